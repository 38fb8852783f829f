//! One simulation of a manoeuvre: inverse kinematics (15-18), inverse dynamics (32),
//! load distribution (38), then forward dynamics (33) closed and open loop, and the
//! linearised growth rate along the path.

use std::time::Instant;

use nalgebra::Vector3;
use wmr_derive::Vehicle;
use wmr_model::Model;

use crate::loads::distribute::Distribution;
use crate::manoeuvre::{Manoeuvre, Twist};
use crate::sim::coordinates::{CoordinateChoice, Coordinates, AUTO_COND_LIMIT};
use crate::sim::dynamics::{Drive, ForwardDynamics, InverseDynamics};
use crate::sim::error::{SetupError, SimError, StepCause, Stop, STEP_COND_LIMIT};
use crate::sim::integrate::{
    dopri5, integrate, Flow, Halt, Integrator, Stats, Tolerances, RK4_STABLE,
};
use crate::sim::kinematics::InverseKinematics;
use crate::sim::stability::{linearise, linearise_motors, Linearisation};
use crate::sim::state::StateLayout;

pub use crate::sim::integrate::DOPRI5_STABLE;
pub use crate::sim::sample::Sample;

/// Which open loops a simulation runs (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenLoops {
    /// The generalized forces tau_ID(t) held (the paper's Figure 5).
    Generalized,
    /// The 2n motor torques x(t) of the split held.
    Motors,
    /// Both.
    Both,
}

impl OpenLoops {
    /// Whether the generalized forces' open loop runs.
    pub fn generalized(self) -> bool {
        matches!(self, OpenLoops::Generalized | OpenLoops::Both)
    }

    /// Whether the motors' open loop runs.
    pub fn motors(self) -> bool {
        matches!(self, OpenLoops::Motors | OpenLoops::Both)
    }
}

/// Settings of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Sample interval, s: samples at t = k dt.
    pub dt: f64,
    /// Relative tolerance of the forward dynamics (Dormand-Prince).
    pub rtol: f64,
    /// Absolute tolerance of the forward dynamics (Dormand-Prince).
    pub atol: f64,
    /// Relative tolerance of the inverse kinematics.
    pub ik_rtol: f64,
    /// Absolute tolerance of the inverse kinematics.
    pub ik_atol: f64,
    /// Kp of the computed-torque loop, s^-2 (docs/model.md §8).
    pub kp: f64,
    /// Kd of the computed-torque loop, s^-1 (docs/model.md §8).
    pub kd: f64,
    /// Integrator of the forward dynamics.
    pub integrator: Integrator,
    /// Step of the fixed-step integrator, s.
    pub step: f64,
    /// The largest step of the adaptive integrator, s.
    pub max_step: f64,
    /// The shortest step of the adaptive integrator, s: a collapse below it ends the run.
    pub min_step: f64,
    /// The most steps of one adaptive run before it gives up.
    pub max_steps: usize,
    /// The open-loop run stops once any angle is this far from the path, rad.
    pub divergence: f64,
    /// Interval of the stability linearisations, s.
    pub stability_interval: f64,
    /// How the generalized forces are split over the 2n motors (docs/model.md §6).
    pub distribution: Distribution,
    /// Which generalized speeds to use (docs/model.md §10).
    pub coordinates: CoordinateChoice,
    /// Which open loops to run, each with its linearisations (docs/model.md §8).
    pub open_loops: OpenLoops,
    /// Run the closed-loop, open-loop and stability passes on threads of their own; the
    /// results are the same as in turn.
    pub parallel: bool,
}

impl Options {
    /// The forward-dynamics tolerances and step limits of Dormand-Prince.
    pub fn tolerances(&self) -> Tolerances {
        Tolerances {
            rtol: self.rtol,
            atol: self.atol,
            h_max: self.max_step,
            h_min: self.min_step,
            max_steps: self.max_steps,
        }
    }
}

impl Default for Options {
    /// dt 0.1 s; rtol 1e-10, atol 1e-11: the paper's manoeuvre then stays within 3e-11 rad of
    /// the path closed loop over 60 s and 3e-10 rad open loop over 5 s, some 30 times inside
    /// the 1e-9 and 1e-8 rad targets;
    /// IK at 1e-12 / 1e-13; Kp 25, Kd 10; RK4 step 5 ms; divergence 1 rad; linearisation every second.
    fn default() -> Self {
        Options {
            dt: 0.1,
            rtol: 1e-10,
            atol: 1e-11,
            ik_rtol: 1e-12,
            ik_atol: 1e-13,
            kp: 25.0,
            kd: 10.0,
            integrator: Integrator::Dopri5,
            step: 0.005,
            max_step: 0.5,
            min_step: 1e-8,
            max_steps: 100_000,
            divergence: 1.0,
            stability_interval: 1.0,
            distribution: Distribution::MinimumNorm,
            coordinates: CoordinateChoice::Auto,
            open_loops: OpenLoops::Both,
            parallel: true,
        }
    }
}

