//! The allocation-free traction split (`wmr_model::solve_split`, docs/model.md §12) against
//! Clarabel solving the same cone program, on random samples of every bundled vehicle with
//! traction data: both feasible samples and samples whose torques no split keeps within
//! the motor limits.

mod common;

use common::{rng, vehicles};
use nalgebra::Vector3;
use rand::Rng;
use wmr::loads::contact::{contacts, peak_utilisation, ContactModel};
use wmr::loads::distribute::minimum_norm;
use wmr::loads::traction::{Outcome, Traction};
use wmr::loads::traction_clarabel::ClarabelTraction;
use wmr::reference::Reference;

/// Samples per vehicle.
const SAMPLES: usize = 10_000;

/// Both solve to 1e-10 (Clarabel's gap and feasibility tolerances, the barrier's m / tau at
/// most 1e-11): their peak utilisations agree to well within 1e-8.
const UTIL_TOL: f64 = 1e-8;

/// The outcome's kind, for comparing statuses.
fn kind(o: &Outcome) -> &'static str {
    match o {
        Outcome::Improved | Outcome::MinimumNorm => "optimal",
        Outcome::Infeasible { .. } => "infeasible",
        Outcome::NotSolved => "not solved",
    }
}

/// Whether every motor of x is within its limit (to 1e-9 N m).
fn within(x: &[f64], limits: &[f64]) -> bool {
    x.iter().zip(limits).all(|(x, l)| x.abs() <= l + 1e-9)
}

