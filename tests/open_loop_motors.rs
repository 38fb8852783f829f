//! The two open loops (docs/model.md §8): the generalized forces of the inverse dynamics
//! held, or all 2n motor torques of the split held. For the paper run the first leaves the
//! path, the second stays on it; at rest on a slope both hold still; the motors' linearisation
//! against central differences; `--open-loop` on the command line.

mod common;

use std::path::Path;

use wmr::backend::{load, Backend};
use wmr::loads::distribute::Distribution;
use wmr::manoeuvre::Manoeuvre;
use wmr::output::{self, OPEN_LOOP_THRESHOLD};
use wmr::sim::coordinates::{CoordinateChoice, Coordinates};
use wmr::sim::run::{ForwardRun, OpenLoops};
use wmr::sim::stability::{growth, linearise_motors, numeric_jacobian_motors};
use wmr::sim::{damping, simulate, Options, Simulation};

/// The largest |forward - inverse| of a run's angles up to time `t`, rad.
fn worst_until(sim: &Simulation, run: &ForwardRun, t: f64) -> f64 {
    run.differences(&sim.samples)
        .iter()
        .zip(&sim.samples)
        .filter(|(_, s)| s.t <= t + 1e-9)
        .flat_map(|(d, _)| d.iter().map(|x| x.abs()))
        .fold(0.0, f64::max)
}

#[test]
fn holding_the_motor_torques_keeps_the_paper_run_on_its_path_while_holding_tau_leaves_it() {
    let v = common::paper();
    let man = Manoeuvre::paper();
    for backend in [Backend::Generated, Backend::Reference] {
        let model = load("paper", backend).unwrap();
        let sim = simulate(
            model.as_ref(),
            &v,
            &man,
            &Options::default(),
            &mut |_, _| {},
        )
        .unwrap();
        assert!(sim.failure().is_none(), "{backend:?}: {:?}", sim.failure());
        assert_eq!(sim.coordinates, Coordinates::Joints);
        let motors = sim
            .open_motors
            .as_ref()
            .expect("the motors' open loop runs");
        let open = sim.open.as_ref().expect("the generalized open loop runs");
        assert!(motors.halt.is_none(), "{backend:?}: {:?}", motors.halt);
        assert_eq!(motors.angles.len(), sim.samples.len(), "{backend:?}");
        let figures: Vec<String> = [5.0, 10.0, 30.0, 60.0]
            .iter()
            .map(|&t| {
                format!(
                    "{t} s: {:.2e} / {:.2e}",
                    worst_until(&sim, open, t),
                    worst_until(&sim, motors, t)
                )
            })
            .collect();
        println!(
            "{backend:?}: max |forward - inverse| (generalized / motors) up to {}",
            figures.join(", ")
        );
        // Holding the motors: within 1e-6 rad over the whole 60 s (2e-8 rad here).
        let held = worst_until(&sim, motors, 60.0);
        assert!(held < OPEN_LOOP_THRESHOLD, "{backend:?}: motors {held:e}");
        // Holding tau: past 1e-6 rad well before the end.
        let summary = output::summary(&sim, "test");
        let first = summary.open_loop.as_ref().unwrap().first_above;
        assert!(first.is_some_and(|t| t < 30.0), "{backend:?}: {first:?}");
        assert!(worst_until(&sim, open, 60.0) > OPEN_LOOP_THRESHOLD);
        let m = summary.open_loop_motors.as_ref().unwrap();
        assert_eq!(m.first_above, None, "{backend:?}");
        assert_eq!(m.max_abs_difference_all, held);
        // The motors' linearisation: far slower growth than holding tau.
        let (g, gm) = (
            summary.growth_rate.as_ref().unwrap().max_real_part,
            summary.growth_rate_motors.as_ref().unwrap().max_real_part,
        );
        println!("{backend:?}: growth rates up to {g:.3} (generalized), {gm:.3} (motors) 1/s");
        assert!(gm.is_finite() && gm < 0.5 * g, "{backend:?}: {gm} vs {g}");
    }
}

