//! The simulator's errors, as values with fields; text only in their `Display`.

use std::fmt;

use wmr_model::{ModelError, Singular};

use crate::loads::DistributionError;
use crate::manoeuvre::InitialSteeringError;
use crate::sim::integrate::Halt;

/// Why a state of the simulation cannot be evaluated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The model refused the state (J_b singular or ill-conditioned, or bad input).
    Model(ModelError),
    /// A 3x3 solve of (15, 16) has a pivot too small for its scale.
    Singular(Singular),
    /// A matrix that must be symmetric positive definite is not, e.g. I (28).
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
    },
    /// The load distribution (38) cannot be formed.
    Distribution(DistributionError),
    /// The linearised dynamics at time t have no computable eigenvalues (not finite, or the
    /// bounded Schur iteration did not converge).
    Linearisation {
        /// Time, s.
        t: f64,
    },
}

impl From<ModelError> for SimError {
    fn from(e: ModelError) -> Self {
        SimError::Model(e)
    }
}

impl From<Singular> for SimError {
    fn from(e: Singular) -> Self {
        SimError::Singular(e)
    }
}

impl From<DistributionError> for SimError {
    fn from(e: DistributionError) -> Self {
        SimError::Distribution(e)
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Model(e) => e.fmt(f),
            SimError::Singular(s) => s.fmt(f),
            SimError::NotPositiveDefinite { what } => write!(f, "{what} is not positive definite"),
            SimError::Distribution(e) => e.fmt(f),
            SimError::Linearisation { t } => write!(
                f,
                "the linearisation at t = {t:.6} s has no computable eigenvalues (its Jacobian \
                 is not finite or the bounded Schur iteration did not converge)"
            ),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Model(e) => Some(e),
            SimError::Distribution(e) => Some(e),
            _ => None,
        }
    }
}

/// Why a simulation could not start.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SetupError {
    /// An option is out of its range.
    Option {
        /// The option, e.g. `dt`.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The model and the vehicle description differ in their number of units.
    UnitMismatch {
        /// The model's name.
        model: String,
        /// Its units.
        model_units: usize,
        /// The vehicle's name.
        vehicle: String,
        /// Its units.
        vehicle_units: usize,
    },
    /// The manoeuvre's initial steering does not fit the vehicle.
    Steering(InitialSteeringError),
    /// The run would hold more samples or steps than the simulator allows.
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// How many the options ask for.
        count: f64,
        /// The limit.
        limit: f64,
    },
    /// `dt` leaves fewer than two samples in the manoeuvre's duration.
    TooFewSamples {
        /// The sample interval, s.
        dt: f64,
        /// The manoeuvre's duration, s.
        duration: f64,
    },
    /// The closed loop's gains make the run stiffer than the integrator's step budget.
    StiffGains {
        /// Kp, 1/s^2.
        kp: f64,
        /// Kd, 1/s.
        kd: f64,
        /// The fastest mode of the error dynamics, 1/s.
        rate: f64,
        /// The steps the gains alone need.
        steps: f64,
        /// The steps allowed.
        limit: usize,
        /// The fixed step, for RK4 (unstable on the mode beyond |h lambda| = 2.7).
        rk4_step: Option<f64>,
    },
    /// A castor trail so short against the manoeuvre's wheel speeds that the steering's
    /// relaxation needs more steps than the integrator allows.
    StiffTrail {
        /// The unit with the shortest trail, 1-based.
        unit: usize,
        /// Its |trail|, m.
        trail: f64,
        /// The fastest relaxation, wheel speed / trail, 1/s.
        rate: f64,
        /// The steps Dormand-Prince needs for it over the manoeuvre.
        steps: f64,
        /// The steps allowed.
        limit: usize,
        /// The fixed step, for RK4.
        rk4_step: Option<f64>,
    },
    /// Joint coordinates were asked for a vehicle whose file names no independent set.
    NoIndependentSet {
        /// The vehicle's name.
        vehicle: String,
    },
    /// Traction analysis was asked for on a vehicle that cannot have it (docs/model.md §12).
    Contact(crate::loads::contact::ContactSetupError),
}

impl From<crate::loads::contact::ContactSetupError> for SetupError {
    fn from(e: crate::loads::contact::ContactSetupError) -> Self {
        SetupError::Contact(e)
    }
}

