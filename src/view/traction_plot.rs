//! The traction figure (docs/model.md §12): the friction utilisation of every wheel over
//! time, minimum-norm against the split in use, with the line util = 1, and the motor
//! torques against their limits; drawn in the style of Figure 4.

use super::panel::{Panel, Series};
use super::torque_unit::{in_torque_unit, torque_text};
use wmr::loads::contact::Contact;
use wmr::output::contact::distribution_name;
use wmr::sim::run::Simulation;

/// A panel over the manoeuvre's duration, with a reference line where given.
fn panel(
    sim: &Simulation,
    title: String,
    y_label: &str,
    series: Vec<Series>,
    line: Option<(f64, String)>,
) -> Panel {
    Panel {
        title,
        y_label: y_label.into(),
        series,
        log: false,
        reference: line,
        t_range: (0.0, sim.manoeuvre.duration),
        x_label: "t (s)",
        y_include: None,
        layered: false,
    }
}

/// util_i of every wheel; an infinite one (lift-off) is left out of the curve.
fn utilisation(sim: &Simulation, contacts: &[Vec<Contact>]) -> Vec<Series> {
    (0..sim.units)
        .map(|i| {
            let peak = contacts.iter().map(|c| c[i].util).fold(0.0, f64::max);
            Series {
                label: format!("wheel {} (peak {peak:.3})", i + 1),
                points: sim
                    .samples
                    .iter()
                    .zip(contacts)
                    .map(|(s, c)| (s.t, c[i].util))
                    .collect(),
            }
        })
        .collect()
}

/// The torques of the drive (`kind` 0) or steering (1) motors of the split in use: |x_j| in
/// the run's own unit where the motors share one limit or have none (the limit drawn where
/// the torques come within half of it), else |x_j| / limit_j.
fn torque_panel(sim: &Simulation, limits: &[Option<f64>], kind: usize, name: &str) -> Panel {
    let what = ["Drive", "Steering"][kind];
    let mine: Vec<Option<f64>> = limits.iter().skip(kind).step_by(2).copied().collect();
    let shared = match mine.first() {
        Some(&first) if mine.iter().all(|l| *l == first) => Some(first),
        _ => None,
    };
    let series: Vec<Series> = (0..sim.units)
        .map(|i| {
            let j = 2 * i + kind;
            let scale = if shared.is_some() {
                1.0
            } else {
                limits[j].unwrap_or(1.0)
            };
            let peak = sim
                .samples
                .iter()
                .map(|s| s.split[j].abs())
                .fold(0.0, f64::max);
            Series {
                label: format!(
                    "{} {} (peak {})",
                    ["drive", "steer"][kind],
                    i + 1,
                    torque_text(peak)
                ),
                points: sim
                    .samples
                    .iter()
                    .map(|s| (s.t, s.split[j].abs() / scale))
                    .collect(),
            }
        })
        .collect();
    let peak = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(0.0, f64::max);
    let mut p = panel(
        sim,
        format!("{what} motor torques, {name} split"),
        "|torque| (N m)",
        series,
        None,
    );
    match shared {
        Some(Some(limit)) => {
            p.title = format!(
                "{what} motor torques, {name} split: peak {:.1} % of the limit {}",
                100.0 * peak / limit,
                torque_text(limit)
            );
            if peak >= 0.5 * limit {
                p.reference = Some((limit, format!("limit {}", torque_text(limit))));
            }
        }
        Some(None) => p.title = format!("{what} motor torques (no limits), {name} split"),
        None => {
            p.title = format!("{what} motor torques against their limits, {name} split");
            p.y_label = "|torque| / limit".into();
            if peak >= 0.5 {
                p.reference = Some((1.0, "limit".into()));
            }
        }
    }
    in_torque_unit(p)
}

/// The traction figure's title and panels, where the simulation has contact figures:
/// utilisation on a scale of its own (util = 1 drawn where the peak comes within half of it),
/// the motor torques in the run's own unit.
pub fn figure(sim: &Simulation) -> Option<(String, Vec<Panel>)> {
    let run = sim.contact.as_ref()?;
    let name = distribution_name(&sim.options.distribution);
    let mut panels = Vec::new();
    let mut util_panel = |split: &str, contacts: &[Vec<Contact>]| {
        panels.push(panel(
            sim,
            format!("Friction utilisation |F_i| / (mu N_i), {split} split"),
            "utilisation",
            utilisation(sim, contacts),
            None,
        ))
    };
    if let Some(mn) = &run.minimum_norm {
        util_panel("minimum-norm", &mn.contacts);
    }
    util_panel(name, &run.contacts);
    // The utilisation panels share one scale, so that the two splits compare at a glance.
    let finite = panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)))
        .filter(|u| u.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), u| {
        (lo.min(u), hi.max(u))
    });
    // Curves widest first: where the traction split equalises the wheels they coincide.
    for p in &mut panels {
        p.layered = true;
        if lo <= hi {
            p.y_include = Some((lo.min(0.0), hi));
        }
        // Each panel's title names its own split's peak; the scale is the shared one.
        let own = p
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .filter(|u| u.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if hi >= 0.5 {
            p.reference = Some((1.0, "util = 1 (slip)".into()));
        } else if own.is_finite() {
            p.title += &format!(": peak {own:.3}, slip at 1");
        }
    }
    for kind in [0, 1] {
        panels.push(torque_panel(sim, &run.limits, kind, name));
    }
    let title = format!(
        "Traction. Manoeuvre {}, vehicle {}: friction utilisation and motor torques",
        sim.manoeuvre.name, sim.vehicle
    );
    Some((title, panels))
}
