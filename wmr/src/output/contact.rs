//! The contact figures in the outputs (docs/model.md §12): the CSV columns, the summary's
//! `traction` object, and the findings as lines for standard error.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::loads::contact::Contact;
use crate::loads::distribute::Distribution;
use crate::loads::path::{ContactRun, Finding, Noted};
use crate::sim::run::Simulation;

/// A finite number as a number, an infinite one as the string `"inf"` (JSON has none).
fn figure<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(*x)
    } else if x.is_nan() {
        s.serialize_str("nan")
    } else {
        s.serialize_str(if *x > 0.0 { "inf" } else { "-inf" })
    }
}

/// The name of a motor, canonical joint index: `tau_drive_i` or `tau_steer_i`.
pub fn motor_name(j: usize) -> String {
    format!("tau_{}_{}", ["drive", "steer"][j % 2], j / 2 + 1)
}

/// The name of a distribution on the command line and in the summary.
pub fn distribution_name(d: &Distribution) -> &'static str {
    match d {
        Distribution::MinimumNorm => "minimum-norm",
        Distribution::Weighted(_) => "weighted",
        Distribution::Traction => "traction",
    }
}

/// The contact columns of the CSV: `f_long_i`, `f_lat_i`, `normal_i`, `util_i`, i = 1..n.
pub fn header(n: usize) -> Vec<String> {
    ["f_long", "f_lat", "normal", "util"]
        .iter()
        .flat_map(|q| (1..=n).map(move |i| format!("{q}_{i}")))
        .collect()
}

/// One sample's contact cells, in the order of [`header`]; `inf` where util is infinite.
pub fn cells(contacts: &[Contact]) -> Vec<String> {
    let column = |f: fn(&Contact) -> f64| contacts.iter().map(move |c| f(c).to_string());
    column(|c| c.f_long)
        .chain(column(|c| c.f_lat))
        .chain(column(|c| c.normal))
        .chain(column(|c| c.util))
        .collect()
}

/// A peak and when it occurs.
#[derive(Debug, Clone, Serialize)]
pub struct Peak {
    /// The value.
    #[serde(serialize_with = "figure")]
    pub value: f64,
    /// Its sample time, s.
    #[serde(serialize_with = "figure")]
    pub t_s: f64,
}

/// A motor's peak torque against its limit.
#[derive(Debug, Clone, Serialize)]
pub struct MotorPeak {
    /// max |x_j|, N m.
    #[serde(serialize_with = "figure")]
    pub torque: f64,
    /// Its sample time, s.
    #[serde(serialize_with = "figure")]
    pub t_s: f64,
    /// The limit, N m; `null` when none.
    pub limit: Option<f64>,
}

/// Peak utilisation per wheel and peak torque per motor of one split.
#[derive(Debug, Clone, Serialize)]
pub struct SplitPeaks {
    /// Per unit (`unit_1`, ...): the largest util_i and its time.
    pub peak_utilisation: BTreeMap<String, Peak>,
    /// Per motor: the largest |x_j| and its time, and the limit.
    pub peak_torque: BTreeMap<String, MotorPeak>,
}

/// Repeated findings of one motor or unit: how often, first and worst.
#[derive(Debug, Clone, Serialize)]
pub struct Occurrences {
    /// `tau_drive_i` / `tau_steer_i`, or `unit_i`.
    pub name: String,
    /// Number of samples.
    pub samples: usize,
    /// First sample time, s.
    #[serde(serialize_with = "figure")]
    pub first_s: f64,
    /// The worst amount: N m beyond the limit, or the lowest normal load, N.
    #[serde(serialize_with = "figure")]
    pub worst: f64,
    /// Its sample time, s.
    #[serde(serialize_with = "figure")]
    pub worst_s: f64,
}

/// The summary's `traction` object (docs/model.md §12).
#[derive(Debug, Clone, Serialize)]
pub struct TractionSummary {
    /// `minimum-norm`, `weighted` or `traction`.
    pub distribution: String,
    /// The split in use.
    #[serde(flatten)]
    pub peaks: SplitPeaks,
    /// For `traction`: the same figures of the minimum-norm split.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub minimum_norm: Option<SplitPeaks>,
    /// Motors beyond their limits in the split in use (minimum-norm, weighted), N m.
    pub limit_exceeded: Vec<Occurrences>,
    /// Samples where no split meets the limits (traction): the motor and by how much, N m.
    pub infeasible: Vec<Occurrences>,
    /// Wheels lifting off (N_i <= 0): the lowest normal load, N.
    pub lift_off: Vec<Occurrences>,
    /// Samples where the cone solver did not converge, or the normal loads were undetermined.
    pub unsolved_samples: usize,
    /// Largest |primal - dual objective| of the cone programs (traction).
    #[serde(serialize_with = "figure")]
    pub max_duality_gap: f64,
    /// Wall time of the contact pass, s.
    #[serde(serialize_with = "figure")]
    pub run_time_s: f64,
    /// Every wheel that a split drives to util >= 1 (predicted slip), split in use first.
    pub slip: Vec<Slip>,
}

