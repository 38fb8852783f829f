//! Platform coordinates (docs/model.md §10): the generated closed forms against the
//! numeric reference on 10,000 seeded states per bundled vehicle, the identities that
//! tie them to the joint coordinates, and I_P positive definite where every joint set fails.

mod common;

use common::{reference, rel_diff};
use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use wmr::reference::Reference;
use wmr_generated::{carrier6, paper, tricycle};

/// Generated vs reference, relative to the largest entry: both evaluate the same
/// quantities by different routes (closed forms on a graph vs a 2x2 solve per unit, the
/// full twist map and dual numbers); nothing is inverted but by r_i and d_i, so the
/// difference is round-off of a few hundred operations, ~1e-14; 1e-10 leaves ample room.
const TOL: f64 = 1e-10;

macro_rules! crosscheck {
    ($name:ident, $module:ident, $n:expr, $seed:expr) => {
        #[test]
        fn $name() {
            let r = reference(stringify!($module));
            let mut rng = ChaCha8Rng::seed_from_u64($seed);
            let mut worst = [0.0f64; 7];
            for _ in 0..10_000 {
                let psi: [f64; $n] = [0.0; $n].map(|_| rng.gen_range(-PI..PI));
                let t_a: [f64; 3] = [0; 3].map(|_| rng.gen_range(-3.0..3.0));
                let s = r.platform_state(&psi, &t_a).unwrap();
                let p = &$module::platform::dynamics(&psi, &t_a);
                let e = [
                    rel_diff($module::platform::q(&psi).as_slice(), s.q.as_slice()),
                    rel_diff(
                        $module::platform::q_dot(&psi, &t_a).as_slice(),
                        s.q_dot.as_slice(),
                    ),
                    rel_diff($module::platform::t(&psi).as_slice(), s.t.as_slice()),
                    rel_diff(
                        $module::platform::t_dot(&psi, &t_a).as_slice(),
                        s.t_dot.as_slice(),
                    ),
                    rel_diff(
                        $module::platform::generalized_inertia(&psi).as_slice(),
                        s.inertia.as_slice(),
                    ),
                    rel_diff(
                        $module::platform::c_matrix(&psi, &t_a).as_slice(),
                        s.c.as_slice(),
                    ),
                    rel_diff(
                        $module::platform::c_rates(&psi, &t_a).as_slice(),
                        s.c_rates.as_slice(),
                    ),
                ];
                // The fused step agrees with the single-purpose functions.
                assert!(rel_diff(p.inertia.as_slice(), s.inertia.as_slice()) < TOL);
                assert!(rel_diff(p.c_rates.as_slice(), s.c_rates.as_slice()) < TOL);
                assert!(rel_diff(p.q.as_slice(), s.q.as_slice()) < TOL);
                for (w, x) in worst.iter_mut().zip(e) {
                    *w = w.max(x);
                }
            }
            println!(
                "{}: worst Q, Q_dot, T_P, T_P_dot, I_P, C_P, C_P t_a: {worst:?}",
                stringify!($module)
            );
            assert!(worst.iter().all(|w| *w < TOL), "{worst:?}");
        }
    };
}

crosscheck!(paper_matches_the_reference, paper, 4, 101);
crosscheck!(tricycle_matches_the_reference, tricycle, 3, 102);
crosscheck!(carrier6_matches_the_reference, carrier6, 6, 103);

