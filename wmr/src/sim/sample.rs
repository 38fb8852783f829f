//! One sample of the inverse-kinematics path, with its inverse dynamics and split.

use crate::sim::dynamics::PathPoint;

/// One sample of the inverse-kinematics path (15-18), its inverse dynamics (32) and split (38).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// X, Y (m), beta (rad).
    pub pose: [f64; 3],
    /// theta_1..theta_n, psi_1..psi_n, rad.
    pub angles: Vec<f64>,
    /// theta_dot_1..theta_dot_n, psi_dot_1..psi_dot_n, rad/s.
    pub rates: Vec<f64>,
    /// w, rad/s.
    pub w: f64,
    /// theta_dot_a, theta_ddot_a and tau.
    pub point: PathPoint,
    /// The split of tau over the motors (38), canonical order (drive_1, steer_1, drive_2, ...), N m.
    pub split: Vec<f64>,
}