impl From<InitialSteeringError> for SetupError {
    fn from(e: InitialSteeringError) -> Self {
        SetupError::Steering(e)
    }
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::Option {
                name,
                value,
                requirement,
            } => write!(f, "option `{name}` must be {requirement}, got {value:e}"),
            SetupError::UnitMismatch {
                model,
                model_units,
                vehicle,
                vehicle_units,
            } => write!(
                f,
                "model `{model}` has {model_units} wheel units, vehicle `{vehicle}` has {vehicle_units}"
            ),
            SetupError::Steering(e) => e.fmt(f),
            SetupError::TooLarge { what, count, limit } => write!(
                f,
                "the run needs {count:.3e} {what}, more than the {limit:.0e} allowed: \
                 shorten the manoeuvre or raise dt / step"
            ),
            SetupError::TooFewSamples { dt, duration } => write!(
                f,
                "dt = {dt} s leaves fewer than two samples in the manoeuvre's {duration} s: \
                 use a dt of at most {duration} s"
            ),
            SetupError::StiffGains {
                kp,
                kd,
                rate,
                steps,
                limit,
                rk4_step,
            } => match rk4_step {
                Some(h) => write!(
                    f,
                    "the gains kp = {kp:e}, kd = {kd:e} give the closed loop a mode of {rate:.3e} 1/s, \
                     on which RK4 with step {h:e} s is unstable (it needs h < {:.3e} s): \
                     lower the gains or the step",
                    crate::sim::integrate::RK4_STABLE / rate
                ),
                None => write!(
                    f,
                    "the gains kp = {kp:e}, kd = {kd:e} give the closed loop a mode of {rate:.3e} 1/s: \
                     stable steps are below {:.3e} s, {steps:.3e} of them over the manoeuvre, more \
                     than the {limit} allowed: lower the gains",
                    crate::sim::integrate::DOPRI5_STABLE / rate
                ),
            },
            SetupError::StiffTrail {
                unit,
                trail,
                rate,
                steps,
                limit,
                rk4_step,
            } => match rk4_step {
                Some(h) => write!(
                    f,
                    "unit {unit}'s castor trail of {trail:e} m makes its steering relax at up to \
                     {rate:.3e} 1/s (wheel speed / trail) on this manoeuvre, on which RK4 with step \
                     {h:e} s is unstable (it needs h < {:.3e} s): use a shorter step or a longer trail",
                    crate::sim::integrate::RK4_STABLE / rate
                ),
                None => write!(
                    f,
                    "unit {unit}'s castor trail of {trail:e} m makes its steering relax at up to \
                     {rate:.3e} 1/s (wheel speed / trail) on this manoeuvre: about {steps:.2e} steps, \
                     well over the {limit} allowed; use a longer trail or a slower or shorter manoeuvre"
                ),
            },
            SetupError::NoIndependentSet { vehicle } => write!(
                f,
                "vehicle `{vehicle}` names no independent set: joint coordinates do not exist; \
                 use --coordinates platform or auto"
            ),
            SetupError::Contact(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SetupError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SetupError::Steering(e) => Some(e),
            SetupError::Contact(e) => Some(e),
            _ => None,
        }
    }
}

/// Why a run (inverse kinematics, a forward run or the linearisations) ended before its end.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// A state could not be evaluated at time t.
    Failed {
        /// Time, s.
        t: f64,
        /// What failed.
        error: SimError,
    },
    /// The adaptive integrator gave up: too many steps or a collapsed step.
    StepFailure {
        /// Time reached, s.
        t: f64,
        /// The step last tried, s.
        h: f64,
        /// True for the step limit, false for a step below the minimum.
        too_many_steps: bool,
        /// The steps the run would take at its pace so far, when it stopped early for it.
        projected: Option<f64>,
        /// What dominates the step size there.
        cause: StepCause,
    },
    /// The open-loop replay left the path by more than the divergence limit.
    Diverged {
        /// Time, s.
        t: f64,
        /// max |forward - inverse| there, rad.
        difference: f64,
        /// The limit, rad.
        limit: f64,
    },
}

impl Stop {
    /// The time at which the run stopped, s.
    pub fn time(&self) -> f64 {
        match self {
            Stop::Failed { t, .. } | Stop::StepFailure { t, .. } | Stop::Diverged { t, .. } => *t,
        }
    }

    /// An integrator halt, with `diagnose(t, h, y)` naming what dominates a step failure.
    pub fn from_halt(
        halt: Halt<SimError>,
        diagnose: impl Fn(f64, f64, &[f64]) -> StepCause,
    ) -> Self {
        match halt {
            Halt::System { t, error } => Stop::Failed { t, error },
            Halt::TooManySteps { t, h, y, projected } => Stop::StepFailure {
                t,
                h,
                too_many_steps: true,
                projected,
                cause: diagnose(t, h, &y),
            },
            Halt::StepTooSmall { t, h, y } => Stop::StepFailure {
                t,
                h,
                too_many_steps: false,
                projected: None,
                cause: diagnose(t, h, &y),
            },
            Halt::Observer(_) => unreachable!("observer stops are turned into Diverged"),
        }
    }
}

