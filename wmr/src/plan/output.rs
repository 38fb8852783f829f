//! A plan's files (docs/model.md §20): `plan.csv`, one row per grid point, and `summary.json`.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Binding, Plan};
use crate::sim::contact_output::motor_name;
use crate::sim::Ground;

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
    /// Grid points bound by each family of constraints.
    pub bound_points: BoundPoints,
}

/// The summary of a plan of `manoeuvre` for `vehicle` on `ground`.
pub fn summary(plan: &Plan, vehicle: &str, manoeuvre: &str, ground: &Ground) -> PlanSummary {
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
    }
}