/// A forward-dynamics run (33).
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardRun {
    /// How it was driven.
    pub drive: Drive,
    /// theta_1..theta_n, psi_1..psi_n at each sample reached.
    pub angles: Vec<Vec<f64>>,
    /// X, Y (m), beta (rad) at each sample reached.
    pub poses: Vec<[f64; 3]>,
    /// Integrator statistics.
    pub stats: Stats,
    /// Why it stopped before the end, if it did.
    pub halt: Option<Stop>,
    /// Wall time, s.
    pub seconds: f64,
}

impl ForwardRun {
    /// forward - inverse of the pose at each sample reached.
    pub fn pose_differences(&self, samples: &[Sample]) -> Vec<[f64; 3]> {
        self.poses
            .iter()
            .zip(samples)
            .map(|(f, s)| [0, 1, 2].map(|k| f[k] - s.pose[k]))
            .collect()
    }

    /// forward - inverse for each angle at each sample reached.
    pub fn differences(&self, samples: &[Sample]) -> Vec<Vec<f64>> {
        self.angles
            .iter()
            .zip(samples)
            .map(|(a, s)| a.iter().zip(&s.angles).map(|(f, i)| f - i).collect())
            .collect()
    }
}

/// Everything a simulation computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The generalized speeds used (docs/model.md §10).
    pub coordinates: Coordinates,
    /// The vehicle's name.
    pub vehicle: String,
    /// The manoeuvre.
    pub manoeuvre: Manoeuvre,
    /// The settings.
    pub options: Options,
    /// Number of wheel units n.
    pub units: usize,
    /// Names of the independent joints, e.g. `theta_1`, in the order of theta_dot_a.
    pub independent: Vec<String>,
    /// The inverse-kinematics samples reached, at t = k dt.
    pub samples: Vec<Sample>,
    /// Integrator statistics of the inverse kinematics.
    pub ik_stats: Stats,
    /// Why the inverse kinematics stopped early, if it did.
    pub ik_halt: Option<Stop>,
    /// Wall time of inverse kinematics, dynamics and distribution, s.
    pub ik_seconds: f64,
    /// Closed-loop forward dynamics.
    pub closed: ForwardRun,
    /// Open-loop forward dynamics with the generalized forces held, where run.
    pub open: Option<ForwardRun>,
    /// Open-loop forward dynamics with the motor torques held, where run.
    pub open_motors: Option<ForwardRun>,
    /// Linearisations along the path of the generalized forces' open loop (empty where it
    /// is not run).
    pub stability: Vec<Linearisation>,
    /// Why a linearisation failed, if one did.
    pub stability_halt: Option<Stop>,
    /// Linearisations along the path of the motors' open loop (empty where it is not run).
    pub stability_motors: Vec<Linearisation>,
    /// Why a linearisation of the motors' open loop failed, if one did.
    pub stability_motors_halt: Option<Stop>,
    /// Wall time of the linearisations, s.
    pub stability_seconds: f64,
    /// Contact forces, normal loads and utilisation (docs/model.md §12), where the vehicle
    /// file has the keys they need.
    pub contact: Option<crate::loads::path::ContactRun>,
}

impl Simulation {
    /// The first error that stopped a run early (inverse kinematics or closed loop), if any.
    ///
    /// The open loop's divergence is expected and not reported here.
    pub fn failure(&self) -> Option<Failure> {
        if let Some(stop) = &self.ik_halt {
            return Some(Failure {
                phase: Phase::InverseKinematics,
                stop: stop.clone(),
            });
        }
        self.closed.halt.as_ref().map(|stop| Failure {
            phase: Phase::ClosedLoop,
            stop: stop.clone(),
        })
    }
}

/// A phase of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Inverse kinematics, dynamics and the split (15-18, 32, 38).
    InverseKinematics,
    /// Closed-loop forward dynamics (33).
    ClosedLoop,
}

/// A phase that stopped before the end of the manoeuvre.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Which phase.
    pub phase: Phase,
    /// Why and when.
    pub stop: Stop,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let phase = match self.phase {
            Phase::InverseKinematics => "inverse kinematics",
            Phase::ClosedLoop => "closed-loop forward dynamics",
        };
        write!(f, "{phase} stopped {}", self.stop)
    }
}

