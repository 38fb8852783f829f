//! The manoeuvre's errors beyond its file's: the initial steering angles it asks for.

use std::fmt;

/// Why the initial steering angles of a manoeuvre cannot be found (docs/model.md §8).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum InitialSteeringError {
    /// Given angles whose number differs from the vehicle's units.
    Count {
        /// The manoeuvre.
        manoeuvre: String,
        /// Angles given.
        got: usize,
        /// Units of the vehicle.
        units: usize,
    },
    /// Steady steering asked for a twist that is zero.
    ZeroTwist {
        /// The manoeuvre, empty when unnamed.
        manoeuvre: String,
    },
    /// The turning centre lies within a unit's castor trail.
    CentreInsideTrail {
        /// The manoeuvre, empty when unnamed.
        manoeuvre: String,
        /// The turning centre in B, m.
        centre: [f64; 2],
        /// The unit, 1-based.
        unit: usize,
    },
}

impl InitialSteeringError {
    /// The same error, naming a manoeuvre.
    pub fn in_manoeuvre(self, name: &str) -> Self {
        let name = name.to_string();
        match self {
            InitialSteeringError::Count { got, units, .. } => InitialSteeringError::Count {
                manoeuvre: name,
                got,
                units,
            },
            InitialSteeringError::ZeroTwist { .. } => {
                InitialSteeringError::ZeroTwist { manoeuvre: name }
            }
            InitialSteeringError::CentreInsideTrail { centre, unit, .. } => {
                InitialSteeringError::CentreInsideTrail {
                    manoeuvre: name,
                    centre,
                    unit,
                }
            }
        }
    }
}

impl fmt::Display for InitialSteeringError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let prefix = |f: &mut fmt::Formatter<'_>, m: &str| {
            if m.is_empty() {
                Ok(())
            } else {
                write!(f, "manoeuvre `{m}`: ")
            }
        };
        match self {
            InitialSteeringError::Count {
                manoeuvre,
                got,
                units,
            } => {
                prefix(f, manoeuvre)?;
                write!(
                    f,
                    "{got} initial steering angles given; the vehicle has {units} wheel units"
                )
            }
            InitialSteeringError::ZeroTwist { manoeuvre } => {
                prefix(f, manoeuvre)?;
                write!(f, "steady initial steering needs a twist that is not zero")
            }
            InitialSteeringError::CentreInsideTrail {
                manoeuvre,
                centre,
                unit,
            } => {
                prefix(f, manoeuvre)?;
                write!(
                    f,
                    "the turning centre ({:.4}, {:.4}) m lies within the castor trail of unit {unit}: no steady steering angle",
                    centre[0], centre[1]
                )
            }
        }
    }
}

impl std::error::Error for InitialSteeringError {}
