//! `report.html`: one self-contained page on a run (no external file or address): the vehicle
//! (its file, a drawing, the independent set), the manoeuvre, the summary's figures, the
//! figures 4 and 5 inline, and an animated top-down view with play/pause and a time slider
//! that also moves a marker over a plot of the motor torques. The samples are embedded as
//! JSON, at most [`MAX_FRAMES`] of them.

use crate::view::DrawFailure;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::drawing;
use super::gif::{frames, viewport};
use super::scene::{grid_step, load_colour, Shape};
use super::ViewError;
use wmr::output::Summary;
use wmr::sim::run::Simulation;
use wmr_derive::Vehicle;

/// The most samples embedded for the animation and the torque plot.
pub const MAX_FRAMES: usize = 1000;

/// Steps of the wheel colour ramp in the page.
const RAMP_STEPS: usize = 20;

/// A summary figure as the report prints it.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (0.1..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// An optional time as the report prints it.
pub fn time(v: Option<f64>) -> String {
    v.map_or_else(|| "never".into(), |t| format!("{t:.3} s"))
}

/// Text escaped for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The rows of the summary table: (quantity, value).
pub fn summary_rows(summary: &Summary) -> Vec<(String, String)> {
    let c = &summary.closed_loop;
    let ground = if summary.ground.slope_deg == 0.0 {
        "level".to_string()
    } else {
        format!(
            "{} deg slope, descending towards {} deg from X",
            super::paint::trim(summary.ground.slope_deg),
            super::paint::trim(summary.ground.downhill_deg)
        )
    };
    let mut rows = vec![
        ("ground".to_string(), ground),
        (
            "closed loop: max |forward - inverse|, rad".to_string(),
            number(c.max_abs_difference_all),
        ),
        (
            "closed loop: first time above 1e-6 rad".into(),
            time(c.first_above),
        ),
    ];
    let loops = [
        (
            "open loop",
            "growth rate",
            &summary.open_loop,
            &summary.growth_rate,
        ),
        (
            "motors' open loop",
            "motors' growth rate",
            &summary.open_loop_motors,
            &summary.growth_rate_motors,
        ),
    ];
    for (what, rate, o, g) in loops {
        let Some(o) = o else { continue };
        rows.extend([
            (
                format!("{what}: max |forward - inverse| over the first 5 s, rad"),
                number(o.max_abs_difference_first_5s),
            ),
            (
                format!("{what}: max |forward - inverse| over the run, rad"),
                number(o.max_abs_difference_all),
            ),
            (
                format!("{what}: first time above 1e-6 rad"),
                time(o.first_above),
            ),
        ]);
        let Some(g) = g else { continue };
        let growth = if g.samples.is_empty() && summary.ground.slope_deg != 0.0 {
            "not linearised on a slope".to_string()
        } else {
            number(g.max_real_part)
        };
        rows.push((format!("{rate}: largest real part, 1/s"), growth));
        if !g.samples.is_empty() {
            rows.push((format!("{rate}: at"), format!("{:.3} s", g.at_s)));
        }
    }
    for (name, v) in &summary.peak_torque.actuators {
        rows.push((format!("peak |{name}|, N m"), number(*v)));
    }
    for (name, v) in &summary.peak_torque.independent {
        rows.push((format!("peak |{name}| (generalized)"), number(*v)));
    }
    rows
}

/// A number with at most 5 decimals, for the embedded data.
fn short(v: f64) -> String {
    let s = format!("{v:.5}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// An inline SVG as plotters writes it, fit for embedding: no XML declaration, no namespace
/// address, scalable.
fn inline_svg(text: &str) -> String {
    let start = text.find("<svg").unwrap_or(0);
    let mut s = text[start..].replace(" xmlns=\"http://www.w3.org/2000/svg\"", "");
    if !s[..s.find('>').unwrap_or(0)].contains("viewBox") {
        let attr = |name: &str| -> Option<String> {
            let head = &s[..s.find('>')?];
            let at = head.find(&format!(" {name}=\""))? + name.len() + 3;
            Some(head[at..].split('"').next()?.to_string())
        };
        if let (Some(w), Some(h)) = (attr("width"), attr("height")) {
            s = s.replacen("<svg", &format!("<svg viewBox=\"0 0 {w} {h}\""), 1);
        }
    }
    s
}

/// The motors' colours in the torque plot and the legend.
const COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
];

/// What the parts of the page share: the run, the frames embedded, the view's ground box
/// (m) and the torque plot's size (px).
struct Page<'a> {
    sim: &'a Simulation,
    n: usize,
    shape: Shape,
    all: Vec<super::scene::Frame>,
    picks: Vec<usize>,
    b: super::scene::Bounds,
    bw: f64,
    bh: f64,
    pw: f64,
    ph: f64,
    pad: f64,
    duration: f64,
    peak: f64,
}

