//! The forward run's path forces through the platform terms (`TrackedPath`): the same on
//! both backends to round-off times cond(Tp), and equal to the joint-coordinate inverse
//! dynamics (15, 16, 32), which goes through Tp, Tp_dot, I and C, where Tp is well-conditioned.

mod common;

use common::{cond3, rel_diff, Lcg};
use wmr::reference::Reference;
use wmr::sim::coordinates::Coordinates;
use wmr::sim::dynamics::InverseDynamics;
use wmr::sim::tracked::{TrackedPath, TrackedPoint};
use wmr::sim::SimError;

/// Whether an error is the refusal of a singular or ill-conditioned joint set.
fn refused<T>(r: &Result<T, SimError>) -> bool {
    matches!(r, Err(SimError::Model(_) | SimError::Singular(_)))
}

#[test]
fn the_tracked_path_agrees_across_backends_and_with_the_joint_inverse_dynamics() {
    // Allowed, relative to the largest entry: generated vs reference tracked path 1e-14 cond(Tp)
    // (one solve with P_a^T after round-off in I_P, C_P t_a and Q); tracked vs joint inverse
    // dynamics 100 eps cond(Tp)^2 where cond(Tp) < 1e2 (measured up to 32): the joint path
    // forms I = Tp^T I_P Tp and takes tau as the difference of I theta_ddot_a and
    // C theta_dot_a, each larger than tau, so it loses about cond(Tp)^2 eps (its two backends
    // disagree by that much; the tracked paths of the two by cond(Tp) eps only).
    for name in ["paper", "carrier6", "tricycle"] {
        let v = wmr::backend::vehicle(name).unwrap();
        let damping = wmr::sim::damping(&v);
        let generated = wmr_generated::model(name).unwrap();
        let reference = Reference::new(&v);
        let mut joints = InverseDynamics::new(generated.as_ref(), &damping);
        let mut tracked = TrackedPath::new(Coordinates::Joints, generated.as_ref(), &damping);
        let mut tracked_ref = TrackedPath::new(Coordinates::Joints, &reference, &damping);
        let mut platform =
            InverseDynamics::in_coordinates(Coordinates::Platform, generated.as_ref(), &damping);
        let mut tracked_p = TrackedPath::new(Coordinates::Platform, generated.as_ref(), &damping);
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15 ^ v.n() as u64);
        let (mut across, mut against, mut compared, mut well) = (0.0f64, 0.0f64, 0, 0);
        for _ in 0..2000 {
            let psi: Vec<f64> = (0..v.n()).map(|_| 3.2 * rng.next()).collect();
            let twist = [rng.next(), rng.next(), rng.next()];
            let twist_dot = [2.0 * rng.next(), 2.0 * rng.next(), 2.0 * rng.next()];
            let (j, t, r) = (
                joints.solve(&twist, &twist_dot, &psi),
                tracked.solve(&twist, &twist_dot, &psi),
                tracked_ref.solve(&twist, &twist_dot, &psi),
            );
            // Near a singular joint set any of them may refuse first.
            if refused(&j) || refused(&t) || refused(&r) {
                continue;
            }
            let (j, t, r): (_, TrackedPoint, TrackedPoint) = (j.unwrap(), t.unwrap(), r.unwrap());
            let k = cond3(&joints.terms().tp);
            for (a, b) in [(t.rates, r.rates), (t.tau, r.tau)] {
                let e = rel_diff(&a, &b);
                assert!(e <= 1e-14 * k, "{name}: backends {e:e} at cond {k:.1}");
                across = across.max(e / k);
            }
            compared += 1;
            if k < 1e2 {
                for (a, b) in [(j.rates, t.rates), (j.tau, t.tau)] {
                    let e = rel_diff(&a, &b);
                    let bound = 100.0 * f64::EPSILON * k * k;
                    assert!(e <= bound, "{name}: joint path {e:e} at cond {k:.1}");
                    against = against.max(e / bound);
                }
                for (a, b) in joints.joint_rates().iter().zip(tracked.joint_rates()) {
                    let bound = 100.0 * f64::EPSILON * k * k * (1.0 + a.abs());
                    assert!((a - b).abs() <= bound, "{name}: {a} {b}");
                }
                well += 1;
            }
            // Platform coordinates: the same computation as the inverse dynamics, bit for bit.
            let p = platform.solve(&twist, &twist_dot, &psi).unwrap();
            let q = tracked_p.solve(&twist, &twist_dot, &psi).unwrap();
            assert_eq!((p.rates, p.tau), (q.rates, q.tau), "{name}");
        }
        println!(
            "{name}: {compared} states, backends {across:.2e} cond(Tp); {well} with cond < 1e2, \
             joint path {against:.2} of its bound"
        );
        assert!(
            compared >= 1500 && well >= 200,
            "{name}: {compared} / {well} states"
        );
    }
}
