//! One simulation of a manoeuvre: inverse kinematics (15-18), inverse dynamics (32),
//! load distribution (38), then forward dynamics (33) closed and open loop, and the
//! linearised growth rate along the path.

use std::time::Instant;

use nalgebra::Vector3;
use wmr_derive::Vehicle;
use wmr_model::Model;

use super::distribute;
use super::dynamics::{Drive, ForwardDynamics, InverseDynamics, PathPoint};
use super::integrate::{dopri5, rk4, Flow, Halt, Outcome, Stats, System, Tolerances};
use super::kinematics::InverseKinematics;
use super::manoeuvre::Manoeuvre;
use super::stability::{linearise, Linearisation};

/// The integrator of the forward dynamics (33).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Adaptive Dormand-Prince 5(4) with dense output.
    Dopri5,
    /// Classical Runge-Kutta 4 with a fixed step.
    Rk4,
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
    /// Kp of the computed-torque loop, s^-2 (section 8).
    pub kp: f64,
    /// Kd of the computed-torque loop, s^-1 (section 8).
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
        }
    }
}

/// One sample of the inverse-kinematics path (15-18), its inverse dynamics (32) and split (38).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// X, Y (m), beta (rad).
    pub pose: [f64; 3],
    /// theta_1..theta_n, psi_1..psi_n, rad.
    pub angles: Vec<f64>,
    /// theta_dot_1..theta_dot_n, psi_dot_1..psi_dot_n, rad/s.
    pub rates: Vec<f64>,
    /// w, rad/s.
    pub w: f64,
    /// theta_dot_a, theta_ddot_a and tau.
    pub point: PathPoint,
    /// The minimum-norm split of tau (38), canonical order (drive_1, steer_1, drive_2, ...), N m.
    pub split: Vec<f64>,
}

/// A forward-dynamics run (33).
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardRun {
    /// How it was driven.
    pub drive: Drive,
    /// theta_1..theta_n, psi_1..psi_n at each sample reached.
    pub angles: Vec<Vec<f64>>,
    /// Integrator statistics.
    pub stats: Stats,
    /// Why it stopped before the end, if it did.
    pub halt: Option<String>,
    /// Wall time, s.
    pub seconds: f64,
}

impl ForwardRun {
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
    pub ik_halt: Option<String>,
    /// Wall time of inverse kinematics, dynamics and distribution, s.
    pub ik_seconds: f64,
    /// Closed-loop forward dynamics.
    pub closed: ForwardRun,
    /// Open-loop forward dynamics.
    pub open: ForwardRun,
    /// Linearisations along the path.
    pub stability: Vec<Linearisation>,
    /// Why a linearisation failed, if one did.
    pub stability_halt: Option<String>,
    /// Wall time of the linearisations, s.
    pub stability_seconds: f64,
}

impl Simulation {
    /// The first error that stopped a run early (inverse kinematics or closed loop), if any.
    ///
    /// The open loop's divergence is expected and not reported here.
    pub fn failure(&self) -> Option<String> {
        if let Some(h) = &self.ik_halt {
            return Some(format!("inverse kinematics stopped {h}"));
        }
        self.closed
            .halt
            .as_ref()
            .map(|h| format!("closed-loop forward dynamics stopped {h}"))
    }
}

/// The 2-norm condition number of J_b (10) at steering angles psi, for error messages.
pub fn condition_of_jb(model: &dyn Model, psi: &[f64]) -> String {
    let mut eval = wmr_model::Evaluation::new(model.layout().units());
    match model.evaluate(psi, &[0.0; 3], &mut eval) {
        Ok(()) => {
            let sv = eval.j_b.clone().singular_values();
            let (max, min) = (sv.max(), sv.min());
            if min > 0.0 {
                format!("cond_2(J_b) = {:.3e}", max / min)
            } else {
                "J_b is singular".into()
            }
        }
        Err(e) => e.to_string(),
    }
}

