//! The growth-rate linearisation (docs/model.md §13) from the closed-form Jacobians against
//! the same by central differences of the forward dynamics, along the paper manoeuvre in
//! both coordinate systems and on both backends.

mod common;

use wmr::manoeuvre::Manoeuvre;
use wmr::reference::Reference;
use wmr::sim::coordinates::{CoordinateChoice, Coordinates};
use wmr::sim::dynamics::ForwardAccelerations;
use wmr::sim::kinematics::pose_rates;
use wmr::sim::stability::{growth, numeric_jacobian};
use wmr::sim::{damping, simulate, Options};
use wmr_model::Model;

#[test]
fn the_jacobian_linearisation_matches_central_differences() {
    let v = common::paper();
    let man = Manoeuvre::paper();
    let generated = wmr_generated::model("paper").unwrap();
    let reference = Reference::new(&v);
    let models: [(&str, &dyn Model); 2] =
        [("generated", generated.as_ref()), ("reference", &reference)];
    for (choice, coordinates) in [
        (CoordinateChoice::Joints, Coordinates::Joints),
        (CoordinateChoice::Platform, Coordinates::Platform),
    ] {
        for (backend, model) in models {
            // The reference is slow: its path every 0.5 s, its linearisations every 10 s.
            let opts = Options {
                coordinates: choice,
                dt: if backend == "reference" { 0.5 } else { 0.1 },
                stability_interval: if backend == "reference" { 10.0 } else { 1.0 },
                ..Options::default()
            };
            let sim = simulate(model, &v, &man, &opts, &mut |_, _| {}).unwrap();
            assert!(
                sim.stability.len() >= 7,
                "{backend}: {}",
                sim.stability.len()
            );
            let n = v.n();
            let (mut worst_entry, mut worst_rate) = (0.0f64, 0.0f64);
            let mut report = vec![];
            for l in &sim.stability {
                let s = sim.samples.iter().find(|s| s.t == l.t).unwrap();
                let psi = &s.angles[n..];
                let numeric =
                    numeric_jacobian(coordinates, model, &damping(&v), &man, l.t, psi).unwrap();
                let closed = wmr::sim::stability::linearise(
                    coordinates,
                    model,
                    &damping(&v),
                    &man,
                    l.t,
                    psi,
                )
                .unwrap();
                assert_eq!(
                    closed.growth_rate, l.growth_rate,
                    "the simulator's own linearisation"
                );
                let by_differences = growth(l.t, numeric.clone()).unwrap();
                let entry = {
                    let mut inverse = wmr::sim::dynamics::InverseDynamics::in_coordinates(
                        coordinates,
                        model,
                        &damping(&v),
                    );
                    let p = inverse
                        .solve(&man.twist(l.t), &man.twist_dot(l.t), psi)
                        .unwrap();
                    let closed_jac = wmr::sim::linear::reduced_jacobian(
                        coordinates,
                        model,
                        psi,
                        &p.rates,
                        &p.tau,
                    )
                    .unwrap();
                    (closed_jac - &numeric).amax() / numeric.amax()
                };
                worst_entry = worst_entry.max(entry);
                worst_rate =
                    worst_rate.max((closed.growth_rate - by_differences.growth_rate).abs());
                report.push(format!(
                    "{:.0}: {:.6} / {:.6}",
                    l.t, closed.growth_rate, by_differences.growth_rate
                ));
            }
            println!(
                "{backend} {coordinates:?}: growth rates (Jacobians / differences) at t = {}",
                report.join(", ")
            );
            println!("{backend} {coordinates:?}: worst entry difference {worst_entry:.2e}, growth-rate difference {worst_rate:.2e} 1/s");
            // Central differences with h = 1e-6: ~1e-10 relative round-off and ~1e-12
            // truncation per entry (stability.rs); allow 1e-7 for the larger entries'
            // cancellation. The growth rates then agree far below the 1e-3 1/s the
            // simulator reports.
            assert!(
                worst_entry < 1e-7,
                "{backend} {coordinates:?}: {worst_entry:e}"
            );
            assert!(
                worst_rate < 1e-6,
                "{backend} {coordinates:?}: {worst_rate:e}"
            );
        }
    }
}

