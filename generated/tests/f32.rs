//! The f32 modules against the f64 ones at the same (f32-rounded) inputs, on 10,000 seeded
//! states per vehicle, within the bounds of docs/model.md §14: I, C theta_dot_a and
//! theta_ddot_a in joint coordinates (bounds growing with cond(J_b)), and I_P, C_P t_a and
//! the platform accelerations t_a_dot in platform coordinates (1e-5 everywhere; for C_P t_a and
//! t_a_dot, times the cancellation of their terms where those cancel).

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::PI;
use wmr_generated::{carrier6, paper};
use wmr_model::ldlt_solve3;

const STATES: usize = 10_000;

/// max |a - b| / max |b| of an f32 result against the f64 one.
fn rel<const R: usize, const C: usize>(a: &SMatrix<f32, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    let d = a.map(|x| x as f64) - b;
    d.amax() / b.amax().max(f64::MIN_POSITIVE)
}

/// 2-norm condition number of a square matrix.
fn cond<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    let sv = DMatrix::from_fn(N, N, |i, j| m[(i, j)]).singular_values();
    sv.max() / sv.min()
}

/// The joint-coordinate bound of docs/model.md §14: 1e-5 where cond(J_b) < 1e2, 4 u
/// cond(J_b) above, u = 2^-24 the f32 unit roundoff (they meet within a factor of 2.4 at
/// cond 1e2).
fn joint_bound(cond_jb: f64) -> f64 {
    if cond_jb < 1e2 {
        1e-5
    } else {
        let u = f64::from(f32::EPSILON) / 2.0;
        4.0 * u * cond_jb
    }
}

/// Worst figures of one vehicle.
#[derive(Default, Debug)]
struct Worst {
    /// Largest error / bound in joint coordinates (I, C theta_dot_a; then theta_ddot_a).
    joint: f64,
    joint_qdd: f64,
    /// Largest relative error where cond(J_b) < 1e2, and the largest cond(J_b) seen.
    well_conditioned: f64,
    max_cond: f64,
    /// Largest relative error in platform coordinates: I_P and C_P t_a, then t_a_dot.
    /// I_P and Gamma_P.
    platform: f64,
    /// C_P t_a, and the same divided by the cancellation of its terms.
    platform_c_rates: f64,
    platform_c_rates_over_cancellation: f64,
    platform_accelerations: f64,
    /// The step's error divided by the cancellation of its right side.
    platform_accelerations_over_cancellation: f64,
    /// States the f32 functions report `Singular` at, and the smallest cond(J_b) there.
    singular: usize,
    singular_min_cond: f64,
    checked: usize,
}

