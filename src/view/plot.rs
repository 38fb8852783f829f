//! The paper's Figure 4 (the inverse-kinematics and -dynamics path and the load
//! distribution) and Figure 5 (forward - inverse angle difference) as PNG and SVG.
//!
//! Text is set in DejaVu Sans (carried by the `dejavu` crate), or in the
//! TrueType font that `WMR_FONT` names.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use wmr::loads::distribute::Distribution;
use wmr::output::{angle_names, OPEN_LOOP_THRESHOLD};
use wmr::sim::coordinates::Coordinates;
use wmr::sim::error::Stop;
use wmr::sim::run::{ForwardRun, Simulation};

pub use super::panel::{Panel, Series};
use super::torque_unit::in_torque_unit;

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
#[non_exhaustive]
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
        } else if y.0 != 0.0 {
            0.5 * y.0.abs()
        } else {
            1.0
        };
        (x.0, x.1, y.0 - pad, y.1 + pad)
    }
}

/// The step between the labels plotters sets on an axis from `lo` to `hi` with at most
/// `max` labels (steps of 1, 2 or 5 times a power of ten, as its key points).
fn label_step(lo: f64, hi: f64, max: usize) -> f64 {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let rem = |a: f64, b: f64| {
        let r = a - (a / b).floor() * b;
        if (r - b).abs() < f64::EPSILON {
            0.0
        } else {
            r
        }
    };
    let mut scale = 10f64.powf(span.log10().floor());
    if 1 + (span / scale).floor() as usize > max {
        scale *= 10.0;
    }
    // At most 40 rounds: 10^-40 of the span is far below any label.
    for _ in 0..40 {
        let old = scale;
        for nxt in [2.0, 5.0, 10.0] {
            let mut left = lo - rem(lo, old / nxt);
            if left < lo {
                left += old / nxt;
            }
            let right = hi - rem(hi, old / nxt);
            if (1.0 + (right - left) / old * nxt).round() as usize > max {
                return scale;
            }
            scale = old / nxt;
        }
    }
    scale
}

/// The decimals of the tick labels of an axis from `lo` to `hi` with at most `max`
/// labels: those of its label step, the same for every label.
fn decimals(lo: f64, hi: f64, max: usize) -> usize {
    let step = label_step(lo, hi, max);
    (-step.log10() - 1e-9).ceil().clamp(0.0, 12.0) as usize
}

/// A tick label with `d` decimals (see [`decimals`]); no "-0".
fn tick(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return if d == 0 {
            "0".into()
        } else {
            format!("{:.d$}", 0.0)
        };
    }
    s
}

/// How one curve is drawn: its colour, width, dashes (on, off; px) and legend entry.
struct Style {
    colour: RGBColor,
    width: u32,
    dash: Option<(u32, u32)>,
    label: String,
}

/// Dashes of the curves drawn over an earlier one they coincide with, in turn.
const DASHES: [(u32, u32); 4] = [(12, 8), (5, 5), (18, 6), (2, 5)];

/// Whether two curves are one line on the panel: the same times, and values within
/// `tolerance` everywhere.
fn coincide(a: &Series, b: &Series, tolerance: f64) -> bool {
    a.points.len() == b.points.len()
        && a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| p.0 == q.0 && (p.1 == q.1 || (p.1 - q.1).abs() <= tolerance))
}

/// The styles of a panel's curves: a curve that coincides with an earlier one (within
/// 1/500 of the y span, linear panels) is dashed over it and says so in its legend entry;
/// a curve that is zero throughout says so.
fn styles(panel: &Panel, span: f64) -> Vec<Style> {
    let n = panel.series.len();
    let mut lead: Vec<usize> = (0..n).collect();
    let mut rank = vec![0usize; n];
    for i in 0..n {
        if panel.log {
            break;
        }
        if let Some(j) = (0..i)
            .find(|&j| lead[j] == j && coincide(&panel.series[i], &panel.series[j], 2e-3 * span))
        {
            lead[i] = j;
            rank[i] = (0..i).filter(|&k| lead[k] == j && k != j).count() + 1;
        }
    }
    (0..n)
        .map(|i| {
            let s = &panel.series[i];
            let zero = !s.points.is_empty() && s.points.iter().all(|p| p.1.abs() <= 1e-9 * span);
            let label = if zero && !panel.log {
                format!("{} = 0", s.label)
            } else if lead[i] != i {
                // The curve it lies on by its name alone, without a parenthesis.
                let on = &panel.series[lead[i]].label;
                format!("{} = {}", s.label, on.split(" (").next().unwrap_or(on))
            } else {
                s.label.clone()
            };
            let width = if panel.layered {
                (2 + 2 * (n - 1 - i) as u32).min(8)
            } else {
                2
            };
            Style {
                colour: COLOURS[i % COLOURS.len()],
                width: if rank[i] > 0 { width.max(3) } else { width },
                dash: (rank[i] > 0).then(|| DASHES[(rank[i] - 1) % DASHES.len()]),
                label,
            }
        })
        .collect()
}