#[test]
fn platform_and_joint_coordinates_agree_where_tp_is_regular() {
    // I_P = P_a^T I P_a, C_P t_a = P_a^T (C theta_dot_a - I P_a_dot t_a), Q = E P_a, with
    // P_a = Tp^-1 and theta_dot_a = P_a t_a; P_a_dot = -P_a Tp_dot P_a. Checked where
    // cond(J_b) < 1e3 so that the joint side is accurate to ~1e-13.
    let r = reference("paper");
    let mut rng = ChaCha8Rng::seed_from_u64(104);
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let psi: [f64; 4] = [0.0; 4].map(|_| rng.gen_range(-PI..PI));
        let t_a: [f64; 3] = [0; 3].map(|_| rng.gen_range(-3.0..3.0));
        if r.cond_jb(&psi) > 1e3 {
            continue;
        }
        let s0 = r.state(&psi, &[0.0; 3]).unwrap();
        let pa = s0.tp.try_inverse().unwrap();
        let th = pa * Vector3::from(t_a);
        let s = r.state(&psi, &[th[0], th[1], th[2]]).unwrap();
        let pa_dot = -pa * s.tp_dot * pa;
        let inertia_p = pa.transpose() * s.inertia * pa;
        let c_rates_p = pa.transpose() * (s.c_rates - s.inertia * (pa_dot * Vector3::from(t_a)));
        let e = wmr_model::Model::layout(&r).e_matrix(&s.g);
        let q = &e * DMatrix::from_column_slice(3, 3, pa.as_slice());
        let p = paper::platform::dynamics(&psi, &t_a);
        let scale = |m: &[f64]| m.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-300);
        let d_i = (p.inertia - inertia_p).amax() / scale(inertia_p.as_slice());
        let d_c = (p.c_rates - c_rates_p).amax()
            / scale(c_rates_p.as_slice()).max(scale(s.c_rates.as_slice()));
        let d_q =
            (DMatrix::from_column_slice(8, 3, p.q.as_slice()) - &q).amax() / scale(q.as_slice());
        worst = worst.max(d_i).max(d_c).max(d_q);
        checked += 1;
    }
    println!("{checked} states: worst identity residual {worst:.2e}");
    assert!(checked > 500);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn inertia_is_positive_definite_where_every_joint_set_is_singular() {
    // Crabbing sideways: every wheel turned across (psi_i = pi/2). J_b is singular for the
    // paper's set; the platform-coordinate inertia is SPD there and its functions are total.
    let psi = [PI / 2.0; 4];
    assert!(paper::g(&psi).is_err(), "the joint set is singular here");
    let i: Matrix3<f64> = paper::platform::generalized_inertia(&psi);
    let eig = i.symmetric_eigen().eigenvalues;
    assert!(eig.min() > 0.0, "{eig}");
    let r = reference("paper");
    let s = r.platform_state(&psi, &[0.0, 0.0, 0.3]).unwrap();
    assert!(rel_diff(i.as_slice(), s.inertia.as_slice()) < TOL);
    // The joint rates of a sideways twist: drives roll at v / r, steering holds.
    let q = paper::platform::q(&psi) * Vector3::new(0.0, 0.0, 0.3);
    for unit in 0..4 {
        assert!((q[2 * unit] - 3.0).abs() < 1e-12, "{q}");
        assert!(q[2 * unit + 1].abs() < 1e-12, "{q}");
    }
}

macro_rules! step_check {
    ($name:ident, $module:ident, $n:expr, $seed:expr) => {
        #[test]
        fn $name() {
            // The generated step (cofactor solve, damping from the vehicle file) against the
            // simulator's platform step on the reference (its own damping, the same 3x3 solve of
            // the reference I_P): round-off of well-conditioned solves, 1e-10 relative.
            let v = wmr::backend::vehicle(stringify!($module)).unwrap();
            let r = Reference::new(&v);
            let damping = wmr::sim::damping(&v);
            let mut forward = wmr::sim::dynamics::ForwardAccelerations::in_coordinates(
                wmr::sim::coordinates::Coordinates::Platform,
                &r,
                &damping,
            );
            let mut rng = ChaCha8Rng::seed_from_u64($seed);
            let mut worst: f64 = 0.0;
            for _ in 0..2000 {
                let psi: [f64; $n] = [0.0; $n].map(|_| rng.gen_range(-PI..PI));
                let t_a: [f64; 3] = [0; 3].map(|_| rng.gen_range(-3.0..3.0));
                let tau: [f64; 3] = [0; 3].map(|_| rng.gen_range(-10.0..10.0));
                let a = $module::platform::accelerations(&psi, &t_a, &tau).expect("I_P is SPD");
                forward.evaluate(&psi, &t_a).unwrap();
                let b = forward.accelerations(&Vector3::from(tau)).unwrap();
                worst = worst.max((a - b).amax() / b.amax().max(1e-300));
            }
            println!("{}: worst step difference {worst:.2e}", stringify!($module));
            assert!(worst < TOL, "{worst:e}");
        }
    };
}

