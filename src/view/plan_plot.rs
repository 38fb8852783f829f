//! The plan figure (docs/model.md §20): sdot along the path under the limit curve of each
//! family of constraints, and the friction utilisation of every wheel along the plan.

use std::path::{Path, PathBuf};

use super::panel::{Panel, Series};
use super::plot::{write_figure, PlotError};
use wmr::plan::Plan;

/// A panel over the path's length.
fn panel(plan: &Plan, title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        y_label: y_label.into(),
        series,
        log: false,
        reference: None,
        t_range: (0.0, plan.length),
        x_label: "s (arc length, m)",
        y_include: None,
        layered: false,
    }
}

/// The panels: sdot and the limit curves (clipped at twice the plan's peak, where a family
/// hardly bounds the speed), then util_i.
pub fn figure(plan: &Plan, vehicle: &str, manoeuvre: &str) -> (String, Vec<Panel>) {
    let peak = plan.points.iter().map(|p| p.sdot).fold(0.0, f64::max);
    let cap = 2.0 * peak.max(f64::MIN_POSITIVE);
    let along = |values: &[f64]| -> Vec<(f64, f64)> {
        plan.points
            .iter()
            .zip(values)
            .filter(|(_, v)| v.is_finite())
            .map(|(p, v)| (p.s, v.min(cap)))
            .collect()
    };
    let sdot: Vec<f64> = plan.points.iter().map(|p| p.sdot).collect();
    let mut series = vec![Series {
        label: format!("plan (T = {:.3} s)", plan.time),
        points: along(&sdot),
    }];
    for (name, curve) in ["friction cones", "motor torque limits", "rate limits"]
        .iter()
        .zip(plan.limit_curves())
    {
        let points = along(&curve);
        if !points.is_empty() {
            series.push(Series {
                label: format!("limit of the {name} alone"),
                points,
            });
        }
    }
    let mut speed = panel(
        plan,
        "sdot along the path, and what each family of constraints allows alone",
        "sdot (m/s in the path metric)",
        series,
    );
    speed.y_include = Some((0.0, 1.1 * peak));
    let n = plan.points.first().map_or(0, |p| p.util.len());
    let util = (0..n)
        .map(|i| {
            let values: Vec<f64> = plan.points.iter().map(|p| p.util[i]).collect();
            let peak = values.iter().copied().fold(0.0, f64::max);
            Series {
                label: format!("wheel {} (peak {peak:.3})", i + 1),
                points: along(&values),
            }
        })
        .collect();
    let mut util = panel(
        plan,
        "Friction utilisation |F_i| / (mu N_i) along the plan",
        "utilisation",
        util,
    );
    util.reference = Some((1.0, "util = 1 (slip)".into()));
    util.layered = true;
    let title = format!(
        "Plan. Path of manoeuvre {manoeuvre}, vehicle {vehicle}: {:.3} s instead of {} s, K = {}",
        plan.time, plan.duration, plan.intervals
    );
    (title, vec![speed, util])
}

/// Writes `plan.png` and `plan.svg` into a folder.
pub fn write(
    dir: &Path,
    plan: &Plan,
    vehicle: &str,
    manoeuvre: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let (title, panels) = figure(plan, vehicle, manoeuvre);
    write_figure(dir, "plan", &title, &panels, 1, (1400, 1100))
}