#[test]
fn the_allocation_free_split_agrees_with_clarabel() {
    for v in vehicles() {
        let Ok(model) = ContactModel::new(&v) else {
            continue;
        };
        let reference = Reference::new(&v);
        let n = v.n();
        let mut rng = rng(&v.name, 27);
        let mut ours = Traction::new(&v.torque_limits());
        let mut theirs = ClarabelTraction::new(&v.torque_limits());
        let (mut optimal, mut infeasible, mut worst) = (0, 0, 0.0f64);
        let mut disagreements = Vec::new();
        let mut skipped = 0;
        let mut clarabel_fell_back = 0;
        let mut clarabel_missed = 0;
        // Interior-point iterations, ours and Clarabel's, over the samples both solved.
        let (mut iterations, mut solved) = ([0usize; 2], 0usize);
        let limits: Vec<f64> = v
            .torque_limits()
            .iter()
            .map(|l| l.unwrap_or(f64::INFINITY))
            .collect();
        for sample in 0..SAMPLES {
            let psi: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.2..3.2)).collect();
            // Accelerations of up to 6 m/s^2 and 6 rad/s^2: small ones meet the limits,
            // large ones do not.
            let a = rng.gen_range(0.0..6.0);
            let t_a = [
                rng.gen_range(-1.5..1.5),
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-2.0..2.0),
            ];
            let t_a_dot = [
                rng.gen_range(-a..a),
                rng.gen_range(-a..a),
                rng.gen_range(-a..a),
            ];
            let Ok(s) = reference.platform_state(&psi, &t_a) else {
                skipped += 1;
                continue;
            };
            let tau = s.inertia * Vector3::from(t_a_dot) - s.c_rates;
            let x_mn = minimum_norm(&s.q.transpose(), &tau).unwrap();
            let Some(units) = model.units(&psi, &t_a, &t_a_dot) else {
                skipped += 1;
                continue;
            };
            if units.iter().all(|u| u.normal <= 0.0) {
                skipped += 1;
                continue;
            }
            let a = ours.split(&units, &s.q, x_mn.as_slice());
            let b = theirs.split(&units, &s.q, x_mn.as_slice());
            iterations[0] += a.iterations;
            iterations[1] += b.iterations;
            solved += 1;
            if b.outcome == Outcome::NotSolved {
                // Clarabel stopped short of its tolerances: nothing to compare with.
                skipped += 1;
                continue;
            }
            let (ua, ub) = (
                peak_utilisation(&contacts(&units, &a.x)),
                peak_utilisation(&contacts(&units, &b.x)),
            );
            // Within 1e-6 N m of the limits a sample is feasible and infeasible alike to the
            // solvers' tolerances: either answer is right.
            let boundary = matches!(b.outcome, Outcome::Infeasible { excess, .. } if excess < 1e-6)
                || matches!(a.outcome, Outcome::Infeasible { excess, .. } if excess < 1e-6);
            if boundary {
                skipped += 1;
                continue;
            }
            // A split within the limits that gives tau proves the program feasible: where
            // Clarabel reports it infeasible, Clarabel's certificate is the wrong one.
            let certified = within(&a.x, &limits)
                && (s.q.transpose() * nalgebra::DVector::from_column_slice(&a.x) - tau).norm()
                    <= 1e-9 * (1.0 + tau.norm());
            if certified && kind(&b.outcome) == "infeasible" && kind(&a.outcome) == "optimal" {
                println!(
                    "{} sample {sample}: feasible (util {ua}), Clarabel says {:?}",
                    v.name, b.outcome
                );
                clarabel_missed += 1;
                continue;
            }
            if kind(&a.outcome) != kind(&b.outcome) {
                disagreements.push(format!(
                    "sample {sample}: {:?} against Clarabel's {:?} (util {ua} and {ub})",
                    a.outcome, b.outcome
                ));
                continue;
            }
            match a.outcome {
                Outcome::Infeasible { excess, .. } => {
                    infeasible += 1;
                    let Outcome::Infeasible { excess: e, .. } = b.outcome else {
                        unreachable!()
                    };
                    // Both exceed the limits by the least excess (to the LP's tolerance),
                    // except where Clarabel's widened program fails and it falls back to the
                    // minimum-norm split: never by more than Clarabel.
                    let mn_excess = x_mn
                        .iter()
                        .zip(v.torque_limits())
                        .map(|(x, l)| x.abs() - l.unwrap_or(f64::INFINITY))
                        .fold(f64::NEG_INFINITY, f64::max);
                    let fell_back = (e - mn_excess).abs() <= 1e-12 * (1.0 + e.abs());
                    assert!(
                        (excess - e).abs() <= 1e-6 * (1.0 + e.abs())
                            || (fell_back && excess < e),
                        "{} sample {sample}: excess {excess} against {e} (minimum-norm {mn_excess})",
                        v.name
                    );
                    if fell_back && excess < e - 1e-6 {
                        clarabel_fell_back += 1;
                    }
                }
                _ => {
                    optimal += 1;
                    if ua.is_finite() && ub.is_finite() {
                        worst = worst.max((ua - ub).abs());
                    }
                }
            }
        }
        println!(
            "{}: {optimal} optimal, {infeasible} infeasible ({clarabel_fell_back} where Clarabel \
             fell back to the minimum-norm split), {clarabel_missed} feasible that Clarabel called \
             infeasible, {skipped} skipped, worst util difference {worst:e}; iterations a sample {:.1} \
             (Clarabel {:.1}), {} of {} from the previous sample's tight set",
            v.name,
            iterations[0] as f64 / solved as f64,
            iterations[1] as f64 / solved as f64,
            ours.solves().1,
            ours.solves().0
        );
        assert!(
            disagreements.is_empty(),
            "{}: {} disagreements, first: {}",
            v.name,
            disagreements.len(),
            disagreements[0]
        );
        assert!(worst <= UTIL_TOL, "{}: {worst:e}", v.name);
        // Both kinds of sample occur (the test would pass vacuously otherwise).
        assert!(
            optimal > SAMPLES / 4 && infeasible > SAMPLES / 50,
            "{}",
            v.name
        );
    }
}