/// The shared layout of a page.
fn layout<'a>(vehicle: &Vehicle, sim: &'a Simulation) -> Page<'a> {
    let n = sim.units;
    let shape = Shape::new(vehicle);
    let all = frames(&shape, sim);
    let step = all.len().div_ceil(MAX_FRAMES).max(1);
    let picks: Vec<usize> = (0..all.len()).step_by(step).collect();
    // The animated view's ground box (m) and torque plot (px).
    let view = viewport(&shape, sim, (600, 600));
    let b = view.bounds;
    let (bw, bh) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    let (pw, ph, pad) = (560.0, 240.0, 64.0);
    let duration = sim.samples.last().map_or(0.0, |s| s.t).max(1e-9);
    let peak = sim
        .samples
        .iter()
        .flat_map(|s| s.split.iter().map(|v| v.abs()))
        .fold(0.0, f64::max)
        .max(1e-12);

    Page {
        sim,
        n,
        shape,
        all,
        picks,
        b,
        bw,
        bh,
        pw,
        ph,
        pad,
        duration,
        peak,
    }
}

/// The samples the page's script plays, as JSON.
fn embedded_data(page: &Page) -> String {
    let Page {
        sim,
        n,
        shape,
        all,
        picks,
        b,
        pw,
        pad,
        duration,
        ..
    } = page;
    let (n, b, pw, pad, duration) = (*n, *b, *pw, *pad, *duration);
    // The embedded data: per frame [t, X, Y, beta, psi_1..n, ramp step of drive 1..n,
    // traced X, Y, ICR X, Y or nulls].
    let mut data = String::from("{\"frames\":[");
    for (j, &k) in picks.iter().enumerate() {
        let s = &sim.samples[k];
        let f = &all[k];
        let mut row: Vec<String> = vec![
            short(s.t),
            short(s.pose[0]),
            short(s.pose[1]),
            short(s.pose[2]),
        ];
        row.extend(s.angles[n..].iter().map(|v| short(*v)));
        row.extend(
            f.units
                .iter()
                .map(|u| ((u.load * RAMP_STEPS as f64).round() as usize).to_string()),
        );
        let traced = sim.closed.poses.get(k).map_or(f.c, |p| [p[0], p[1]]);
        row.extend(traced.iter().map(|v| short(*v)));
        match f.icr.filter(|p| b.contains(*p)) {
            Some(p) => row.extend(p.iter().map(|v| short(*v))),
            None => row.extend(["null".to_string(), "null".to_string()]),
        }
        if j > 0 {
            data.push(',');
        }
        let _ = write!(data, "[{}]", row.join(","));
    }
    data.push_str("],\"axes\":[");
    data.push_str(
        &shape
            .units
            .iter()
            .map(|u| format!("[{},{}]", short(u.axis[0]), short(u.axis[1])))
            .collect::<Vec<_>>()
            .join(","),
    );
    let ramp: Vec<String> = (0..=RAMP_STEPS)
        .map(|i| {
            let [r, g, b] = load_colour(i as f64 / RAMP_STEPS as f64);
            format!("\"#{r:02x}{g:02x}{b:02x}\"")
        })
        .collect();
    let _ = write!(
        data,
        "],\"ramp\":[{}],\"n\":{n},\"plot\":[{pad},{},{duration}]}}",
        ramp.join(","),
        pw - pad - 10.0
    );

    data
}