/// The first-order system's Jacobians (pose, angles, speeds; motor torques) against central
/// differences of its own y_dot, and y_dot against the simulator's pieces, in both
/// coordinate systems at seeded states of the paper vehicle.
#[test]
fn the_system_jacobian_matches_central_differences() {
    use rand::Rng;
    use wmr::sim::linear::system_jacobian;
    let v = common::paper();
    let model = wmr_generated::model("paper").unwrap();
    let reference = Reference::new(&v);
    let n = v.n();
    let mut r = common::rng("paper", 41);
    for coordinates in [Coordinates::Joints, Coordinates::Platform] {
        let mut worst = 0.0f64;
        let mut states = 0;
        while states < 200 {
            let (psi, speeds) = common::random_state(&mut r, n);
            if coordinates == Coordinates::Joints && reference.cond_jb(&psi) > 1e3 {
                continue;
            }
            states += 1;
            let mut y: Vec<f64> = (0..3 + n).map(|_| r.gen_range(-3.0..3.0)).collect();
            y.extend_from_slice(&psi);
            y.extend_from_slice(&speeds);
            let x: Vec<f64> = (0..2 * n).map(|_| r.gen_range(-2.0..2.0)).collect();
            let lin = system_jacobian(coordinates, model.as_ref(), &y, &x).unwrap();
            // y_dot against the simulator's pieces: the pose rates (17, 18), the joint rates and
            // the accelerations (33) under tau_k = x . (joint rates of the speeds e_k), which
            // is the generalized force of the motor torques (equal power).
            let mut forward =
                ForwardAccelerations::in_coordinates(coordinates, model.as_ref(), &damping(&v));
            let tau: Vec<f64> = (0..3)
                .map(|k| {
                    let mut e = [0.0; 3];
                    e[k] = 1.0;
                    forward.evaluate(&psi, &e).unwrap();
                    forward
                        .joint_rates()
                        .iter()
                        .zip(&x)
                        .map(|(a, b)| a * b)
                        .sum()
                })
                .collect();
            forward.evaluate(&psi, &speeds).unwrap();
            let qdd = forward
                .accelerations(&nalgebra::Vector3::new(tau[0], tau[1], tau[2]))
                .unwrap();
            let pose = pose_rates(&forward.twist(&speeds), y[2]);
            let mut expected = pose.to_vec();
            let mut angles = vec![0.0; 2 * n];
            for (c, q) in forward.joint_rates().iter().enumerate() {
                angles[wmr_model::Joint::from_canonical(c).angle_index(n)] = *q;
            }
            expected.extend(angles);
            expected.extend(qdd.iter());
            let d = common::rel_diff(lin.y_dot.as_slice(), &expected);
            // The same quantities by other routes: a few hundred roundings.
            assert!(d < 1e-11, "{coordinates:?}: y_dot differs by {d:e}");
            // Central differences, step 1e-6 max(1, |z|): ~1e-10 relative error (stability.rs).
            let column = |z: &mut Vec<f64>, j: usize, state: bool| {
                let z0 = z[j];
                let h = 1e-6 * z0.abs().max(1.0);
                let eval = |z: &Vec<f64>| {
                    let (yy, xx) = if state {
                        (z.as_slice(), x.as_slice())
                    } else {
                        (y.as_slice(), z.as_slice())
                    };
                    system_jacobian(coordinates, model.as_ref(), yy, xx)
                        .unwrap()
                        .y_dot
                };
                z[j] = z0 + h;
                let plus = eval(z);
                z[j] = z0 - h;
                let minus = eval(z);
                z[j] = z0;
                (plus - minus) / (2.0 * h)
            };
            let mut yy = y.clone();
            for j in 0..y.len() {
                let fd = column(&mut yy, j, true);
                worst = worst.max((fd - lin.a.column(j)).amax() / lin.a.amax());
            }
            let mut xx = x.clone();
            for j in 0..x.len() {
                let fd = column(&mut xx, j, false);
                worst = worst.max((fd - lin.b.column(j)).amax() / lin.b.amax());
            }
        }
        println!(
            "{coordinates:?}: worst relative difference of A, B to central differences {worst:.2e}"
        );
        assert!(worst < 1e-6, "{coordinates:?}: {worst:e}");
    }
}
