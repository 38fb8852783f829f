//! The simulator: inverse kinematics (15-18) and dynamics (32), forward dynamics (33) open
//! and closed loop, their integrators and linearised stability, and one run of a manoeuvre
//! through all of them. Everything runs over `&dyn wmr_model::Model`, so either backend
//! drives it; the manoeuvre files are `crate::manoeuvre`'s, the load analysis
//! `crate::loads`' and the files a run writes `crate::output`'s.

pub mod coordinates;
mod damping;
pub mod dynamics;
pub mod error;
pub mod integrate;
pub mod kinematics;
pub mod linear;
pub mod run;
pub(crate) mod sample;
pub mod stability;
pub mod state;
pub mod tracked;
mod twist;

pub use error::{SetupError, SimError, Stop};
pub use run::{simulate, Options, Simulation};

/// The per-joint viscous damping of a vehicle in canonical order (docs/model.md §5): drive, steer, unit by unit.
pub fn damping(vehicle: &wmr_derive::Vehicle) -> Vec<f64> {
    vehicle.damping()
}