/// The animated top-down view: an SVG in N coordinates that the script moves.
fn animated_view(page: &Page) -> String {
    let Page {
        sim,
        shape,
        all,
        picks,
        b,
        bw,
        bh,
        ..
    } = page;
    let (b, bw, bh) = (*b, *bw, *bh);
    // The animated view, in N coordinates with y up.
    let mut anim = String::new();
    let _ = write!(
        anim,
        "<svg id=\"anim\" viewBox=\"{} {} {} {}\" width=\"600\" height=\"600\"><g transform=\"scale(1,-1)\">",
        short(b.min[0]),
        short(-b.max[1]),
        short(bw),
        short(bh)
    );
    let stroke = bw / 600.0;
    let g = grid_step(bw, 8.0);
    let mut x = (b.min[0] / g).ceil() * g;
    while x <= b.max[0] {
        let _ = write!(anim, "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#ddd\" stroke-width=\"{3}\"/>", short(x), short(b.min[1]), short(b.max[1]), short(stroke));
        x += g;
    }
    let mut y = (b.min[1] / g).ceil() * g;
    while y <= b.max[1] {
        let _ = write!(anim, "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\" stroke=\"#ddd\" stroke-width=\"{3}\"/>", short(y), short(b.min[0]), short(b.max[0]), short(stroke));
        y += g;
    }
    let reference: Vec<String> = picks
        .iter()
        .map(|&k| format!("{},{}", short(all[k].c[0]), short(all[k].c[1])))
        .collect();
    let _ = write!(
        anim,
        "<polyline points=\"{}\" fill=\"none\" stroke=\"#999\" stroke-width=\"{}\" stroke-dasharray=\"{} {}\"/>",
        reference.join(" "),
        short(stroke),
        short(6.0 * stroke),
        short(4.0 * stroke)
    );
    let _ = write!(anim, "<polyline id=\"traced\" points=\"\" fill=\"none\" stroke=\"#0066cc\" stroke-width=\"{}\"/>", short(2.0 * stroke));
    anim.push_str("<g id=\"vehicle\">");
    let outline: Vec<String> = shape
        .outline
        .iter()
        .map(|p| format!("{},{}", short(p[0]), short(p[1])))
        .collect();
    let _ = write!(
        anim,
        "<polygon points=\"{}\" fill=\"#ccccff\" stroke=\"#333399\" stroke-width=\"{}\"/>",
        outline.join(" "),
        short(stroke)
    );
    // The heading: the platform frame's x axis from C to the front, as in the animation.
    let (front, head) = (shape.front(), 10.0 * stroke);
    let _ = write!(
        anim,
        "<g id=\"heading\" stroke=\"#333399\" fill=\"#333399\" stroke-width=\"{}\"><line x1=\"0\" y1=\"0\" x2=\"{}\" y2=\"0\"/><polygon points=\"{},{} {},0 {},{}\"/></g>",
        short(2.0 * stroke),
        short(front - head),
        short(front - head),
        short(0.5 * head),
        short(front),
        short(front - head),
        short(-0.5 * head)
    );
    for (i, u) in shape.units.iter().enumerate() {
        let (r, w) = (u.radius, 0.5 * super::scene::WHEEL_WIDTH * u.radius);
        let _ = write!(
            anim,
            "<g id=\"unit{i}\"><line x1=\"0\" y1=\"0\" x2=\"{}\" y2=\"0\" stroke=\"#000\" stroke-width=\"{}\"/><rect id=\"wheel{i}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#3366ff\" stroke=\"#000\" stroke-width=\"{}\"><title>{}</title></rect><circle r=\"{}\" fill=\"#000\"/></g>",
            short(-u.trail),
            short(2.0 * stroke),
            short(-u.trail - r),
            short(-w),
            short(2.0 * r),
            short(2.0 * w),
            short(stroke),
            escape(&u.name),
            short(4.0 * stroke)
        );
    }
    anim.push_str("</g>");
    let _ = write!(anim, "<g id=\"icr\" stroke=\"#cc00cc\" stroke-width=\"{0}\"><line x1=\"-{1}\" y1=\"-{1}\" x2=\"{1}\" y2=\"{1}\"/><line x1=\"-{1}\" y1=\"{1}\" x2=\"{1}\" y2=\"-{1}\"/></g>", short(2.0 * stroke), short(6.0 * stroke));
    anim.push_str("</g>");
    // The scale bar and the clock, unflipped.
    let _ = write!(
        anim,
        "<g font-family=\"sans-serif\" font-size=\"{0}\"><path d=\"M{1} {2} v{3} h{4} v-{3}\" fill=\"none\" stroke=\"#000\" stroke-width=\"{5}\"/><text x=\"{6}\" y=\"{2}\">{7} m</text><text id=\"clock\" x=\"{8}\" y=\"{9}\" text-anchor=\"end\">t = 0.0 s</text></g>",
        short(15.0 * stroke),
        short(b.min[0] + 16.0 * stroke),
        short(-b.min[1] - 24.0 * stroke),
        short(6.0 * stroke),
        short(g),
        short(2.0 * stroke),
        short(b.min[0] + 22.0 * stroke + g),
        super::paint::trim(g),
        short(b.max[0] - 12.0 * stroke),
        short(-b.max[1] + 24.0 * stroke)
    );
    anim.push_str(&downhill_mark(&sim.manoeuvre.ground, b, stroke));
    anim.push_str("</svg>");

    anim
}

