//! Why a plan cannot be made (docs/model.md §20).

use std::fmt;

/// Below this fraction of its peak rho-norm, a twist strictly inside the duration is a stop.
pub const STOP_FRACTION: f64 = 1e-6;

/// Why a plan cannot be made.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// The vehicle file lacks what the planner needs.
    Vehicle {
        /// The vehicle.
        vehicle: String,
        /// What is missing or wrong, with the key.
        what: String,
    },
    /// Fewer than 2 intervals.
    Intervals(usize),
    /// The manoeuvre's path has zero length.
    EmptyPath,
    /// The twist vanishes strictly inside the duration.
    Stop {
        /// Where, s.
        t: f64,
    },
    /// t_hat' has no finite limit at an end.
    NoLimit {
        /// `start` or `end`.
        end: &'static str,
    },
    /// The original path could not be followed or evaluated.
    Path(String),
    /// The model failed at a grid point.
    Model(String),
    /// No timing meets the constraints (the solver's certificate).
    Infeasible,
    /// The solver stopped without a solution.
    Solver(String),
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::Vehicle { vehicle, what } => {
                write!(f, "vehicle `{vehicle}` cannot be planned for: {what}")
            }
            PlanError::Intervals(k) => write!(f, "--samples must be at least 2, got {k}"),
            PlanError::EmptyPath => write!(f, "the manoeuvre's path has zero length: nothing to plan"),
            PlanError::Stop { t } => write!(
                f,
                "the manoeuvre stops at t = {t:.6} s (its twist falls below {} of its peak strictly inside its duration): plan each part alone",
                STOP_FRACTION
            ),
            PlanError::NoLimit { end } => write!(
                f,
                "at the {end} of the path the twist's direction turns without bound as the speed vanishes (t_hat' has no finite limit, docs/model.md §20): give every twist component the same lowest order there"
            ),
            PlanError::Path(m) | PlanError::Model(m) => f.write_str(m),
            PlanError::Infeasible => write!(
                f,
                "no timing of this path meets the friction, motor and rate limits (the cone program is infeasible): even standing still needs more than they allow"
            ),
            PlanError::Solver(m) => write!(f, "the cone program was not solved: {m}"),
        }
    }
}

impl std::error::Error for PlanError {}
