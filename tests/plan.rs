//! The time-optimal retiming of docs/model.md §20: optimality, feasibility checked with the
//! section 12 functions (not the planner's matrices), invariance under the original timing,
//! convergence in K, and refusals.

mod common;

use std::path::Path;

use nalgebra::{DMatrix, Vector3};
use wmr::backend::{load, Backend};
use wmr::loads::contact::{contacts, peak_utilisation, ContactModel};
use wmr::loads::traction::{Outcome, Traction};
use wmr::manoeuvre::Manoeuvre;
use wmr::plan::{plan, Plan, PlanError};
use wmr::sim::coordinates::Coordinates;
use wmr::sim::dynamics::InverseDynamics;
use wmr_derive::Vehicle;

/// The bundled manoeuvres the paper vehicle plans in these tests.
const MANOEUVRES: [&str; 3] = ["lane_change", "accelerating_turn", "slope_traverse"];

/// Feasibility at the optimum: the cone program's tolerances are 1e-10 (absolute and
/// relative); the recomputation takes the plan's own printed quantities through other
/// functions (inverse dynamics, the contact model), round-off ~1e-12 relative. 1e-7 of each
/// bound is the contract's figure.
const FEASIBLE: f64 = 1e-7;

fn plan_of(v: &Vehicle, m: &Manoeuvre, k: usize) -> Plan {
    let model = load(&v.name, Backend::Generated).unwrap();
    plan(model.as_ref(), v, m, k).unwrap_or_else(|e| panic!("{}: {e}", m.name))
}

/// The plan's worst constraint, recomputed at every grid point: the largest of util_i,
/// |x_j| / limit_j and |rate_j| / limit_j, and the largest relative mismatch between Q^T x
/// and the inverse dynamics' tau_P at the plan's twist and its rate.
fn recheck(v: &Vehicle, m: &Manoeuvre, p: &Plan, speedup: f64) -> (f64, f64, bool) {
    let model = load(&v.name, Backend::Generated).unwrap();
    let contact = ContactModel::new(v).unwrap();
    let limits = v.torque_limits();
    let mut inverse =
        InverseDynamics::in_coordinates(Coordinates::Platform, model.as_ref(), &v.damping());
    let mut traction = Traction::new(&limits);
    let (mut worst, mut mismatch, mut violated) = (0.0f64, 0.0f64, false);
    for pt in &p.points {
        let twist = pt.twist.map(|x| x * speedup);
        let twist_dot = pt.twist_dot.map(|x| x * speedup * speedup);
        let g_body = m.ground.g_body(pt.pose[2]);
        let tau = inverse
            .solve_on_slope(&twist, &twist_dot, &pt.psi, &g_body)
            .unwrap();
        let b = inverse.b_matrix();
        let units = contact
            .units_on_slope(&pt.psi, &twist, &twist_dot, &m.ground, pt.pose[2])
            .unwrap();
        if speedup == 1.0 {
            let x = DMatrix::from_column_slice(pt.torques.len(), 1, &pt.torques);
            let qtx = &b * &x;
            let scale = tau.tau.iter().fold(1.0f64, |a, t| a.max(t.abs()));
            for r in 0..3 {
                mismatch = mismatch.max((qtx[r] - tau.tau[r]).abs() / scale);
            }
            let c = contacts(&units, &pt.torques);
            worst = worst.max(peak_utilisation(&c));
            for (x, l) in pt.torques.iter().zip(&limits) {
                worst = worst.max(x.abs() / l.unwrap());
            }
        } else {
            // The internal forces free: the traction split is the best any split can do.
            let x_mn = wmr::loads::distribute::minimum_norm(&b, &Vector3::from(tau.tau)).unwrap();
            let q = b.transpose();
            let s = traction.split(&units, &q, x_mn.as_slice());
            let util = peak_utilisation(&contacts(&units, &s.x));
            worst = worst.max(util);
            violated |= util > 1.0 + 1e-6 || matches!(s.outcome, Outcome::Infeasible { .. });
        }
        for (j, l) in v.rate_limits().into_iter().enumerate() {
            if let Some(l) = l {
                let r = (pt.joint_rates[j] * speedup).abs() / l;
                worst = worst.max(r);
                violated |= r > 1.0 + 1e-6;
            }
        }
    }
    (worst, mismatch, violated)
}

