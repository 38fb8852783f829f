//! The Jacobians of the forward dynamics (docs/model.md §13): the generated closed form
//! against the dual-number reference on 10,000 seeded states per bundled vehicle and
//! coordinate system, and against central differences of the generated dynamics; the
//! reference's joint-coordinate qdd to cond(Tp) eps of the generated one.

mod common;

use common::{cond3, rel_diff, rng, vehicles, Lcg, Worst, COND_SKIP, STATES};
use rand::Rng;
use wmr::reference::Reference;
use wmr_model::{DynamicsJacobian, DynamicsTerms, Model, ModelError};

/// A random generalized force, uniform in [-10, 10] per entry.
fn random_tau(r: &mut rand_chacha::ChaCha8Rng) -> [f64; 3] {
    [0, 1, 2].map(|_| r.gen_range(-10.0..=10.0))
}

/// The worst relative difference over the four blocks (each relative to its own largest entry).
fn block_diff(a: &DynamicsJacobian, b: &DynamicsJacobian) -> f64 {
    [
        rel_diff(a.qdd.as_slice(), b.qdd.as_slice()),
        rel_diff(a.dqdd_dpsi.as_slice(), b.dqdd_dpsi.as_slice()),
        rel_diff(a.dqdd_drates.as_slice(), b.dqdd_drates.as_slice()),
        rel_diff(a.dqdd_dtau.as_slice(), b.dqdd_dtau.as_slice()),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// Generated against reference at `STATES` seeded states, in either coordinate system.
fn generated_matches_reference(platform: bool) {
    for v in vehicles() {
        let generated = wmr_generated::model(&v.name).expect("bundled");
        let reference = Reference::new(&v);
        let n = v.n();
        let (mut a, mut b) = (DynamicsJacobian::new(n), DynamicsJacobian::new(n));
        let mut r = rng(&v.name, 13 + u64::from(platform));
        let mut worst = Worst::default();
        let (mut compared, mut skipped) = (0, 0);
        for _ in 0..STATES {
            let (psi, rates) = common::random_state(&mut r, n);
            let tau = random_tau(&mut r);
            let tolerance = if platform {
                // Platform coordinates have no singular state: a few hundred roundings.
                generated
                    .platform_dynamics_jacobian(&psi, &rates, &tau, &mut a)
                    .unwrap();
                reference
                    .platform_dynamics_jacobian(&psi, &rates, &tau, &mut b)
                    .unwrap();
                1e-10
            } else {
                let cond = reference.cond_jb(&psi);
                if cond > COND_SKIP {
                    skipped += 1;
                    continue;
                }
                match generated.dynamics_jacobian(&psi, &rates, &tau, &mut a) {
                    Ok(()) => {}
                    Err(ModelError::Singular(_)) => {
                        skipped += 1;
                        continue;
                    }
                    Err(e) => panic!("{}: {e} at {psi:?}", v.name),
                }
                reference
                    .dynamics_jacobian(&psi, &rates, &tau, &mut b)
                    .unwrap();
                // Derivatives near a singular joint set lose about cond^2 (docs/model.md §13).
                1e-10 * (cond / 1e3).powi(2).max(1.0)
            };
            compared += 1;
            let d = block_diff(&a, &b);
            worst.see(d / tolerance, || {
                format!("{d:.2e} at psi {psi:?}, rates {rates:?}")
            });
        }
        println!(
            "{} ({}): {compared} states, {skipped} skipped, worst difference / tolerance {:.2e}: {}",
            v.name,
            if platform { "platform" } else { "joints" },
            worst.value,
            worst.at
        );
        assert!(compared > STATES / 2, "{}: too few states compared", v.name);
        assert!(worst.value <= 1.0, "{}: {}", v.name, worst.at);
    }
}

#[test]
fn generated_jacobians_match_the_reference_in_platform_coordinates() {
    generated_matches_reference(true);
}

#[test]
fn generated_jacobians_match_the_reference_in_joint_coordinates() {
    generated_matches_reference(false);
}

#[test]
fn the_reference_qdd_in_joint_coordinates_loses_only_cond_tp_eps() {
    // The reference takes theta_ddot_a through the platform terms, as the generated code
    // does (t_a from P_a, then I_P): both lose about cond(Tp) eps, where solving with
    // I = Tp^T I_P Tp loses cond(Tp)^2 eps. Measured over these states (cond(Tp) up to
    // 1.1e4 for carrier6, 7e3 paper, 9.2e3 tricycle): at most 16.7, 4.0 and 2.6 eps cond(Tp)
    // relative (2.7e-13, 7.3e-13, 5.4e-14); with the reference's former solve with I,
    // 5.6e3, 1.4e3 and 1.5e3 eps cond(Tp) (5.8e-9, 1.1e-9, 3.2e-9). The bound, 3 times the
    // worst measured, lies 28 times below the smallest of the former route's errors.
    let eps = f64::EPSILON;
    for v in vehicles() {
        let generated = wmr_generated::model(&v.name).expect("bundled");
        let reference = Reference::new(&v);
        let n = v.n();
        let (mut a, mut b) = (DynamicsJacobian::new(n), DynamicsJacobian::new(n));
        let mut terms = DynamicsTerms::new(n);
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15 ^ n as u64);
        let (mut worst, mut worst_cond, mut raw, mut compared) = (0.0f64, 0.0f64, 0.0f64, 0);
        for _ in 0..3000 {
            let psi: Vec<f64> = (0..n).map(|_| 3.2 * rng.next()).collect();
            let rates = [5.0 * rng.next(), 5.0 * rng.next(), 5.0 * rng.next()];
            let tau = [10.0 * rng.next(), 10.0 * rng.next(), 10.0 * rng.next()];
            let (g, r) = (
                generated.dynamics_jacobian(&psi, &rates, &tau, &mut a),
                reference.dynamics_jacobian(&psi, &rates, &tau, &mut b),
            );
            // Near a singular joint set either backend may refuse first.
            if g.is_err() || r.is_err() {
                continue;
            }
            let k = cond3(&generated.tp(&psi, &mut terms).unwrap());
            let d = rel_diff(a.qdd.as_slice(), b.qdd.as_slice());
            worst = worst.max(d / k);
            raw = raw.max(d);
            worst_cond = worst_cond.max(k);
            compared += 1;
        }
        println!(
            "{}: {compared} states, cond(Tp) up to {worst_cond:.2e}, qdd across backends at \
             most {:.1} eps cond(Tp) ({raw:.1e} relative)",
            v.name,
            worst / eps
        );
        assert!(compared > 2500, "{}: {compared}", v.name);
        assert!(worst_cond > 1e3, "{}: no ill-conditioned state", v.name);
        assert!(
            worst <= 50.0 * eps,
            "{}: {:.1} eps cond(Tp)",
            v.name,
            worst / eps
        );
    }
}

/// Central differences of the generated qdd, the step chosen per input: steps
/// `h_k = 1e-2 4^-k max(1, |z|)`, k = 0..7, each with one Richardson step (h, h/2), and the
/// estimate kept that differs least from the next finer one. Large steps lose to truncation
/// near a singular joint set (the higher derivatives grow like powers of cond(J_b)), small
/// ones to round-off (~1e-16 / h); the least-changing estimate sits between the two.
fn central_differences(
    model: &dyn Model,
    platform: bool,
    psi: &[f64],
    rates: &[f64; 3],
    tau: &[f64; 3],
) -> DynamicsJacobian {
    let n = psi.len();
    let mut out = DynamicsJacobian::new(n);
    let mut buf = DynamicsJacobian::new(n);
    let qdd = |z: &[f64], buf: &mut DynamicsJacobian| {
        let (p, r, t) = (
            &z[..n],
            [z[n], z[n + 1], z[n + 2]],
            [z[n + 3], z[n + 4], z[n + 5]],
        );
        if platform {
            model.platform_dynamics_jacobian(p, &r, &t, buf).unwrap();
        } else {
            model.dynamics_jacobian(p, &r, &t, buf).unwrap();
        }
        buf.qdd
    };
    let z0: Vec<f64> = psi.iter().chain(rates).chain(tau).copied().collect();
    out.qdd = qdd(&z0, &mut buf);
    for j in 0..n + 6 {
        let mut central = |h: f64| {
            let mut z = z0.clone();
            z[j] = z0[j] + h;
            let plus = qdd(&z, &mut buf);
            z[j] = z0[j] - h;
            let minus = qdd(&z, &mut buf);
            (plus - minus) / (2.0 * h)
        };
        let scale = z0[j].abs().max(1.0);
        let estimates: Vec<nalgebra::Vector3<f64>> = (0..8)
            .map(|k| {
                let h = 1e-2 * 0.25f64.powi(k) * scale;
                (central(h / 2.0) * 4.0 - central(h)) / 3.0
            })
            .collect();
        let best = (0..7)
            .min_by(|&a, &b| {
                let change = |k: usize| (estimates[k] - estimates[k + 1]).amax();
                change(a).total_cmp(&change(b))
            })
            .expect("seven pairs");
        let col = estimates[best + 1];
        match j {
            j if j < n => out.dqdd_dpsi.set_column(j, &col),
            j if j < n + 3 => out.dqdd_drates.set_column(j - n, &col),
            j => out.dqdd_dtau.set_column(j - n - 3, &col),
        }
    }
    out
}

#[test]
fn generated_jacobians_match_central_differences() {
    const STATES_FD: usize = 1_000;
    for v in vehicles() {
        let model = wmr_generated::model(&v.name).expect("bundled");
        let reference = Reference::new(&v);
        let n = v.n();
        let mut a = DynamicsJacobian::new(n);
        for platform in [true, false] {
            let mut r = rng(&v.name, 17 + u64::from(platform));
            let mut worst = Worst::default();
            let mut compared = 0;
            while compared < STATES_FD {
                let (psi, rates) = common::random_state(&mut r, n);
                let tau = random_tau(&mut r);
                // Joint coordinates where J_b is well conditioned (cond < 1e3): the differences
                // themselves lose accuracy like cond^2 nearer a singular set.
                if !platform && reference.cond_jb(&psi) > 1e3 {
                    continue;
                }
                if platform {
                    model
                        .platform_dynamics_jacobian(&psi, &rates, &tau, &mut a)
                        .unwrap();
                } else {
                    model.dynamics_jacobian(&psi, &rates, &tau, &mut a).unwrap();
                }
                let fd = central_differences(model.as_ref(), platform, &psi, &rates, &tau);
                compared += 1;
                let d = block_diff(&a, &fd);
                worst.see(d, || format!("at psi {psi:?}, rates {rates:?}"));
            }
            println!(
                "{} ({}): worst relative difference to central differences {:.2e} {}",
                v.name,
                if platform { "platform" } else { "joints" },
                worst.value,
                worst.at
            );
            assert!(
                worst.value <= 1e-6,
                "{}: {:.2e} {}",
                v.name,
                worst.value,
                worst.at
            );
        }
    }
}

#[test]
fn bad_input_and_singular_states_are_error_values() {
    let v = common::paper();
    let model = wmr_generated::model(&v.name).unwrap();
    let reference = Reference::new(&v);
    let mut out = DynamicsJacobian::new(4);
    for m in [model.as_ref(), &reference as &dyn Model] {
        let e = m.dynamics_jacobian(&[0.0; 4], &[1.0; 3], &[f64::NAN, 0.0, 0.0], &mut out);
        assert_eq!(
            e,
            Err(ModelError::NonFinite {
                what: "tau",
                index: 0
            })
        );
        let e = m.platform_dynamics_jacobian(&[0.0; 3], &[1.0; 3], &[0.0; 3], &mut out);
        assert!(
            matches!(e, Err(ModelError::Length { what: "psi", .. })),
            "{e:?}"
        );
        let mut small = DynamicsJacobian::new(3);
        let e = m.dynamics_jacobian(&[0.0; 4], &[1.0; 3], &[0.0; 3], &mut small);
        assert!(matches!(e, Err(ModelError::Length { .. })), "{e:?}");
        // Every wheel turned across (psi = pi/2): J_b is singular for the paper's set (docs/model.md §10).
        let across = [std::f64::consts::FRAC_PI_2; 4];
        let e = m.dynamics_jacobian(&across, &[1.0; 3], &[0.0; 3], &mut out);
        assert!(
            matches!(
                e,
                Err(ModelError::Singular(_) | ModelError::IllConditioned { .. })
            ),
            "{e:?}"
        );
        m.platform_dynamics_jacobian(&across, &[1.0; 3], &[0.0; 3], &mut out)
            .unwrap();
        assert!(out.qdd.iter().all(|x| x.is_finite()));
    }
}
