//! Inverse kinematics -> inverse dynamics -> forward dynamics returns to the inverse-
//! kinematics path (docs/model.md §8), the work of the actuators equals the change of kinetic
//! energy (docs/model.md §5), the load distribution lowers the peak torque (docs/model.md §6), and
//! manoeuvre files are checked.

mod common;

use std::path::Path;
use std::sync::OnceLock;

use common::{manoeuvre, root, temp_file, vehicle, wmr_command};
use nalgebra::Vector3;
use wmr::loads::distribute::{b_matrix, minimum_norm};
use wmr::manoeuvre::InitialSteeringError;
use wmr::manoeuvre::{steady_steering, Manoeuvre};
use wmr::output::{self, csv_header};
use wmr::reference::Reference;
use wmr::sim::dynamics::InverseDynamics;
use wmr::sim::integrate::{dopri5, Flow, System, Tolerances};
use wmr::sim::kinematics::InverseKinematics;
use wmr::sim::run::Phase;
use wmr::sim::{simulate, Options, SimError, Simulation, Stop};
use wmr_model::Model;

/// The models of a vehicle to test: the generated one where it is compiled in, and the reference.
fn models(name: &str) -> Vec<(&'static str, Box<dyn Model>)> {
    let mut out: Vec<(&'static str, Box<dyn Model>)> = Vec::new();
    if let Some(m) = wmr_generated::model(name) {
        out.push(("generated", m));
    }
    out.push(("reference", Box::new(Reference::new(&vehicle(name)))));
    out
}

fn run(vehicle_name: &str, man: &Manoeuvre, opts: &Options) -> Vec<(&'static str, Simulation)> {
    let v = vehicle(vehicle_name);
    models(vehicle_name)
        .into_iter()
        .map(|(backend, model)| {
            (
                backend,
                simulate(model.as_ref(), &v, man, opts, &mut |_, _| {}).unwrap(),
            )
        })
        .collect()
}

/// The paper's manoeuvre at the default settings, once per backend for all tests.
fn paper() -> &'static [(&'static str, Simulation)] {
    static SIMS: OnceLock<Vec<(&'static str, Simulation)>> = OnceLock::new();
    SIMS.get_or_init(|| run("paper", &Manoeuvre::paper(), &Options::default()))
}

fn lane_change() -> &'static [(&'static str, Simulation)] {
    static SIMS: OnceLock<Vec<(&'static str, Simulation)>> = OnceLock::new();
    SIMS.get_or_init(|| run("paper", &manoeuvre("lane_change"), &Options::default()))
}

/// The targets of docs/model.md §8: closed loop within 1e-9 rad over the whole manoeuvre, open loop
/// within 1e-8 rad over its first 5 s, at the default tolerances.
fn check_returns_to_path(sims: &[(&str, Simulation)], what: &str) {
    for (backend, sim) in sims {
        let s = output::summary(sim, backend);
        assert!(
            sim.failure().is_none(),
            "{what} on {backend}: {:?}",
            sim.failure()
        );
        assert_eq!(sim.closed.angles.len(), sim.samples.len());
        assert!(
            s.closed_loop.max_abs_difference_all <= 1e-9,
            "{what} on {backend}: closed loop {:e} rad",
            s.closed_loop.max_abs_difference_all
        );
        assert!(
            s.open_loop.as_ref().unwrap().max_abs_difference_first_5s <= 1e-8,
            "{what} on {backend}: open loop {:e} rad over 5 s",
            s.open_loop.as_ref().unwrap().max_abs_difference_first_5s
        );
        // The differences are those of two independent integrations, not identically zero.
        assert!(s.closed_loop.max_abs_difference_all > 0.0);
    }
}

#[test]
fn the_paper_manoeuvre_returns_to_the_inverse_kinematics_path() {
    check_returns_to_path(paper(), "paper");
}

#[test]
fn the_lane_change_returns_to_the_inverse_kinematics_path() {
    let sims = lane_change();
    check_returns_to_path(sims, "lane change");
    // The turning centre moves: the steering angles change by more than 0.1 rad.
    for (_, sim) in sims {
        let n = sim.units;
        for i in 0..n {
            let psi: Vec<f64> = sim.samples.iter().map(|s| s.angles[n + i]).collect();
            let span = psi.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - psi.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(span > 0.1, "psi_{} spans {span} rad", i + 1);
        }
    }
}

#[test]
fn steering_not_matching_the_initial_twist_still_returns_to_the_path() {
    // The wheels start turned against the straight initial twist: the independent rates
    // follow from Tp^-1 t_a, the dependent ones from G, and the angles from their rates.
    let mut man = manoeuvre("lane_change");
    man.duration = 3.0;
    man.steering = wmr::manoeuvre::InitialSteering::Given(vec![0.1, -0.1, 0.05, 0.0]);
    let opts = Options {
        stability_interval: 0.0,
        ..Options::default()
    };
    let sims = run("paper", &man, &opts);
    check_returns_to_path(&sims, "lane change from misaligned wheels");
    for (_, sim) in &sims {
        // The castors swing towards the direction of travel: psi_1 leaves 0.1 rad.
        let psi1: Vec<f64> = sim.samples.iter().map(|s| s.angles[4]).collect();
        assert!((psi1[psi1.len() - 1] - 0.1).abs() > 1e-3, "{psi1:?}");
    }
}

#[test]
fn the_paper_open_loop_diverges_at_the_linearised_growth_rate() {
    for (backend, sim) in paper() {
        let s = output::summary(sim, backend);
        // Unstable along the path (docs/model.md §8: +0.5 to +2.5 per second).
        let mid: Vec<f64> = sim
            .stability
            .iter()
            .filter(|l| (5.0..=40.0).contains(&l.t))
            .map(|l| l.growth_rate)
            .collect();
        assert!(
            mid.iter().all(|g| *g > 0.3),
            "{backend}: growth rates {mid:?}"
        );
        assert!(s.growth_rate.as_ref().unwrap().max_real_part < 5.0);
        // The open loop leaves the path after the first 5 s.
        let t_above = s
            .open_loop
            .as_ref()
            .unwrap()
            .first_above
            .expect("the open loop diverges");
        assert!(t_above > 5.0, "{backend}: above 1e-6 rad at {t_above} s");
        // Its observed exponential rate, between 1e-9 and 1e-3 rad, lies within the range
        // of the linearised growth rates over that time (halved and 1.5 times for slack:
        // the largest mode is not the only one excited).
        let diffs = sim.open.as_ref().unwrap().differences(&sim.samples);
        let worst: Vec<(f64, f64)> = diffs
            .iter()
            .zip(&sim.samples)
            .map(|(d, smp)| (smp.t, d.iter().map(|x| x.abs()).fold(0.0, f64::max)))
            .collect();
        let a = worst.iter().find(|w| w.1 > 1e-9).unwrap();
        let b = worst.iter().find(|w| w.1 > 1e-3).unwrap();
        let observed = (b.1 / a.1).ln() / (b.0 - a.0);
        let window: Vec<f64> = sim
            .stability
            .iter()
            .filter(|l| l.t >= a.0 - 1.0 && l.t <= b.0 + 1.0)
            .map(|l| l.growth_rate)
            .collect();
        let (lo, hi) = window
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, g| {
                (acc.0.min(*g), acc.1.max(*g))
            });
        assert!(
            observed > 0.5 * lo && observed < 1.5 * hi,
            "{backend}: observed rate {observed} per s, linearised {lo}..{hi}"
        );
    }
}

