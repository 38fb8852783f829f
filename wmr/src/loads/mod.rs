//! Load analysis (docs/model.md §6, §12): the load distribution (35-38), the contact forces,
//! normal loads and friction utilisation of every wheel, the traction-aware split and the
//! loads along a simulated path.

pub mod contact;
pub mod distribute;
pub mod error;
pub mod path;
pub mod traction;
pub mod traction_clarabel;

pub use error::DistributionError;