/// The slope's mark in the view's top-left corner, unflipped (docs/model.md §19): an arrow
/// pointing downhill and the slope in degrees; nothing on level ground.
fn downhill_mark(ground: &wmr::manoeuvre::Ground, b: super::scene::Bounds, stroke: f64) -> String {
    if ground.is_level() {
        return String::new();
    }
    let (s, c) = ground.downhill().sin_cos();
    let (half, centre) = (
        22.0 * stroke,
        [b.min[0] + 40.0 * stroke, -b.max[1] + 40.0 * stroke],
    );
    // Screen y points down: the direction (cos phi, sin phi) is drawn as (cos phi, -sin phi).
    let at = |along: f64, across: f64| {
        format!(
            "{},{}",
            short(centre[0] + along * c - across * s),
            short(centre[1] - along * s - across * c)
        )
    };
    format!(
        "<g id=\"downhill\" stroke=\"#000\" stroke-width=\"{0}\" fill=\"none\"><polyline points=\"{1} {2}\"/><polyline points=\"{3} {2} {4}\"/></g><text x=\"{5}\" y=\"{6}\" font-family=\"sans-serif\" font-size=\"{7}\">downhill, {8} deg</text>",
        short(2.0 * stroke),
        at(-half, 0.0),
        at(half, 0.0),
        at(half - 9.0 * stroke, 7.0 * stroke),
        at(half - 9.0 * stroke, -7.0 * stroke),
        short(b.min[0] + 10.0 * stroke),
        short(centre[1] + 38.0 * stroke),
        short(15.0 * stroke),
        super::paint::trim(ground.slope_degrees())
    )
}

/// The motor torques over time with the slider's marker.
fn torque_plot(page: &Page) -> String {
    let Page {
        sim,
        n,
        picks,
        pw,
        ph,
        pad,
        duration,
        peak,
        ..
    } = page;
    let (n, pw, ph, pad, duration, peak) = (*n, *pw, *ph, *pad, *duration, *peak);
    let bottom = ph - 46.0;
    // y: a whole number of tick steps either side of 0, in the run's own unit of torque.
    let step = grid_step(peak, 2.5);
    let top = (peak / step).ceil().max(1.0) * step;
    let (unit, k) = super::torque_unit::torque_scale(top);
    let px = |t: f64| pad + (pw - pad - 10.0) * t / duration;
    let py = |v: f64| 10.0 + (bottom - 10.0) * 0.5 * (1.0 - v / top);
    let mut plot = String::new();
    let _ = write!(
        plot,
        "<svg id=\"torques\" viewBox=\"0 0 {pw} {ph}\" width=\"{pw}\" height=\"{ph}\" font-family=\"sans-serif\" font-size=\"11\">"
    );
    let decimals = |step: f64| (-step.log10()).ceil().max(0.0) as usize;
    let (yd, ticks) = (decimals(step * k), (top / step).round() as i32);
    for j in -ticks..=ticks {
        let v = j as f64 * step;
        let y = py(v);
        let _ = write!(plot, "<line x1=\"{pad}\" y1=\"{y:.1}\" x2=\"{0}\" y2=\"{y:.1}\" stroke=\"{1}\"/><text x=\"{2}\" y=\"{3:.1}\" text-anchor=\"end\">{4:.yd$}</text>", pw - 10.0, if j == 0 { "#999" } else { "#eee" }, pad - 4.0, y + 4.0, v * k);
    }
    let t_step = grid_step(duration, 6.0);
    let td = decimals(t_step);
    let mut t = 0.0;
    while t <= duration * (1.0 + 1e-9) {
        let x = px(t);
        let _ = write!(plot, "<line x1=\"{x:.1}\" y1=\"{bottom}\" x2=\"{x:.1}\" y2=\"{0}\" stroke=\"#999\"/><text x=\"{x:.1}\" y=\"{1}\" text-anchor=\"middle\">{t:.td$}</text>", bottom + 4.0, bottom + 16.0);
        t += t_step;
    }
    let _ = write!(plot, "<line x1=\"{pad}\" y1=\"10\" x2=\"{pad}\" y2=\"{bottom}\" stroke=\"#999\"/><text x=\"12\" y=\"{0}\" transform=\"rotate(-90 12 {0})\" text-anchor=\"middle\">torque ({unit})</text>", 0.5 * (10.0 + bottom));
    let _ = write!(plot, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">t (s); motor torques: solid drive, dashed steer</text>", pw / 2.0, ph - 8.0);
    for m in 0..2 * n {
        let points: Vec<String> = picks
            .iter()
            .map(|&k| {
                let s = &sim.samples[k];
                format!("{:.1},{:.1}", px(s.t), py(s.split[m]))
            })
            .collect();
        let dash = if m % 2 == 1 {
            " stroke-dasharray=\"5 3\""
        } else {
            ""
        };
        let name = if m % 2 == 0 { "drive" } else { "steer" };
        let _ = write!(
            plot,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\"{dash}><title>{name} {}</title></polyline>",
            points.join(" "),
            COLOURS[(m / 2) % COLOURS.len()],
            m / 2 + 1
        );
    }
    let _ = write!(plot, "<line id=\"marker\" x1=\"{pad}\" y1=\"10\" x2=\"{pad}\" y2=\"{bottom}\" stroke=\"#000\" stroke-width=\"1.5\"/></svg>");
    plot
}