/// Along runs, where each sample's program starts from the last one's tight constraints
/// (`wmr_model::traction::solve_split_warm`): every bundled vehicle with traction data on
/// each manoeuvre it drives, sampled every 10 ms, with the accelerations scaled from 0.5 to 8
/// times the manoeuvre's along the run so that motors reach their limits and then no split
/// meets them. Each sample against Clarabel (the same statuses, the peak utilisations within
/// 1e-8 where optimal) and against a solve from nothing (within 1e-9).
#[test]
fn along_runs_the_warm_start_agrees_with_clarabel() {
    use wmr::manoeuvre::Manoeuvre;
    use wmr::sim::{simulate, Options};
    for v in vehicles() {
        let Ok(contact) = ContactModel::new(&v) else {
            continue;
        };
        let reference = Reference::new(&v);
        let n = v.n();
        let mut ours = Traction::new(&v.torque_limits());
        let mut theirs = ClarabelTraction::new(&v.torque_limits());
        let (mut compared, mut worst, mut worst_cold) = (0usize, 0.0f64, 0.0f64);
        let mut kinds = std::collections::BTreeMap::new();
        for name in ["accelerating_turn", "figure_eight", "lane_change", "crab"] {
            let m: Manoeuvre = common::manoeuvre(name);
            let opts = Options {
                dt: 0.01,
                stability_interval: 1e9,
                ..Options::default()
            };
            let Ok(run) = simulate(&reference, &v, &m, &opts, &mut |_, _| {}) else {
                continue;
            };
            let end = run.samples.last().map_or(1.0, |s| s.t).max(1e-9);
            for s in &run.samples {
                let psi: Vec<f64> = s.angles[n..2 * n].to_vec();
                let gain = 0.5 + 7.5 * s.t / end;
                let t_a = m.twist(s.t);
                let t_a_dot = m.twist_dot(s.t).map(|a| gain * a);
                let Ok(state) = reference.platform_state(&psi, &t_a) else {
                    continue;
                };
                let tau = state.inertia * Vector3::from(t_a_dot) - state.c_rates;
                let x_mn = minimum_norm(&state.q.transpose(), &tau).unwrap();
                let Some(units) = contact.units(&psi, &t_a, &t_a_dot) else {
                    continue;
                };
                let a = ours.split(&units, &state.q, x_mn.as_slice());
                let b = theirs.split(&units, &state.q, x_mn.as_slice());
                let cold =
                    Traction::new(&v.torque_limits()).split(&units, &state.q, x_mn.as_slice());
                if b.outcome == Outcome::NotSolved {
                    continue;
                }
                let boundary = [&a.outcome, &b.outcome]
                    .iter()
                    .any(|o| matches!(o, Outcome::Infeasible { excess, .. } if *excess < 1e-6));
                if boundary {
                    continue;
                }
                assert_eq!(
                    kind(&a.outcome),
                    kind(&b.outcome),
                    "{} {name} t = {}: {:?} against Clarabel's {:?}",
                    v.name,
                    s.t,
                    a.outcome,
                    b.outcome
                );
                *kinds.entry(kind(&a.outcome)).or_insert(0usize) += 1;
                compared += 1;
                if kind(&a.outcome) == "optimal" {
                    let util = |x: &[f64]| peak_utilisation(&contacts(&units, x));
                    let (ua, ub, uc) = (util(&a.x), util(&b.x), util(&cold.x));
                    if ua.is_finite() && ub.is_finite() {
                        worst = worst.max((ua - ub).abs());
                        worst_cold = worst_cold.max((ua - uc).abs());
                    }
                }
            }
        }
        let (solved, warm) = ours.solves();
        println!(
            "{}: {compared} samples compared ({kinds:?}), worst util difference {worst:e} \
             (Clarabel), {worst_cold:e} (from nothing); {warm} of {solved} programs from the \
             previous sample's tight set",
            v.name
        );
        assert!(worst <= UTIL_TOL, "{}: {worst:e}", v.name);
        // Both solves reach the tolerance 1e-10; the warm one to round-off.
        assert!(worst_cold <= 1e-9, "{}: {worst_cold:e}", v.name);
        // The runs reach both kinds of program, and most programs start warm (the test would
        // pass vacuously on the interior-point method alone otherwise).
        assert!(
            kinds.get("optimal").copied().unwrap_or(0) > compared / 4
                && kinds.get("infeasible").copied().unwrap_or(0) > 0,
            "{}: {kinds:?}",
            v.name
        );
        assert!(2 * warm > solved, "{}: {warm} of {solved}", v.name);
    }
}
