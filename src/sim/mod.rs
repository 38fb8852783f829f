//! The simulator: manoeuvres, inverse kinematics (15-18) and dynamics (32), load
//! distribution (35-38), forward dynamics (33) open and closed loop, linearised
//! stability, and the CSV, JSON and plot outputs. Everything runs over
//! `&dyn wmr_model::Model`, so either backend drives it.

pub mod distribute;
pub mod dynamics;
pub mod integrate;
pub mod kinematics;
pub mod manoeuvre;
pub mod output;
pub mod plot;
pub mod run;
pub mod stability;

use std::fmt;

use wmr_model::ModelError;

pub use manoeuvre::Manoeuvre;
pub use run::{simulate, Options, Simulation};

/// Why a state of the simulation cannot be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The model refused the state (J_b singular or ill-conditioned, or bad input).
    Model(ModelError),
    /// A 3x3 solve of (15, 16) failed; `ratio` = |det| / product of row norms.
    Singular {
        /// What was being solved.
        what: &'static str,
        /// |det| over Hadamard's bound: about 1 / condition.
        ratio: f64,
    },
    /// I (28) is not positive definite.
    NotPositiveDefinite,
    /// The load distribution (38) cannot be formed.
    Distribution(String),
}

impl From<ModelError> for SimError {
    fn from(e: ModelError) -> Self {
        SimError::Model(e)
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Model(e) => e.fmt(f),
            SimError::Singular { what, ratio } => write!(
                f,
                "{what} is singular or ill-conditioned: |det| / Hadamard bound = {ratio:.3e}"
            ),
            SimError::NotPositiveDefinite => write!(f, "I (28) is not positive definite"),
            SimError::Distribution(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SimError {}

/// The per-joint viscous damping of a vehicle in canonical order (section 5): drive, steer, unit by unit.
pub fn damping(vehicle: &wmr_derive::Vehicle) -> Vec<f64> {
    vehicle
        .units
        .iter()
        .flat_map(|u| [u.drive_damping, u.steer_damping])
        .collect()
}
