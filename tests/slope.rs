//! Runs on a slope (docs/model.md §19): holding still, a free run's energy, the contact
//! totals, level ground unchanged, and the refusals of bad slopes.

mod common;

use std::path::Path;

use nalgebra::Vector3;
use wmr::backend::{load, Backend};
use wmr::manoeuvre::ground::GRAVITY;
use wmr::manoeuvre::{Ground, Manoeuvre};
use wmr::sim::coordinates::{CoordinateChoice, Coordinates};
use wmr::sim::dynamics::ForwardAccelerations;
use wmr::sim::integrate::{dopri5, Flow, System, Tolerances};
use wmr::sim::{simulate, Options};
use wmr_derive::Vehicle;

fn manoeuvre(text: &str) -> Manoeuvre {
    Manoeuvre::from_toml(text, Path::new("test.toml"), "test").unwrap()
}

fn total_mass(v: &Vehicle) -> f64 {
    v.platform.mass
        + v.units
            .iter()
            .map(|u| u.link.mass + u.wheel.mass)
            .sum::<f64>()
}

/// Holding still takes torque; the minimum-norm torques of the inverse dynamics hold the
/// vehicle: the open-loop forward run from rest stays there. Its accelerations are round-off
/// of I_P^-1 (tau_P + gamma_P) with |gamma_P| ~ 20 N, ~1e-15 m/s^2, which over 1 s moves the
/// vehicle by ~1e-15 m: 1e-12 leaves room for the integrator's own round-off.
#[test]
fn at_rest_on_a_slope_the_minimum_norm_torques_hold_the_vehicle() {
    let v = common::paper();
    let model = load("paper", Backend::Generated).unwrap();
    let m = common::at_rest_on_a_slope(1.0);
    for coordinates in [CoordinateChoice::Platform, CoordinateChoice::Joints] {
        let opts = Options {
            coordinates,
            ..Options::default()
        };
        let sim = simulate(model.as_ref(), &v, &m, &opts, &mut |_, _| {}).unwrap();
        assert!(sim.failure().is_none(), "{:?}", sim.failure());
        let open = sim.open.as_ref().unwrap();
        let pose_moved = open.pose_differences(&sim.samples);
        let angles_moved = open.angles.iter().zip(&sim.samples).flat_map(|(a, s)| {
            a.iter()
                .zip(&s.angles)
                .map(|(x, y)| x - y)
                .collect::<Vec<_>>()
        });
        let moved = pose_moved
            .iter()
            .flatten()
            .copied()
            .chain(angles_moved)
            .fold(0.0f64, |acc, x| acc.max(x.abs()));
        assert!(moved < 1e-12, "{coordinates:?}: moved {moved:e}");
        // Holding still takes torque.
        let peak = sim.samples[0]
            .split
            .iter()
            .fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(peak > 0.1, "{coordinates:?}: peak motor torque {peak}");
        // The ground's friction holds the weight's in-plane part, its normal loads the rest.
        let contact = sim
            .contact
            .as_ref()
            .expect("the paper vehicle has contact keys");
        let weight = total_mass(&v) * GRAVITY;
        let alpha = 10f64.to_radians();
        for (cs, s) in contact.contacts.iter().zip(&sim.samples) {
            let psi = &s.angles[4..];
            let (mut fx, mut fy) = (0.0, 0.0);
            for (c, &p) in cs.iter().zip(psi) {
                let (sn, cn) = p.sin_cos();
                fx += c.f_long * cn - c.f_lat * sn;
                fy += c.f_long * sn + c.f_lat * cn;
            }
            let normal: f64 = cs.iter().map(|c| c.normal).sum();
            // Sums of a few terms of 10 to 100 N: round-off 1e-13 N, 1e-12 relative.
            assert!(
                (fx.hypot(fy) - weight * alpha.sin()).abs() < 1e-12 * weight,
                "friction {} vs {}",
                fx.hypot(fy),
                weight * alpha.sin()
            );
            // At heading 0 the slope descends towards +j: friction points uphill, -j.
            assert!(fy < 0.0 && fx.abs() < 1e-12 * weight, "({fx}, {fy})");
            assert!((normal - weight * alpha.cos()).abs() < 1e-12 * weight);
        }
        // The slope descends towards +y: the uphill wheels (right, -y: units 2 and 4) carry
        // less than the downhill ones (left: units 1 and 3).
        let n = &contact.contacts[0];
        assert!(
            n[1].normal < n[0].normal && n[3].normal < n[2].normal,
            "{n:?}"
        );
    }
}