#[test]
fn optimal_plans_meet_every_constraint_and_a_two_percent_faster_one_does_not() {
    let v = common::vehicle("paper");
    for name in MANOEUVRES {
        let m = common::manoeuvre(name);
        let p = plan_of(&v, &m, 400);
        println!(
            "{name}: T = {:.6} s (S = {} s), gap {:.1e}, bound at {:?} points, {} iterations, assembly {:.3} s, solve {:.3} s",
            p.time, p.duration, p.gap, p.bound_counts(), p.iterations, p.assembly_seconds, p.solve_seconds
        );
        assert!(p.gap < 1e-7, "{name}: duality gap {:e}", p.gap);
        assert!(p.time.is_finite() && p.time > 0.0);
        let (worst, mismatch, _) = recheck(&v, &m, &p, 1.0);
        println!("{name}: worst constraint {worst:.9}, Q^T x vs tau_P {mismatch:.1e}");
        assert!(worst <= 1.0 + FEASIBLE, "{name}: a constraint at {worst}");
        assert!(worst >= 1.0 - 1e-6, "{name}: nothing binds ({worst})");
        assert!(
            mismatch < 1e-9,
            "{name}: Q^T x differs from tau_P by {mismatch:e}"
        );
        let (worst, _, violated) = recheck(&v, &m, &p, 1.02);
        println!("{name}: 2 % faster, best split's worst constraint {worst:.6}");
        assert!(
            violated,
            "{name}: 2 % faster still meets every constraint ({worst})"
        );
    }
}

/// The same path at half the speed (twist(t) -> twist(t / 2) / 2 over twice the duration)
/// gives the same plan: the path by arc length does not know its timing. Both runs take the
/// path through the same integrator tolerances (1e-12), so T agrees to 1e-6 relative.
#[test]
fn the_plan_does_not_depend_on_the_original_speed() {
    let v = common::vehicle("paper");
    let m = common::manoeuvre("lane_change");
    let mut slow = m.clone();
    slow.duration = 2.0 * m.duration;
    let original = m.twist.polynomials().expect("a polynomial manoeuvre");
    slow.twist = wmr::manoeuvre::Twist::Polynomials(original.clone().map(|p| {
        let halved = p
            .coefficients
            .iter()
            .enumerate()
            .map(|(k, c)| 0.5 * c * 0.5f64.powi(k as i32))
            .collect();
        wmr::manoeuvre::Polynomial::new(halved)
    }));
    let (a, b) = (plan_of(&v, &m, 200), plan_of(&v, &slow, 200));
    println!(
        "T {} vs {} (length {} vs {})",
        a.time, b.time, a.length, b.length
    );
    assert!(
        (a.time - b.time).abs() < 1e-6 * a.time,
        "{} vs {}",
        a.time,
        b.time
    );
    assert!((a.length - b.length).abs() < 1e-9 * a.length);
}

/// T as K grows: the discretisation converges (report in the closing note).
#[test]
fn the_time_converges_as_the_grid_is_refined() {
    let v = common::vehicle("paper");
    let m = common::manoeuvre("lane_change");
    let times: Vec<f64> = [50, 100, 200, 400, 800]
        .iter()
        .map(|&k| plan_of(&v, &m, k).time)
        .collect();
    println!("T for K = 50, 100, 200, 400, 800: {times:?}");
    let steps: Vec<f64> = times.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    // Each doubling changes T by less than the one before until the changes reach the
    // solver's reproducibility (2e-7 relative, measured) plus what the finer grid's added
    // constraints add (measured 1.6e-6 from K = 400 to 800); the last by under 1e-5 of T.
    let floor = 5e-6 * times[4];
    for w in steps.windows(2) {
        assert!(w[1] < w[0].max(floor), "no convergence: {times:?}");
    }
    assert!(steps[3] < 1e-5 * times[4], "{times:?}");
}