#[test]
fn steady_steering_is_constant_on_the_paper_circle() {
    let v = vehicle("paper");
    for (_, sim) in paper() {
        let n = sim.units;
        // The initial angles satisfy the wheel-centre-along-u_i condition: the velocity of
        // O_i = a_i - d u_i, w k x (O_i - P) with P = (0, R), is along +u_i.
        for (i, unit) in v.units.iter().enumerate() {
            let psi = sim.samples[0].angles[n + i];
            let u = [psi.cos(), psi.sin()];
            let o = [
                unit.axis[0] - unit.trail * u[0],
                unit.axis[1] - unit.trail * u[1],
            ];
            let vel = [-(o[1] - 1.0), o[0]];
            let cross = vel[0] * u[1] - vel[1] * u[0];
            let dot = vel[0] * u[0] + vel[1] * u[1];
            assert!(
                cross.abs() < 1e-14 && dot > 0.0,
                "unit {}: cross {cross:e}",
                i + 1
            );
        }
        // ... and stay constant: the turning centre is fixed in B (docs/model.md §8).
        for s in &sim.samples {
            for i in 0..n {
                let d = (s.angles[n + i] - sim.samples[0].angles[n + i]).abs();
                assert!(d < 1e-9, "psi_{} moved by {d:e} at t = {}", i + 1, s.t);
            }
        }
        // The heading follows the quintic: beta(60) = 2 pi.
        let last = sim.samples.last().unwrap();
        assert!((last.pose[2] - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    }
}

#[test]
fn steady_steering_of_a_straight_or_reversed_twist() {
    let axes = [[0.4, 0.4], [-0.4, -0.4]];
    let trails = [0.05, 0.05];
    assert_eq!(
        steady_steering(&axes, &trails, [0.0, 1.0, 1.0]).unwrap(),
        vec![std::f64::consts::FRAC_PI_4; 2]
    );
    // Turning clockwise (w < 0) about P = (0, -1): the wheel centres still move along +u_i.
    let psi = steady_steering(&axes, &trails, [-1.0, 1.0, 0.0]).unwrap();
    for (a, p) in axes.iter().zip(&psi) {
        let u = [p.cos(), p.sin()];
        let o = [a[0] - 0.05 * u[0], a[1] - 0.05 * u[1]];
        // v = w k x (O - P), w = -1.
        let vel = [(o[1] + 1.0), -o[0]];
        assert!((vel[0] * u[1] - vel[1] * u[0]).abs() < 1e-14);
        assert!(vel[0] * u[0] + vel[1] * u[1] > 0.0);
    }
    // A turning centre on a wheel's castor circle has no steady angle.
    assert!(steady_steering(&[[0.0, 1.0]], &[0.05], [1.0, 1.0, 0.0]).is_err());
}

#[test]
fn distribution_lowers_the_peak_motor_torque() {
    for (backend, sim) in paper() {
        let s = output::summary(sim, backend);
        // The paper's point: spread over eight motors, no motor carries more than a quarter
        // of the largest generalized torque (measured: about 2 %).
        assert!(
            s.peak_torque.max_actuator < 0.25 * s.peak_torque.max_independent,
            "{backend}: {:?}",
            s.peak_torque
        );
        // The split reproduces tau at every sample (B x = tau, docs/model.md §6).
        let model = Reference::new(&vehicle("paper"));
        let mut id = InverseDynamics::new(&model, &[0.0; 8]);
        for smp in sim.samples.iter().step_by(50) {
            let m = Manoeuvre::paper();
            let p = id
                .solve(&m.twist(smp.t), &m.twist_dot(smp.t), &smp.angles[4..])
                .unwrap();
            let tau = id.layout().e_transpose(&id.terms().g, &smp.split);
            for k in 0..3 {
                assert!((tau[k] - p.tau[k]).abs() < 1e-12 * (1.0 + p.tau[k].abs()));
            }
        }
    }
}

/// The inverse-kinematics ODE with two quadratures: the work of the minimum-norm actuator
/// torques, `int x . (E theta_dot_a) dt`, and of the damping, `-int sum d_j rate_j^2 dt`.
struct Work<'a> {
    ik: InverseKinematics<'a>,
    id: InverseDynamics<'a>,
    manoeuvre: &'a Manoeuvre,
    damping: Vec<f64>,
}

impl System for Work<'_> {
    type Error = SimError;
    fn dim(&self) -> usize {
        self.ik.dim() + 2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let m = self.ik.dim();
        self.ik.rhs(t, &y[..m], &mut dy[..m])?;
        let n = self.damping.len() / 2;
        let p = self.id.solve(
            &self.manoeuvre.twist(t),
            &self.manoeuvre.twist_dot(t),
            &y[3 + n..3 + 2 * n],
        )?;
        let b = b_matrix(self.id.layout(), &self.id.terms().g);
        let x = minimum_norm(&b, &Vector3::from(p.tau))?;
        let jr = self.id.joint_rates();
        dy[m] = x.iter().zip(jr).map(|(x, r)| x * r).sum();
        dy[m + 1] = -jr
            .iter()
            .zip(&self.damping)
            .map(|(r, d)| d * r * r)
            .sum::<f64>();
        Ok(())
    }
}

