//! Which generalized speeds the simulator uses (docs/model.md §10): the independent joint
//! rates theta_dot_a (the paper's, docs/model.md §3-§5) or the platform twist t_a.

use serde::Serialize;

/// The generalized speeds of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Coordinates {
    /// theta_dot_a, the independent joint rates the vehicle file names (docs/model.md §3).
    Joints,
    /// t_a = [w, v_Cx, v_Cy], the platform twist in B components (docs/model.md §10).
    Platform,
}

/// How a simulation chooses its coordinates (docs/model.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateChoice {
    /// Always the joint coordinates.
    Joints,
    /// Always the platform coordinates.
    Platform,
    /// The joint coordinates where J_b stays well conditioned along the whole
    /// inverse-kinematics path on level ground, platform coordinates otherwise (and on a
    /// slope, where only the platform loop corrects the heading, docs/model.md §19).
    Auto,
}

/// The largest cond_2(J_b) along the path for which `auto` keeps the joint coordinates.
pub const AUTO_COND_LIMIT: f64 = 1e6;

impl Coordinates {
    /// Names of the three generalized forces in the CSV (docs/model.md §10).
    pub fn force_names(self) -> [&'static str; 3] {
        match self {
            Coordinates::Joints => ["tau_1", "tau_2", "tau_3"],
            Coordinates::Platform => ["tau_w", "tau_vx", "tau_vy"],
        }
    }

    /// Names of the three generalized accelerations in the CSV.
    pub fn acceleration_names(self) -> [&'static str; 3] {
        match self {
            Coordinates::Joints => ["theta_ddot_a1", "theta_ddot_a2", "theta_ddot_a3"],
            Coordinates::Platform => ["w_dot", "v_x_dot", "v_y_dot"],
        }
    }
}