fn manoeuvre(text: &str) -> Manoeuvre {
    Manoeuvre::from_toml(text, Path::new("test.toml"), "test").unwrap()
}

#[test]
fn bad_paths_and_vehicles_are_refused() {
    let v = common::vehicle("paper");
    let model = load("paper", Backend::Generated).unwrap();
    let at = |m: &Manoeuvre| plan(model.as_ref(), &v, m, 100).unwrap_err();
    // Standing still: a path of zero length.
    let still = manoeuvre("duration = 1.0\n[twist]\n[initial]\nsteering = [0.0, 0.0, 0.0, 0.0]\n");
    assert_eq!(at(&still), PlanError::EmptyPath);
    // A stop half way: v_x = (t - 1)^2.
    let stop = manoeuvre("duration = 2.0\n[twist]\nv_x = [1.0, -2.0, 1.0]\n");
    match at(&stop) {
        PlanError::Stop { t } => assert!((t - 1.0).abs() < 0.01, "{t}"),
        e => panic!("{e}"),
    }
    // From rest with components of different orders: the direction turns without bound.
    let turning = manoeuvre("duration = 2.0\n[twist]\nv_x = [0.0, 1.0]\nv_y = [0.0, 0.0, 1.0]\n");
    assert!(
        matches!(at(&turning), PlanError::NoLimit { end: "start" }),
        "{}",
        at(&turning)
    );
    assert_eq!(
        plan(model.as_ref(), &v, &common::manoeuvre("lane_change"), 1).unwrap_err(),
        PlanError::Intervals(1)
    );
    // Friction too low to stand on a 10 deg slope (tan 10 deg = 0.18).
    let mut slippery = v.clone();
    for u in &mut slippery.units {
        u.friction = Some(0.1);
    }
    let slope = common::manoeuvre("slope_traverse");
    let e = plan(model.as_ref(), &slippery, &slope, 100).unwrap_err();
    assert_eq!(e, PlanError::Infeasible, "{e}");
    // What the vehicle file must give.
    let mut unlimited = v.clone();
    unlimited.units[2].steer_torque_limit = None;
    let e = plan(model.as_ref(), &unlimited, &slope, 100)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unit[2].steer_torque_limit"), "{e}");
    let carrier = common::vehicle("carrier6");
    let carrier_model = load("carrier6", Backend::Generated).unwrap();
    let e = plan(
        carrier_model.as_ref(),
        &carrier,
        &common::manoeuvre("lane_change"),
        100,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("unit[0].drive_damping") && e.contains("not convex"),
        "{e}"
    );
}

/// Where the joint coordinates are singular (every wheel across, crab.toml) the planner,
/// in platform coordinates, plans as anywhere else.
#[test]
fn a_path_through_a_singular_choice_of_joints_is_planned() {
    let v = common::vehicle("paper");
    let p = plan_of(&v, &common::manoeuvre("crab"), 200);
    assert!(
        p.time.is_finite() && p.time > 0.0 && p.gap < 1e-7,
        "{} {}",
        p.time,
        p.gap
    );
}