/// Kinetic energy 1/2 theta_dot_a^T I theta_dot_a (docs/model.md §5) on the path at (t, psi).
fn kinetic_energy(model: &dyn Model, damping: &[f64], man: &Manoeuvre, t: f64, psi: &[f64]) -> f64 {
    let mut id = InverseDynamics::new(model, damping);
    let p = id.solve(&man.twist(t), &man.twist_dot(t), psi).unwrap();
    let r = Vector3::from(p.rates);
    0.5 * r.dot(&(id.terms().inertia * r))
}

fn check_work(vehicle_name: &str, man: &Manoeuvre) {
    let v = vehicle(vehicle_name);
    let damping = wmr::sim::damping(&v);
    for (backend, model) in models(vehicle_name) {
        let model: &dyn Model = model.as_ref();
        let n = v.n();
        let psi0 = man.initial_steering(&v).unwrap();
        let mut sys = Work {
            ik: InverseKinematics::new(model, man),
            id: InverseDynamics::new(model, &damping),
            manoeuvre: man,
            damping: damping.clone(),
        };
        let mut y0 = vec![0.0; sys.dim()];
        y0[3 + n..3 + 2 * n].copy_from_slice(&psi0);
        let mut end = Vec::new();
        let out = dopri5(
            &mut sys,
            0.0,
            &y0,
            &[0.0, man.duration],
            Tolerances::new(1e-12, 1e-14),
            &mut |_, _, y| {
                end = y.to_vec();
                Flow::Continue
            },
        );
        assert!(out.halt.is_none(), "{:?}", out.halt);
        let m = 3 + 2 * n;
        let (w_act, w_diss) = (end[m], end[m + 1]);
        let k0 = kinetic_energy(model, &damping, man, 0.0, &psi0);
        let k1 = kinetic_energy(model, &damping, man, man.duration, &end[3 + n..3 + 2 * n]);
        let scale = w_act.abs().max(w_diss.abs()).max(k1.max(k0));
        let balance = (w_act + w_diss - (k1 - k0)).abs();
        // Quadrature at rtol 1e-12 over a few hundred steps: 1e-8 relative is ample.
        assert!(
            balance <= 1e-8 * scale,
            "{vehicle_name} on {backend}: work {w_act} + {w_diss} J, energy change {} J",
            k1 - k0
        );
        eprintln!("{vehicle_name} on {backend}: actuators {w_act:.6e} J, damping {w_diss:.6e} J, energy change {:.6e} J, balance {balance:.1e} J", k1 - k0);
        assert!(w_act.abs() > 0.0 && scale > 0.0);
    }
}