/// Where the run's inputs came from, for the page's title: the vehicle as given (a bundled
/// name or a file) and the manoeuvre file, if any (else the paper's built-in manoeuvre).
#[derive(Debug, Clone, Default)]
pub struct Origin {
    /// The vehicle argument: a bundled vehicle's name or a file.
    pub vehicle: String,
    /// The manoeuvre file; `None` for the paper's built-in manoeuvre.
    pub manoeuvre: Option<PathBuf>,
}

/// The figures the page embeds, as SVG text.
#[derive(Debug, Clone, Default)]
pub struct Figures {
    /// Figures 4 and 5.
    pub main: Vec<String>,
    /// The traction figure, where the vehicle has friction data.
    pub traction: Option<String>,
    /// The plan's figure, for a run of a planned manoeuvre beside its plan.
    pub plan: Option<String>,
}

/// One sentence on a forward run against the threshold 1e-6 rad.
fn run_sentence(what: &str, o: &wmr::output::RunSummary) -> String {
    let worst = o.max_abs_difference_all;
    match o.first_above {
        Some(t) => format!(
            "{what} leaves the path: |forward - inverse| exceeds 1e-6 rad from t = {t:.2} s (max {} rad{}).",
            number(worst),
            o.stopped
                .as_ref()
                .map(|s| format!("; stopped: {s}"))
                .unwrap_or_default()
        ),
        None if worst < 1e-9 => format!(
            "{what} follows the path: max |forward - inverse| {} rad, numerical noise (threshold 1e-6 rad).",
            number(worst)
        ),
        None => format!(
            "{what} stays within 1e-6 rad of the path (max {} rad).",
            number(worst)
        ),
    }
}

