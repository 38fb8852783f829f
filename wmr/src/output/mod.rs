//! The files of a simulation: `timeseries.csv` (one row per sample) and `summary.json`, with
//! the contact figures among them (`contact`).

pub mod contact;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::sim::coordinates::Coordinates;
use crate::sim::error::Stop;
use crate::sim::integrate::Stats;
use crate::sim::run::{ForwardRun, Simulation};
use crate::sim::stability::Linearisation;

/// Figures of the summary as JSON: a finite number as a number, an infinite or undefined
/// one as the string `"inf"`, `"-inf"` or `"nan"` (JSON has no such numbers, and `null`
/// would hide what happened).
mod figures {
    use std::collections::BTreeMap;

    use serde::ser::{SerializeMap, SerializeSeq};
    use serde::Serializer;

    fn text(x: f64) -> &'static str {
        if x.is_nan() {
            "nan"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        }
    }

    pub fn number<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_str(text(*x))
        }
    }

    struct Figure(f64);

    impl serde::Serialize for Figure {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            number(&self.0, s)
        }
    }

    pub fn optional<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match x {
            Some(x) => number(x, s),
            None => s.serialize_none(),
        }
    }

    pub fn map<S: Serializer>(m: &BTreeMap<String, f64>, s: S) -> Result<S::Ok, S::Error> {
        let mut out = s.serialize_map(Some(m.len()))?;
        for (k, v) in m {
            out.serialize_entry(k, &Figure(*v))?;
        }
        out.end()
    }

    pub fn pairs<S: Serializer>(v: &[[f64; 2]], s: S) -> Result<S::Ok, S::Error> {
        let mut out = s.serialize_seq(Some(v.len()))?;
        for p in v {
            out.serialize_element(&[Figure(p[0]), Figure(p[1])])?;
        }
        out.end()
    }
}

/// The open-loop threshold of docs/model.md §8: report when |forward - inverse| first exceeds it, rad.
pub const OPEN_LOOP_THRESHOLD: f64 = 1e-6;

/// The horizon over which the open-loop difference is also reported, s.
pub const OPEN_LOOP_HORIZON: f64 = 5.0;

/// Names of the 2n angles: theta_1..theta_n, psi_1..psi_n.
pub fn angle_names(n: usize) -> Vec<String> {
    (1..=n)
        .map(|i| format!("theta_{i}"))
        .chain((1..=n).map(|i| format!("psi_{i}")))
        .collect()
}

/// The CSV header (docs/model.md §8 outputs): pose, angles, rates, w, theta_ddot_a, tau, the split,
/// the closed-loop forward angles and differences, the open-loop differences.
pub fn csv_header(n: usize) -> Vec<String> {
    csv_header_in(n, Coordinates::Joints)
}