/// A free run (no torque, no damping) on a slope, platform coordinates.
struct FreeRun<'a> {
    forward: ForwardAccelerations<'a>,
    ground: Ground,
    n: usize,
}

impl System for FreeRun<'_> {
    type Error = wmr::sim::SimError;

    fn dim(&self) -> usize {
        3 + self.n + 3
    }

    /// y = [X, Y, beta, psi (n), t_a (3)].
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
        let n = self.n;
        let (beta, psi, t_a) = (y[2], &y[3..3 + n], [y[3 + n], y[4 + n], y[5 + n]]);
        let g_body = self.ground.g_body(beta);
        let a = self
            .forward
            .accelerations_on_slope(psi, &t_a, &Vector3::zeros(), &g_body)?;
        let (s, c) = beta.sin_cos();
        dy[0] = t_a[1] * c - t_a[2] * s;
        dy[1] = t_a[1] * s + t_a[2] * c;
        dy[2] = t_a[0];
        for i in 0..n {
            dy[3 + i] = self.forward.joint_rates()[2 * i + 1];
        }
        dy[3 + n..].copy_from_slice(a.as_slice());
        Ok(())
    }
}

/// Kinetic energy 1/2 t_a^T I_P t_a plus the potential of the in-plane weight,
/// -sum_b m_b g_p . r_b, every mass centre r_b in the plane's axes.
fn energy(v: &Vehicle, model: &dyn wmr_model::Model, ground: &Ground, y: &[f64]) -> f64 {
    let n = v.n();
    let (x, yy, beta, psi) = (y[0], y[1], y[2], &y[3..3 + n]);
    let t_a = Vector3::new(y[3 + n], y[4 + n], y[5 + n]);
    let mut terms = wmr_model::PlatformTerms::new(n);
    model.platform_dynamics(psi, &[0.0; 3], &mut terms).unwrap();
    let kinetic = 0.5 * t_a.dot(&(terms.inertia * t_a));
    let (s, c) = beta.sin_cos();
    let in_plane = |p: [f64; 2]| [x + c * p[0] - s * p[1], yy + s * p[0] + c * p[1]];
    let mut bodies = vec![(v.platform.mass, v.platform.mass_centre)];
    for (u, &p) in v.units.iter().zip(psi) {
        let (sn, cn) = p.sin_cos();
        let [su, se] = u.link.mass_centre;
        let a = u.axis;
        bodies.push((
            u.link.mass,
            [a[0] + su * cn - se * sn, a[1] + su * sn + se * cn],
        ));
        bodies.push((u.wheel.mass, [a[0] - u.trail * cn, a[1] - u.trail * sn]));
    }
    let g = ground.in_plane();
    let potential: f64 = bodies
        .iter()
        .map(|(m, p)| {
            let r = in_plane(*p);
            -m * (g[0] * r[0] + g[1] * r[1])
        })
        .sum();
    kinetic + potential
}