#[test]
fn actuator_work_equals_the_change_of_kinetic_energy() {
    // The paper vehicle (no damping) over the first half of its manoeuvre: speeding up.
    let mut half = Manoeuvre::paper();
    half.duration = 30.0;
    check_work("paper", &half);
    // The tricycle and the carrier have damping: actuator work = energy change + dissipation.
    check_work("tricycle", &manoeuvre("lane_change"));
    check_work("carrier6", &manoeuvre("lane_change"));
}

/// The figure eight at T = 40 s for 10 s: it drives the paper vehicle's independent set
/// through a singular choice (J_b singular) near t = 7.4 s.
fn figure_eight_40() -> Manoeuvre {
    let mut man = manoeuvre("figure_eight");
    let tt: f64 = 40.0;
    let c = 384.0 * std::f64::consts::PI / tt.powi(6);
    man.duration = 10.0;
    let wmr::manoeuvre::Twist::Polynomials(twist) = &mut man.twist else {
        panic!("figure_eight.toml gives polynomials");
    };
    twist[0] = wmr::manoeuvre::Polynomial::new(vec![
        0.0,
        0.0,
        c * tt.powi(3),
        -4.0 * c * tt * tt,
        5.0 * c * tt,
        -2.0 * c,
    ]);
    man
}