/// What limits the step size where an adaptive run gave up, judged in this order.
#[derive(Debug, Clone, PartialEq)]
pub enum StepCause {
    /// J_b is singular or ill-conditioned there (cond_2 above 1e6, or not computable).
    Conditioning {
        /// cond_2(J_b), infinite where singular.
        cond_jb: f64,
    },
    /// The closed loop's gains: the step is within a factor of a few of the stability
    /// bound of the error dynamics' fastest mode.
    Gains {
        /// Kp, 1/s^2.
        kp: f64,
        /// Kd, 1/s.
        kd: f64,
        /// The fastest mode, 1/s.
        rate: f64,
        /// cond_2(J_b) there.
        cond_jb: f64,
    },
    /// The castor trail: a wheel's steering relaxes at about its speed over the trail,
    /// and the step is within a factor of a few of that mode's stability bound.
    Trail {
        /// The smallest |trail| of the vehicle, m.
        trail: f64,
        /// The mode, 1/s.
        rate: f64,
        /// cond_2(J_b) there.
        cond_jb: f64,
    },
    /// Tolerances near round-off.
    Tolerances {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// cond_2(J_b) there.
        cond_jb: f64,
    },
    /// The motion itself is fast there, on a well-conditioned J_b.
    Motion {
        /// |w|, rad/s, of the manoeuvre there.
        w: f64,
        /// |v_C|, m/s, of the manoeuvre there.
        speed: f64,
        /// cond_2(J_b) there.
        cond_jb: f64,
    },
}

/// cond_2(J_b) above which a step failure is blamed on the conditioning.
pub const STEP_COND_LIMIT: f64 = 1e6;

impl fmt::Display for StepCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let well = |c: &f64| {
            if *c <= 1e3 {
                format!("; cond_2(J_b) = {c:.3e} there, well-conditioned")
            } else if c.is_finite() {
                format!("; cond_2(J_b) = {c:.3e} there")
            } else {
                String::new()
            }
        };
        match self {
            StepCause::Conditioning { cond_jb } if cond_jb.is_finite() => write!(
                f,
                "cond_2(J_b) = {cond_jb:.3e} there: the independent joints are close to a \
                 singular choice (use --coordinates platform)"
            ),
            StepCause::Conditioning { .. } => write!(
                f,
                "J_b is singular there: the independent joints are a singular choice \
                 (use --coordinates platform)"
            ),
            StepCause::Gains {
                kp,
                kd,
                rate,
                cond_jb,
            } => write!(
                f,
                "the gains kp = {kp:e}, kd = {kd:e} dominate: the closed loop's mode of \
                 {rate:.3e} 1/s bounds the step; lower them{}",
                well(cond_jb)
            ),
            StepCause::Trail {
                trail,
                rate,
                cond_jb,
            } => write!(
                f,
                "the castor trail of {trail:.3e} m dominates: the steering relaxes at about \
                 wheel speed / trail = {rate:.3e} 1/s, which bounds the step{}",
                well(cond_jb)
            ),
            StepCause::Tolerances {
                rtol,
                atol,
                cond_jb,
            } => write!(
                f,
                "the tolerances rtol = {rtol:e}, atol = {atol:e} are near round-off and \
                 dominate; loosen them{}",
                well(cond_jb)
            ),
            StepCause::Motion { w, speed, cond_jb } => write!(
                f,
                "the motion is fast there (|w| = {w:.3e} rad/s, |v_C| = {speed:.3e} m/s){}",
                well(cond_jb)
            ),
        }
    }
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stop::Failed { t, error } => write!(f, "at t = {t:.6} s: {error}"),
            Stop::StepFailure {
                t,
                h,
                too_many_steps,
                projected,
                cause,
            } => {
                if let Some(n) = projected {
                    write!(
                        f,
                        "at t = {t:.6} s: the run would take about {n:.2e} steps (step size \
                         {h:.3e} s), well over the limit"
                    )?;
                } else if *too_many_steps {
                    write!(f, "at t = {t:.6} s: too many steps (step size {h:.3e} s)")?;
                } else {
                    write!(f, "at t = {t:.6} s: the step size collapsed to {h:.3e} s")?;
                }
                write!(f, ": {cause}")
            }
            Stop::Diverged {
                t,
                difference,
                limit,
            } => write!(
                f,
                "at t = {t:.6} s: |forward - inverse| = {difference:.3e} rad exceeds the divergence limit {limit:.3e} rad"
            ),
        }
    }
}
