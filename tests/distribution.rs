//! Load distribution (35-38) at random states of every bundled vehicle: the split
//! reproduces tau, is the minimum-norm one, internal forces change no acceleration.

mod common;

use common::vehicle;
use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use wmr::loads::distribute::{b_matrix, internal_part, minimum_norm, null_space, weighted};
use wmr::reference::Reference;
use wmr::sim::dynamics::ForwardAccelerations;
use wmr_model::{Evaluation, Model};

/// The models to test: the reference, and the generated one where it is compiled in.
fn models(name: &str) -> Vec<Box<dyn Model>> {
    let mut out: Vec<Box<dyn Model>> = vec![Box::new(Reference::new(&vehicle(name)))];
    out.extend(wmr_generated::model(name));
    out
}

/// Random regular states: steering angles within +-1 rad, rates within +-2 rad/s.
fn states(model: &dyn Model, count: usize, seed: u64) -> Vec<(Vec<f64>, [f64; 3], Evaluation)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = model.layout().n();
    let mut out = Vec::new();
    while out.len() < count {
        let psi: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let rates = [0; 3].map(|_| rng.gen_range(-2.0..2.0));
        let mut eval = Evaluation::new(n);
        if model.evaluate(&psi, &rates, &mut eval).is_ok() {
            out.push((psi, rates, eval));
        }
    }
    out
}

const VEHICLES: [&str; 3] = ["paper", "tricycle", "carrier6"];

#[test]
fn the_split_reproduces_tau_and_matches_the_pseudo_inverse() {
    for name in VEHICLES {
        for model in models(name) {
            let map = model.layout();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            for (_, _, eval) in states(model.as_ref(), 20, 1) {
                let b = b_matrix(map, &eval.g);
                assert_eq!(b.shape(), (3, model.layout().joints()));
                let tau = Vector3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
                let x = minimum_norm(&b, &tau).unwrap();
                // B x = tau to round-off of the 3x3 solve: 1e-12 relative to |B| |x|.
                let residual = (&b * &x - DVector::from_column_slice(tau.as_slice())).norm();
                assert!(
                    residual < 1e-12 * b.norm() * x.norm().max(1.0),
                    "{name}: residual {residual:e}"
                );
                // Against an independent pseudo-inverse (SVD).
                let pinv = b.clone().pseudo_inverse(1e-14).unwrap();
                let x_svd = &pinv * DVector::from_column_slice(tau.as_slice());
                assert!(
                    (&x - &x_svd).norm() < 1e-10 * x.norm().max(1.0),
                    "{name}: B^+ differs from SVD"
                );
                // B = E^T: the actuators' power equals tau . theta_dot_a for any rates.
                let e = map.e_matrix(&eval.g);
                assert!((&b - e.transpose()).norm() == 0.0);
            }
        }
    }
}

#[test]
fn internal_forces_change_no_acceleration() {
    for name in VEHICLES {
        for model in models(name) {
            let map = model.layout();
            let joints = model.layout().joints();
            let damping = wmr::sim::damping(&vehicle(name));
            let mut forward = ForwardAccelerations::new(model.as_ref(), &damping);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            for (psi, rates, eval) in states(model.as_ref(), 20, 2) {
                let b = b_matrix(map, &eval.g);
                let basis = null_space(map, &eval.g);
                assert_eq!(basis.shape(), (joints, joints - 3));
                // Orthonormal, and in the null space of B.
                let gram = basis.transpose() * &basis;
                assert!((gram - DMatrix::identity(joints - 3, joints - 3)).norm() < 1e-12);
                assert!((&b * &basis).norm() < 1e-12 * b.norm());
                let tau = Vector3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
                let x = minimum_norm(&b, &tau).unwrap();
                let eps = DVector::from_fn(joints - 3, |_, _| rng.gen_range(-10.0..10.0));
                let x2 = &x + &basis * eps;
                // Accelerations (33) from the generalized torque E^T x of each split.
                forward.evaluate(&psi, &rates).unwrap();
                let a1 = forward
                    .accelerations(&map.e_transpose(&eval.g, x.as_slice()))
                    .unwrap();
                let a2 = forward
                    .accelerations(&map.e_transpose(&eval.g, x2.as_slice()))
                    .unwrap();
                // The internal part is 10^1 larger than tau: 1e-11 absolute covers its round-off.
                assert!(
                    (a1 - a2).norm() < 1e-11 * (1.0 + a1.norm()),
                    "{name}: {a1} vs {a2}"
                );
                // The minimum-norm split is the shortest, and internal_part recovers N eps.
                assert!(x.norm() <= x2.norm());
                let internal = internal_part(&b, &x2).unwrap();
                assert!((&internal - (&x2 - &x)).norm() < 1e-10 * x2.norm());
            }
        }
    }
}

#[test]
fn the_weighted_split_reproduces_tau_and_follows_the_weights() {
    for name in VEHICLES {
        for model in models(name) {
            let map = model.layout();
            let joints = model.layout().joints();
            for (_, _, eval) in states(model.as_ref(), 10, 3) {
                let b = b_matrix(map, &eval.g);
                let tau = Vector3::new(0.3, -0.2, 0.1);
                let tau_d = DVector::from_column_slice(tau.as_slice());
                // Equal weights: the minimum-norm split.
                let x = minimum_norm(&b, &tau).unwrap();
                let xw = weighted(&b, &vec![3.0; joints], &tau).unwrap();
                // Round-off of two 3x3 solves with G entries up to ~10^2 at random states.
                assert!((&x - &xw).norm() < 1e-10 * x.norm());
                // Steering motors unloaded (weight 0): only the drives carry tau, and B x = tau.
                let w: Vec<f64> = (0..joints)
                    .map(|c| if c % 2 == 0 { 1.0 } else { 0.0 })
                    .collect();
                if let Ok(xd) = weighted(&b, &w, &tau) {
                    assert!((&b * &xd - &tau_d).norm() < 1e-10 * (1.0 + xd.norm()));
                    for c in (1..joints).step_by(2) {
                        assert_eq!(xd[c], 0.0);
                    }
                }
                // Unequal weights: B x = tau, and sum x_k^2 / w_k is no larger than at any
                // other split, e.g. the minimum-norm one or that plus an internal force.
                let w: Vec<f64> = (0..joints).map(|c| 1.0 + c as f64).collect();
                let xh = weighted(&b, &w, &tau).unwrap();
                assert!((&b * &xh - &tau_d).norm() < 1e-10 * (1.0 + xh.norm()));
                let cost = |v: &DVector<f64>| v.iter().zip(&w).map(|(x, w)| x * x / w).sum::<f64>();
                let other = &x + null_space(map, &eval.g).column(0) * 0.01;
                assert!(cost(&xh) <= cost(&x) * (1.0 + 1e-12));
                assert!(cost(&xh) <= cost(&other) * (1.0 + 1e-12));
                assert!(weighted(&b, &vec![-1.0; joints], &tau).is_err());
            }
        }
    }
}
