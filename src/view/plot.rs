//! The paper's Figure 4 (the inverse-kinematics and -dynamics path and the load
//! distribution) and Figure 5 (forward - inverse angle difference) as PNG and SVG.
//!
//! Text is set in DejaVu Sans (carried by the `dejavu` crate), or in the
//! TrueType font that `WMR_FONT` names.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use wmr::sim::coordinates::Coordinates;
use wmr::sim::distribute::Distribution;
use wmr::sim::error::Stop;
use wmr::sim::output::{angle_names, OPEN_LOOP_THRESHOLD};
use wmr::sim::run::{ForwardRun, Simulation};

pub use super::panel::{Panel, Series};

const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Registers the plots' font once: the TrueType file `WMR_FONT` names, else the
/// DejaVu Sans face the `dejavu` crate carries.
pub fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<Result<(), PlotError>> = OnceLock::new();
    FONT.get_or_init(|| {
        let bytes: &'static [u8] = match std::env::var_os("WMR_FONT") {
            Some(path) => {
                let data = std::fs::read(&path).map_err(|e| PlotError::FontFile {
                    file: PathBuf::from(&path),
                    reason: e.to_string(),
                })?;
                Box::leak(data.into_boxed_slice())
            }
            None => dejavu::sans::regular(),
        };
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| PlotError::BadFont)
    })
    .clone()
}

/// Why a figure could not be written.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// The font file `WMR_FONT` names cannot be read.
    FontFile {
        /// The file.
        file: PathBuf,
        /// The reading error.
        reason: String,
    },
    /// The font is not a usable TrueType font.
    BadFont,
    /// A figure's file could not be written (e.g. a full disk).
    Write {
        /// The figure's file.
        file: PathBuf,
        /// The operating system's error.
        reason: String,
    },
    /// The drawing backend failed on a file.
    Draw {
        /// The figure's file.
        file: PathBuf,
        /// The backend's report.
        reason: String,
    },
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlotError::FontFile { file, reason } => {
                write!(f, "WMR_FONT={}: {reason}", file.display())
            }
            PlotError::BadFont => write!(f, "the plots' font is not a usable TrueType font"),
            PlotError::Write { file, reason } => {
                write!(f, "cannot write {}: {reason}", file.display())
            }
            PlotError::Draw { file, reason } => {
                write!(f, "cannot draw {}: {reason}", file.display())
            }
        }
    }
}

impl std::error::Error for PlotError {}

/// A drawing backend's failure, before it is tied to a file.
struct BackendFailure(String);

impl<E: std::fmt::Display> From<E> for BackendFailure {
    fn from(e: E) -> Self {
        BackendFailure(e.to_string())
    }
}

/// The most decades a log axis spans.
const LOG_DECADES: i32 = 30;
/// The most points drawn of one series: beyond it a series is thinned to the smallest and
/// largest value of each of `MAX_POINTS / 2` equal runs of samples, which keeps its envelope
/// (a pixel column holds several runs at 1600 px).
pub const MAX_POINTS: usize = 8000;