/// The CSV header in the given coordinates: the generalized accelerations and forces are
/// `theta_ddot_a1..3`, `tau_1..3` in joint coordinates and `w_dot, v_x_dot, v_y_dot`,
/// `tau_w, tau_vx, tau_vy` in platform coordinates (docs/model.md §10).
pub fn csv_header_in(n: usize, coordinates: Coordinates) -> Vec<String> {
    let names = angle_names(n);
    let mut h: Vec<String> = ["t", "X", "Y", "beta"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(names.iter().cloned());
    h.extend((1..=n).map(|i| format!("theta_dot_{i}")));
    h.extend((1..=n).map(|i| format!("psi_dot_{i}")));
    h.push("w".into());
    h.extend(coordinates.acceleration_names().map(String::from));
    h.extend(coordinates.force_names().map(String::from));
    h.extend((1..=n).map(|i| format!("tau_drive_{i}")));
    h.extend((1..=n).map(|i| format!("tau_steer_{i}")));
    h.extend(names.iter().map(|s| format!("fd_{s}")));
    h.extend(names.iter().map(|s| format!("err_{s}")));
    h.extend(names.iter().map(|s| format!("ol_err_{s}")));
    h
}

/// The time series as CSV text: one row per inverse-kinematics sample; forward-dynamics
/// columns are empty after a run stopped, and `ol_err_*` where the generalized forces' open
/// loop is not run. The motors' open-loop differences `olm_err_*` come last, where that open
/// loop is run.
pub fn csv(sim: &Simulation) -> String {
    let n = sim.units;
    let mut header = csv_header_in(n, sim.coordinates);
    if sim.contact.is_some() {
        header.extend(crate::output::contact::header(n));
    }
    if sim.open_motors.is_some() {
        header.extend(angle_names(n).iter().map(|s| format!("olm_err_{s}")));
    }
    let mut out = header.join(",");
    out.push('\n');
    let closed = sim.closed.differences(&sim.samples);
    let differences = |run: &Option<ForwardRun>| {
        run.as_ref()
            .map(|r| r.differences(&sim.samples))
            .unwrap_or_default()
    };
    let (open, motors) = (differences(&sim.open), differences(&sim.open_motors));
    for (k, s) in sim.samples.iter().enumerate() {
        let mut row: Vec<String> = Vec::with_capacity(8 * n + 14);
        row.push(format!("{}", s.t));
        row.extend(s.pose.iter().map(|v| v.to_string()));
        row.extend(s.angles.iter().map(|v| v.to_string()));
        row.extend(s.rates.iter().map(|v| v.to_string()));
        row.push(s.w.to_string());
        row.extend(s.point.accelerations.iter().map(|v| v.to_string()));
        row.extend(s.point.tau.iter().map(|v| v.to_string()));
        row.extend((0..n).map(|i| s.split[2 * i].to_string()));
        row.extend((0..n).map(|i| s.split[2 * i + 1].to_string()));
        let cell = |v: Option<&Vec<f64>>| -> Vec<String> {
            match v {
                Some(v) => v.iter().map(|x| x.to_string()).collect(),
                None => vec![String::new(); 2 * n],
            }
        };
        row.extend(cell(sim.closed.angles.get(k)));
        row.extend(cell(closed.get(k)));
        row.extend(cell(open.get(k)));
        if let Some(c) = &sim.contact {
            row.extend(crate::output::contact::cells(&c.contacts[k]));
        }
        if sim.open_motors.is_some() {
            row.extend(cell(motors.get(k)));
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

/// A forward-dynamics run in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// max |forward - inverse| per angle over the samples reached, rad.
    #[serde(serialize_with = "figures::map")]
    pub max_abs_difference: BTreeMap<String, f64>,
    /// The largest of them, rad.
    #[serde(serialize_with = "figures::number")]
    pub max_abs_difference_all: f64,
    /// The largest over t <= 5 s, rad.
    #[serde(serialize_with = "figures::number")]
    pub max_abs_difference_first_5s: f64,
    /// The first sample time at which any difference exceeds 1e-6 rad, s.
    #[serde(rename = "first_sample_above_1e-6_s")]
    #[serde(serialize_with = "figures::optional")]
    pub first_sample_above: Option<f64>,
    /// That time refined by log-linear interpolation between the bracketing samples, s.
    #[serde(rename = "first_above_1e-6_s")]
    #[serde(serialize_with = "figures::optional")]
    pub first_above: Option<f64>,
    /// The last sample time reached, s.
    #[serde(serialize_with = "figures::number")]
    pub reached_s: f64,
    /// Why the run stopped before the end, if it did.
    pub stopped: Option<String>,
    /// Integrator statistics.
    pub integrator: Stats,
    /// Wall time, s.
    #[serde(serialize_with = "figures::number")]
    pub run_time_s: f64,
}

fn run_summary(sim: &Simulation, run: &ForwardRun) -> RunSummary {
    let n = sim.units;
    let mut names = angle_names(n);
    let mut diffs = run.differences(&sim.samples);
    if sim.coordinates == Coordinates::Platform {
        // In platform coordinates the comparison covers the pose too (docs/model.md §10).
        names.extend(["X", "Y", "beta"].map(String::from));
        for (d, p) in diffs.iter_mut().zip(run.pose_differences(&sim.samples)) {
            d.extend(p);
        }
    }
    let mut max = vec![0.0f64; names.len()];
    let mut first5 = 0.0f64;
    let mut worst = Vec::with_capacity(diffs.len());
    for (k, d) in diffs.iter().enumerate() {
        let mut w = 0.0f64;
        for (m, v) in max.iter_mut().zip(d) {
            *m = m.max(v.abs());
            w = w.max(v.abs());
        }
        if sim.samples[k].t <= OPEN_LOOP_HORIZON + 1e-9 {
            first5 = first5.max(w);
        }
        worst.push(w);
    }
    let above = worst.iter().position(|w| *w > OPEN_LOOP_THRESHOLD);
    let refined = above.map(|k| {
        if k == 0 || worst[k - 1] <= 0.0 {
            sim.samples[k].t
        } else {
            let (t0, t1) = (sim.samples[k - 1].t, sim.samples[k].t);
            let (e0, e1) = (worst[k - 1].ln(), worst[k].ln());
            t0 + (t1 - t0) * (OPEN_LOOP_THRESHOLD.ln() - e0) / (e1 - e0)
        }
    });
    RunSummary {
        max_abs_difference: names.into_iter().zip(max.iter().copied()).collect(),
        max_abs_difference_all: max.iter().copied().fold(0.0, f64::max),
        max_abs_difference_first_5s: first5,
        first_sample_above: above.map(|k| sim.samples[k].t),
        first_above: refined,
        reached_s: run
            .angles
            .len()
            .checked_sub(1)
            .map(|k| sim.samples[k].t)
            .unwrap_or(0.0),
        stopped: run.halt.as_ref().map(|h| h.to_string()),
        integrator: run.stats,
        run_time_s: run.seconds,
    }
}

/// The linearised growth rate along the path.
#[derive(Debug, Clone, Serialize)]
pub struct GrowthSummary {
    /// The largest real part of the eigenvalues over the path, 1/s.
    #[serde(serialize_with = "figures::number")]
    pub max_real_part: f64,
    /// Where it occurs, s.
    #[serde(serialize_with = "figures::number")]
    pub at_s: f64,
    /// The smallest of the per-time largest real parts, 1/s.
    #[serde(serialize_with = "figures::number")]
    pub min_over_path: f64,
    /// (t, largest real part) at each linearisation.
    #[serde(serialize_with = "figures::pairs")]
    pub samples: Vec<[f64; 2]>,
    /// Why a linearisation failed, if one did.
    pub stopped: Option<String>,
    /// Wall time, s.
    #[serde(serialize_with = "figures::number")]
    pub run_time_s: f64,
}

/// Peak torques before and after distribution.
#[derive(Debug, Clone, Serialize)]
pub struct PeakTorques {
    /// max |tau_k| of the generalized torques (32), N m.
    #[serde(serialize_with = "figures::map")]
    pub independent: BTreeMap<String, f64>,
    /// max |x_j| of the minimum-norm split (38), N m.
    #[serde(serialize_with = "figures::map")]
    pub actuators: BTreeMap<String, f64>,
    /// The largest of `independent`, N m.
    #[serde(serialize_with = "figures::number")]
    pub max_independent: f64,
    /// The largest of `actuators`, N m.
    #[serde(serialize_with = "figures::number")]
    pub max_actuator: f64,
}

/// The inverse-kinematics pass in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct IkSummary {
    /// Samples computed.
    pub samples: usize,
    /// Why it stopped early, if it did.
    pub stopped: Option<String>,
    /// Integrator statistics.
    pub integrator: Stats,
    /// Wall time of IK, ID and the split, s.
    #[serde(serialize_with = "figures::number")]
    pub run_time_s: f64,
}

/// The ground of a run (docs/model.md §19): level is slope 0.
#[derive(Debug, Clone, Serialize)]
pub struct GroundSummary {
    /// alpha, degrees.
    #[serde(serialize_with = "figures::number")]
    pub slope_deg: f64,
    /// The direction it descends towards, degrees from the X axis.
    #[serde(serialize_with = "figures::number")]
    pub downhill_deg: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The generalized speeds used: `joints` or `platform` (docs/model.md §10).
    pub coordinates: Coordinates,
    /// The vehicle's name.
    pub vehicle: String,
    /// The manoeuvre's name.
    pub manoeuvre: String,
    /// The backend.
    pub backend: String,
    /// The last sample time, s.
    #[serde(serialize_with = "figures::number")]
    pub duration_s: f64,
    /// The sample interval, s.
    #[serde(serialize_with = "figures::number")]
    pub dt_s: f64,
    /// The forward-dynamics integrator.
    pub integrator: crate::sim::integrate::Integrator,
    /// Its tolerances (Dormand-Prince) or step (RK4).
    #[serde(serialize_with = "figures::number")]
    pub rtol: f64,
    /// Absolute tolerance.
    #[serde(serialize_with = "figures::number")]
    pub atol: f64,
    /// RK4 step, s.
    #[serde(serialize_with = "figures::number")]
    pub step_s: f64,
    /// Computed-torque gains.
    #[serde(serialize_with = "figures::number")]
    pub kp: f64,
    /// Computed-torque gains.
    #[serde(serialize_with = "figures::number")]
    pub kd: f64,
    /// The ground the manoeuvre was driven on (docs/model.md §19).
    pub ground: GroundSummary,
    /// The inverse-kinematics pass.
    pub inverse_kinematics: IkSummary,
    /// Closed-loop forward dynamics.
    pub closed_loop: RunSummary,
    /// Open-loop forward dynamics with the generalized forces held (docs/model.md §8), where run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub open_loop: Option<RunSummary>,
    /// Open-loop forward dynamics with the 2n motor torques held (docs/model.md §8), where run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub open_loop_motors: Option<RunSummary>,
    /// The growth rate of the linearised open loop with the generalized forces held, where run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub growth_rate: Option<GrowthSummary>,
    /// The growth rate of the linearised open loop with the motor torques held, where run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub growth_rate_motors: Option<GrowthSummary>,
    /// Peak torques.
    pub peak_torque: PeakTorques,
    /// Wall times of the phases and of the whole command, s.
    #[serde(serialize_with = "figures::map")]
    pub run_time_s: BTreeMap<String, f64>,
    /// Contact figures (docs/model.md §12), where the vehicle file has their keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub traction: Option<crate::output::contact::TractionSummary>,
}

/// The growth rates of one open loop's linearisations.
fn growth_summary(
    sim: &Simulation,
    stability: &[Linearisation],
    halt: &Option<Stop>,
) -> GrowthSummary {
    let growth: Vec<[f64; 2]> = stability.iter().map(|l| [l.t, l.growth_rate]).collect();
    let (at, max_re) = growth.iter().fold((0.0, f64::NEG_INFINITY), |acc, g| {
        if g[1] > acc.1 {
            (g[0], g[1])
        } else {
            acc
        }
    });
    GrowthSummary {
        max_real_part: max_re,
        at_s: at,
        min_over_path: growth.iter().map(|g| g[1]).fold(f64::INFINITY, f64::min),
        samples: growth,
        stopped: match halt {
            Some(h) => Some(h.to_string()),
            None if !sim.manoeuvre.ground.is_level() => Some(
                "not linearised on a slope: the heading enters the dynamics through g_B \
                 (docs/model.md §19)"
                    .into(),
            ),
            None => None,
        },
        run_time_s: sim.stability_seconds,
    }
}

/// The summary of a simulation.
pub fn summary(sim: &Simulation, backend: &str) -> Summary {
    let n = sim.units;
    let mut independent = [0.0f64; 3];
    let mut actuators = vec![0.0f64; 2 * n];
    for s in &sim.samples {
        for (m, v) in independent.iter_mut().zip(&s.point.tau) {
            *m = m.max(v.abs());
        }
        for (m, v) in actuators.iter_mut().zip(&s.split) {
            *m = m.max(v.abs());
        }
    }
    let actuator_names = (0..2 * n).map(|c| {
        if c % 2 == 0 {
            format!("tau_drive_{}", c / 2 + 1)
        } else {
            format!("tau_steer_{}", c / 2 + 1)
        }
    });
    let mut times = BTreeMap::new();
    times.insert("inverse".to_string(), sim.ik_seconds);
    times.insert("closed_loop".to_string(), sim.closed.seconds);
    if let Some(open) = &sim.open {
        times.insert("open_loop".to_string(), open.seconds);
    }
    if let Some(open) = &sim.open_motors {
        times.insert("open_loop_motors".to_string(), open.seconds);
    }
    times.insert("stability".to_string(), sim.stability_seconds);
    let o = &sim.options;
    Summary {
        coordinates: sim.coordinates,
        vehicle: sim.vehicle.clone(),
        manoeuvre: sim.manoeuvre.name.clone(),
        backend: backend.to_string(),
        duration_s: sim.samples.last().map(|s| s.t).unwrap_or(0.0),
        dt_s: o.dt,
        integrator: o.integrator,
        rtol: o.rtol,
        atol: o.atol,
        step_s: o.step,
        kp: o.kp,
        kd: o.kd,
        ground: GroundSummary {
            slope_deg: sim.manoeuvre.ground.slope_degrees(),
            downhill_deg: sim.manoeuvre.ground.downhill_degrees(),
        },
        inverse_kinematics: IkSummary {
            samples: sim.samples.len(),
            stopped: sim.ik_halt.as_ref().map(|h| h.to_string()),
            integrator: sim.ik_stats,
            run_time_s: sim.ik_seconds,
        },
        closed_loop: run_summary(sim, &sim.closed),
        open_loop: sim.open.as_ref().map(|run| run_summary(sim, run)),
        open_loop_motors: sim.open_motors.as_ref().map(|run| run_summary(sim, run)),
        growth_rate: sim
            .open
            .is_some()
            .then(|| growth_summary(sim, &sim.stability, &sim.stability_halt)),
        growth_rate_motors: sim
            .open_motors
            .is_some()
            .then(|| growth_summary(sim, &sim.stability_motors, &sim.stability_motors_halt)),
        peak_torque: PeakTorques {
            independent: sim
                .coordinates
                .force_names()
                .map(String::from)
                .into_iter()
                .zip(independent)
                .collect(),
            max_independent: independent.iter().copied().fold(0.0, f64::max),
            max_actuator: actuators.iter().copied().fold(0.0, f64::max),
            actuators: actuator_names.zip(actuators).collect(),
        },
        run_time_s: times,
        traction: sim
            .contact
            .as_ref()
            .map(|c| crate::output::contact::summary(sim, c)),
    }
}

/// A file of the outputs that could not be written.
#[derive(Debug)]
pub struct WriteError {
    /// The file.
    pub file: PathBuf,
    /// The operating system's error.
    pub error: std::io::Error,
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.file.display(), self.error)
    }
}

impl std::error::Error for WriteError {}

/// Writes a file atomically (beside it, then renamed into place).
fn write_file(file: PathBuf, text: &str) -> Result<PathBuf, WriteError> {
    match wmr_files::write_atomic(&file, text.as_bytes()) {
        Ok(()) => Ok(file),
        Err(e) => Err(WriteError {
            file: e.file,
            error: e.error,
        }),
    }
}

/// Writes `timeseries.csv` into a folder.
pub fn write_csv(sim: &Simulation, dir: &Path) -> Result<PathBuf, WriteError> {
    write_file(dir.join("timeseries.csv"), &csv(sim))
}

/// Writes `summary.json` into a folder.
pub fn write_summary(summary: &Summary, dir: &Path) -> Result<PathBuf, WriteError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| WriteError {
        file: dir.join("summary.json"),
        error: e.into(),
    })?;
    write_file(dir.join("summary.json"), &(text + "\n"))
}

/// An output folder written whole: every file goes into `.NAME.partial-PID` beside the
/// target, which replaces the target only on commit, and only when the target is absent,
/// empty or an earlier run's (its marker file `.wmr-output`), unless forced (see `wmr-files`).
pub use wmr_files::Staging;
