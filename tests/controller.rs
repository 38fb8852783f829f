//! The controller kinematics of docs/model.md §10 and §11: Q and Q_dot against central
//! differences and against the joint-coordinate reference (Q = E P_a), steady steering,
//! rate limits, and the odometry fit on single samples.

#![allow(clippy::needless_range_loop)]

mod common;

use std::f64::consts::PI;

use common::*;
use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::Rng;
use wmr::controller::{
    Branch, FitError, InputError, Kinematics, Odometry, OdometryError, SteeringError,
};
use wmr::reference::Reference;
use wmr_model::{Joint, Model, RateSource};

const RANDOM_STATES: usize = 500;

fn q_of(k: &Kinematics, psi: &[f64]) -> DMatrix<f64> {
    let mut rows = vec![[0.0; 3]; k.joints()];
    k.q_matrix(psi, &mut rows).unwrap();
    DMatrix::from_fn(k.joints(), 3, |r, c| rows[r][c])
}

fn random_twist(rng: &mut impl Rng) -> [f64; 3] {
    [
        rng.gen_range(-2.0..=2.0),
        rng.gen_range(-1.5..=1.5),
        rng.gen_range(-1.5..=1.5),
    ]
}

#[test]
fn q_t_a_satisfies_every_units_velocity_relation() {
    for v in vehicles() {
        let k = Kinematics::new(&v);
        let mut rng = rng(&v.name, 1);
        let mut q_dot = vec![0.0; k.joints()];
        for _ in 0..RANDOM_STATES {
            let (psi, _) = random_state(&mut rng, v.n());
            let t = random_twist(&mut rng);
            k.joint_rates(&psi, &t, &mut q_dot).unwrap();
            for (i, u) in v.units.iter().enumerate() {
                // (V_i): v_C = r theta_dot u + d (w + psi_dot) e - w k x a.
                let (s, c) = psi[i].sin_cos();
                let (th, ps) = (q_dot[2 * i], q_dot[2 * i + 1]);
                let vc = [
                    u.radius * th * c + u.trail * (t[0] + ps) * -s + t[0] * u.axis[1],
                    u.radius * th * s + u.trail * (t[0] + ps) * c - t[0] * u.axis[0],
                ];
                assert!((vc[0] - t[1]).abs() < 1e-12 && (vc[1] - t[2]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn dq_dpsi_q_dot_and_accelerations_match_central_differences() {
    let h = 1e-6;
    for v in vehicles() {
        let k = Kinematics::new(&v);
        let n = v.n();
        let mut rng = rng(&v.name, 2);
        let mut d = vec![[0.0; 3]; 2 * n];
        let mut qd = vec![[0.0; 3]; 2 * n];
        let mut worst = 0.0f64;
        for _ in 0..RANDOM_STATES {
            let (psi, _) = random_state(&mut rng, n);
            let t = random_twist(&mut rng);
            let t_dot = random_twist(&mut rng);
            for j in 0..n {
                k.dq_dpsi(&psi, j, &mut d).unwrap();
                let mut plus = psi.clone();
                let mut minus = psi.clone();
                plus[j] += h;
                minus[j] -= h;
                let fd = (q_of(&k, &plus) - q_of(&k, &minus)) / (2.0 * h);
                let an = DMatrix::from_fn(2 * n, 3, |r, c| d[r][c]);
                worst = worst.max(rel_diff_m(&an, &fd));
            }
            // Along psi(s) = psi + s psi_dot, t_a(s) = t_a + s t_a_dot.
            let mut rates = vec![0.0; 2 * n];
            k.joint_rates(&psi, &t, &mut rates).unwrap();
            let psi_dot: Vec<f64> = (0..n).map(|i| rates[2 * i + 1]).collect();
            let at = |s: f64| -> (Vec<f64>, [f64; 3]) {
                (
                    psi.iter().zip(&psi_dot).map(|(p, pd)| p + s * pd).collect(),
                    [0, 1, 2].map(|c| t[c] + s * t_dot[c]),
                )
            };
            let (pp, tp) = at(h);
            let (pm, tm) = at(-h);
            k.q_dot_matrix(&psi, &t, &mut qd).unwrap();
            let an = DMatrix::from_fn(2 * n, 3, |r, c| qd[r][c]);
            let fd = (q_of(&k, &pp) - q_of(&k, &pm)) / (2.0 * h);
            worst = worst.max(rel_diff_m(&an, &fd));
            let mut q_ddot = vec![0.0; 2 * n];
            k.joint_accelerations(&psi, &t, &t_dot, &mut q_ddot)
                .unwrap();
            let mut rp = vec![0.0; 2 * n];
            let mut rm = vec![0.0; 2 * n];
            k.joint_rates(&pp, &tp, &mut rp).unwrap();
            k.joint_rates(&pm, &tm, &mut rm).unwrap();
            let fd: Vec<f64> = rp
                .iter()
                .zip(&rm)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            worst = worst.max(rel_diff(&q_ddot, &fd));
        }
        println!(
            "{}: worst relative difference to central differences {worst:.2e}",
            v.name
        );
        assert!(worst < 1e-7, "{}: {worst:e}", v.name);
    }
}

/// E_dot: zero rows for independent joints, rows of G_dot for dependent ones.
fn e_dot(model: &Reference, g_dot: &DMatrix<f64>) -> DMatrix<f64> {
    let layout = model.layout();
    DMatrix::from_fn(layout.joints(), 3, |r, c| {
        match layout.source(Joint::from_canonical(r)) {
            RateSource::Independent(_) => 0.0,
            RateSource::Dependent(g) => g_dot[(g, c)],
        }
    })
}

#[test]
fn q_and_q_dot_equal_the_joint_coordinate_reference_where_tp_is_regular() {
    for v in vehicles() {
        let k = Kinematics::new(&v);
        let model = Reference::new(&v);
        let n = v.n();
        let mut rng = rng(&v.name, 3);
        let mut qd = vec![[0.0; 3]; 2 * n];
        let (mut checked, mut skipped) = (0, 0);
        let (mut worst_q, mut worst_qd) = (0.0f64, 0.0f64);
        while checked < RANDOM_STATES {
            let (psi, _) = random_state(&mut rng, n);
            let t = random_twist(&mut rng);
            let Ok(s0) = model.state(&psi, &[0.0; 3]) else {
                skipped += 1;
                continue;
            };
            if s0.cond_jb > 1e3 {
                skipped += 1;
                continue;
            }
            let Some(p_a) = s0.tp.try_inverse() else {
                skipped += 1;
                continue;
            };
            if (p_a.norm() * s0.tp.norm()) > 1e3 {
                skipped += 1;
                continue;
            }
            let rates = p_a * Vector3::from(t);
            let s = model.state(&psi, &[rates[0], rates[1], rates[2]]).unwrap();
            let e = model.layout().e_matrix(&s.g);
            let p_a_dyn = DMatrix::from_fn(3, 3, |r, c| p_a[(r, c)]);
            let q_ref = &e * &p_a_dyn;
            worst_q = worst_q.max(rel_diff_m(&q_of(&k, &psi), &q_ref));
            // Q = E P_a, so Q_dot = E_dot P_a + E P_a_dot with P_a_dot = -P_a Tp_dot P_a.
            let p_a_dot: Matrix3<f64> = -p_a * s.tp_dot * p_a;
            let p_a_dot = DMatrix::from_fn(3, 3, |r, c| p_a_dot[(r, c)]);
            let qd_ref = e_dot(&model, &s.g_dot) * &p_a_dyn + &e * p_a_dot;
            k.q_dot_matrix(&psi, &t, &mut qd).unwrap();
            let an = DMatrix::from_fn(2 * n, 3, |r, c| qd[r][c]);
            worst_qd = worst_qd.max(rel_diff_m(&an, &qd_ref));
            checked += 1;
        }
        println!(
            "{}: {checked} states ({skipped} with cond(J_b) or |Tp||P_a| > 1e3 skipped): Q {worst_q:.2e}, Q_dot {worst_qd:.2e}",
            v.name
        );
        assert!(worst_q < 1e-12 && worst_qd < 1e-10, "{}", v.name);
    }
}

#[test]
fn steady_steering_holds_every_steering_joint_still() {
    for v in vehicles() {
        let k = Kinematics::new(&v);
        let n = v.n();
        let mut rng = rng(&v.name, 4);
        let mut psi = vec![0.0; n];
        let mut rates = vec![0.0; 2 * n];
        let mut tested = 0;
        for _ in 0..RANDOM_STATES {
            let t = random_twist(&mut rng);
            let current: Vec<f64> = (0..n).map(|_| rng.gen_range(-4.0..=4.0)).collect();
            for branch in [Some(Branch::Forward), Some(Branch::Reverse), None] {
                let r = match branch {
                    Some(b) => k.steady_steering(&t, b, &mut psi),
                    None => k.steady_steering_nearest(&t, &current, &mut psi),
                };
                match r {
                    Ok(()) => {}
                    Err(SteeringError::Unreachable { unit, .. }) => {
                        assert!((1..=n).contains(&unit));
                        continue;
                    }
                    Err(e) => panic!("{e}"),
                }
                tested += 1;
                k.joint_rates(&psi, &t, &mut rates).unwrap();
                for i in 0..n {
                    assert!(
                        rates[2 * i + 1].abs() < 1e-12,
                        "psi_dot_{} = {}",
                        i + 1,
                        rates[2 * i + 1]
                    );
                    let rolling = rates[2 * i];
                    match branch {
                        Some(Branch::Forward) => assert!(rolling >= -1e-12),
                        Some(Branch::Reverse) => assert!(rolling <= 1e-12),
                        None => assert!((psi[i] - current[i]).abs() <= PI + 1e-12),
                    }
                }
            }
        }
        assert!(tested > RANDOM_STATES, "{}: {tested}", v.name);
    }
}

#[test]
fn steady_steering_is_the_papers_initial_steering_and_names_an_unreachable_unit() {
    let v = paper();
    let k = Kinematics::new(&v);
    let m = wmr::manoeuvre::Manoeuvre::paper();
    let expected = m.initial_steering(&v).unwrap();
    let mut psi = vec![0.0; 4];
    // Twist direction of the paper manoeuvre: [1, R, 0] beta_dot.
    k.steady_steering(&[0.3, 0.3, 0.0], Branch::Forward, &mut psi)
        .unwrap();
    for i in 0..4 {
        assert!((psi[i] - expected[i]).abs() < 1e-14, "{psi:?} {expected:?}");
    }
    // Turning about unit 3's steering axis a_3 = (0.4, 0.4): v_A = 0 there, w != 0.
    let w = 0.5;
    let t = [w, w * 0.4, -w * 0.4];
    let e = k
        .steady_steering(&t, Branch::Forward, &mut psi)
        .unwrap_err();
    assert!(
        matches!(e, SteeringError::Unreachable { unit: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().starts_with("unit 3:"), "{e}");
    assert_eq!(
        k.steady_steering(&[0.0; 3], Branch::Forward, &mut psi),
        Err(SteeringError::ZeroTwist)
    );
    let current = [0.1, 0.2, 0.3, 0.4];
    k.steady_steering_nearest(&[0.0; 3], &current, &mut psi)
        .unwrap();
    assert_eq!(psi, current);
    let e = k
        .steady_steering(&[f64::NAN, 0.0, 0.0], Branch::Forward, &mut psi)
        .unwrap_err();
    assert_eq!(
        e,
        SteeringError::Input(InputError::NonFinite {
            what: "t_a",
            index: 0
        })
    );
}

fn limited_paper() -> wmr_derive::Vehicle {
    let mut v = paper();
    for (i, u) in v.units.iter_mut().enumerate() {
        u.drive_rate_limit = Some(10.0 + i as f64);
        u.steer_rate_limit = if i == 2 { None } else { Some(2.0) };
    }
    v
}

#[test]
fn the_rate_scale_is_the_largest_that_keeps_every_limited_joint_within_its_limit() {
    let v = limited_paper();
    let k = Kinematics::new(&v);
    let mut rng = rng("limits", 5);
    let mut rates = vec![0.0; 8];
    let mut binding_seen = 0;
    for _ in 0..RANDOM_STATES {
        let (psi, _) = random_state(&mut rng, 4);
        let size: f64 = rng.gen_range(0.001..=1.0);
        let t = random_twist(&mut rng).map(|x| size * x);
        let s = k.rate_scale(&psi, &t).unwrap();
        assert!(s.scale > 0.0 && s.scale <= 1.0);
        let scaled = t.map(|x| s.scale * x);
        k.joint_rates(&psi, &scaled, &mut rates).unwrap();
        let mut tight = false;
        for (j, r) in rates.iter().enumerate() {
            let joint = Joint::from_canonical(j);
            if let Some(limit) = k.limit(joint) {
                assert!(r.abs() <= limit * (1.0 + 1e-12), "{joint}: {r} > {limit}");
                if s.binding == Some(joint) {
                    assert!((r.abs() - limit).abs() < 1e-12 * limit);
                    tight = true;
                }
            }
        }
        match s.binding {
            Some(_) => {
                assert!(tight && s.scale < 1.0);
                binding_seen += 1;
            }
            None => assert_eq!(s.scale, 1.0),
        }
    }
    assert!(
        binding_seen > 10 && binding_seen < RANDOM_STATES,
        "{binding_seen} of {RANDOM_STATES}"
    );
    // No limits at all: always 1. Bad input: an error value.
    let free = Kinematics::new(&paper());
    assert_eq!(
        free.rate_scale(&[0.0; 4], &[50.0, 30.0, 0.0])
            .unwrap()
            .scale,
        1.0
    );
    assert_eq!(
        k.rate_scale(&[0.0; 3], &[1.0, 0.0, 0.0]),
        Err(InputError::Length {
            what: "psi",
            expected: 4,
            got: 3
        })
    );
    assert!(k.rate_scale(&[0.0; 4], &[1.0, f64::INFINITY, 0.0]).is_err());
    // A huge twist does not overflow to a zero scale.
    let s = k.rate_scale(&[0.3; 4], &[1e307, 1e307, 0.0]).unwrap();
    assert!(s.scale > 0.0 && s.binding.is_some());
}

#[test]
fn an_exact_sample_is_fitted_exactly_and_a_slipping_unit_is_flagged_alone() {
    let v = paper();
    let k = Kinematics::new(&v);
    let mut rng = rng("fit", 6);
    let mut rates = vec![0.0; 8];
    for _ in 0..RANDOM_STATES {
        let (psi, _) = random_state(&mut rng, 4);
        let t = random_twist(&mut rng);
        k.joint_rates(&psi, &t, &mut rates).unwrap();
        let mut odo = Odometry::new(&v);
        let s = odo.update(0.0, &psi, &rates).unwrap();
        for c in 0..3 {
            assert!((s.twist[c] - t[c]).abs() < 1e-12);
        }
        assert!(max_abs(&s.residual) < 1e-12);
        assert!(s.twist_cov.iter().flatten().all(|x| x.abs() < 1e-20));
        assert_eq!(s.slip().count(), 0);
        // Unit 2's drive reads 0.5 rad/s too fast: 0.05 m/s at the wheel.
        let slipping: usize = rng.gen_range(0..4);
        rates[2 * slipping] += 0.5;
        let s = odo.update(0.01, &psi, &rates).unwrap();
        assert_eq!(s.slip().collect::<Vec<_>>(), vec![slipping + 1]);
        for c in 0..3 {
            assert!((s.twist[c] - t[c]).abs() < 1e-12);
        }
        assert!((s.residual[2 * slipping] - 0.05).abs() < 1e-12);
        let mut plain = Odometry::new(&v).with_exclusion(false);
        let p = plain.update(0.0, &psi, &rates).unwrap();
        assert!((0..3).any(|c| (p.twist[c] - t[c]).abs() > 1e-4));
        assert!(p.twist_cov[0][0] > 0.0);
    }
}

#[test]
fn bad_samples_are_error_values_and_change_nothing() {
    let v = paper();
    let mut odo = Odometry::new(&v);
    let psi = [0.1, 0.2, 0.3, 0.4];
    let mut rates = vec![0.0; 8];
    Kinematics::new(&v)
        .joint_rates(&psi, &[0.2, 0.3, 0.0], &mut rates)
        .unwrap();
    // The first sample's dt is ignored, whatever it is.
    odo.update(-1.0, &psi, &rates).unwrap();
    let before = odo.last().clone();
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let e = odo.update(dt, &psi, &rates).unwrap_err();
        assert!(matches!(e, OdometryError::BadDt { .. }), "{e}");
    }
    let e = odo.update(0.1, &psi[..3], &rates).unwrap_err();
    assert_eq!(e.to_string(), "psi has 3 numbers, expected 4");
    rates[5] = f64::NAN;
    let e = odo.update(0.1, &psi, &rates).unwrap_err();
    assert_eq!(e.to_string(), "rates[5] is not a finite number");
    assert_eq!(odo.last(), &before);
    assert!(Odometry::new(&v).with_slip_threshold(-1.0).is_err());
    assert!(Odometry::new(&v).with_pose([0.0, f64::NAN, 0.0]).is_err());
}

#[test]
fn units_whose_wheel_centres_coincide_do_not_determine_the_twist() {
    let mut v = paper();
    v.units.truncate(2);
    v.units[0].axis = [0.0, 0.0];
    v.units[1].axis = [0.1, 0.0];
    // psi_1 = pi puts O_1 = a_1 - d u_1 at (0.05, 0); psi_2 = 0 puts O_2 there too.
    let mut odo = Odometry::new(&v);
    let e = odo.update(0.0, &[PI, 0.0], &[0.0; 4]).unwrap_err();
    assert!(
        matches!(e, OdometryError::Fit(FitError::Degenerate { units: 2, .. })),
        "{e}"
    );
    odo.update(0.0, &[PI, 0.5], &[0.0; 4]).unwrap();
}