/// `points` thinned to at most `max` points: each of `max` runs of samples keeps its
/// largest value, the upper envelope a log panel of deviations shows.
pub fn thin_to_peaks(points: impl Iterator<Item = (f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = points.collect();
    if all.len() <= max {
        return all;
    }
    (0..max)
        .map(|r| {
            let run = &all[r * all.len() / max..(r + 1) * all.len() / max];
            run.iter()
                .copied()
                .fold(run[0], |best, p| if p.1 > best.1 { p } else { best })
        })
        .collect()
}

/// `points` thinned to at most `max` (even) points, keeping each run's extremes in order.
pub fn thin(points: impl Iterator<Item = (f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = points.collect();
    if all.len() <= max {
        return all;
    }
    let runs = max / 2;
    let mut out = Vec::with_capacity(2 * runs);
    for r in 0..runs {
        let run = &all[r * all.len() / runs..(r + 1) * all.len() / runs];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in run.iter().enumerate() {
            if p.1 < run[lo].1 {
                lo = i;
            }
            if p.1 > run[hi].1 {
                hi = i;
            }
        }
        out.push(run[lo.min(hi)]);
        if lo != hi {
            out.push(run[lo.max(hi)]);
        }
    }
    out
}

fn range(panel: &Panel) -> (f64, f64, f64, f64) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let values = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(panel.reference.iter().map(|r| (f64::NAN, r.0)))
        .chain(
            panel
                .y_include
                .iter()
                .flat_map(|&(lo, hi)| [(f64::NAN, lo), (f64::NAN, hi)]),
        );
    for (px, py) in values {
        if px.is_finite() {
            x = (x.0.min(px), x.1.max(px));
        }
        if py.is_finite() && (!panel.log || py > 0.0) {
            y = (y.0.min(py), y.1.max(py));
        }
    }
    if panel.t_range.1 > panel.t_range.0 {
        x = panel.t_range;
    }
    if !x.0.is_finite() {
        x = (0.0, 1.0);
    }
    if x.1 <= x.0 {
        x.1 = x.0 + 1.0;
    }
    if panel.log {
        if !y.0.is_finite() {
            y = (1e-16, 1.0);
        }
        // At most LOG_DECADES decades, counted down from the largest value: a range of
        // hundreds of decades says nothing more and stalls the axis layout.
        let hi = 10f64.powf(y.1.log10().ceil());
        let lo = 10f64
            .powf(y.0.log10().floor())
            .max(hi / 10f64.powi(LOG_DECADES));
        let hi = hi.max(lo * 10.0);
        (x.0, x.1, lo, hi)
    } else {
        if !y.0.is_finite() {
            y = (-1.0, 1.0);
        }
        let span = y.1 - y.0;
        let pad = if span > 1e-12 * y.1.abs().max(y.0.abs()) && span > 0.0 {
            0.06 * span
        } else {
            0.5 * y.0.abs().max(1e-3)
        };
        (x.0, x.1, y.0 - pad, y.1 + pad)
    }
}

/// A tick label: up to six decimals, trailing zeros dropped, no "-0".
fn tick(v: f64) -> String {
    if v == 0.0 || v.abs() < 1e-12 {
        return "0".into();
    }
    if v.abs() < 1e-3 || v.abs() >= 1e6 {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The corner whose legend box would cover the fewest data points.
fn legend_corner(panel: &Panel, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let rows = panel.series.len() + usize::from(panel.reference.is_some());
    let height = (0.06 * rows as f64 + 0.04).min(0.9);
    let width = 0.28;
    let corners = [
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerLeft, false, false),
        (SeriesLabelPosition::LowerRight, true, false),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperLeft);
    for (pos, right, upper) in corners {
        let mut count = 0;
        for s in &panel.series {
            for &(px, py) in &s.points {
                let py = if panel.log {
                    if py <= 0.0 {
                        continue;
                    }
                    py.log10()
                } else {
                    py
                };
                let u = (px - x.0) / (x.1 - x.0);
                let v = (py - y.0) / (y.1 - y.0);
                let in_x = if right { u > 1.0 - width } else { u < width };
                let in_y = if upper { v > 1.0 - height } else { v < height };
                count += usize::from(in_x && in_y);
            }
        }
        if count < best.0 {
            best = (count, pos);
        }
    }
    best.1
}

macro_rules! draw_chart {
    ($area:expr, $panel:expr, $x:expr, $y:expr, $x_range:expr, $y_range:expr) => {{
        let panel: &Panel = $panel;
        let log_floor = 10f64.powf($y_range.0);
        let mut chart = ChartBuilder::on($area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(96)
            .build_cartesian_2d($x, $y)?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label.as_str())
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| {
                if panel.log {
                    format!("{:.0e}", v)
                } else {
                    tick(*v)
                }
            })
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let n = panel.series.len();
        for (i, s) in panel.series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let width = if panel.layered {
                (2 + 2 * (n - 1 - i) as u32).min(8)
            } else {
                2
            };
            let finite = s
                .points
                .iter()
                .copied()
                .filter(|p| p.1.is_finite() && (!panel.log || p.1 > 0.0));
            // A log panel (deviations) keeps each run's peak, drawn no lower than the axis'
            // floor; a linear one each run's extremes.
            let points: Vec<(f64, f64)> = if panel.log {
                thin_to_peaks(finite.map(|p| (p.0, p.1.max(log_floor))), MAX_POINTS / 2)
            } else {
                thin(finite, MAX_POINTS)
            };
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(width)))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        if let Some((value, label)) = &panel.reference {
            let (x0, x1) = panel.t_range;
            if x0.is_finite() && x1.is_finite() {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(x0, *value), (x1, *value)],
                        8,
                        6,
                        BLACK.stroke_width(1),
                    ))?
                    .label(label.as_str())
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(1))
                    });
            }
        }
        chart
            .configure_series_labels()
            .position(legend_corner(panel, $x_range, $y_range))
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()?;
    }};
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    let (x0, x1, y0, y1) = range(panel);
    if panel.log {
        draw_chart!(
            area,
            panel,
            x0..x1,
            (y0..y1).log_scale(),
            (x0, x1),
            (y0.log10(), y1.log10())
        );
    } else {
        draw_chart!(area, panel, x0..x1, y0..y1, (x0, x1), (y0, y1));
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 28))?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present()?;
    Ok(())
}