/// The 2-norm condition number of J_b (10) at steering angles psi; infinite where J_b is
/// singular, `None` where the model refuses the state.
pub fn condition_of_jb(model: &dyn Model, psi: &[f64]) -> Option<f64> {
    let mut eval = wmr_model::Evaluation::new(model.layout().n());
    model.evaluate(psi, &[0.0; 3], &mut eval).ok()?;
    let sv = eval.j_b.clone().singular_values();
    let (max, min) = (sv.max(), sv.min());
    Some(if min > 0.0 { max / min } else { f64::INFINITY })
}

/// True when J_b stays well conditioned along a path of states: cond_2(J_b) below
/// [`AUTO_COND_LIMIT`] at every sample and det J_b of one sign throughout (a sign change
/// between two samples is a singular choice crossed between them).
fn joints_regular(model: &dyn Model, states: &[Vec<f64>]) -> bool {
    let state = StateLayout::path(model.layout().n());
    let mut eval = wmr_model::Evaluation::new(model.layout().n());
    let mut sign = 0.0;
    for y in states {
        if model.evaluate(state.psi(y), &[0.0; 3], &mut eval).is_err() {
            return false;
        }
        let sv = eval.j_b.clone().singular_values();
        let det = eval.j_b.determinant();
        if !(sv.min() > 0.0 && sv.max() / sv.min() < AUTO_COND_LIMIT) || det * sign < 0.0 {
            return false;
        }
        sign = det.signum();
    }
    true
}

/// The sample times t = k dt, k = 0..=floor(duration / dt).
pub fn sample_times(duration: f64, dt: f64) -> Vec<f64> {
    let count = (duration / dt * (1.0 + 1e-12)).floor() as usize;
    (0..=count).map(|k| k as f64 * dt).collect()
}

/// What every phase of one simulation shares.
struct Setup<'a> {
    coordinates: Coordinates,
    model: &'a dyn Model,
    manoeuvre: &'a Manoeuvre,
    opts: &'a Options,
    damping: Vec<f64>,
    psi0: Vec<f64>,
    times: Vec<f64>,
    /// The smallest |castor trail|, m.
    trail: f64,
    /// The largest distance of a steering axis from C, m.
    reach: f64,
}

impl Setup<'_> {
    fn duration(&self) -> f64 {
        self.times
            .last()
            .copied()
            .unwrap_or(0.0)
            .max(f64::MIN_POSITIVE)
    }

    /// An integrator halt of a pass with these tolerances and, closed loop, these gains.
    fn stop(
        &self,
        halt: Halt<SimError>,
        state: StateLayout,
        tolerances: (f64, f64),
        gains: Option<(f64, f64)>,
    ) -> Stop {
        Stop::from_halt(halt, |t, h, y| {
            let cond_jb = condition_of_jb(self.model, state.psi(y)).unwrap_or(f64::INFINITY);
            let joints = self.coordinates == Coordinates::Joints;
            let twist = self.manoeuvre.twist(t);
            let wheel_speed = twist[1].hypot(twist[2]) + twist[0].abs() * self.reach;
            let trail = (self.trail, wheel_speed / self.trail);
            step_cause(joints, cond_jb, h, tolerances, gains, trail, twist)
        })
    }
}

/// What dominates the step size `h` where an adaptive run gave up: a singular or
/// ill-conditioned J_b in joint coordinates, the gains (when `h` is within a factor of ten of their stability
/// bound), the castor trail (likewise for wheel speed / trail), tolerances within a
/// hundredfold of the accepted floor, else the motion itself.
fn step_cause(
    joints: bool,
    cond_jb: f64,
    h: f64,
    (rtol, atol): (f64, f64),
    gains: Option<(f64, f64)>,
    (trail, trail_rate): (f64, f64),
    twist: [f64; 3],
) -> StepCause {
    if joints && (cond_jb.is_nan() || cond_jb > STEP_COND_LIMIT) {
        return StepCause::Conditioning { cond_jb };
    }
    if let Some((kp, kd)) = gains {
        let rate = gain_rate(kp, kd);
        if h * rate > 0.1 * DOPRI5_STABLE {
            return StepCause::Gains {
                kp,
                kd,
                rate,
                cond_jb,
            };
        }
    }
    if h * trail_rate > 0.1 * DOPRI5_STABLE {
        return StepCause::Trail {
            trail,
            rate: trail_rate,
            cond_jb,
        };
    }
    if rtol < 1e-12 || atol < 1e-13 {
        return StepCause::Tolerances {
            rtol,
            atol,
            cond_jb,
        };
    }
    StepCause::Motion {
        w: twist[0].abs(),
        speed: twist[1].hypot(twist[2]),
        cond_jb,
    }
}

