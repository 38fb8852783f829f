//! The gravity maps of docs/model.md §19, Gamma_P and Gamma = Tp^T Gamma_P, of both backends
//! against an independent computation on 10,000 seeded states per bundled vehicle: every
//! body's mass centre written out in B as a function of psi, its velocity for each unit twist
//! `v_C + w k x p_b + (dp_b/dpsi_i) psi_dot_i` with psi_dot_i from the castor equation of
//! docs/model.md §10, weighted by the body's mass (no twist map, no generated code).

mod common;

use nalgebra::{Matrix3, Matrix3x2};
use wmr::backend::{load, Backend};
use wmr_derive::Vehicle;

/// Both routes sum about 2n + 1 products of moderate numbers (Gamma_P) and then apply a 3x3
/// map (Gamma): round-off ~1e-15 relative to the largest entry. In joint coordinates Tp =
/// P_a^-1 amplifies it by cond(P_a), so the joint check keeps states with cond(J_b) below
/// 1e3 and allows 1e-12 there, the bound the contract asks for.
const TOL: f64 = 1e-12;
const COND_JOINTS: f64 = 1e3;

/// Gamma_P from the mass centres: row k is sum_b m_b v_b(e_k), e_k the unit twist.
fn independent_platform_gravity(v: &Vehicle, psi: &[f64]) -> Matrix3x2<f64> {
    let mut gamma = Matrix3x2::zeros();
    for k in 0..3 {
        let mut t_a = [0.0; 3];
        t_a[k] = 1.0;
        let [w, vx, vy] = t_a;
        // A point p of B moves with v_C + w k x p at beta = 0.
        let rigid = |p: [f64; 2]| [vx - w * p[1], vy + w * p[0]];
        let mut momentum = [0.0; 2];
        let mut add = |m: f64, v: [f64; 2]| {
            momentum[0] += m * v[0];
            momentum[1] += m * v[1];
        };
        add(v.platform.mass, rigid(v.platform.mass_centre));
        for (u, &p) in v.units.iter().zip(psi) {
            let (s, c) = p.sin_cos();
            let (uu, e) = ([c, s], [-s, c]);
            let a = u.axis;
            // d_i psi_dot_i = e_i . (v_C + w k x a_i) - d_i w (docs/model.md §10).
            let va = rigid(a);
            let psi_dot = (e[0] * va[0] + e[1] * va[1]) / u.trail - w;
            let [su, se] = u.link.mass_centre;
            let link = [a[0] + su * uu[0] + se * e[0], a[1] + su * uu[1] + se * e[1]];
            // d(link)/dpsi = s_u e - s_e u.
            let dlink = [su * e[0] - se * uu[0], su * e[1] - se * uu[1]];
            let rl = rigid(link);
            add(
                u.link.mass,
                [rl[0] + dlink[0] * psi_dot, rl[1] + dlink[1] * psi_dot],
            );
            // O_i = a_i - d_i u_i, d(O_i)/dpsi = -d_i e_i.
            let wheel = [a[0] - u.trail * uu[0], a[1] - u.trail * uu[1]];
            let rw = rigid(wheel);
            add(
                u.wheel.mass,
                [
                    rw[0] - u.trail * e[0] * psi_dot,
                    rw[1] - u.trail * e[1] * psi_dot,
                ],
            );
        }
        gamma[(k, 0)] = momentum[0];
        gamma[(k, 1)] = momentum[1];
    }
    gamma
}

/// P_a: the rows of the independent joints in Q (docs/model.md §10), from the unit equations.
fn independent_pa(v: &Vehicle, psi: &[f64]) -> Option<Matrix3<f64>> {
    let joints = v.independent?;
    let mut pa = Matrix3::zeros();
    for (r, j) in joints.iter().enumerate() {
        let u = &v.units[j.unit];
        let (s, c) = psi[j.unit].sin_cos();
        let a = u.axis;
        for k in 0..3 {
            let mut t = [0.0; 3];
            t[k] = 1.0;
            let va = [t[1] - t[0] * a[1], t[2] + t[0] * a[0]];
            pa[(r, k)] = match j.kind {
                wmr_model::JointKind::Drive => (c * va[0] + s * va[1]) / u.radius,
                wmr_model::JointKind::Steer => (-s * va[0] + c * va[1]) / u.trail - t[0],
            };
        }
    }
    Some(pa)
}

fn rel(a: &Matrix3x2<f64>, b: &Matrix3x2<f64>) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1e-300)
}