fn series(sim: &Simulation, label: String, value: impl Fn(usize) -> f64) -> Series {
    Series {
        label,
        points: sim
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| (s.t, value(k)))
            .collect(),
    }
}

/// A linear panel over the manoeuvre's duration.
fn time_panel(sim: &Simulation, title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        y_label: y_label.into(),
        series,
        log: false,
        reference: None,
        t_range: (0.0, sim.manoeuvre.duration),
        x_label: "t (s)",
        y_include: None,
        layered: false,
    }
}

/// The generalized accelerations: of the independent joints (16), or t_a_dot.
fn accelerations_panel(sim: &Simulation) -> Panel {
    let s = &sim.samples;
    let (title, unit, labels): (&str, &str, Vec<String>) = match sim.coordinates {
        Coordinates::Joints => (
            "Accelerations of the independent joints (16)",
            "acceleration (rad/s^2)",
            (0..3)
                .map(|j| format!("d2{}/dt2", sim.independent[j]))
                .collect(),
        ),
        Coordinates::Platform => (
            "Platform accelerations t_a_dot (B components)",
            "rad/s^2, m/s^2",
            ["dw/dt", "dv_Cx/dt", "dv_Cy/dt"].map(String::from).to_vec(),
        ),
    };
    let series = labels
        .into_iter()
        .enumerate()
        .map(|(j, label)| series(sim, label, |k| s[k].point.accelerations[j]))
        .collect();
    time_panel(sim, title, unit, series)
}

/// The generalized forces: tau of the independent joints (32), or tau_P.
fn forces_panel(sim: &Simulation) -> Panel {
    let s = &sim.samples;
    let names = sim.coordinates.force_names();
    let (title, unit, labels): (&str, &str, Vec<String>) = match sim.coordinates {
        Coordinates::Joints => (
            "Independent torques tau (32)",
            "torque (N m)",
            (0..3)
                .map(|j| format!("{} ({})", names[j], sim.independent[j]))
                .collect(),
        ),
        Coordinates::Platform => (
            "Platform generalized forces tau_P",
            "N m, N",
            names.map(String::from).to_vec(),
        ),
    };
    let series = labels
        .into_iter()
        .enumerate()
        .map(|(j, label)| series(sim, label, |k| s[k].point.tau[j]))
        .collect();
    time_panel(sim, title, unit, series)
}

/// The eight panels of the paper's Figure 4: angles, steering, rates, w, accelerations (16),
/// torques (32), the split (38) on drives and on steers.
pub fn figure4(sim: &Simulation) -> Vec<Panel> {
    let n = sim.units;
    let s = &sim.samples;
    let names = angle_names(n);
    let panel =
        |title: &str, y_label: &str, series: Vec<Series>| time_panel(sim, title, y_label, series);
    vec![
        panel(
            "Wheel joint angles",
            "angle (rad)",
            (0..n)
                .map(|i| series(sim, names[i].clone(), |k| s[k].angles[i]))
                .collect(),
        ),
        panel(
            "Steering angles",
            "angle (rad)",
            (0..n)
                .map(|i| series(sim, names[n + i].clone(), |k| s[k].angles[n + i]))
                .collect(),
        ),
        panel(
            "Joint rates",
            "rate (rad/s)",
            (0..2 * n)
                .map(|j| series(sim, format!("d{}/dt", names[j]), |k| s[k].rates[j]))
                .collect(),
        ),
        panel(
            "Body angular velocity",
            "w (rad/s)",
            vec![series(sim, "w".into(), |k| s[k].w)],
        ),
        accelerations_panel(sim),
        forces_panel(sim),
        panel(
            "Distributed drive torques (38)",
            "torque (N m)",
            (0..n)
                .map(|i| series(sim, format!("drive {}", i + 1), |k| s[k].split[2 * i]))
                .collect(),
        ),
        panel(
            "Distributed steering torques (38)",
            "torque (N m)",
            (0..n)
                .map(|i| series(sim, format!("steer {}", i + 1), |k| s[k].split[2 * i + 1]))
                .collect(),
        ),
    ]
}

