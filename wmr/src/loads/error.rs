//! The load analysis's errors, as values with fields; text only in their `Display`.

use std::fmt;

/// Why a load distribution (38) cannot be formed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DistributionError {
    /// An actuator weight is negative or not finite.
    BadWeight {
        /// The actuator, canonical joint order.
        actuator: usize,
        /// Its weight.
        weight: f64,
    },
    /// The weights and actuators do not match.
    WeightCount {
        /// Weights given.
        got: usize,
        /// Actuators of the vehicle (2n).
        expected: usize,
    },
    /// B W B^T is singular: the weighted actuators cannot produce every tau.
    Unreachable,
    /// B does not have the three rows of tau (docs/model.md §10).
    Rows {
        /// Rows of the B given.
        got: usize,
    },
}

impl fmt::Display for DistributionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DistributionError::BadWeight { actuator, weight } => write!(
                f,
                "the weight of actuator {actuator} must be finite and not negative, got {weight}"
            ),
            DistributionError::WeightCount { got, expected } => write!(
                f,
                "{got} actuator weights given, the vehicle has {expected} actuators"
            ),
            DistributionError::Unreachable => write!(
                f,
                "B W B^T is singular: the weighted actuators cannot produce every tau"
            ),
            DistributionError::Rows { got } => {
                write!(f, "B must have the 3 rows of tau, got {got}")
            }
        }
    }
}

impl std::error::Error for DistributionError {}
