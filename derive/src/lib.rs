//! The symbolic side of wmr: vehicle files, a hash-consed expression graph,
//! and the mechanics of MODEL sections 4 and 5 built on it.

// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod expr;
pub mod mechanics;
pub mod vehicle;

pub use vehicle::{Vehicle, VehicleError};