#[test]
fn gravity_maps_of_both_backends_match_the_mass_centres() {
    for v in common::vehicles() {
        for backend in [Backend::Generated, Backend::Reference] {
            let model = load(&v.name, backend).unwrap();
            let mut rng = common::rng(&v.name, 19);
            let (mut worst_p, mut worst_j, mut joint_states) = (0.0f64, 0.0f64, 0);
            for _ in 0..common::STATES {
                let (psi, _) = common::random_state(&mut rng, v.n());
                let expected = independent_platform_gravity(&v, &psi);
                let got = model.platform_gravity(&psi).unwrap();
                worst_p = worst_p.max(rel(&got, &expected));
                let Some(pa) = independent_pa(&v, &psi) else {
                    continue;
                };
                let cond = {
                    let s = pa.singular_values();
                    s.max() / s.min()
                };
                if cond > COND_JOINTS
                    || wmr::reference::Reference::new(&v).cond_jb(&psi) > COND_JOINTS
                {
                    continue;
                }
                let tp = pa
                    .try_inverse()
                    .expect("P_a is regular where cond is below 1e3");
                let expected = tp.transpose() * expected;
                let got = model.gravity(&psi).unwrap();
                worst_j = worst_j.max(rel(&got, &expected));
                joint_states += 1;
            }
            println!(
                "{} {backend:?}: Gamma_P worst {worst_p:.2e}, Gamma worst {worst_j:.2e} over {joint_states} states",
                v.name
            );
            assert!(
                worst_p < TOL,
                "{} {backend:?}: Gamma_P off by {worst_p:e}",
                v.name
            );
            assert!(
                worst_j < TOL,
                "{} {backend:?}: Gamma off by {worst_j:e}",
                v.name
            );
            if v.independent.is_some() {
                assert!(
                    joint_states > common::STATES / 10,
                    "{}: only {joint_states} well-conditioned states",
                    v.name
                );
            } else {
                assert!(model.gravity(&[0.0; 1].repeat(v.n())).is_err());
            }
        }
    }
}

