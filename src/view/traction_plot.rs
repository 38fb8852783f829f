//! The traction figure (docs/model.md §12): the friction utilisation of every wheel over
//! time, minimum-norm against the split in use, with the line util = 1, and the motor
//! torques against their limits; drawn in the style of Figure 4.

use super::panel::{Panel, Series};
use wmr::sim::contact::Contact;
use wmr::sim::contact_output::distribution_name;
use wmr::sim::run::Simulation;

/// A panel over the manoeuvre's duration with a reference line.
fn panel(
    sim: &Simulation,
    title: String,
    y_label: &str,
    series: Vec<Series>,
    line: (f64, String),
) -> Panel {
    Panel {
        title,
        y_label: y_label.into(),
        series,
        log: false,
        reference: Some(line),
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

/// |x_j| / limit_j of the drive (`kind` 0) or steering (1) motors of the split in use.
fn torques(sim: &Simulation, limits: &[Option<f64>], kind: usize) -> Vec<Series> {
    (0..sim.units)
        .map(|i| {
            let j = 2 * i + kind;
            let scale = limits[j].unwrap_or(1.0);
            let peak = sim
                .samples
                .iter()
                .map(|s| s.split[j].abs())
                .fold(0.0, f64::max);
            Series {
                label: format!(
                    "{} {} (peak {peak:.2} N m)",
                    ["drive", "steer"][kind],
                    i + 1
                ),
                points: sim
                    .samples
                    .iter()
                    .map(|s| (s.t, s.split[j].abs() / scale))
                    .collect(),
            }
        })
        .collect()
}

/// The traction figure's title and panels, where the simulation has contact figures.
pub fn figure(sim: &Simulation) -> Option<(String, Vec<Panel>)> {
    let run = sim.contact.as_ref()?;
    let name = distribution_name(&sim.options.distribution);
    let slip = || (1.0, "util = 1 (slip)".to_string());
    let mut panels = Vec::new();
    if let Some(mn) = &run.minimum_norm {
        panels.push(panel(
            sim,
            "Friction utilisation |F_i| / (mu N_i), minimum-norm split".into(),
            "utilisation",
            utilisation(sim, &mn.contacts),
            slip(),
        ));
    }
    panels.push(panel(
        sim,
        format!("Friction utilisation |F_i| / (mu N_i), {name} split"),
        "utilisation",
        utilisation(sim, &run.contacts),
        slip(),
    ));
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
            p.y_include = Some((lo, hi));
        }
    }
    let limited = |kind: usize| run.limits.iter().skip(kind).step_by(2).all(Option::is_some);
    for (kind, what) in [(0, "Drive"), (1, "Steering")] {
        let mut p = panel(
            sim,
            format!("{what} motor torques against their limits, {name} split"),
            "|torque| / limit",
            torques(sim, &run.limits, kind),
            (1.0, "limit".to_string()),
        );
        if !limited(kind) {
            p.y_label = "|torque| (N m)".into();
            p.reference = None;
        }
        panels.push(p);
    }
    let title = format!(
        "Traction. Manoeuvre {}, vehicle {}: friction utilisation and motor torques",
        sim.manoeuvre.name, sim.vehicle
    );
    Some((title, panels))
}
