//! Simulation in platform coordinates (docs/model.md §10): the manoeuvres that make the
//! paper's joint set singular run to their end, `auto` picks the right coordinates, and
//! where both formulations are regular they distribute the same motor torques.

mod common;

use std::path::Path;

use common::{manoeuvre, root, vehicle};
use nalgebra::Vector3;
use wmr::loads::distribute::minimum_norm;
use wmr::manoeuvre::Manoeuvre;
use wmr::output;
use wmr::reference::Reference;
use wmr::sim::coordinates::{CoordinateChoice, Coordinates};
use wmr::sim::dynamics::InverseDynamics;
use wmr::sim::{simulate, Options, Simulation};
use wmr_derive::Vehicle;
use wmr_model::Model;

fn run(v: &Vehicle, m: &Manoeuvre, choice: CoordinateChoice) -> Simulation {
    let model = wmr_generated::model(&v.name).unwrap();
    let opts = Options {
        coordinates: choice,
        stability_interval: 5.0,
        ..Options::default()
    };
    simulate(model.as_ref(), v, m, &opts, &mut |_, _| {}).unwrap()
}

/// The closed loop stays on the path: angles (rad) and pose (m, rad), every sample.
fn assert_on_path(sim: &Simulation, what: &str) {
    assert!(
        sim.failure().is_none(),
        "{what}: {}",
        sim.failure().unwrap()
    );
    assert_eq!(sim.closed.angles.len(), sim.samples.len(), "{what}");
    let angles = sim.closed.differences(&sim.samples);
    let poses = sim.closed.pose_differences(&sim.samples);
    let worst = angles
        .iter()
        .flatten()
        .chain(poses.iter().flatten())
        .fold(0.0f64, |a, d| a.max(d.abs()));
    println!(
        "{what}: {:?}, closed loop max |forward - inverse| = {worst:.2e}",
        sim.coordinates
    );
    // docs/model.md §10: 1e-9 closed loop; the defaults hold Dormand-Prince at rtol 1e-10.
    assert!(worst <= 1e-9, "{what}: {worst:e}");
}

#[test]
fn the_crab_and_the_tight_figure_eight_run_to_their_end_in_platform_coordinates() {
    let v = vehicle("paper");
    for name in ["crab", "figure_eight_tight"] {
        let m = manoeuvre(name);
        // The joint coordinates fail on these (the reason for platform coordinates).
        let joints = run(&v, &m, CoordinateChoice::Joints);
        assert!(
            joints.failure().is_some(),
            "{name} should fail in joint coordinates"
        );
        let sim = run(&v, &m, CoordinateChoice::Auto);
        assert_eq!(sim.coordinates, Coordinates::Platform, "{name}");
        assert!((sim.samples.last().unwrap().t - m.duration).abs() < 1e-9);
        assert_on_path(&sim, name);
    }
}

#[test]
fn auto_keeps_the_joint_coordinates_where_they_are_regular_and_every_manoeuvre_runs() {
    let v = vehicle("paper");
    let paper = run(&v, &Manoeuvre::paper(), CoordinateChoice::Auto);
    assert_eq!(paper.coordinates, Coordinates::Joints);
    for name in ["lane_change", "figure_eight", "crab", "figure_eight_tight"] {
        let m = manoeuvre(name);
        for choice in [CoordinateChoice::Auto, CoordinateChoice::Platform] {
            let sim = run(&v, &m, choice);
            assert_on_path(&sim, &format!("{name} {choice:?}"));
        }
    }
    for name in ["tricycle", "carrier6"] {
        let v = vehicle(name);
        let sim = run(&v, &manoeuvre("lane_change"), CoordinateChoice::Platform);
        assert_on_path(&sim, &format!("{name} lane change"));
    }
}

#[test]
fn both_formulations_distribute_the_same_motor_torques_where_both_are_regular() {
    // docs/model.md §10: where both are regular, x = Q (Q^T Q)^-1 tau_P equals section 6's
    // x for the same motion. Along the paper manoeuvre (cond(J_b) < 1e3 throughout).
    let v = vehicle("paper");
    let model = Reference::new(&v);
    let damping = wmr::sim::damping(&v);
    let m = Manoeuvre::paper();
    let sim = run(&v, &m, CoordinateChoice::Joints);
    let mut joints = InverseDynamics::in_coordinates(Coordinates::Joints, &model, &damping);
    let mut platform = InverseDynamics::in_coordinates(Coordinates::Platform, &model, &damping);
    let mut worst: f64 = 0.0;
    for s in sim.samples.iter().skip(1).step_by(20) {
        let psi = &s.angles[4..];
        let (twist, twist_dot) = (m.twist(s.t), m.twist_dot(s.t));
        let pj = joints.solve(&twist, &twist_dot, psi).unwrap();
        let xj = minimum_norm(&joints.b_matrix(), &Vector3::from(pj.tau)).unwrap();
        let pp = platform.solve(&twist, &twist_dot, psi).unwrap();
        let xp = minimum_norm(&platform.b_matrix(), &Vector3::from(pp.tau)).unwrap();
        let scale = xj.amax().max(1e-300);
        worst = worst.max((&xj - &xp).amax() / scale);
        // The same joint rates from either map.
        for (a, b) in joints.joint_rates().iter().zip(platform.joint_rates()) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
        }
    }
    println!("paper manoeuvre: worst relative difference of the minimum-norm torques {worst:.2e}");
    // Both are round-off of well-conditioned solves (cond(J_b) < 1e3): 1e-9 relative.
    assert!(worst < 1e-9, "{worst:e}");
    assert_eq!(model.layout().n(), 4);
}