/// The page's first paragraphs: what happened (the closed loop, the open loops, slip,
/// limits) and what to look at first.
fn findings(summary: &Summary) -> String {
    let mut lines = vec![run_sentence("The closed loop", &summary.closed_loop)];
    if let Some(o) = &summary.open_loop {
        lines.push(run_sentence("The open loop (generalized forces held)", o));
    }
    if let Some(o) = &summary.open_loop_motors {
        lines.push(run_sentence("The open loop (motor torques held)", o));
    }
    let mut out: String = lines
        .iter()
        .map(|l| format!("<p>{}</p>\n", escape(l)))
        .collect();
    let warnings = summary
        .traction
        .as_ref()
        .map(wmr::output::contact::report_lines)
        .unwrap_or_default();
    for w in &warnings {
        let _ = writeln!(out, "<p class=\"warn\">&#9888; {}</p>", escape(w));
    }
    let first = match &summary.traction {
        None => "The vehicle file has no friction data, so no slip is predicted. Look first at Figure 5 (how far the forward runs stay from the path), then at the run from above and Figure 4.".to_string(),
        Some(t) => {
            let (unit, peak) = t
                .peaks
                .peak_utilisation
                .iter()
                .fold(("", f64::NEG_INFINITY), |a, (u, p)| {
                    if p.value > a.1 { (u.as_str(), p.value) } else { a }
                });
            let slipping = t.slip.iter().any(|w| w.in_use);
            if slipping || !warnings.is_empty() {
                format!("Look first at the warnings above and the traction figure; then at Figure 5 and the run from above. Peak friction utilisation of the {} split: {peak:.3} ({}).", t.distribution, unit.replace('_', " "))
            } else {
                format!("No wheel slips with the {} split (peak friction utilisation {peak:.3}, {}) and no motor exceeds its limit. Look first at Figure 5 (how far the forward runs stay from the path), then at the run from above and Figure 4.", t.distribution, unit.replace('_', " "))
            }
        }
    };
    let _ = writeln!(out, "<p><b>{}</b></p>", escape(&first));
    out
}

/// The traction section: per wheel the peak utilisation, per motor the peak torque against
/// its limit, and the traction figure; empty without friction data.
fn traction_section(summary: &Summary, figure: Option<&String>) -> String {
    let Some(t) = &summary.traction else {
        return String::new();
    };
    let mut rows = String::new();
    for (unit, p) in &t.peaks.peak_utilisation {
        let mn = t
            .minimum_norm
            .as_ref()
            .and_then(|m| m.peak_utilisation.get(unit))
            .map(|q| format!("; minimum-norm split {:.3} at {:.2} s", q.value, q.t_s))
            .unwrap_or_default();
        let _ = write!(
            rows,
            "<tr><td>{}: peak friction utilisation ({} split){}</td><td>{:.3} at {:.2} s</td></tr>",
            escape(&unit.replace('_', " ")),
            escape(&t.distribution),
            escape(&mn),
            p.value,
            p.t_s
        );
    }
    for (motor, p) in &t.peaks.peak_torque {
        let limit = p.limit.map_or_else(
            || "no limit".to_string(),
            |l| {
                format!(
                    "{:.1} % of the limit {}",
                    100.0 * p.torque / l,
                    super::torque_unit::torque_text(l)
                )
            },
        );
        let _ = write!(
            rows,
            "<tr><td>peak |{}|</td><td>{} at {:.2} s, {}</td></tr>",
            escape(motor),
            escape(&super::torque_unit::torque_text(p.torque)),
            p.t_s,
            escape(&limit)
        );
    }
    format!(
        "<h2>Traction</h2>\n<table>{rows}</table>\n{}",
        figure
            .map(|f| format!("<div class=\"figure\">{}</div>", inline_svg(f)))
            .unwrap_or_default()
    )
}

/// The page's title: the vehicle and the manoeuvre, each with where it came from.
fn title(vehicle: &Vehicle, sim: &Simulation, origin: &Origin) -> String {
    let vsource = if origin.vehicle.is_empty() || origin.vehicle == vehicle.name {
        "bundled".to_string()
    } else {
        origin.vehicle.clone()
    };
    let msource = origin.manoeuvre.as_ref().map_or_else(
        || "built in, docs/model.md §8".to_string(),
        |p| p.display().to_string(),
    );
    format!(
        "Vehicle {} ({vsource}) on manoeuvre {} ({msource})",
        vehicle.name, sim.manoeuvre.name
    )
}