/// The check that closes the loop (docs/model.md §20): the planned run, a sampled manoeuvre,
/// driven through the full model with the traction split, keeps every wheel and motor within
/// its limits up to the discretisation error, which shrinks as K grows. Between grid points
/// nothing is constrained and the plan's twist is a Hermite cubic, and the simulation's
/// samples (every 0.02 s) fall between them. Samples at which the traction split's own cone
/// solver does not converge (it then keeps the minimum-norm split, section 12) say nothing
/// about the plan: they are counted and left out.
#[test]
fn the_planned_run_keeps_its_limits_up_to_the_discretisation() {
    let v = common::vehicle("paper");
    let model = load("paper", Backend::Generated).unwrap();
    let m = common::manoeuvre("lane_change");
    let mut excess = vec![];
    for k in [100, 200, 400] {
        let p = plan(model.as_ref(), &v, &m, k).unwrap();
        let planned = p.manoeuvre(&m).unwrap();
        // The file round trip: what `wmr simulate --manoeuvre planned.toml` reads.
        let text = planned.to_toml();
        let read = Manoeuvre::from_toml(&text, Path::new("planned.toml"), "planned").unwrap();
        let opts = wmr::sim::Options {
            dt: 0.02,
            distribution: wmr::loads::distribute::Distribution::Traction,
            coordinates: wmr::sim::coordinates::CoordinateChoice::Platform,
            ..wmr::sim::Options::default()
        };
        let sim = wmr::sim::simulate(model.as_ref(), &v, &read, &opts, &mut |_, _| {}).unwrap();
        let contact = sim.contact.as_ref().unwrap();
        let unsolved: Vec<f64> = contact
            .findings
            .iter()
            .filter(|f| matches!(f.finding, wmr::loads::path::Finding::NotSolved))
            .map(|f| f.t)
            .collect();
        let limits = v.torque_limits();
        let (mut util, mut torque) = (0.0f64, 0.0f64);
        for (c, s) in contact.contacts.iter().zip(&sim.samples) {
            if unsolved.iter().any(|t| (t - s.t).abs() < 1e-9) {
                continue;
            }
            util = util.max(peak_utilisation(c));
            for (x, l) in s.split.iter().zip(&limits) {
                torque = torque.max(x.abs() / l.unwrap());
            }
        }
        println!(
            "K = {k}: T = {:.5} s, peak util {util:.5}, peak |x| / limit {torque:.5} ({} of {} samples unsolved by the traction split)",
            p.time,
            unsolved.len(),
            sim.samples.len()
        );
        assert!(unsolved.len() * 20 < sim.samples.len(), "{unsolved:?}");
        excess.push((util - 1.0).max(torque - 1.0));
    }
    println!("excess over the limits at K = 100, 200, 400: {excess:?}");
    assert!(excess[2] < 0.01, "{excess:?}");
    assert!(excess[2] < excess[0], "{excess:?}");
}

/// The comparison model (`--model point-mass`, docs/model.md §20): the common planner's point
/// mass with massless wheels finds a faster timing of every bundled path, and that timing,
/// driven through the full model, slips a wheel even with the best split of the internal
/// forces (the traction split): the price of the simplification.
#[test]
fn the_point_mass_plan_is_faster_and_slips_in_the_full_model() {
    let v = common::vehicle("paper");
    let model = load("paper", Backend::Generated).unwrap();
    for name in MANOEUVRES {
        let m = common::manoeuvre(name);
        let full = plan(model.as_ref(), &v, &m, 200).unwrap();
        let pm = wmr::plan::plan_with(model.as_ref(), &v, &m, 200, wmr::plan::PlanModel::PointMass)
            .unwrap();
        let util = pm
            .points
            .iter()
            .flat_map(|p| p.util.iter().copied())
            .fold(0.0, f64::max);
        let util_mn = pm
            .points
            .iter()
            .flat_map(|p| p.util_minimum_norm.iter().copied())
            .fold(0.0, f64::max);
        println!(
            "{name}: T full {:.4} s, point mass {:.4} s; in the full model peak util {util:.3} (traction), {util_mn:.3} (minimum-norm)",
            full.time, pm.time
        );
        assert!(pm.gap < 1e-7, "{name}: gap {}", pm.gap);
        assert!(pm.time < full.time, "{name}: {} vs {}", pm.time, full.time);
        assert!(util > 1.01 && util_mn > 1.01, "{name}: {util} {util_mn}");
    }
}