/// max |closed loop - path| over the samples before `t_end`.
fn off_path(sim: &Simulation, t_end: f64) -> f64 {
    sim.closed
        .differences(&sim.samples)
        .iter()
        .zip(&sim.samples)
        .filter(|(_, s)| s.t < t_end)
        .flat_map(|(d, _)| d.iter())
        .fold(0.0f64, |a, d| a.max(d.abs()))
}

/// The default options in joint coordinates, without the stability pass.
fn in_joints() -> Options {
    Options {
        stability_interval: 0.0,
        coordinates: wmr::sim::coordinates::CoordinateChoice::Joints,
        ..Options::default()
    }
}

#[test]
fn the_joint_forward_step_crosses_a_singular_choice_on_both_backends() {
    // In joint coordinates (`auto` would run it in platform coordinates). Through I the step
    // lost cond(Tp)^2 eps and collapsed near the singular choice; through the platform terms
    // (docs/model.md §16) only t_a = Tp theta_dot_a sees the pivot, so no stage is refused and
    // both backends cross it alike.
    let man = figure_eight_40();
    let opts = in_joints();
    let v = vehicle("paper");
    let reference = Reference::new(&v);
    let generated = wmr_generated::model("paper").unwrap();
    let runs: Vec<Simulation> = [&reference as &dyn Model, generated.as_ref()]
        .into_iter()
        .map(|m| simulate(m, &v, &man, &opts, &mut |_, _| {}).unwrap())
        .collect();
    let mut nearest = f64::INFINITY;
    for sim in &runs {
        assert!(sim.failure().is_none(), "{}", sim.failure().unwrap());
        assert_eq!(sim.closed.angles.len(), sim.samples.len());
        // Before the crossing the loop holds the path to 1e-9 (docs/model.md §8); the
        // crossing amplifies round-off by cond(Tp) and the loop pulls it back (measured at
        // most 3.0e-6 and 3.6e-6 rad at 8.0 s, 4e-7 at 10 s).
        let (before, all) = (off_path(sim, 7.0), off_path(sim, 11.0));
        assert!(before <= 1e-9, "{before:e}");
        assert!(all <= 1e-5, "{all:e}");
        nearest = nearest.min(all);
    }
    // The two backends' runs agree well inside the distance either keeps from the path: the
    // crossing amplifies their (different) round-off alike, so how close they come depends
    // on the order of the arithmetic (measured 5.2e-7; 5e-8 with another order of the
    // generated sums), but a third of that distance (1.0e-6) holds for both.
    let worst = runs[0]
        .closed
        .angles
        .iter()
        .zip(&runs[1].closed.angles)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max);
    assert!(worst <= nearest / 3.0, "{worst:e} against {nearest:e}");
}