/// Checks the options a simulation depends on before any work is done.
fn check_options(opts: &Options) -> Result<(), SetupError> {
    let positive = "a positive number";
    for (name, value) in [
        ("dt", opts.dt),
        ("rtol", opts.rtol),
        ("atol", opts.atol),
        ("ik_rtol", opts.ik_rtol),
        ("ik_atol", opts.ik_atol),
        ("step", opts.step),
        ("max_step", opts.max_step),
        ("kp", opts.kp),
        ("kd", opts.kd),
        ("divergence", opts.divergence),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SetupError::Option {
                name,
                value,
                requirement: positive,
            });
        }
    }
    if !(opts.min_step.is_finite() && opts.min_step >= 0.0) {
        return Err(SetupError::Option {
            name: "min_step",
            value: opts.min_step,
            requirement: "a number >= 0",
        });
    }
    // Below these the error estimate of a step is round-off (f64 eps 2.2e-16 on angles and
    // positions of order one), so the step size collapses; above them the error control
    // does not control.
    for (name, value, requirement) in [
        (
            "rtol",
            opts.rtol,
            "between 1e-14 and 0.1 (below 1e-14 a step's error estimate is round-off)",
        ),
        (
            "ik_rtol",
            opts.ik_rtol,
            "between 1e-14 and 0.1 (below 1e-14 a step's error estimate is round-off)",
        ),
        (
            "atol",
            opts.atol,
            "between 1e-15 and 0.1 (below 1e-15 rad or m a step's error estimate is round-off)",
        ),
        (
            "ik_atol",
            opts.ik_atol,
            "between 1e-15 and 0.1 (below 1e-15 rad or m a step's error estimate is round-off)",
        ),
    ] {
        let low = if name.ends_with("rtol") { 1e-14 } else { 1e-15 };
        if !(low..=0.1).contains(&value) {
            return Err(SetupError::Option {
                name,
                value,
                requirement,
            });
        }
    }
    Ok(())
}

/// The fastest mode of the closed loop's error dynamics `e'' + kd e' + kp e = 0`, 1/s:
/// the larger |root| of `s^2 + kd s + kp`.
pub fn gain_rate(kp: f64, kd: f64) -> f64 {
    // Over-damped: kd/2 (1 + sqrt(1 - 4 kp / kd^2)), which stays finite for huge kd.
    let q = 4.0 * kp / (kd * kd);
    if q < 1.0 {
        0.5 * kd * (1.0 + (1.0 - q).sqrt())
    } else {
        kp.sqrt()
    }
}

/// The most samples one simulation keeps (each holds some 10n numbers per run).
pub const MAX_SAMPLES: f64 = 1e6;
/// The most fixed steps of one RK4 run.
pub const MAX_RK4_STEPS: f64 = 1e8;

/// Checks that the run is bounded: samples (duration / dt) and RK4 steps (duration / step).
fn check_size(opts: &Options, duration: f64) -> Result<(), SetupError> {
    let samples = duration / opts.dt;
    // sample_times's count, without building them.
    if (samples * (1.0 + 1e-12)).floor() < 1.0 {
        return Err(SetupError::TooFewSamples {
            dt: opts.dt,
            duration,
        });
    }
    // The closed loop's gains alone set a step bound; a run that needs more steps than
    // the integrator allows is refused before any work.
    let rate = gain_rate(opts.kp, opts.kd);
    let steps = duration * rate / DOPRI5_STABLE;
    if opts.integrator == Integrator::Dopri5 && steps > opts.max_steps as f64 {
        return Err(SetupError::StiffGains {
            kp: opts.kp,
            kd: opts.kd,
            rate,
            steps,
            limit: opts.max_steps,
            rk4_step: None,
        });
    }
    if opts.integrator == Integrator::Rk4 && opts.step * rate > RK4_STABLE {
        return Err(SetupError::StiffGains {
            kp: opts.kp,
            kd: opts.kd,
            rate,
            steps: duration * rate / RK4_STABLE,
            limit: (duration / opts.step) as usize,
            rk4_step: Some(opts.step),
        });
    }
    if samples > MAX_SAMPLES {
        return Err(SetupError::TooLarge {
            what: "samples (duration / dt)",
            count: samples,
            limit: MAX_SAMPLES,
        });
    }
    let steps = duration / opts.step;
    if opts.integrator == Integrator::Rk4 && steps > MAX_RK4_STEPS {
        return Err(SetupError::TooLarge {
            what: "RK4 steps (duration / step)",
            count: steps,
            limit: MAX_RK4_STEPS,
        });
    }
    Ok(())
}