/// Energy is conserved in a free run on a slope: the weight's work is what gamma_P does, so
/// kinetic plus potential energy stays constant to the integrator's tolerance. Dormand-Prince
/// at rtol 1e-11 over 2 s: local errors ~1e-11 of the state over some 100 steps, so a drift
/// of order 1e-10 of the energy scale (~100 J: 10 kg, speeds ~1 m/s, 5 m across a 15 deg
/// slope) at most; measured ~1e-12 J. 1e-8 J is the bound.
#[test]
fn a_free_run_on_a_slope_conserves_its_energy() {
    for name in ["paper", "carrier6", "tricycle"] {
        let v = wmr::backend::vehicle(name).unwrap();
        let model = load(name, Backend::Generated).unwrap();
        let ground = Ground::from_degrees(15.0, 30.0).unwrap();
        let n = v.n();
        let mut sys = FreeRun {
            // No damping: carrier6's own would dissipate energy.
            forward: ForwardAccelerations::in_coordinates(
                Coordinates::Platform,
                model.as_ref(),
                &vec![0.0; 2 * n],
            ),
            ground,
            n,
        };
        let mut y0 = vec![0.0, 0.0, 0.4];
        y0.extend((0..n).map(|i| 0.2 + 0.3 * i as f64));
        y0.extend([0.3, 0.8, -0.2]);
        let e0 = energy(&v, model.as_ref(), &ground, &y0);
        let times: Vec<f64> = (0..=20).map(|k| 0.1 * k as f64).collect();
        let tol = Tolerances {
            rtol: 1e-11,
            atol: 1e-12,
            h_max: 0.05,
            h_min: 1e-10,
            max_steps: 1_000_000,
        };
        let mut worst = 0.0f64;
        let mut moved = 0.0f64;
        let outcome = dopri5(&mut sys, 0.0, &y0, &times, tol, &mut |_, _, y| {
            worst = worst.max((energy(&v, model.as_ref(), &ground, y) - e0).abs());
            moved = moved.max(y[0].hypot(y[1]));
            Flow::Continue
        });
        assert!(outcome.halt.is_none(), "{name}: the free run stopped");
        println!("{name}: energy drift {worst:.2e} J over 2 s, moved {moved:.2} m");
        assert!(moved > 0.5, "{name}: the run hardly moved ({moved} m)");
        assert!(worst < 1e-8, "{name}: energy drifted by {worst:e} J");
    }
}

/// Without a slope the downhill direction changes nothing: the run is cell for cell the same
/// as one without a `[ground]` table.
#[test]
fn level_ground_ignores_the_downhill_direction() {
    let v = common::paper();
    let model = load("paper", Backend::Generated).unwrap();
    let base = "duration = 3.0\n[twist]\nw = [0.0, 0.2]\nv_x = [0.5]\n";
    let plain = manoeuvre(base);
    let turned = manoeuvre(&format!("{base}[ground]\nslope = 0.0\ndownhill = 37.0\n"));
    let opts = Options::default();
    let a = simulate(model.as_ref(), &v, &plain, &opts, &mut |_, _| {}).unwrap();
    let b = simulate(model.as_ref(), &v, &turned, &opts, &mut |_, _| {}).unwrap();
    assert_eq!(
        wmr::output::csv(&a),
        wmr::output::csv(&b),
        "level ground with a downhill direction changed the run"
    );
}

#[test]
fn bad_slopes_are_refused_with_the_field_and_line() {
    for (table, field, what) in [
        ("slope = 45.0", "ground.slope", "below 45"),
        ("slope = -3.0", "ground.slope", "at least 0"),
        ("slope = nan", "ground.slope", "finite"),
        ("slope = 10.0\ndownhill = inf", "ground.downhill", "finite"),
        ("tilt = 3.0", "ground", "tilt"),
    ] {
        let text = format!("duration = 1.0\n[twist]\nv_x = [0.5]\n[ground]\n{table}\n");
        let e = Manoeuvre::from_toml(&text, Path::new("bad.toml"), "bad").unwrap_err();
        let shown = e.to_string();
        assert!(shown.contains("bad.toml"), "{shown}");
        assert!(shown.contains(field), "{table}: {shown}");
        assert!(shown.contains(what), "{table}: {shown}");
        assert!(e.line.is_some(), "{table}: no line in {shown}");
    }
}

#[test]
fn bad_slope_options_are_refused_before_any_work() {
    let out = std::env::temp_dir().join(format!("wmr-slope-{}", std::process::id()));
    for (args, expected) in [
        (
            vec!["--slope", "45"],
            "--slope: slope must be at least 0 and below 45",
        ),
        (
            vec!["--slope", "NaN"],
            "--slope: slope must be a finite number",
        ),
        (
            vec!["--slope", "5", "--downhill", "inf"],
            "--downhill: downhill must be a finite",
        ),
    ] {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmr"))
            .args(["simulate", "paper", "--out"])
            .arg(&out)
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{args:?} ran");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