/// The page's style sheet; `RAMP` stands for the load colours' gradient stops.
const STYLE: &str = r#"body { font-family: sans-serif; margin: 1.5em auto; max-width: 1320px; color: #111; }
table { border-collapse: collapse; } td { border-bottom: 1px solid #ddd; padding: 2px 10px; }
td:last-child { text-align: right; font-family: monospace; }
.row { display: flex; gap: 2em; flex-wrap: wrap; align-items: flex-start; }
.figure svg { width: 100%; height: auto; }
.row > div { min-width: 0; max-width: 100%; flex: 1 1 0; }
.row > div:first-child { flex: 0 1 auto; }
#anim, #torques { max-width: 100%; height: auto; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; }
.warn { color: #a40000; font-weight: bold; }
#ramp { display: inline-block; width: 160px; height: 12px; background: linear-gradient(to right, RAMP); vertical-align: middle; }
"#;

/// The page's player: shows frame k of the embedded data, plays and scrubs.
const SCRIPT: &str = r#"const D = JSON.parse(document.getElementById("data").textContent);
const n = D.n, F = D.frames, deg = 180 / Math.PI;
const slider = document.getElementById("slider"), button = document.getElementById("play");
const el = id => document.getElementById(id);
function show(k) {
  const f = F[k];
  el("vehicle").setAttribute("transform", "translate(" + f[1] + " " + f[2] + ") rotate(" + f[3] * deg + ")");
  for (let i = 0; i < n; i++) {
    el("unit" + i).setAttribute("transform", "translate(" + D.axes[i][0] + " " + D.axes[i][1] + ") rotate(" + f[4 + i] * deg + ")");
    el("wheel" + i).setAttribute("fill", D.ramp[f[4 + n + i]]);
  }
  el("traced").setAttribute("points", F.slice(0, k + 1).map(g => g[4 + 2 * n] + "," + g[5 + 2 * n]).join(" "));
  const icr = el("icr");
  if (f[6 + 2 * n] === null) icr.setAttribute("visibility", "hidden");
  else { icr.setAttribute("visibility", "visible"); icr.setAttribute("transform", "translate(" + f[6 + 2 * n] + " " + f[7 + 2 * n] + ")"); }
  const x = D.plot[0] + D.plot[1] * f[0] / D.plot[2];
  el("marker").setAttribute("x1", x); el("marker").setAttribute("x2", x);
  el("clock").textContent = el("time").textContent = "t = " + f[0].toFixed(1) + " s";
  slider.value = k;
}
let playing = false, start = 0, t0 = 0;
function tick(now) {
  if (!playing) return;
  const t = t0 + 4 * (now - start) / 1000;
  let k = F.findIndex(f => f[0] >= t);
  if (k < 0) { k = F.length - 1; playing = false; button.textContent = "Play"; }
  show(k);
  if (playing) requestAnimationFrame(tick);
}
button.onclick = () => {
  playing = !playing; button.textContent = playing ? "Pause" : "Play";
  if (playing) {
    let k = +slider.value; if (k >= F.length - 1) k = 0;
    t0 = F[k][0]; start = performance.now(); requestAnimationFrame(tick);
  }
};
slider.oninput = () => { playing = false; button.textContent = "Play"; show(+slider.value); };
show(0);
"#;

/// The units' colours in the torque plot, with their indices and names.
fn unit_legend(shape: &Shape) -> String {
    shape
        .units
        .iter()
        .enumerate()
        .map(|(i, u)| {
            format!(
                "<span style=\"color:{}\">&#9644; {} {}</span> ",
                COLOURS[i % COLOURS.len()],
                i + 1,
                escape(&u.name)
            )
        })
        .collect()
}

/// The style sheet with the load colours' gradient.
fn style_sheet() -> String {
    let ramp: Vec<String> = (0..=4)
        .map(|i| {
            let [r, g, b] = load_colour(i as f64 / 4.0);
            format!("#{r:02x}{g:02x}{b:02x}")
        })
        .collect();
    STYLE.replace("RAMP", &ramp.join(", "))
}

/// The page's HTML.
pub fn html(
    vehicle: &Vehicle,
    vehicle_text: &str,
    sim: &Simulation,
    summary: &Summary,
    origin: &Origin,
    figures: &Figures,
) -> Result<String, DrawFailure> {
    let page = layout(vehicle, sim);
    let data = embedded_data(&page);
    let anim = animated_view(&page);
    let plot = torque_plot(&page);
    let Page {
        n, shape, picks, ..
    } = &page;
    let n = *n;

    let drawing = inline_svg(&drawing::svg(vehicle, &[])?);
    let independent = vehicle.independent.as_ref().map_or_else(
        || "none (platform coordinates)".to_string(),
        |joints| {
            joints
                .iter()
                .map(|j| j.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        },
    );
    let legend = unit_legend(shape);
    let rows: String = summary_rows(summary)
        .iter()
        .map(|(q, v)| format!("<tr><td>{}</td><td>{}</td></tr>", escape(q), escape(v)))
        .collect();
    let embed = |f: &String| format!("<div class=\"figure\">{}</div>", inline_svg(f));
    let main: String = figures.main.iter().map(embed).collect();
    let plan = figures
        .plan
        .as_ref()
        .map(|f| {
            format!(
                "<h2>Plan</h2>\n<p>The plan this manoeuvre was timed by (wmr plan).</p>\n{}",
                embed(f)
            )
        })
        .unwrap_or_default();
    let m = &sim.manoeuvre;
    let page = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>wmr: {vname} / {mname}</title>
<style>
{style}</style></head><body>
<h1>{title}</h1>
{findings}<h2>Vehicle</h2>
<div class="row"><div>{drawing}</div><div>
<p><b>{vname}</b>: {vdesc}</p>
<p>{units} wheel units: {unit_names}</p>
<p>Independent set: {independent}; the simulation ran in {coords} coordinates.</p>
<details><summary>Vehicle file</summary><pre>{vtext}</pre></details>
</div></div>
<h2>Manoeuvre</h2>
<p><b>{mname}</b>: {mdesc}. Duration {duration} s, samples every {dt} s, backend {backend}.</p>
<h2>Summary</h2>
<table>{rows}</table>
<h2>The run from above</h2>
<p><button id="play">Play</button> <input id="slider" type="range" min="0" max="{last}" value="0" style="width:480px"> <span id="time">t = 0.0 s</span></p>
<div class="row" style="flex-wrap: nowrap"><div>{anim}</div><div>
<p>Dashed grey: the reference path of C (inverse kinematics); blue: C in the closed-loop forward run;
magenta cross: the instantaneous centre of rotation. Wheel colour: drive torque relative to that motor's peak,
0 <span id="ramp"></span> 1.</p>
{plot}<p>{legend}</p></div></div>
{traction}
<h2>Figures</h2>
{main}
{plan}
<script type="application/json" id="data">{data}</script>
<script>
{script}</script>
</body></html>
"#,
        title = escape(&title(vehicle, sim, origin)),
        findings = findings(summary),
        traction = traction_section(summary, figures.traction.as_ref()),
        vname = escape(&vehicle.name),
        mname = escape(&m.name),
        vdesc = escape(&vehicle.description),
        units = n,
        unit_names = shape
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| format!("{} {}", i + 1, escape(&u.name)))
            .collect::<Vec<_>>()
            .join(", "),
        coords = match sim.coordinates {
            wmr::sim::coordinates::Coordinates::Joints => "joint",
            wmr::sim::coordinates::Coordinates::Platform => "platform",
        },
        vtext = escape(vehicle_text),
        mdesc = escape(&m.description),
        duration = short(m.duration),
        dt = short(sim.options.dt),
        backend = escape(&summary.backend),
        style = style_sheet(),
        script = SCRIPT,
        last = picks.len().saturating_sub(1),
    );
    Ok(page)
}

/// Writes `report.html` into the folder of the run's other outputs, embedding the
/// `figure4.svg`, `figure5.svg` and `traction.svg` found there, and the `plan.svg` beside
/// a planned manoeuvre's file (`planned.toml`, as `wmr plan` writes it).
pub fn write_report(
    vehicle: &Vehicle,
    vehicle_text: &str,
    sim: &Simulation,
    summary: &Summary,
    origin: &Origin,
    dir: &Path,
) -> Result<PathBuf, ViewError> {
    let file = dir.join("report.html");
    let read = |f: &Path| std::fs::read_to_string(f).ok();
    let figures = Figures {
        main: ["figure4.svg", "figure5.svg"]
            .iter()
            .filter_map(|f| read(&dir.join(f)))
            .collect(),
        traction: read(&dir.join("traction.svg")),
        // `wmr plan` writes planned.toml beside plan.svg.
        plan: origin
            .manoeuvre
            .as_ref()
            .filter(|m| m.file_name().is_some_and(|f| f == "planned.toml"))
            .and_then(|m| read(&m.with_file_name("plan.svg"))),
    };
    let page = html(vehicle, vehicle_text, sim, summary, origin, &figures).map_err(|reason| {
        ViewError::Draw {
            file: file.clone(),
            reason: reason.0,
        }
    })?;
    wmr_files::write_atomic(&file, page.as_bytes()).map_err(super::io_error)?;
    Ok(file)
}
