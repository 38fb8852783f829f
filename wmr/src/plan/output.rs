//! A plan's files (docs/model.md §20): `plan.csv`, one row per grid point, and `summary.json`.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Binding, Plan};
use crate::manoeuvre::Ground;
use crate::output::contact::motor_name;

/// `plan.csv`'s header for a vehicle of n units.
pub fn csv_header(n: usize) -> Vec<String> {
    let mut h: Vec<String> = ["s", "t", "sdot", "sddot", "X", "Y", "beta"]
        .map(String::from)
        .to_vec();
    h.extend((1..=n).map(|i| format!("psi_{i}")));
    h.extend(["w", "v_x", "v_y", "w_dot", "v_x_dot", "v_y_dot"].map(String::from));
    for i in 1..=n {
        h.push(format!("theta_dot_{i}"));
        h.push(format!("psi_dot_{i}"));
    }
    h.extend((0..2 * n).map(motor_name));
    h.extend((1..=n).map(|i| format!("normal_{i}")));
    h.extend((1..=n).map(|i| format!("util_{i}")));
    h.push("binding".into());
    h
}

/// `plan.csv`: every grid point; `binding` lists the constraints binding there, separated by
/// `;` (`friction_i`, `motor_tau_drive_i`, `rate_tau_steer_i`, ...).
pub fn csv(plan: &Plan, n: usize) -> String {
    let mut out = csv_header(n).join(",");
    out.push('\n');
    for p in &plan.points {
        let mut cells: Vec<f64> = vec![p.s, p.t, p.sdot, p.sddot];
        cells.extend(p.pose);
        cells.extend(&p.psi);
        cells.extend(p.twist);
        cells.extend(p.twist_dot);
        cells.extend(&p.joint_rates);
        cells.extend(&p.torques);
        cells.extend(&p.normals);
        cells.extend(&p.util);
        let text: Vec<String> = cells.iter().map(|x| format!("{x:e}")).collect();
        let binding: Vec<String> = p.binding.iter().map(Binding::to_string).collect();
        let _ = writeln!(out, "{},{}", text.join(","), binding.join(";"));
    }
    out
}

/// Grid points at which each family of constraints binds.
#[derive(Debug, Clone, Serialize)]
pub struct BoundPoints {
    /// Some wheel's friction cone.
    pub friction: usize,
    /// Some motor's torque limit.
    pub motor: usize,
    /// Some joint's rate limit.
    pub rate: usize,
}

/// `summary.json` of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct PlanSummary {
    /// The vehicle.
    pub vehicle: String,
    /// The manoeuvre whose path was planned.
    pub manoeuvre: String,
    /// The ground's slope and downhill direction, degrees.
    pub slope_deg: f64,
    /// The direction the ground descends towards, degrees from X.
    pub downhill_deg: f64,
    /// The optimal traversal time T, s.
    pub time_s: f64,
    /// The original manoeuvre's duration S, s.
    pub original_duration_s: f64,
    /// The path length L in the metric of docs/model.md §20.
    pub length: f64,
    /// rho of the metric, m.
    pub rho_m: f64,
    /// Grid intervals K.
    pub intervals: usize,
    /// `|p - d| / |p|` of the cone program.
    pub duality_gap: f64,
    /// The solver's status.
    pub solver_status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of the path and the assembly, s.
    pub assembly_time_s: f64,
    /// Wall time of the solve, s.
    pub solve_time_s: f64,
    /// Grid points bound by each family of constraints (0 for a point-mass plan).
    pub bound_points: BoundPoints,
    /// `full` or `point-mass` (docs/model.md §20).
    pub model: &'static str,
    /// A point-mass plan in the full model: what its simplification costs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub in_full_model: Option<InFullModel>,
}

/// A point-mass plan's motion in the full model (docs/model.md §20): per wheel the peak
/// utilisation with the traction and with the minimum-norm split, per motor the peak torque of
/// the traction split over its limit.
#[derive(Debug, Clone, Serialize)]
pub struct InFullModel {
    /// Peak util_i, traction split.
    pub peak_util_traction: Vec<f64>,
    /// Peak util_i, minimum-norm split.
    pub peak_util_minimum_norm: Vec<f64>,
    /// Peak |x_j| / limit_j of the traction split, canonical order.
    pub peak_torque_over_limit: Vec<f64>,
}

/// The full-model figures of a point-mass plan; `None` for a full plan.
pub fn in_full_model(plan: &Plan, limits: &[Option<f64>]) -> Option<InFullModel> {
    if plan.model != super::PlanModel::PointMass {
        return None;
    }
    let n = plan.points.first().map_or(0, |p| p.util.len());
    let peak = |f: &dyn Fn(&super::PlanPoint) -> f64| plan.points.iter().map(f).fold(0.0, f64::max);
    Some(InFullModel {
        peak_util_traction: (0..n).map(|i| peak(&|p| p.util[i])).collect(),
        peak_util_minimum_norm: (0..n).map(|i| peak(&|p| p.util_minimum_norm[i])).collect(),
        peak_torque_over_limit: limits
            .iter()
            .enumerate()
            .map(|(j, l)| peak(&|p| p.torques[j].abs() / l.unwrap_or(f64::INFINITY)))
            .collect(),
    })
}

/// The summary of a plan of `manoeuvre` for `vehicle` (with its torque limits) on `ground`.
pub fn summary(
    plan: &Plan,
    (vehicle, limits): (&str, &[Option<f64>]),
    manoeuvre: &str,
    ground: &Ground,
) -> PlanSummary {
    let [friction, motor, rate] = plan.bound_counts();
    PlanSummary {
        vehicle: vehicle.to_string(),
        manoeuvre: manoeuvre.to_string(),
        slope_deg: ground.slope_degrees(),
        downhill_deg: ground.downhill_degrees(),
        time_s: plan.time,
        original_duration_s: plan.duration,
        length: plan.length,
        rho_m: plan.rho,
        intervals: plan.intervals,
        duality_gap: plan.gap,
        solver_status: plan.status.clone(),
        iterations: plan.iterations,
        assembly_time_s: plan.assembly_seconds,
        solve_time_s: plan.solve_seconds,
        bound_points: BoundPoints {
            friction,
            motor,
            rate,
        },
        model: match plan.model {
            super::PlanModel::Full => "full",
            super::PlanModel::PointMass => "point-mass",
        },
        in_full_model: in_full_model(plan, limits),
    }
}