/// The closed-form Jacobian of the motors' open loop (the derivative of B(psi) x included)
/// against central differences of z_dot with x held, in both coordinate systems.
#[test]
fn the_motors_linearisation_matches_central_differences() {
    let v = common::paper();
    let man = Manoeuvre::paper();
    let model = load("paper", Backend::Generated).unwrap();
    let model = model.as_ref();
    for (choice, coordinates) in [
        (CoordinateChoice::Joints, Coordinates::Joints),
        (CoordinateChoice::Platform, Coordinates::Platform),
    ] {
        let opts = Options {
            coordinates: choice,
            open_loops: OpenLoops::Motors,
            stability_interval: 5.0,
            ..Options::default()
        };
        let sim = simulate(model, &v, &man, &opts, &mut |_, _| {}).unwrap();
        assert!(sim.open.is_none() && sim.stability.is_empty());
        assert!(sim.stability_motors.len() >= 12, "{coordinates:?}");
        let n = v.n();
        let dist = Distribution::MinimumNorm;
        let (mut worst_entry, mut worst_rate) = (0.0f64, 0.0f64);
        for l in &sim.stability_motors {
            let s = sim.samples.iter().find(|s| s.t == l.t).unwrap();
            let psi = &s.angles[n..];
            let d = damping(&v);
            let closed = linearise_motors(coordinates, model, &d, &man, &dist, l.t, psi).unwrap();
            assert_eq!(closed.growth_rate, l.growth_rate);
            let numeric =
                numeric_jacobian_motors(coordinates, model, &d, &man, &dist, l.t, psi).unwrap();
            let by_differences = growth(l.t, numeric.clone()).unwrap();
            // The closed-form Jacobian itself, rebuilt from the path point's torques.
            let mut inverse =
                wmr::sim::dynamics::InverseDynamics::in_coordinates(coordinates, model, &d);
            let p = inverse
                .solve(&man.twist(l.t), &man.twist_dot(l.t), psi)
                .unwrap();
            let x = dist
                .split(&inverse.b_matrix(), &nalgebra::Vector3::from(p.tau))
                .unwrap();
            let jac = wmr::sim::linear::reduced_jacobian_motors(
                coordinates,
                model,
                psi,
                &p.rates,
                x.as_slice(),
            )
            .unwrap();
            worst_entry = worst_entry.max((jac - &numeric).amax() / numeric.amax());
            worst_rate = worst_rate.max((closed.growth_rate - by_differences.growth_rate).abs());
        }
        println!(
            "{coordinates:?}: worst entry difference {worst_entry:.2e}, growth-rate difference {worst_rate:.2e} 1/s"
        );
        // As for the generalized open loop (tests/linearisation.rs): ~1e-10 round-off of the
        // differences, 1e-7 for the larger entries' cancellation.
        assert!(worst_entry < 1e-7, "{coordinates:?}: {worst_entry:e}");
        assert!(worst_rate < 1e-5, "{coordinates:?}: {worst_rate:e}");
    }
}

/// Holding still on a slope takes torque; held either way, as generalized forces or as the
/// motors' torques, it holds the vehicle: both open loops stay at rest (round-off of
/// I_P^-1 (tau_P + gamma_P), ~1e-15 m/s^2, moves it by far less than 1e-12).
#[test]
fn at_rest_on_a_slope_both_open_loops_stay_at_rest() {
    let v = common::paper();
    let man = common::at_rest_on_a_slope(2.0);
    for backend in [Backend::Generated, Backend::Reference] {
        let model = load("paper", backend).unwrap();
        for coordinates in [CoordinateChoice::Platform, CoordinateChoice::Joints] {
            let opts = Options {
                coordinates,
                ..Options::default()
            };
            let sim = simulate(model.as_ref(), &v, &man, &opts, &mut |_, _| {}).unwrap();
            assert!(sim.failure().is_none(), "{:?}", sim.failure());
            let peak = sim.samples[0]
                .split
                .iter()
                .fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(peak > 0.1, "holding still takes torque: {peak}");
            for (what, run) in [("generalized", &sim.open), ("motors", &sim.open_motors)] {
                let run = run.as_ref().unwrap();
                assert!(run.halt.is_none(), "{what}: {:?}", run.halt);
                assert_eq!(run.angles.len(), sim.samples.len());
                let poses = run.pose_differences(&sim.samples);
                let moved = poses
                    .iter()
                    .flatten()
                    .copied()
                    .chain(run.differences(&sim.samples).into_iter().flatten())
                    .fold(0.0f64, |acc, x| acc.max(x.abs()));
                assert!(
                    moved < 1e-12,
                    "{backend:?} {coordinates:?} {what}: moved {moved:e}"
                );
            }
        }
    }
}