/// The castor trail sets a step bound: a wheel's steering relaxes towards its rolling
/// direction at about wheel speed / |trail|, so an explicit integrator takes about
/// `wheel path length / (3 |trail|)` steps. A run needing well over the step limit for it
/// (or RK4 with a step beyond the mode's stability bound) is refused before any work.
fn check_trail(opts: &Options, vehicle: &Vehicle, manoeuvre: &Manoeuvre) -> Result<(), SetupError> {
    let Some((unit, trail)) = vehicle
        .units
        .iter()
        .enumerate()
        .map(|(i, u)| (i + 1, u.trail.abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
    else {
        return Ok(());
    };
    let reach = vehicle
        .units
        .iter()
        .map(|u| u.axis[0].hypot(u.axis[1]))
        .fold(0.0, f64::max);
    // The wheel speed bound |v_C| + |w| reach, integrated by the midpoint rule: on 1000
    // intervals of the whole duration for polynomials (of degree at most 15), on at least 4
    // intervals of each Hermite segment (cubics) for samples, 1000 in all when they are few.
    let intervals: Vec<(f64, f64)> = match &manoeuvre.twist {
        Twist::Polynomials(_) => vec![(0.0, manoeuvre.duration)],
        Twist::Samples(s) => s.segments().collect(),
    };
    let pieces = (1000 / intervals.len()).max(4);
    let speed = |t: f64| {
        let [w, vx, vy] = manoeuvre.twist(t);
        vx.hypot(vy) + w.abs() * reach
    };
    let (mut path, mut peak) = (0.0, 0.0_f64);
    for (t0, t1) in intervals {
        let dt = (t1 - t0) / pieces as f64;
        for k in 0..pieces {
            let v = speed(t0 + (k as f64 + 0.5) * dt);
            path += v * dt;
            peak = peak.max(v);
        }
    }
    let rate = peak / trail;
    let steps = path / (DOPRI5_STABLE * trail);
    let too_many = match opts.integrator {
        Integrator::Dopri5 => steps > 1.5 * opts.max_steps as f64,
        Integrator::Rk4 => opts.step * rate > RK4_STABLE,
    };
    if too_many {
        return Err(SetupError::StiffTrail {
            unit,
            trail,
            rate,
            steps,
            limit: opts.max_steps,
            rk4_step: (opts.integrator == Integrator::Rk4).then_some(opts.step),
        });
    }
    Ok(())
}

/// The inverse-kinematics path (15, 17, 18) at the sample times: the states reached,
/// the integrator's statistics, and why it stopped early if it did.
fn inverse_path(setup: &Setup, progress: &mut dyn FnMut(&str, f64)) -> InversePath {
    let state = StateLayout::path(setup.psi0.len());
    let mut ik = InverseKinematics::in_coordinates(setup.coordinates, setup.model, setup.manoeuvre);
    let mut y0 = vec![0.0; state.len()];
    state
        .pose_mut(&mut y0)
        .copy_from_slice(&setup.manoeuvre.pose);
    state.psi_mut(&mut y0).copy_from_slice(&setup.psi0);
    let mut states: Vec<Vec<f64>> = Vec::with_capacity(setup.times.len());
    let opts = setup.opts;
    let tolerances = Tolerances {
        rtol: opts.ik_rtol,
        atol: opts.ik_atol,
        ..opts.tolerances()
    };
    let outcome = dopri5(
        &mut ik,
        0.0,
        &y0,
        &setup.times,
        tolerances,
        &mut |_, t, y| {
            states.push(y.to_vec());
            progress("inverse kinematics", t / setup.duration());
            Flow::Continue
        },
    );
    let stop = outcome
        .halt
        .map(|h| setup.stop(h, state, (tolerances.rtol, tolerances.atol), None));
    (states, outcome.stats, stop)
}

/// Inverse dynamics (16, 32) and the split (38) at each path state; stops at the first
/// state that fails.
fn path_samples(setup: &Setup, states: &[Vec<f64>]) -> (Vec<Sample>, Option<Stop>) {
    let state = StateLayout::path(setup.psi0.len());
    let mut inverse =
        InverseDynamics::in_coordinates(setup.coordinates, setup.model, &setup.damping);
    let mut samples = Vec::with_capacity(states.len());
    for (y, &t) in states.iter().zip(&setup.times) {
        let (twist, twist_dot) = (setup.manoeuvre.twist(t), setup.manoeuvre.twist_dot(t));
        let g_body = setup.manoeuvre.ground.g_body(state.pose(y)[2]);
        let result = inverse
            .solve_on_slope(&twist, &twist_dot, state.psi(y), &g_body)
            .and_then(|point| {
                let b = inverse.b_matrix();
                let split = setup
                    .opts
                    .distribution
                    .split(&b, &Vector3::from(point.tau))?;
                Ok((point, split))
            });
        let (point, split) = match result {
            Ok(p) => p,
            Err(error) => return (samples, Some(Stop::Failed { t, error })),
        };
        let mut rates = vec![0.0; state.len()];
        state.set_joint_rates(&mut rates, inverse.joint_rates());
        samples.push(Sample {
            t,
            pose: state.pose(y),
            angles: state.angles(y).to_vec(),
            rates: state.angles(&rates).to_vec(),
            w: twist[0],
            point,
            split: split.iter().copied().collect(),
        });
    }
    (samples, None)
}

/// One forward-dynamics run (33) over the samples reached, driven as `drive` says.
fn forward_run(
    setup: &Setup,
    samples: &[Sample],
    drive: Drive,
    phase: &str,
    progress: &mut dyn FnMut(&str, f64),
) -> ForwardRun {
    let start = Instant::now();
    let reached = &setup.times[..samples.len()];
    let mut sys = ForwardDynamics::in_coordinates(
        setup.coordinates,
        setup.model,
        &setup.damping,
        setup.manoeuvre,
        drive,
    )
    .with_distribution(setup.opts.distribution.clone());
    let state = sys.forward_state();
    let mut angles: Vec<Vec<f64>> = Vec::with_capacity(reached.len());
    let mut poses: Vec<[f64; 3]> = Vec::with_capacity(reached.len());
    let y0 = match sys.initial_state(setup.manoeuvre.pose, &setup.psi0) {
        Ok(y) => y,
        Err(error) => {
            return ForwardRun {
                drive,
                angles,
                poses,
                stats: Stats::default(),
                halt: Some(Stop::Failed { t: 0.0, error }),
                seconds: start.elapsed().as_secs_f64(),
            }
        }
    };
    let opts = setup.opts;
    let mut diverged = None;
    let outcome = integrate(
        opts.integrator,
        &mut sys,
        &y0,
        reached,
        opts.tolerances(),
        opts.step,
        &mut |k, t, y| {
            let a = state.angles(y).to_vec();
            let worst = a
                .iter()
                .zip(&samples[k].angles)
                .map(|(f, i)| (f - i).abs())
                .fold(0.0, f64::max);
            angles.push(a);
            poses.push(state.pose(y));
            progress(phase, t / setup.duration());
            let open = matches!(drive, Drive::OpenLoop | Drive::OpenLoopMotors);
            if open && (worst.is_nan() || worst > opts.divergence) {
                diverged = Some(Stop::Diverged {
                    t,
                    difference: worst,
                    limit: opts.divergence,
                });
                return Flow::Stop;
            }
            Flow::Continue
        },
    );
    let halt = match outcome.halt {
        Some(Halt::Observer(_)) => diverged,
        Some(h) => {
            let gains = match drive {
                Drive::ComputedTorque { kp, kd } => Some((kp, kd)),
                _ => None,
            };
            Some(setup.stop(h, state, (opts.rtol, opts.atol), gains))
        }
        None => None,
    };
    ForwardRun {
        drive,
        angles,
        poses,
        stats: outcome.stats,
        halt,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// The linearised growth rate at path samples `stability_interval` apart, and the last one:
/// of the motors' open loop where `motors`, else of the generalized forces' one.
fn linearisations(
    setup: &Setup,
    samples: &[Sample],
    motors: bool,
    progress: &mut dyn FnMut(&str, f64),
) -> (Vec<Linearisation>, Option<Stop>) {
    let opts = setup.opts;
    let mut out = Vec::new();
    // On a slope the heading enters the dynamics through g_B (docs/model.md §19), and the
    // reduced state without it is no longer closed: no linearisation is taken there.
    if opts.stability_interval.is_nan()
        || opts.stability_interval <= 0.0
        || samples.is_empty()
        || !setup.manoeuvre.ground.is_level()
    {
        return (out, None);
    }
    let n = setup.psi0.len();
    let last = samples.len() - 1;
    let every = ((opts.stability_interval / opts.dt).round() as usize).max(1);
    let mut picks: Vec<usize> = (0..=last).step_by(every).collect();
    if picks.last() != Some(&last) {
        picks.push(last);
    }
    for k in picks {
        let s = &samples[k];
        let result = if motors {
            linearise_motors(
                setup.coordinates,
                setup.model,
                &setup.damping,
                setup.manoeuvre,
                &opts.distribution,
                s.t,
                &s.angles[n..],
            )
        } else {
            linearise(
                setup.coordinates,
                setup.model,
                &setup.damping,
                setup.manoeuvre,
                s.t,
                &s.angles[n..],
            )
        };
        match result {
            Ok(l) => out.push(l),
            Err(error) => return (out, Some(Stop::Failed { t: s.t, error })),
        }
        progress("linearisation", s.t / setup.duration());
    }
    (out, None)
}

/// What the passes that only read the path computed.
struct Passes {
    closed: ForwardRun,
    open: Option<ForwardRun>,
    open_motors: Option<ForwardRun>,
    stability: (Vec<Linearisation>, Option<Stop>),
    stability_motors: (Vec<Linearisation>, Option<Stop>),
    stability_seconds: f64,
}

/// The passes that only read the path: the closed-loop run, the open-loop runs the options
/// ask for, and their linearisations with their wall time. With `opts.parallel` each run and
/// the linearisations go on a scoped thread and send their progress to the calling thread,
/// which reports it; otherwise in turn.
fn passes(
    setup: &Setup,
    samples: &[Sample],
    closed_loop: Drive,
    progress: &mut dyn FnMut(&str, f64),
) -> Passes {
    let loops = setup.opts.open_loops;
    let stability = |progress: &mut dyn FnMut(&str, f64)| {
        let start = Instant::now();
        let none = || (Vec::new(), None);
        let generalized = if loops.generalized() {
            linearisations(setup, samples, false, progress)
        } else {
            none()
        };
        let motors = if loops.motors() {
            linearisations(setup, samples, true, progress)
        } else {
            none()
        };
        (generalized, motors, start.elapsed().as_secs_f64())
    };
    if !setup.opts.parallel {
        let closed = forward_run(setup, samples, closed_loop, "closed loop", progress);
        let open = loops
            .generalized()
            .then(|| forward_run(setup, samples, Drive::OpenLoop, "open loop", progress));
        let open_motors = loops.motors().then(|| {
            let phase = "open loop (motors)";
            forward_run(setup, samples, Drive::OpenLoopMotors, phase, progress)
        });
        let (generalized, motors, seconds) = stability(progress);
        return Passes {
            closed,
            open,
            open_motors,
            stability: generalized,
            stability_motors: motors,
            stability_seconds: seconds,
        };
    }
    std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::channel::<(String, f64)>();
        let reporter = |tx: std::sync::mpsc::Sender<(String, f64)>| {
            move |phase: &str, fraction: f64| {
                // The receiver outlives every pass; a failed send cannot happen.
                let _ = tx.send((phase.to_string(), fraction));
            }
        };
        let run = |drive: Drive, phase: &'static str| {
            let mut report = reporter(tx.clone());
            scope.spawn(move || forward_run(setup, samples, drive, phase, &mut report))
        };
        let closed = run(closed_loop, "closed loop");
        let open = loops
            .generalized()
            .then(|| run(Drive::OpenLoop, "open loop"));
        let open_motors = loops
            .motors()
            .then(|| run(Drive::OpenLoopMotors, "open loop (motors)"));
        let mut report = reporter(tx);
        let lin = scope.spawn(move || stability(&mut report));
        for (phase, fraction) in rx {
            progress(&phase, fraction);
        }
        let join = |h: std::thread::ScopedJoinHandle<'_, ForwardRun>| {
            h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
        };
        let closed = join(closed);
        let (open, open_motors) = (open.map(join), open_motors.map(join));
        let (generalized, motors, seconds) =
            lin.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        Passes {
            closed,
            open,
            open_motors,
            stability: generalized,
            stability_motors: motors,
            stability_seconds: seconds,
        }
    })
}

