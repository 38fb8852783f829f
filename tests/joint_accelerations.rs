//! The forward step in joint coordinates through the platform terms (docs/model.md §16):
//! `Model::acceleration_terms` agrees across backends, and `joint_accelerations` gives the accelerations of
//! (33), I^-1 (C theta_dot_a + tau + delta), without forming I, more accurately than the
//! route through I does.

mod common;

use common::{cond3, rel_diff, Lcg};
use nalgebra::Vector3;
use wmr::reference::Reference;
use wmr_model::{
    joint_accelerations, ldlt_solve3, AccelerationTerms, DynamicsTerms, Model, ModelError,
};

/// theta_ddot_a by the platform route: delta_P = -Q^T D q_dot joins C_P t_a, then `joint_accelerations`.
fn platform_route(s: &AccelerationTerms, damping: &[f64], tau: &[f64; 3]) -> Vector3<f64> {
    let mut force = s.c_rates;
    for (c, (d, v)) in damping.iter().zip(&s.joint_rates).enumerate() {
        for k in 0..3 {
            force[k] -= s.q[(c, k)] * (d * v);
        }
    }
    joint_accelerations(&s.platform_inertia, &force, &s.pa, &s.turning, tau).expect("I_P is SPD")
}

/// theta_ddot_a through I: LDL^T of I against C theta_dot_a + tau + delta, delta = -E^T D E
/// theta_dot_a from G (33).
fn inertia_route(
    model: &dyn Model,
    (psi, rates, tau): (&[f64], &[f64; 3], &[f64; 3]),
    damping: &[f64],
    d: &mut DynamicsTerms,
) -> Result<Vector3<f64>, ModelError> {
    model.dynamics(psi, rates, d)?;
    let layout = model.layout();
    let mut joint_rates = vec![0.0; layout.joints()];
    layout.joint_rates(&d.g, rates, &mut joint_rates);
    let delta = layout.dissipation(&d.g, damping, &joint_rates);
    Ok(ldlt_solve3(&d.inertia, &(d.c_rates + Vector3::from(*tau) + delta)).expect("I is SPD"))
}

/// The generated module's `accelerations` (its damping compiled in) at one state.
type Accelerations = fn(&[f64], &[f64; 3], &[f64; 3]) -> Result<Vector3<f64>, ModelError>;

fn module_accelerations(name: &str) -> Accelerations {
    match name {
        "paper" => |p, r, t| wmr_generated::paper::accelerations(p.try_into().unwrap(), r, t),
        "carrier6" => |p, r, t| wmr_generated::carrier6::accelerations(p.try_into().unwrap(), r, t),
        _ => |p, r, t| wmr_generated::tricycle::accelerations(p.try_into().unwrap(), r, t),
    }
}

/// Whether an error is the refusal of a singular or ill-conditioned joint set.
fn refused<T>(r: &Result<T, ModelError>) -> bool {
    matches!(
        r,
        Err(ModelError::Singular(_) | ModelError::IllConditioned { .. })
    )
}

#[test]
fn the_platform_route_agrees_across_backends_and_is_the_accurate_one() {
    for name in ["paper", "carrier6", "tricycle"] {
        let v = wmr::backend::vehicle(name).unwrap();
        let damping = wmr::sim::damping(&v);
        let generated = wmr_generated::model(name).unwrap();
        let reference = Reference::new(&v);
        let n = v.n();
        let (mut gs, mut rs) = (AccelerationTerms::new(n), AccelerationTerms::new(n));
        let (mut gd, mut rd) = (DynamicsTerms::new(n), DynamicsTerms::new(n));
        let module = module_accelerations(name);
        let mut rng = Lcg(0x51_7cc1_b727_220a ^ n as u64);
        let (mut terms, mut step, mut through_i, mut gap) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut own, mut worst_cond) = (0.0f64, 0.0f64);
        let (mut compared, mut refusals) = (0, 0);
        for _ in 0..3000 {
            let psi: Vec<f64> = (0..n).map(|_| 3.2 * rng.next()).collect();
            let rates = [5.0 * rng.next(), 5.0 * rng.next(), 5.0 * rng.next()];
            let tau = [10.0 * rng.next(), 10.0 * rng.next(), 10.0 * rng.next()];
            let (g, r) = (
                generated.acceleration_terms(&psi, &rates, &mut gs),
                reference.acceleration_terms(&psi, &rates, &mut rs),
            );
            let (gi, ri) = (
                inertia_route(generated.as_ref(), (&psi, &rates, &tau), &damping, &mut gd),
                inertia_route(&reference, (&psi, &rates, &tau), &damping, &mut rd),
            );
            // Near a singular joint set either backend may refuse first.
            if refused(&g) || refused(&r) || refused(&gi) || refused(&ri) {
                refusals += 1;
                continue;
            }
            g.unwrap();
            r.unwrap();
            let k = cond3(&gd.tp);
            for (a, b) in [
                (gs.twist.as_slice(), rs.twist.as_slice()),
                (&gs.joint_rates[..], &rs.joint_rates[..]),
                (gs.q.as_slice(), rs.q.as_slice()),
                (
                    gs.platform_inertia.as_slice(),
                    rs.platform_inertia.as_slice(),
                ),
                (gs.c_rates.as_slice(), rs.c_rates.as_slice()),
                (gs.pa.as_slice(), rs.pa.as_slice()),
                (gs.turning.as_slice(), rs.turning.as_slice()),
            ] {
                terms = terms.max(rel_diff(a, b) / k);
            }
            let (a, b) = (
                platform_route(&gs, &damping, &tau),
                platform_route(&rs, &damping, &tau),
            );
            step = step.max(rel_diff(a.as_slice(), b.as_slice()) / k);
            let m = module(&psi, &rates, &tau).unwrap();
            own = own.max(rel_diff(a.as_slice(), m.as_slice()));
            worst_cond = worst_cond.max(k);
            let (ai, bi) = (gi.unwrap(), ri.unwrap());
            through_i = through_i.max(rel_diff(ai.as_slice(), bi.as_slice()) / (k * k));
            gap = gap.max(rel_diff(a.as_slice(), ai.as_slice()) / (k * k));
            compared += 1;
        }
        let eps = f64::EPSILON;
        println!(
            "{name}: {compared} states ({refusals} refused), cond(Tp) up to {worst_cond:.0}; in \
             units of eps: terms across backends {:.1} cond(Tp), platform-route steps {:.1} \
             cond(Tp), steps through I {:.1} cond(Tp)^2, platform route against through I \
             {:.1} cond(Tp)^2, the module's step against the Model route {:.1}",
            terms / eps,
            step / eps,
            through_i / eps,
            gap / eps,
            own / eps
        );
        // Bounds, about four times the measured worst (see the closing lines of each): the
        // two independent derivations of the platform route agree to round-off times
        // cond(Tp) (one solve with P_a for t_a), while through I they agree only to
        // cond(Tp)^2 (I = Tp^T I_P Tp), so the platform route is the accurate one and its
        // distance from the route through I is the latter's error.
        assert!(terms <= 100.0 * eps, "{name}: terms {:.1}", terms / eps);
        assert!(step <= 40.0 * eps, "{name}: steps {:.1}", step / eps);
        assert!(
            through_i <= 40.0 * eps,
            "{name}: through I {:.1}",
            through_i / eps
        );
        assert!(gap <= 10.0 * eps, "{name}: gap {:.1}", gap / eps);
        // The module's step does the Model route's arithmetic, damping included: bit for bit.
        assert!(own == 0.0, "{name}: module step {:.1}", own / eps);
        assert!(compared > 2500, "{name}: {compared}");
    }
}