/// Runs `wmr simulate paper` into a fresh folder with extra arguments; returns the folder.
fn run_cli(name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = common::scratch(name).join("out");
    let status = common::wmr_command()
        .args([
            "simulate",
            "paper",
            "--no-plots",
            "--no-animation",
            "--no-report",
        ])
        .arg("--out")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    out
}

/// The summary without its wall times, which no two runs share.
fn without_times(v: &mut serde_json::Value) {
    if let Some(map) = v.as_object_mut() {
        map.remove("run_time_s");
        for (_, child) in map.iter_mut() {
            without_times(child);
        }
    }
}

/// `--open-loop generalized` writes what the program wrote before the motors' open loop: the
/// CSV's columns and the summary's keys of the generalized open loop alone, each equal to
/// the default run's, which only appends the motors' columns and keys.
#[test]
fn open_loop_generalized_reproduces_the_outputs_without_the_motors() {
    let generalized = run_cli("ol-generalized", &["--open-loop", "generalized"]);
    let both = run_cli("ol-both", &[]);
    let motors = run_cli("ol-motors", &["--open-loop", "motors"]);
    let read = |dir: &Path| std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let (g, b, m) = (read(&generalized), read(&both), read(&motors));
    let header = output::csv_header(4);
    let g_lines: Vec<&str> = g.lines().collect();
    // Today's columns: those of `csv_header`, then the contact columns, no motors' ones.
    assert!(g_lines[0].starts_with(&format!("{},f_long_1,", header.join(","))));
    assert!(!g_lines[0].contains("olm_"));
    // The default run: every row starts with the generalized run's row, bit for bit, and
    // adds the 2n motors' differences.
    let b_lines: Vec<&str> = b.lines().collect();
    assert_eq!(g_lines.len(), b_lines.len());
    let olm: Vec<String> = output::angle_names(4)
        .iter()
        .map(|s| format!("olm_err_{s}"))
        .collect();
    assert_eq!(b_lines[0], format!("{},{}", g_lines[0], olm.join(",")));
    for (gl, bl) in g_lines.iter().zip(&b_lines).skip(1) {
        assert!(bl.starts_with(&format!("{gl},")), "{gl}\n{bl}");
        assert_eq!(bl.split(',').count(), gl.split(',').count() + 8);
    }
    // Only the motors: the generalized differences are empty, the motors' equal the default's.
    let m_lines: Vec<&str> = m.lines().collect();
    assert_eq!(m_lines[0], b_lines[0]);
    for (ml, bl) in m_lines.iter().zip(&b_lines).skip(1) {
        let (mc, bc): (Vec<&str>, Vec<&str>) = (ml.split(',').collect(), bl.split(',').collect());
        let ol = header.iter().position(|h| h == "ol_err_theta_1").unwrap();
        assert!(mc[ol..ol + 8].iter().all(|c| c.is_empty()));
        assert_eq!(mc[..ol], bc[..ol]);
        assert_eq!(mc[ol + 8..], bc[ol + 8..]);
    }
    let json = |dir: &Path| -> serde_json::Value {
        let mut v =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        without_times(&mut v);
        v
    };
    let (gj, mut bj, mj) = (json(&generalized), json(&both), json(&motors));
    for key in ["open_loop", "growth_rate"] {
        assert!(gj.get(key).is_some() && mj.get(key).is_none(), "{key}");
    }
    for key in ["open_loop_motors", "growth_rate_motors"] {
        assert!(gj.get(key).is_none(), "{key}");
        assert_eq!(mj[key], bj[key], "{key}");
        bj.as_object_mut().unwrap().remove(key);
    }
    assert_eq!(gj, bj, "the default summary less the motors' keys");
}

#[test]
fn a_bad_open_loop_value_is_refused_by_the_parser() {
    let out = common::wmr(&["simulate", "paper", "--open-loop", "sideways"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("invalid value 'sideways' for '--open-loop <OPEN_LOOP>'"),
        "{err}"
    );
    assert!(
        err.contains("[possible values: generalized, motors, both]"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}