step_check!(paper_step_matches_the_reference, paper, 4, 111);
step_check!(tricycle_step_matches_the_reference, tricycle, 3, 112);
step_check!(carrier6_step_matches_the_reference, carrier6, 6, 113);

#[test]
fn power_balance_and_positive_inertia_at_every_state() {
    // d/dt (1/2 t_a^T I_P t_a) = t_a^T (tau_P + delta_P) (docs/model.md §5, §10) holds for
    // every tau exactly when t_a^T (C_P + 1/2 I_P_dot) t_a = 0, I_P_dot along the motion
    // (psi_dot from Q t_a) by central differences.
    // I_P is SPD at every state, including where every joint set is badly conditioned.
    let mut rng = ChaCha8Rng::seed_from_u64(105);
    let (mut worst, mut min_eig): (f64, f64) = (0.0, f64::INFINITY);
    for _ in 0..10_000 {
        let psi: [f64; 4] = [0.0; 4].map(|_| rng.gen_range(-PI..PI));
        let t_a: [f64; 3] = [0; 3].map(|_| rng.gen_range(-3.0..3.0));
        let q = paper::platform::q(&psi) * Vector3::from(t_a);
        // Every angle moves by at most 1e-5 rad: truncation ~1e-11, round-off ~1e-11.
        let fastest = (0..4).map(|i| q[2 * i + 1].abs()).fold(1e-300, f64::max);
        let h = 1e-5 / fastest;
        let shifted =
            |sign: f64| -> [f64; 4] { std::array::from_fn(|i| psi[i] + sign * h * q[2 * i + 1]) };
        let i_dot = (paper::platform::generalized_inertia(&shifted(1.0))
            - paper::platform::generalized_inertia(&shifted(-1.0)))
            / (2.0 * h);
        let t = Vector3::from(t_a);
        let c = paper::platform::c_matrix(&psi, &t_a);
        let i = paper::platform::generalized_inertia(&psi);
        let residual = t.dot(&(c * t)) + 0.5 * t.dot(&(i_dot * t));
        let scale = t
            .abs()
            .dot(&((c.abs() + 0.5 * i_dot.abs()) * t.abs()))
            .max(1e-300);
        worst = worst.max(residual.abs() / scale);
        min_eig = min_eig.min(i.symmetric_eigen().eigenvalues.min());
    }
    println!("power balance: worst relative residual {worst:.2e}; smallest eigenvalue of I_P {min_eig:.3e}");
    assert!(worst < 1e-8, "{worst:e}");
    assert!(min_eig > 0.0, "{min_eig}");
}

#[test]
fn i_p_is_well_conditioned_at_every_state_so_cofactors_solve_it() {
    // platform::accelerations and the simulator's platform step solve I_P by cofactors, whose error
    // grows like cond(I_P)^2 eps (wmr-model's solve tests): fine while cond(I_P) is small.
    // Measured over 20,000 random steering states: at most 5.0 (paper), 3.0 (carrier6),
    // 9.5 (tricycle); the platform's mass and inertia dominate every unit's share.
    for name in ["paper", "carrier6", "tricycle"] {
        let m = wmr_generated::model(name).unwrap();
        let n = m.layout().n();
        let mut terms = wmr_model::PlatformTerms::new(n);
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let mut worst: f64 = 0.0;
        for _ in 0..20_000 {
            let psi: Vec<f64> = (0..n).map(|_| rng.gen_range(-PI..PI)).collect();
            m.platform_dynamics(&psi, &[0.0; 3], &mut terms).unwrap();
            let e = terms.inertia.symmetric_eigenvalues();
            worst = worst.max(e.max() / e.min());
        }
        println!("{name}: cond(I_P) at most {worst:.2}");
        assert!(worst < 20.0, "{name}: cond(I_P) reaches {worst:.2}");
    }
}