macro_rules! compare {
    ($v:ident, $n:literal, $seed:literal) => {{
        let mut rng = ChaCha8Rng::seed_from_u64($seed);
        let mut w = Worst {
            singular_min_cond: f64::INFINITY,
            ..Worst::default()
        };
        for _ in 0..STATES {
            let psi: [f32; $n] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
            let rates: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-5.0..5.0));
            let tau: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
            // The f64 reference at exactly the same inputs.
            let (psi64, rates64, tau64) = (
                psi.map(|x| x as f64),
                rates.map(|x| x as f64),
                tau.map(|x| x as f64),
            );

            // Platform coordinates: defined everywhere, 1e-5 everywhere.
            let p32 = $v::f32::platform::dynamics(&psi, &rates);
            let p64 = $v::platform::dynamics(&psi64, &rates64);
            let s32 = $v::f32::platform::accelerations(&psi, &rates, &tau).unwrap();
            let s64 = $v::platform::accelerations(&psi64, &rates64, &tau64).unwrap();
            // I_P and Gamma_P (docs/model.md §19): sums of like-signed mass terms, no
            // cancellation to speak of.
            w.platform = w.platform.max(rel(&p32.inertia, &p64.inertia)).max(rel(
                &$v::f32::platform::gravity_map(&psi),
                &$v::platform::gravity_map(&psi64),
            ));
            // C_P t_a is itself a sum of rounded terms: where they cancel (1 state in 10^4
            // or so reaches a factor of 20), its relative error grows by the ratio of the
            // terms' size, |C_P| |t_a|, to the sum's.
            let c64 = $v::platform::c_matrix(&psi64, &rates64);
            let c_terms = c64.abs() * Vector3::from(rates64).abs();
            let c_cancellation = (c_terms.amax() / p64.c_rates.amax()).max(1.0);
            let e_c = rel(&p32.c_rates, &p64.c_rates);
            w.platform_c_rates = w.platform_c_rates.max(e_c);
            w.platform_c_rates_over_cancellation = w
                .platform_c_rates_over_cancellation
                .max(e_c / c_cancellation);
            // The step solves I_P t_a_dot = C_P t_a + tau - Q^T D Q t_a: where the three
            // terms cancel, the relative error of their sum (and so of t_a_dot) grows by
            // the ratio of the terms' size to the sum's, as for any sum of rounded terms.
            let q_dot = p64.q * Vector3::from(rates64);
            let damping: Vector3<f64> = p64.q.transpose()
                * SMatrix::<f64, { 2 * $n }, 1>::from_fn(|c, _| {
                    $v::platform::DAMPING[c] * q_dot[c]
                });
            let terms = p64.c_rates.abs() + Vector3::from(tau64).abs() + damping.abs();
            let sum = p64.c_rates + Vector3::from(tau64) - damping;
            let cancellation = (terms.amax() / sum.amax()).max(1.0);
            let e_step = rel(&s32, &s64);
            w.platform_accelerations = w.platform_accelerations.max(e_step);
            w.platform_accelerations_over_cancellation = w
                .platform_accelerations_over_cancellation
                .max(e_step / cancellation);

            // Joint coordinates.
            let Ok(d64) = $v::dynamics(&psi64, &rates64) else {
                continue;
            };
            let k = cond(&$v::j_b(&psi64));
            w.max_cond = w.max_cond.max(k);
            let d32 = match $v::f32::dynamics(&psi, &rates) {
                Ok(d) => d,
                Err(_) => {
                    w.singular += 1;
                    w.singular_min_cond = w.singular_min_cond.min(k);
                    continue;
                }
            };
            let rhs64 = d64.c_rates + Vector3::from(tau64);
            let rhs32 = d32.c_rates + Vector3::from(tau);
            let q64 = ldlt_solve3(&d64.inertia, &rhs64).unwrap();
            let q32 = ldlt_solve3(&d32.inertia, &rhs32).unwrap();
            let e = rel(&d32.inertia, &d64.inertia).max(rel(&d32.c_rates, &d64.c_rates));
            let eq = rel(&q32, &q64);
            let bound = joint_bound(k);
            // theta_ddot_a also grows with cond(I) (docs/model.md §14).
            let bound_qdd = bound * cond(&d64.inertia).max(1.0);
            w.joint = w.joint.max(e / bound);
            w.joint_qdd = w.joint_qdd.max(eq / bound_qdd);
            if k < 1e2 {
                w.well_conditioned = w.well_conditioned.max(e).max(eq);
            }
            w.checked += 1;
        }
        println!("{}: {w:?}", stringify!($v));
        w
    }};
}

fn check(w: &Worst) {
    assert!(w.checked > STATES * 9 / 10, "{w:?}");
    assert!(w.joint <= 1.0, "I or C theta_dot_a beyond the bound: {w:?}");
    assert!(w.joint_qdd <= 1.0, "theta_ddot_a beyond the bound: {w:?}");
    assert!(w.platform <= 1e-5, "I_P or Gamma_P beyond 1e-5: {w:?}");
    assert!(
        w.platform_c_rates_over_cancellation <= 1e-5,
        "C_P t_a beyond 1e-5 times the cancellation of its terms: {w:?}"
    );
    assert!(
        w.platform_accelerations_over_cancellation <= 1e-5,
        "t_a_dot beyond 1e-5 times the cancellation of its right side: {w:?}"
    );
    // SINGULAR_RATIO_F32 (5.4e-4) is a threshold on the pivot against the product of its
    // row norms; a report where J_b is well conditioned (cond < 1e2) would be a false alarm.
    assert!(
        w.singular_min_cond >= 1e2,
        "f32 Singular at cond(J_b) {:e}",
        w.singular_min_cond
    );
}

#[test]
fn paper_f32_within_the_precision_bounds() {
    check(&compare!(paper, 4, 31));
}

#[test]
fn carrier6_f32_within_the_precision_bounds() {
    check(&compare!(carrier6, 6, 32));
}

#[test]
fn the_f32_functions_share_the_f64_layout() {
    // Same shapes, and the singularity threshold is scaled, not copied.
    let psi = [0.1f32, -0.2, 0.3, 0.0];
    let d = paper::f32::dynamics(&psi, &[1.0, 2.0, 0.5]).unwrap();
    let _: (SMatrix<f32, 6, 3>, Matrix3<f32>) = (d.g, d.inertia);
    assert!(paper::f32::SINGULAR_RATIO_SQ as f64 > 1e10 * paper::SINGULAR_RATIO_SQ);
    assert!(paper::f32::dynamics(&[f32::NAN, 0.0, 0.0, 0.0], &[1.0; 3]).is_err());
}