/// A halt as text; for a collapsed step, with the condition of J_b at the steering angles
/// `psi_at(state)`.
fn halt_text<E: std::fmt::Display>(
    halt: &Halt<E>,
    times: &[f64],
    model: &dyn Model,
    psi_at: impl Fn(&[f64]) -> Vec<f64>,
) -> String {
    match halt {
        Halt::Observer(k) => format!("at t = {:.6} s", times[*k]),
        Halt::TooManySteps { y, .. } | Halt::StepTooSmall { y, .. } => format!(
            "{halt}; {} there: the independent joints are close to a singular choice",
            condition_of_jb(model, &psi_at(y))
        ),
        other => other.to_string(),
    }
}

fn integrate<S: System + ?Sized>(
    sys: &mut S,
    y0: &[f64],
    times: &[f64],
    opts: &Options,
    observe: &mut dyn FnMut(usize, f64, &[f64]) -> Flow,
) -> Outcome<S::Error> {
    match opts.integrator {
        Integrator::Dopri5 => dopri5(sys, 0.0, y0, times, opts.tolerances(), observe),
        Integrator::Rk4 => rk4(sys, 0.0, y0, times, opts.step, observe),
    }
}

/// The sample times t = k dt, k = 0..=floor(duration / dt).
pub fn sample_times(duration: f64, dt: f64) -> Vec<f64> {
    let count = (duration / dt * (1.0 + 1e-12)).floor() as usize;
    (0..=count).map(|k| k as f64 * dt).collect()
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
) -> Result<Simulation, String> {
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return Err(format!(
            "the sample interval must be positive, got {}",
            opts.dt
        ));
    }
    if model.layout().units() != vehicle.n() {
        return Err(format!(
            "model `{}` has {} wheel units, vehicle `{}` has {}",
            model.name(),
            model.layout().units(),
            vehicle.name,
            vehicle.n()
        ));
    }
    let n = vehicle.n();
    let damping = super::damping(vehicle);
    let psi0 = manoeuvre.initial_steering(vehicle)?;
    let times = sample_times(manoeuvre.duration, opts.dt);
    let duration = *times.last().expect("at least t = 0");

    // Inverse kinematics (15, 17, 18).
    let start = Instant::now();
    let mut ik = InverseKinematics::new(model, manoeuvre);
    let mut y0 = vec![0.0; 3 + 2 * n];
    y0[..3].copy_from_slice(&manoeuvre.pose);
    y0[3 + n..].copy_from_slice(&psi0);
    let mut states: Vec<Vec<f64>> = Vec::with_capacity(times.len());
    let outcome = dopri5(
        &mut ik,
        0.0,
        &y0,
        &times,
        Tolerances {
            rtol: opts.ik_rtol,
            atol: opts.ik_atol,
            h_max: opts.max_step,
            h_min: opts.min_step,
            max_steps: opts.max_steps,
        },
        &mut |_, t, y| {
            states.push(y.to_vec());
            progress("inverse kinematics", t / duration.max(f64::MIN_POSITIVE));
            Flow::Continue
        },
    );
    let ik_stats = outcome.stats;
    let mut ik_halt = outcome
        .halt
        .map(|h| halt_text(&h, &times, model, |y| y[3 + n..3 + 2 * n].to_vec()));

    // Inverse dynamics (16, 32) and the minimum-norm split (38) at each sample.
    let mut inverse = InverseDynamics::new(model, &damping);
    let mut samples = Vec::with_capacity(states.len());
    for (k, y) in states.iter().enumerate() {
        let t = times[k];
        let result = inverse
            .solve(&manoeuvre.twist(t), &manoeuvre.twist_dot(t), &y[3 + n..])
            .and_then(|point| {
                let b = distribute::b_matrix(inverse.rate_map(), &inverse.evaluation().g);
                let split = distribute::minimum_norm(&b, &Vector3::from(point.tau))?;
                Ok((point, split))
            });
        let (point, split) = match result {
            Ok(p) => p,
            Err(e) => {
                ik_halt = Some(format!("at t = {t:.6} s: {e}"));
                break;
            }
        };
        let jr = inverse.joint_rates();
        let map = inverse.rate_map();
        let mut rates = vec![0.0; 2 * n];
        for (c, r) in jr.iter().enumerate() {
            rates[map.angle_index(c)] = *r;
        }
        samples.push(Sample {
            t,
            pose: [y[0], y[1], y[2]],
            angles: y[3..].to_vec(),
            rates,
            w: manoeuvre.twist(t)[0],
            point,
            split: split.iter().copied().collect(),
        });
    }
    let ik_seconds = start.elapsed().as_secs_f64();
    let reached = &times[..samples.len()];

    // Forward dynamics (33).
    let mut forward_run = |drive: Drive, phase: &str| -> ForwardRun {
        let start = Instant::now();
        let mut sys = ForwardDynamics::new(model, &damping, manoeuvre, drive);
        let mut angles: Vec<Vec<f64>> = Vec::with_capacity(reached.len());
        let y0 = match sys.initial_state(manoeuvre.pose, &psi0) {
            Ok(y) => y,
            Err(e) => {
                return ForwardRun {
                    drive,
                    angles,
                    stats: Stats::default(),
                    halt: Some(format!("at t = 0 s: {e}")),
                    seconds: start.elapsed().as_secs_f64(),
                }
            }
        };
        let mut diverged = None;
        let outcome = integrate(&mut sys, &y0, reached, opts, &mut |k, t, y| {
            let a = y[3..3 + 2 * n].to_vec();
            let worst = a
                .iter()
                .zip(&samples[k].angles)
                .map(|(f, i)| (f - i).abs())
                .fold(0.0, f64::max);
            angles.push(a);
            progress(phase, t / duration.max(f64::MIN_POSITIVE));
            if drive == Drive::OpenLoop && (worst.is_nan() || worst > opts.divergence) {
                diverged = Some(format!(
                    "at t = {t:.6} s: |forward - inverse| = {worst:.3e} rad exceeds the divergence limit {:.3e} rad",
                    opts.divergence
                ));
                return Flow::Stop;
            }
            Flow::Continue
        });
        let halt = match outcome.halt {
            Some(Halt::Observer(_)) => diverged,
            Some(h) => Some(halt_text(&h, reached, model, |y| {
                y[3 + n..3 + 2 * n].to_vec()
            })),
            None => None,
        };
        ForwardRun {
            drive,
            angles,
            stats: outcome.stats,
            halt,
            seconds: start.elapsed().as_secs_f64(),
        }
    };
    let closed = forward_run(
        Drive::ComputedTorque {
            kp: opts.kp,
            kd: opts.kd,
        },
        "closed loop",
    );
    let open = forward_run(Drive::OpenLoop, "open loop");

    // Linearised growth rate along the path.
    let start = Instant::now();
    let mut stability = Vec::new();
    let mut stability_halt = None;
    if opts.stability_interval > 0.0 && !samples.is_empty() {
        let last = samples.len() - 1;
        let every = ((opts.stability_interval / opts.dt).round() as usize).max(1);
        let mut picks: Vec<usize> = (0..=last).step_by(every).collect();
        if picks.last() != Some(&last) {
            picks.push(last);
        }
        for k in picks {
            let s = &samples[k];
            match linearise(model, &damping, manoeuvre, s.t, &s.angles[n..]) {
                Ok(l) => stability.push(l),
                Err(e) => {
                    stability_halt = Some(format!("at t = {:.6} s: {e}", s.t));
                    break;
                }
            }
            progress("linearisation", s.t / duration.max(f64::MIN_POSITIVE));
        }
    }
    Ok(Simulation {
        vehicle: vehicle.name.clone(),
        manoeuvre: manoeuvre.clone(),
        options: opts.clone(),
        units: n,
        independent: model
            .layout()
            .independent
            .iter()
            .map(|j| j.to_string())
            .collect(),
        samples,
        ik_stats,
        ik_halt,
        ik_seconds,
        closed,
        open,
        stability,
        stability_halt,
        stability_seconds: start.elapsed().as_secs_f64(),
    })
}