/// A wheel that a split drives to a friction utilisation of 1 or more (predicted slip).
#[derive(Debug, Clone, Serialize)]
pub struct Slip {
    /// The split: `minimum-norm`, `weighted` or `traction`.
    pub split: String,
    /// Whether it is the split the run used (else computed for comparison only).
    pub in_use: bool,
    /// `unit_i`.
    pub unit: String,
    /// The first sample time with util_i >= 1, s.
    #[serde(serialize_with = "figure")]
    pub first_s: f64,
    /// The number of samples with util_i >= 1.
    pub samples: usize,
    /// The largest util_i (`"inf"` where the wheel lifts off).
    #[serde(serialize_with = "figure")]
    pub peak: f64,
    /// Its sample time, s.
    #[serde(serialize_with = "figure")]
    pub peak_s: f64,
}

/// The wheels of one split's contacts (`contacts[k]` at `times[k]`) at util >= 1.
fn slips(split: &str, in_use: bool, times: &[f64], contacts: &[Vec<Contact>]) -> Vec<Slip> {
    let n = contacts.first().map_or(0, Vec::len);
    (0..n)
        .filter_map(|i| {
            let over: Vec<(f64, f64)> = contacts
                .iter()
                .zip(times)
                .map(|(c, &t)| (t, c[i].util))
                .filter(|&(_, u)| u >= 1.0)
                .collect();
            let &(first_s, _) = over.first()?;
            let (peak_s, peak) = over
                .iter()
                .copied()
                .fold(
                    (first_s, f64::NEG_INFINITY),
                    |a, p| if p.1 > a.1 { p } else { a },
                );
            Some(Slip {
                split: split.into(),
                in_use,
                unit: format!("unit_{}", i + 1),
                first_s,
                samples: over.len(),
                peak,
                peak_s,
            })
        })
        .collect()
}

/// Peaks of one split: `splits[k]` and `contacts[k]` at sample time `times[k]`.
fn peaks(
    times: &[f64],
    splits: &[&[f64]],
    contacts: &[Vec<Contact>],
    limits: &[Option<f64>],
) -> SplitPeaks {
    let n = limits.len() / 2;
    let best = |values: &mut dyn Iterator<Item = f64>| {
        values.zip(times).fold(
            (f64::NEG_INFINITY, 0.0),
            |a, (v, &t)| if v > a.0 { (v, t) } else { a },
        )
    };
    let peak_utilisation = (0..n)
        .map(|i| {
            let (value, t_s) = best(&mut contacts.iter().map(|c| c[i].util));
            (format!("unit_{}", i + 1), Peak { value, t_s })
        })
        .collect();
    let peak_torque = (0..2 * n)
        .map(|j| {
            let (torque, t_s) = best(&mut splits.iter().map(|x| x[j].abs()));
            (
                motor_name(j),
                MotorPeak {
                    torque,
                    t_s,
                    limit: limits[j],
                },
            )
        })
        .collect();
    SplitPeaks {
        peak_utilisation,
        peak_torque,
    }
}

/// Groups findings by motor or unit.
fn occurrences(
    findings: &[Noted],
    pick: impl Fn(&Finding) -> Option<(String, f64, bool)>,
) -> Vec<Occurrences> {
    let mut out: BTreeMap<String, Occurrences> = BTreeMap::new();
    for f in findings {
        let Some((name, amount, larger_is_worse)) = pick(&f.finding) else {
            continue;
        };
        let o = out.entry(name.clone()).or_insert(Occurrences {
            name,
            samples: 0,
            first_s: f.t,
            worst: amount,
            worst_s: f.t,
        });
        o.samples += 1;
        if (larger_is_worse && amount > o.worst) || (!larger_is_worse && amount < o.worst) {
            o.worst = amount;
            o.worst_s = f.t;
        }
    }
    out.into_values().collect()
}