/// The accelerations on a slope: with g_B = [0, 0] bit for bit those on level ground; otherwise
/// the weight's generalized force joins tau, so the joint `accelerations_on_slope` equals
/// `accelerations` at tau + Gamma g_B and the platform one `platform::accelerations` at
/// tau_P + Gamma_P g_B, up to the round-off of where the sum is formed: 1e-11 relative to the
/// acceleration in platform coordinates (the same 3x3 solve);
/// in joint coordinates the weight passes through Tp^T and back through P_a^T, exact only to
/// round-off times cond(P_a) (states below cond(J_b) = 1e3), hence 1e-9.
#[test]
fn slope_steps_add_the_weight_to_the_generalized_force() {
    use wmr_generated::paper;
    let mut rng = common::rng("paper", 21);
    let mut checked = 0;
    for _ in 0..2000 {
        let (psi, rates) = common::random_state(&mut rng, 4);
        let psi: [f64; 4] = psi.try_into().unwrap();
        let (tau, g_body) = {
            let (x, y) = common::random_state(&mut rng, 2);
            (y, [x[0] * 3.0, x[1] * 3.0])
        };
        let level = paper::accelerations(&psi, &rates, &tau);
        let flat = paper::accelerations_on_slope(&psi, &rates, &tau, &[0.0, 0.0]);
        assert_eq!(format!("{level:?}"), format!("{flat:?}"));
        let p = paper::platform::accelerations(&psi, &rates, &tau).unwrap();
        let pf = paper::platform::accelerations_on_slope(&psi, &rates, &tau, &[0.0, 0.0]).unwrap();
        assert_eq!(p.as_slice(), pf.as_slice());
        let gp = paper::platform::gravity_map(&psi) * nalgebra::Vector2::from(g_body);
        let tau_p = [tau[0] + gp[0], tau[1] + gp[1], tau[2] + gp[2]];
        let a = paper::platform::accelerations_on_slope(&psi, &rates, &tau, &g_body).unwrap();
        let b = paper::platform::accelerations(&psi, &rates, &tau_p).unwrap();
        assert!((a - b).amax() <= 1e-11 * b.amax().max(1.0), "{a} {b}");
        let (Ok(gamma), Ok(a)) = (
            paper::gravity_map(&psi),
            paper::accelerations_on_slope(&psi, &rates, &tau, &g_body),
        ) else {
            continue;
        };
        if wmr::reference::Reference::new(&common::paper()).cond_jb(&psi) > COND_JOINTS {
            continue;
        }
        let gj = gamma * nalgebra::Vector2::from(g_body);
        let b = paper::accelerations(
            &psi,
            &rates,
            &[tau[0] + gj[0], tau[1] + gj[1], tau[2] + gj[2]],
        )
        .unwrap();
        assert!((a - b).amax() <= 1e-9 * b.amax().max(1.0), "{a} {b}");
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

/// Inverse then forward dynamics on a slope give back the accelerations, in both coordinates
/// and both backends: the weight enters both the same way (docs/model.md §19). The round trip
/// solves with I_P and P_a; at cond(J_b) below 1e3 it holds to 1e-9 relative.
#[test]
fn inverse_and_forward_dynamics_on_a_slope_agree() {
    use wmr::sim::coordinates::Coordinates;
    use wmr::sim::dynamics::{ForwardAccelerations, InverseDynamics};
    let v = common::paper();
    let damping = v.damping();
    for backend in [Backend::Generated, Backend::Reference] {
        let model = load("paper", backend).unwrap();
        let mut rng = common::rng("paper", 22);
        for coordinates in [Coordinates::Joints, Coordinates::Platform] {
            let mut inverse =
                InverseDynamics::in_coordinates(coordinates, model.as_ref(), &damping);
            let mut forward =
                ForwardAccelerations::in_coordinates(coordinates, model.as_ref(), &damping);
            let mut checked = 0;
            for _ in 0..300 {
                let (psi, twist) = common::random_state(&mut rng, 4);
                let (_, twist_dot) = common::random_state(&mut rng, 0);
                let g_body = [twist_dot[0], twist_dot[1]];
                if wmr::reference::Reference::new(&v).cond_jb(&psi) > COND_JOINTS {
                    continue;
                }
                let p = inverse
                    .solve_on_slope(&twist, &twist_dot, &psi, &g_body)
                    .unwrap();
                let a = forward
                    .accelerations_on_slope(
                        &psi,
                        &p.rates,
                        &nalgebra::Vector3::from(p.tau),
                        &g_body,
                    )
                    .unwrap();
                let e = nalgebra::Vector3::from(p.accelerations);
                assert!(
                    (a - e).amax() <= 1e-9 * e.amax().max(1.0),
                    "{backend:?} {coordinates:?}: {a} vs {e}"
                );
                checked += 1;
            }
            assert!(checked > 100);
        }
    }
}

/// d gamma / d psi of the generated closed forms (symbolic derivatives) against the
/// reference's dual numbers through the mass centres, and both against central differences
/// of gamma itself. Closed forms and dual numbers are exact to round-off (1e-10 relative
/// leaves room for cond(P_a) up to 1e3 in joint coordinates); the differences, step 1e-6,
/// carry a truncation error ~1e-12 and round-off ~1e-10 relative, hence 1e-7.
#[test]
fn gravity_jacobians_of_both_backends_agree_with_each_other_and_with_differences() {
    for v in common::vehicles() {
        let generated = load(&v.name, Backend::Generated).unwrap();
        let reference = load(&v.name, Backend::Reference).unwrap();
        let mut rng = common::rng(&v.name, 23);
        let mut worst = [0.0f64; 2];
        for _ in 0..500 {
            let (psi, r) = common::random_state(&mut rng, v.n());
            let g_body = [r[0], r[1]];
            let joints = v.independent.is_some()
                && wmr::reference::Reference::new(&v).cond_jb(&psi) < COND_JOINTS;
            for platform in [true, false] {
                if !platform && !joints {
                    continue;
                }
                let jac = |m: &dyn wmr_model::Model, psi: &[f64]| {
                    if platform {
                        m.platform_gravity_jacobian(psi, &g_body).unwrap()
                    } else {
                        m.gravity_jacobian(psi, &g_body).unwrap()
                    }
                };
                let (gamma, d) = jac(generated.as_ref(), &psi);
                let (gamma_r, d_r) = jac(reference.as_ref(), &psi);
                let scale = d.amax().max(gamma.amax()).max(1e-300);
                let e = (&d - &d_r).amax().max((gamma - gamma_r).amax()) / scale;
                worst[0] = worst[0].max(e);
                assert!(e < 1e-10, "{} platform={platform}: {e:e}", v.name);
                for j in 0..v.n() {
                    let h = 1e-6;
                    let mut p = psi.clone();
                    p[j] += h;
                    let plus = jac(generated.as_ref(), &p).0;
                    p[j] -= 2.0 * h;
                    let minus = jac(generated.as_ref(), &p).0;
                    let fd = (plus - minus) / (2.0 * h);
                    let e = (fd - d.column(j)).amax() / scale;
                    worst[1] = worst[1].max(e);
                    assert!(e < 1e-7, "{} platform={platform} psi_{j}: {e:e}", v.name);
                }
            }
        }
        println!(
            "{}: closed forms vs duals {:.1e}, vs differences {:.1e}",
            v.name, worst[0], worst[1]
        );
    }
}