/// An inverse-kinematics path: the states at the sample times, the integrator's counts, and
/// where it stopped short.
type InversePath = (Vec<Vec<f64>>, Stats, Option<Stop>);

/// The inverse-kinematics path in the coordinates `opts.coordinates` chooses (docs/model.md
/// §16), which it sets in `setup`.
fn reference_path(
    setup: &mut Setup,
    vehicle: &Vehicle,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<InversePath, SetupError> {
    let (model, manoeuvre) = (setup.model, setup.manoeuvre);
    Ok(match setup.opts.coordinates {
        CoordinateChoice::Platform => inverse_path(setup, progress),
        CoordinateChoice::Joints if model.layout().independent().is_none() => {
            return Err(SetupError::NoIndependentSet {
                vehicle: vehicle.name.clone(),
            })
        }
        CoordinateChoice::Joints => {
            setup.coordinates = Coordinates::Joints;
            inverse_path(setup, progress)
        }
        // On a slope the heading enters the dynamics through g_B (docs/model.md §19): the
        // joint-coordinate computed torque corrects the independent joints only, leaves the
        // heading free and lets it drift away (the paper run on 1 deg leaves J_b's regular
        // region after 33 s), while the platform-coordinate loop corrects the pose itself.
        CoordinateChoice::Auto
            if model.layout().independent().is_none() || !manoeuvre.ground.is_level() =>
        {
            inverse_path(setup, progress)
        }
        CoordinateChoice::Auto => {
            // The path in platform coordinates exists wherever the manoeuvre does; the
            // joint coordinates are kept where J_b stays well conditioned along all of it.
            let platform = inverse_path(setup, progress);
            let regular = platform.2.is_none() && joints_regular(model, &platform.0);
            if regular {
                setup.coordinates = Coordinates::Joints;
                inverse_path(setup, progress)
            } else {
                platform
            }
        }
    })
}

/// Runs a manoeuvre on a model: IK, ID and split at every sample, then forward dynamics
/// closed loop and open loop, then the linearised growth rate; `progress(phase, fraction)`
/// is told how far each phase is.
pub fn simulate(
    model: &dyn Model,
    vehicle: &Vehicle,
    manoeuvre: &Manoeuvre,
    opts: &Options,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<Simulation, SetupError> {
    check_options(opts)?;
    check_size(opts, manoeuvre.duration)?;
    check_trail(opts, vehicle, manoeuvre)?;
    if model.layout().n() != vehicle.n() {
        return Err(SetupError::UnitMismatch {
            model: model.name().to_string(),
            model_units: model.layout().n(),
            vehicle: vehicle.name.clone(),
            vehicle_units: vehicle.n(),
        });
    }
    let mut setup = Setup {
        coordinates: Coordinates::Platform,
        model,
        manoeuvre,
        opts,
        damping: super::damping(vehicle),
        psi0: manoeuvre.initial_steering(vehicle)?,
        times: sample_times(manoeuvre.duration, opts.dt),
        trail: vehicle
            .units
            .iter()
            .map(|u| u.trail.abs())
            .fold(f64::INFINITY, f64::min),
        reach: vehicle
            .units
            .iter()
            .map(|u| u.axis[0].hypot(u.axis[1]))
            .fold(0.0, f64::max),
    };
    let contact_model = crate::loads::path::model_for(vehicle, &opts.distribution)?;
    let start = Instant::now();
    let (states, ik_stats, ik_stop) = reference_path(&mut setup, vehicle, progress)?;
    let (mut samples, sample_stop) = path_samples(&setup, &states);
    let contact = contact_model.map(|m| {
        crate::loads::path::analyse(
            model,
            &m,
            vehicle,
            manoeuvre,
            &opts.distribution,
            &mut samples,
        )
    });
    let ik_seconds = start.elapsed().as_secs_f64();
    let closed_loop = Drive::ComputedTorque {
        kp: opts.kp,
        kd: opts.kd,
    };
    let Passes {
        closed,
        open,
        open_motors,
        stability: (stability, stability_halt),
        stability_motors: (stability_motors, stability_motors_halt),
        stability_seconds,
    } = passes(&setup, &samples, closed_loop, progress);
    Ok(Simulation {
        coordinates: setup.coordinates,
        vehicle: vehicle.name.clone(),
        manoeuvre: manoeuvre.clone(),
        options: opts.clone(),
        units: vehicle.n(),
        independent: model
            .layout()
            .independent()
            .map(|set| set.iter().map(|j| j.to_string()).collect())
            .unwrap_or_default(),
        samples,
        ik_stats,
        ik_halt: sample_stop.or(ik_stop),
        ik_seconds,
        closed,
        open,
        open_motors,
        stability,
        stability_halt,
        stability_motors,
        stability_motors_halt,
        stability_seconds,
        contact,
    })
}
