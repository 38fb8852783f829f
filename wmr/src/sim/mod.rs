//! The simulator: manoeuvres, inverse kinematics (15-18) and dynamics (32), load
//! distribution (35-38), forward dynamics (33) open and closed loop, linearised
//! stability, and the CSV, JSON and plot outputs. Everything runs over
//! `&dyn wmr_model::Model`, so either backend drives it.

mod bounds;
pub mod contact;
pub mod contact_output;
pub mod coordinates;
mod damping;
pub mod distribute;
pub mod dynamics;
pub mod error;
pub mod ground;
pub mod integrate;
pub mod kinematics;
pub mod linear;
pub mod loads;
pub mod manoeuvre;
pub mod output;
pub mod polynomial;
pub mod run;
mod sample;
pub mod sampled;
pub mod stability;
pub mod state;
pub mod tracked;
pub mod traction;
pub mod traction_clarabel;
mod twist;

pub use error::{DistributionError, InitialSteeringError, SetupError, SimError, Stop};
pub use ground::Ground;
pub use manoeuvre::Manoeuvre;
pub use run::{simulate, Options, Simulation};

/// The per-joint viscous damping of a vehicle in canonical order (docs/model.md §5): drive, steer, unit by unit.
pub fn damping(vehicle: &wmr_derive::Vehicle) -> Vec<f64> {
    vehicle.damping()
}