/// The paper's Figure 5: |forward - inverse| per angle, closed loop and each open loop run
/// (the generalized forces held, the motor torques held), log scale; where both open loops
/// are drawn their panels share one scale.
pub fn figure5(sim: &Simulation) -> Vec<Panel> {
    let n = sim.units;
    let names = angle_names(n);
    let (kp, kd) = (sim.options.kp, sim.options.kd);
    let diff_panel =
        |title: String, diffs: Vec<Vec<f64>>, reference: Option<(f64, String)>| Panel {
            title,
            y_label: "|forward - inverse| (rad)".into(),
            series: (0..2 * n)
                .map(|j| Series {
                    label: names[j].clone(),
                    points: diffs
                        .iter()
                        .zip(&sim.samples)
                        .map(|(d, s)| (s.t, d[j].abs()))
                        .collect(),
                })
                .collect(),
            log: true,
            reference,
            t_range: (0.0, sim.manoeuvre.duration),
            x_label: "t (s)",
            y_include: None,
            layered: false,
        };
    let open_title = |run: &ForwardRun, what: &str| {
        let reached = run
            .angles
            .len()
            .checked_sub(1)
            .and_then(|k| sim.samples.get(k))
            .map_or(0.0, |s| s.t);
        match &run.halt {
            Some(Stop::Diverged { .. }) => format!(
                "{what}: off the path by {} rad at t = {reached:.1} s",
                sim.options.divergence
            ),
            Some(_) => format!("{what}: stopped at t = {reached:.1} s"),
            None => what.to_string(),
        }
    };
    let mut panels = vec![diff_panel(
        format!("Closed loop (computed torque, Kp = {kp} 1/s^2, Kd = {kd} 1/s)"),
        sim.closed.differences(&sim.samples),
        None,
    )];
    let threshold = || Some((OPEN_LOOP_THRESHOLD, "1e-6 rad".into()));
    if let Some(run) = &sim.open {
        panels.push(diff_panel(
            open_title(
                run,
                if sim.open_motors.is_some() {
                    "Open loop, generalized forces (tau = tau_ID(t))"
                } else {
                    "Open loop (tau = tau_ID(t))"
                },
            ),
            run.differences(&sim.samples),
            threshold(),
        ));
    }
    if let Some(run) = &sim.open_motors {
        let split = match sim.options.distribution {
            Distribution::Weighted(_) => "weighted",
            _ => "minimum-norm",
        };
        panels.push(diff_panel(
            open_title(
                run,
                &format!(
                    "Open loop, motors (x = {split} split of tau_ID(t), {} motors)",
                    2 * n
                ),
            ),
            run.differences(&sim.samples),
            threshold(),
        ));
    }
    if sim.open.is_some() && sim.open_motors.is_some() {
        // One scale for both open loops, so that their panels compare at a glance.
        let values = panels[1..]
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)))
            .chain([OPEN_LOOP_THRESHOLD])
            .filter(|v| *v > 0.0 && v.is_finite());
        let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        for p in &mut panels[1..] {
            p.y_include = Some((lo, hi));
        }
    }
    panels
}

/// A backend's failure on `file`: the system's error when its report holds one.
fn backend_error(file: &Path, reason: String) -> PlotError {
    match wmr_files::io_error_in(&reason) {
        Some(e) => PlotError::Write {
            file: file.to_path_buf(),
            reason: e.to_string(),
        },
        None => PlotError::Draw {
            file: file.to_path_buf(),
            reason,
        },
    }
}

/// Writes figure4 and figure5 as PNG and SVG into a folder; returns the paths written.
pub fn write_plots(sim: &Simulation, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let title4 = format!(
        "Figure 4. Manoeuvre {}, vehicle {}: inverse kinematics, inverse dynamics, load distribution",
        sim.manoeuvre.name, sim.vehicle
    );
    let title5 = format!(
        "Figure 5. Manoeuvre {}, vehicle {}: forward dynamics driven by the inverse-dynamics torques",
        sim.manoeuvre.name, sim.vehicle
    );
    let panels5 = figure5(sim);
    // Side by side: 800 px a panel, as many columns as panels (two or three).
    let cols5 = panels5.len().max(2);
    let mut figures = vec![
        ("figure4", title4, figure4(sim), 2usize, (1600u32, 2000u32)),
        ("figure5", title5, panels5, cols5, (800 * cols5 as u32, 650)),
    ];
    if let Some((title, panels)) = super::traction_plot::figure(sim) {
        figures.push(("traction", title, panels, 2, (1600, 1300)));
    }
    let mut written = Vec::new();
    for (name, title, panels, cols, size) in figures {
        written.extend(write_figure(dir, name, &title, &panels, cols, size)?);
    }
    Ok(written)
}

/// Writes one figure, `name.png` and `name.svg`, of panels in `cols` columns into a folder.
pub fn write_figure(
    dir: &Path,
    name: &str,
    title: &str,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let png = dir.join(format!("{name}.png"));
    draw_figure(
        BitMapBackend::new(&png, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(|e| backend_error(&png, e.0))?;
    let svg = dir.join(format!("{name}.svg"));
    draw_figure(
        SVGBackend::new(&svg, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(|e| backend_error(&svg, e.0))?;
    Ok(vec![png, svg])
}