#[test]
fn the_outputs_say_which_coordinates_were_used() {
    let v = vehicle("paper");
    let sim = run(&v, &manoeuvre("crab"), CoordinateChoice::Auto);
    let header = output::csv_header_in(4, sim.coordinates);
    assert!(["tau_w", "tau_vx", "tau_vy", "w_dot"]
        .iter()
        .all(|k| header.contains(&k.to_string())));
    assert!(!header.contains(&"tau_1".to_string()));
    let csv = output::csv(&sim);
    assert!(csv.starts_with(&header.join(",")));
    let summary = serde_json::to_value(output::summary(&sim, "generated")).unwrap();
    assert_eq!(summary["coordinates"], "platform");
    assert!(summary["closed_loop"]["max_abs_difference"]["Y"].is_number());
    assert!(
        summary["closed_loop"]["max_abs_difference_all"]
            .as_f64()
            .unwrap()
            <= 1e-9
    );
}

#[test]
fn a_vehicle_without_an_independent_set_simulates_in_platform_coordinates() {
    let text = std::fs::read_to_string(root().join("vehicles/tricycle.toml")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("independent"))
        .map(|l| format!("{l}\n"))
        .collect();
    let v = Vehicle::from_toml(
        &text,
        Path::new("tricycle_platform.toml"),
        "tricycle_platform",
    )
    .unwrap();
    assert!(v.independent.is_none());
    let model = Reference::new(&v);
    let m = manoeuvre("lane_change");
    let opts = |coordinates| Options {
        coordinates,
        stability_interval: 5.0,
        ..Options::default()
    };
    let sim = simulate(
        &model,
        &v,
        &m,
        &opts(CoordinateChoice::Auto),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(sim.coordinates, Coordinates::Platform);
    assert_on_path(&sim, "tricycle without a set");
    let err = simulate(
        &model,
        &v,
        &m,
        &opts(CoordinateChoice::Joints),
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(
        matches!(err, wmr::sim::SetupError::NoIndependentSet { .. }),
        "{err}"
    );
}

#[test]
fn the_internal_forces_in_platform_coordinates_change_no_motion() {
    // docs/model.md §10: the internal forces are the null space of Q^T, dimension 2n - 3;
    // adding any of them to the minimum-norm split leaves tau_P unchanged.
    use wmr::loads::distribute::null_space_of;
    for name in ["paper", "tricycle", "carrier6"] {
        let v = vehicle(name);
        let model = Reference::new(&v);
        let damping = wmr::sim::damping(&v);
        let mut id = InverseDynamics::in_coordinates(Coordinates::Platform, &model, &damping);
        let psi = vec![std::f64::consts::FRAC_PI_2; v.n()];
        let p = id
            .solve(&[0.1, 0.2, 0.3], &[0.01, -0.02, 0.05], &psi)
            .unwrap();
        let b = id.b_matrix();
        let basis = null_space_of(&b).unwrap();
        assert_eq!(basis.shape(), (2 * v.n(), 2 * v.n() - 3));
        let orthonormal = (basis.transpose() * &basis
            - nalgebra::DMatrix::identity(2 * v.n() - 3, 2 * v.n() - 3))
        .amax();
        assert!(orthonormal < 1e-12, "{orthonormal:e}");
        assert!((&b * &basis).amax() < 1e-12 * b.amax());
        let x = minimum_norm(&b, &Vector3::from(p.tau)).unwrap();
        let eps = nalgebra::DVector::from_fn(2 * v.n() - 3, |k, _| 1.0 + k as f64);
        let tau = &b * (&x + &basis * eps);
        for k in 0..3 {
            assert!((tau[k] - p.tau[k]).abs() <= 1e-12 * (1.0 + p.tau[k].abs()));
        }
    }
}