/// The summary's `traction` object of a simulation with a contact pass.
pub fn summary(sim: &Simulation, run: &ContactRun) -> TractionSummary {
    let times: Vec<f64> = sim.samples.iter().map(|s| s.t).collect();
    let splits: Vec<&[f64]> = sim.samples.iter().map(|s| s.split.as_slice()).collect();
    let minimum_norm = run.minimum_norm.as_ref().map(|mn| {
        let x: Vec<&[f64]> = mn.splits.iter().map(Vec::as_slice).collect();
        peaks(&times, &x, &mn.contacts, &run.limits)
    });
    let name = distribution_name(&sim.options.distribution);
    TractionSummary {
        distribution: name.into(),
        peaks: peaks(&times, &splits, &run.contacts, &run.limits),
        minimum_norm,
        limit_exceeded: occurrences(&run.findings, |f| match *f {
            Finding::LimitExceeded { motor, excess } => Some((motor_name(motor), excess, true)),
            _ => None,
        }),
        infeasible: occurrences(&run.findings, |f| match *f {
            Finding::Infeasible { motor, excess } => Some((motor_name(motor), excess, true)),
            _ => None,
        }),
        lift_off: occurrences(&run.findings, |f| match *f {
            Finding::LiftOff { unit, normal } => {
                Some((format!("unit_{}", unit + 1), normal, false))
            }
            _ => None,
        }),
        unsolved_samples: run
            .findings
            .iter()
            .filter(|f| matches!(f.finding, Finding::NotSolved | Finding::Undetermined))
            .count(),
        max_duality_gap: run.max_gap,
        run_time_s: run.seconds,
        slip: slips(name, true, &times, &run.contacts)
            .into_iter()
            .chain(run.minimum_norm.iter().flat_map(|mn| {
                slips(
                    distribution_name(&Distribution::MinimumNorm),
                    false,
                    &times,
                    &mn.contacts,
                )
            }))
            .collect(),
    }
}

/// One line on a wheel driven to util >= 1: when first, how often, the peak and when.
fn slip_line(s: &TractionSummary, w: &Slip) -> String {
    let unit = w.unit.replace('_', " ");
    let hint = if w.in_use && s.distribution != "traction" {
        "; the traction split (--distribution traction) may keep it from slipping".to_string()
    } else if w.in_use {
        String::new()
    } else {
        let kept = s
            .peaks
            .peak_utilisation
            .get(&w.unit)
            .map_or(f64::NAN, |p| p.value);
        format!(
            "; the {} split in use keeps it at {kept:.3}",
            s.distribution
        )
    };
    format!(
        "{unit} {} with the {} split{}: friction utilisation at least 1 from t = {:.2} s ({} sample{}), peak {:.3} at t = {:.2} s{hint}",
        if w.in_use { "slips" } else { "would slip" },
        w.split,
        if w.in_use { "" } else { " (computed for comparison)" },
        w.first_s,
        w.samples,
        if w.samples == 1 { "" } else { "s" },
        w.peak,
        w.peak_s
    )
}

/// Lines for standard error on what the contact pass found: wheels slipping, limits
/// exceeded, infeasible samples, lift-off (docs/model.md §12); none when nothing was found.
pub fn report_lines(s: &TractionSummary) -> Vec<String> {
    let mut out: Vec<String> = s.slip.iter().map(|w| slip_line(s, w)).collect();
    for o in &s.limit_exceeded {
        out.push(format!(
            "{} split: {} exceeds its limit at {} samples from t = {:.2} s, by up to {:.4} N m at t = {:.2} s",
            s.distribution, o.name, o.samples, o.first_s, o.worst, o.worst_s
        ));
    }
    for o in &s.infeasible {
        out.push(format!(
            "traction split: no split meets the motor limits at {} samples from t = {:.2} s; the least excess, {} by up to {:.4} N m at t = {:.2} s, is used",
            o.samples, o.first_s, o.name, o.worst, o.worst_s
        ));
    }
    for o in &s.lift_off {
        out.push(format!(
            "{} lifts off (normal load <= 0) at {} samples from t = {:.2} s, down to {:.3} N at t = {:.2} s",
            o.name, o.samples, o.first_s, o.worst, o.worst_s
        ));
    }
    if s.unsolved_samples > 0 {
        out.push(format!(
            "traction split: the minimum-norm split is used at {} samples where the cone program was not solved or the normal loads are undetermined",
            s.unsolved_samples
        ));
    }
    out
}