/// A short horizontal stroke at (x, y), solid or dashed, as in a legend.
fn legend_stroke<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    colour: RGBColor,
    width: u32,
    dash: Option<(u32, u32)>,
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    let style = colour.stroke_width(width.min(4));
    let line = vec![(x, y), (x + 36, y)];
    match dash {
        Some((on, off)) => area.draw(&DashedPathElement::new(
            line,
            on.min(9) as i32,
            off.min(6) as i32,
            style,
        ))?,
        None => area.draw(&PathElement::new(line, style))?,
    }
    Ok(())
}

/// The width of a legend strip for these entries, px (about 7.6 px a character at 14 px).
fn legend_width(entries: &[Entry]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.0.chars().count())
        .max()
        .unwrap_or(0);
    if entries.is_empty() {
        0
    } else {
        58 + (7.6 * chars as f64) as u32
    }
}

/// Draws the legend entries in a strip beside the chart, each stroke styled as its curve.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    for (row, (label, colour, width, dash)) in entries.iter().enumerate() {
        let y = 26 + 21 * row as i32;
        legend_stroke(area, (6, y), *colour, *width, *dash)?;
        area.draw(&Text::new(
            label.clone(),
            (48, y - 8),
            ("sans-serif", 14).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}

/// Draws a panel's chart on `area` over x in `x` and y in `y`; a log panel is drawn on a
/// linear axis of log10 of its values (`y` in decades), labelled `1e-12` and so on, each
/// decade with its label.
fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    styles: &[Style],
    x: (f64, f64),
    y: (f64, f64),
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    // plotters' default of x labels, and the y labels set below.
    let (xd, yd) = (decimals(x.0, x.1, 11), decimals(y.0, y.1, 10));
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(4)
        .x_label_area_size(44)
        .y_label_area_size(96)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    let decades = (y.1 - y.0).round() as usize;
    let x_format = |v: &f64| tick(*v, xd);
    let y_format = |v: &f64| {
        if !panel.log {
            tick(*v, yd)
        } else if (v - v.round()).abs() < 1e-6 {
            format!("1e{}", v.round())
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label)
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .y_labels(if panel.log { decades + 1 } else { 10 })
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(244, 244, 244))
        .x_max_light_lines(2)
        .y_max_light_lines(if panel.log { 0 } else { 2 })
        .draw()?;
    let at = |v: f64| if panel.log { v.log10() } else { v };
    for (s, style) in panel.series.iter().zip(styles) {
        let finite = s
            .points
            .iter()
            .copied()
            .filter(|p| p.1.is_finite() && (!panel.log || p.1 > 0.0));
        // A log panel (deviations) keeps each run's peak, drawn no lower than the axis'
        // floor; a linear one each run's extremes.
        let points: Vec<(f64, f64)> = if panel.log {
            thin_to_peaks(finite.map(|p| (p.0, at(p.1).max(y.0))), MAX_POINTS / 2)
        } else {
            thin(finite, MAX_POINTS)
        };
        let stroke = style.colour.stroke_width(style.width);
        match style.dash {
            Some((on, off)) => {
                chart.draw_series(DashedLineSeries::new(points, on as i32, off as i32, stroke))?
            }
            None => chart.draw_series(LineSeries::new(points, stroke))?,
        };
    }
    if let Some((value, _)) = &panel.reference {
        let (x0, x1) = panel.t_range;
        if x0.is_finite() && x1.is_finite() {
            chart.draw_series(DashedLineSeries::new(
                vec![(x0, at(*value)), (x1, at(*value))],
                8,
                6,
                BLACK.stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// A legend entry: the label, and the colour, width and dashes of its stroke.
type Entry = (String, RGBColor, u32, Option<(u32, u32)>);

/// A panel's curve styles and legend entries (the reference line last).
fn legend(panel: &Panel) -> (Vec<Style>, Vec<Entry>) {
    let (_, _, y0, y1) = range(panel);
    let styles = styles(panel, y1 - y0);
    let mut entries: Vec<Entry> = styles
        .iter()
        .map(|s| (s.label.clone(), s.colour, s.width, s.dash))
        .collect();
    if let Some((_, label)) = &panel.reference {
        entries.push((label.clone(), BLACK, 1, Some((8, 6))));
    }
    (styles, entries)
}

/// Draws a panel: its title over the whole area, the chart, and beside it a legend strip
/// `strip` px wide.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    strip: u32,
) -> Result<(), BackendFailure>
where
    DB::ErrorType: 'static,
{
    let (x0, x1, y0, y1) = range(panel);
    let (styles, entries) = legend(panel);
    let area = area.titled(&plain(&panel.title), ("sans-serif", 22))?;
    let (w, _) = area.dim_in_pixel();
    let strip = strip.min(w * 2 / 5);
    let (chart_area, legend_area) = area.split_horizontally(w - strip);
    draw_legend(&legend_area, &entries)?;
    let y = if panel.log {
        (y0.log10(), y1.log10())
    } else {
        (y0, y1)
    };
    draw_chart(&chart_area, panel, &styles, (x0, x1), y)?;
    Ok(())
}

/// A title without Markdown: backticks and asterisks dropped.
pub fn plain(title: &str) -> String {
    title.chars().filter(|c| !matches!(c, '`' | '*')).collect()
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
    let root = root.titled(&plain(title), ("sans-serif", 28))?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    // One legend strip's width for every panel, so that the charts line up.
    let strip = panels
        .iter()
        .map(|p| legend_width(&legend(p).1))
        .max()
        .unwrap_or(0);
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel, strip)?;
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

/// The generalized accelerations: of the independent joints (16); or t_a_dot, the angular
/// and the linear components in panels of their own units.
fn accelerations_panels(sim: &Simulation) -> Vec<Panel> {
    let s = &sim.samples;
    let of = |j: usize, label: String| series(sim, label, |k| s[k].point.accelerations[j]);
    match sim.coordinates {
        Coordinates::Joints => vec![time_panel(
            sim,
            "Accelerations of the independent joints (16)",
            "acceleration (rad/s^2)",
            (0..3)
                .map(|j| of(j, format!("d2{}/dt2", sim.independent[j])))
                .collect(),
        )],
        Coordinates::Platform => vec![
            time_panel(
                sim,
                "Platform angular acceleration (t_a_dot)",
                "dw/dt (rad/s^2)",
                vec![of(0, "dw/dt".into())],
            ),
            time_panel(
                sim,
                "Platform acceleration of C (t_a_dot, B components)",
                "acceleration (m/s^2)",
                vec![of(1, "dv_Cx/dt".into()), of(2, "dv_Cy/dt".into())],
            ),
        ],
    }
}

/// The generalized forces: tau of the independent joints (32); or tau_P, its torque and its
/// forces in panels of their own units.
fn forces_panels(sim: &Simulation) -> Vec<Panel> {
    let s = &sim.samples;
    let names = sim.coordinates.force_names();
    let of = |j: usize, label: String| series(sim, label, |k| s[k].point.tau[j]);
    match sim.coordinates {
        Coordinates::Joints => vec![time_panel(
            sim,
            "Independent torques tau (32)",
            "torque (N m)",
            (0..3)
                .map(|j| of(j, format!("{} ({})", names[j], sim.independent[j])))
                .collect(),
        )],
        Coordinates::Platform => vec![
            time_panel(
                sim,
                "Platform generalized torque tau_P",
                "torque (N m)",
                vec![of(0, names[0].into())],
            ),
            time_panel(
                sim,
                "Platform generalized forces tau_P",
                "force (N)",
                vec![of(1, names[1].into()), of(2, names[2].into())],
            ),
        ],
    }
}

/// The panels of the paper's Figure 4: angles, steering, rates, w, accelerations (16),
/// torques (32), the split (38) on drives and on steers; ten in platform coordinates,
/// whose accelerations and forces are split by unit. Torques in the run's own unit.
pub fn figure4(sim: &Simulation) -> Vec<Panel> {
    let n = sim.units;
    let s = &sim.samples;
    let names = angle_names(n);
    let panel =
        |title: &str, y_label: &str, series: Vec<Series>| time_panel(sim, title, y_label, series);
    let mut panels = vec![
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
    ];
    panels.extend(accelerations_panels(sim));
    panels.extend(forces_panels(sim));
    panels.extend([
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
    ]);
    panels.into_iter().map(in_torque_unit).collect()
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
    let threshold = || Some((OPEN_LOOP_THRESHOLD, "1e-6 rad".into()));
    let closed = sim.closed.differences(&sim.samples);
    let worst = closed.iter().flatten().map(|d| d.abs()).fold(0.0, f64::max);
    // Far below the threshold the closed loop's deviation is the integrator's noise.
    let title = if worst < 1e-3 * OPEN_LOOP_THRESHOLD {
        format!("Closed loop (Kp = {kp} 1/s^2, Kd = {kd} 1/s): max {worst:.1e} rad, noise")
    } else {
        format!("Closed loop (computed torque, Kp = {kp} 1/s^2, Kd = {kd} 1/s)")
    };
    let mut panels = vec![diff_panel(title, closed, threshold())];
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
    let panels4 = figure4(sim);
    let rows4 = panels4.len().div_ceil(2) as u32;
    let mut figures = vec![
        ("figure4", title4, panels4, 2usize, (1600u32, 500 * rows4)),
        ("figure5", title5, panels5, cols5, (800 * cols5 as u32, 650)),
    ];
    if let Some((title, panels)) = super::traction_plot::figure(sim) {
        // Three panels (one split) in a column, four (traction against minimum-norm) in two.
        let (cols, size) = if panels.len() == 3 {
            (1, (1400, 1500))
        } else {
            (2, (1600, 1300))
        };
        figures.push(("traction", title, panels, cols, size));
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