#[test]
fn a_singular_stretch_of_the_path_stops_the_run_and_keeps_the_samples() {
    // The tight figure eight puts a singular choice on the path itself: the inverse
    // kinematics refuses Tp there (docs/model.md §4) and the run keeps what came before.
    let opts = in_joints();
    let v = vehicle("paper");
    let model = Reference::new(&v);
    let sim = simulate(
        &model,
        &v,
        &manoeuvre("figure_eight_tight"),
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let failure = sim.failure().expect("the run stops");
    assert_eq!(failure.phase, Phase::InverseKinematics, "{failure}");
    match failure.stop {
        Stop::Failed {
            t,
            error: SimError::Singular(_),
        } => assert!((7.0..8.0).contains(&t), "{failure}"),
        _ => panic!("expected Tp refused as singular, got {failure}"),
    }
    // The samples before the stop are kept, and the closed loop on them is on the path.
    assert!(sim.samples.len() >= 70, "{}", sim.samples.len());
    assert_eq!(sim.closed.angles.len(), sim.samples.len());
    let worst = off_path(&sim, f64::INFINITY);
    assert!(worst < 1e-9, "{worst:e}");
}

#[test]
fn bad_manoeuvre_files_name_the_file_and_the_field() {
    let cases = [
        (
            "no_duration.toml",
            "[twist]\nw = [0.1]\n",
            "duration",
            "missing",
        ),
        (
            "negative.toml",
            "duration = -1.0\n[twist]\nw = [0.1]\n",
            "duration",
            "positive",
        ),
        (
            "word.toml",
            "duration = 1.0\n[twist]\nw = [0.1]\n[initial]\nsteering = \"straight\"\n",
            "initial.steering",
            "steady",
        ),
        (
            "typo.toml",
            "duration = 1.0\n[twist]\nomega = [0.1]\n",
            "twist.omega",
            "omega",
        ),
        ("zero.toml", "duration = 1.0\n[twist]\n", "twist", "zero"),
        (
            "text.toml",
            "duration = 1.0\n[twist]\nw = [\"fast\"]\n",
            "twist.w",
            ":3: ",
        ),
    ];
    for (file, text, field, needle) in cases {
        let path = temp_file(file, text);
        let err = Manoeuvre::from_file(&path).unwrap_err();
        let msg = err.to_string();
        assert_eq!(err.field, field, "{file}: {msg}");
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(msg.contains(needle), "{file}: {msg}");
        if file == "text.toml" {
            assert_eq!(err.line, Some(3), "{msg}");
        }
    }
    let err = Manoeuvre::from_file(Path::new("/nonexistent/m.toml")).unwrap_err();
    assert!(err.to_string().contains("cannot read"));
    // Given angles must match the vehicle.
    let path = temp_file(
        "angles.toml",
        "duration = 1.0\n[twist]\nv_x = [0.1]\n[initial]\nsteering = [0.0, 0.1]\n",
    );
    let m = Manoeuvre::from_file(&path).unwrap();
    assert_eq!(
        m.initial_steering(&vehicle("paper")).unwrap_err(),
        InitialSteeringError::Count {
            manoeuvre: "angles".into(),
            got: 2,
            units: 4
        }
    );
}

#[test]
fn the_command_writes_its_files() {
    let dir = std::env::temp_dir().join(format!("wmr-sim-cli-{}", std::process::id()));
    let out = wmr_command()
        .args(["simulate", "paper", "--backend", "reference", "--manoeuvre"])
        .arg(root().join("manoeuvres/lane_change.toml"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    for f in [
        "timeseries.csv",
        "summary.json",
        "figure4.png",
        "figure4.svg",
        "figure5.png",
        "figure5.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
        assert!(printed.contains(f), "{f} not printed");
    }
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    // The paper vehicle has the traction keys: the contact columns follow (docs/model.md §12).
    let mut header = csv_header(4);
    header.extend(wmr::output::contact::header(4));
    // Then the motors' open-loop differences (docs/model.md §8), last.
    header.extend(
        wmr::output::angle_names(4)
            .iter()
            .map(|s| format!("olm_err_{s}")),
    );
    assert_eq!(lines.next().unwrap(), header.join(","));
    assert_eq!(
        csv_header(4).len(),
        1 + 3 + 8 + 8 + 1 + 3 + 3 + 8 + 8 + 8 + 8
    );
    assert_eq!(lines.count(), 101);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["closed_loop"]["max_abs_difference_all"]
            .as_f64()
            .unwrap()
            <= 1e-9
    );
    assert!(summary["open_loop"]["max_abs_difference"]["psi_3"].is_number());
    assert!(summary["growth_rate"]["max_real_part"].is_number());
    assert!(summary["run_time_s"]["total"].as_f64().unwrap() > 0.0);
    // A bad manoeuvre file is an error naming it.
    let bad = temp_file("bad.toml", "duration = 0\n[twist]\nw = [1]\n");
    let out = wmr_command()
        .args(["simulate", "paper", "--backend", "reference", "--manoeuvre"])
        .arg(&bad)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.toml:1: field `duration`"));
}
