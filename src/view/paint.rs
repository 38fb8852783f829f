//! Paints scenes (see [`super::scene`]) with plotters onto any of its backends: the GIF's
//! RGB frames, the vehicle drawing's PNG and SVG.

use crate::view::DrawFailure;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::scene::{grid_step, load_colour, Bounds, Frame, Point};

/// The colours drawn, each in the animation's fixed palette (see [`super::gif::palette`]).
pub mod colour {
    use plotters::style::RGBColor;
    /// The background.
    pub const BACKGROUND: RGBColor = RGBColor(255, 255, 255);
    /// The ground grid.
    pub const GRID: RGBColor = RGBColor(221, 221, 221);
    /// The platform's fill.
    pub const PLATFORM_FILL: RGBColor = RGBColor(204, 204, 255);
    /// The platform's edge.
    pub const PLATFORM_EDGE: RGBColor = RGBColor(51, 51, 153);
    /// Ink: steering axes, trails, wheel edges, text.
    pub const INK: RGBColor = RGBColor(0, 0, 0);
    /// The path of C traced so far.
    pub const PATH: RGBColor = RGBColor(0, 102, 204);
    /// The reference (inverse-kinematics) path.
    pub const REFERENCE: RGBColor = RGBColor(153, 153, 153);
    /// The instantaneous centre of rotation.
    pub const ICR: RGBColor = RGBColor(204, 0, 204);
    /// The platform's mass centre, and a slipping wheel's outline.
    pub const MASS_CENTRE: RGBColor = RGBColor(204, 0, 0);
}

/// Maps N coordinates (m) onto a picture's pixels, x to the right and y up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// The part of the ground shown.
    pub bounds: Bounds,
    /// The picture's size, px.
    pub size: (u32, u32),
}

impl Viewport {
    /// The view of a box of ground, fitted into a picture of the given size.
    pub fn fit(bounds: Bounds, size: (u32, u32)) -> Viewport {
        Viewport {
            bounds: bounds.with_aspect(size.0 as f64, size.1 as f64),
            size,
        }
    }

    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        self.size.0 as f64 / (self.bounds.max[0] - self.bounds.min[0])
    }

    /// The pixel of a ground point.
    pub fn pixel(&self, p: Point) -> (i32, i32) {
        let s = self.scale();
        (
            ((p[0] - self.bounds.min[0]) * s).round() as i32,
            (self.size.1 as f64 - (p[1] - self.bounds.min[1]) * s).round() as i32,
        )
    }
}

/// The result of a drawing step.
pub type DrawResult = Result<(), DrawFailure>;

fn err<E: std::fmt::Debug>(e: E) -> DrawFailure {
    DrawFailure(format!("{e:?}"))
}

/// The ground grid and a scale bar in the lower-left corner.
pub fn ground<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, view: &Viewport) -> DrawResult {
    let b = view.bounds;
    let step = grid_step(b.max[0] - b.min[0], 8.0);
    let style = ShapeStyle::from(colour::GRID).stroke_width(1);
    let mut x = (b.min[0] / step).ceil() * step;
    while x <= b.max[0] {
        let line = vec![view.pixel([x, b.min[1]]), view.pixel([x, b.max[1]])];
        area.draw(&PathElement::new(line, style)).map_err(err)?;
        x += step;
    }
    let mut y = (b.min[1] / step).ceil() * step;
    while y <= b.max[1] {
        let line = vec![view.pixel([b.min[0], y]), view.pixel([b.max[0], y])];
        area.draw(&PathElement::new(line, style)).map_err(err)?;
        y += step;
    }
    let (h, px) = (view.size.1 as i32, (step * view.scale()).round() as i32);
    let (x0, y0) = (16, h - 16);
    let ink = ShapeStyle::from(colour::INK).stroke_width(2);
    let bar = vec![(x0, y0 - 5), (x0, y0), (x0 + px, y0), (x0 + px, y0 - 5)];
    area.draw(&PathElement::new(bar, ink)).map_err(err)?;
    area.draw(&Text::new(
        format!("{} m", trim(step)),
        (x0 + px + 6, y0 - 14),
        ("sans-serif", 15).into_font().color(&colour::INK),
    ))
    .map_err(err)?;
    Ok(())
}

/// A length without trailing zeros.
pub fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// How a polyline is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// A solid line.
    Solid,
    /// Dashes of 8 px with gaps of 6 px.
    Dashed,
}

/// A polyline of ground points, solid or dashed.
pub fn path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &Viewport,
    points: &[Point],
    colour: RGBColor,
    width: u32,
    stroke: Stroke,
) -> DrawResult {
    if points.len() < 2 {
        return Ok(());
    }
    let px: Vec<(i32, i32)> = points.iter().map(|&p| view.pixel(p)).collect();
    let style = ShapeStyle::from(colour).stroke_width(width);
    match stroke {
        Stroke::Solid => area.draw(&PathElement::new(px, style)),
        Stroke::Dashed => area.draw(&DashedPathElement::new(px, 8, 6, style)),
    }
    .map_err(err)
}

/// An arrow from `from` to `to` (pixels) with a head of `head` px.
pub fn arrow<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    from: (i32, i32),
    to: (i32, i32),
    head: f64,
    style: ShapeStyle,
) -> DrawResult {
    let (dx, dy) = ((to.0 - from.0) as f64, (to.1 - from.1) as f64);
    let len = dx.hypot(dy);
    area.draw(&PathElement::new(vec![from, to], style))
        .map_err(err)?;
    if len < 1.0 {
        return Ok(());
    }
    let (ux, uy) = (dx / len, dy / len);
    let wing = |side: f64| {
        (
            (to.0 as f64 - head * ux - side * 0.5 * head * uy).round() as i32,
            (to.1 as f64 - head * uy + side * 0.5 * head * ux).round() as i32,
        )
    };
    area.draw(&Polygon::new(
        vec![wing(1.0), to, wing(-1.0)],
        style.color.filled(),
    ))
    .map_err(err)
}

fn polygon<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &Viewport,
    points: &[Point],
    fill: RGBColor,
    edge: RGBColor,
) -> DrawResult {
    let px: Vec<(i32, i32)> = points.iter().map(|&p| view.pixel(p)).collect();
    area.draw(&Polygon::new(px.clone(), fill.filled()))
        .map_err(err)?;
    let mut closed = px;
    closed.push(closed[0]);
    area.draw(&PathElement::new(
        closed,
        ShapeStyle::from(edge).stroke_width(1),
    ))
    .map_err(err)
}

/// The vehicle: platform with its heading (an arrow along its x axis from C), then per unit
/// the trail, a slipping wheel ringed in red, the wheel (coloured by its drive load) and
/// the steering axis; the mass centre if asked; the instantaneous centre where it is in view.
pub fn vehicle<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &Viewport,
    frame: &Frame,
    mass_centre: bool,
) -> DrawResult {
    polygon(
        area,
        view,
        &frame.outline,
        colour::PLATFORM_FILL,
        colour::PLATFORM_EDGE,
    )?;
    // The heading: the platform frame's x axis from C to the front.
    let edge = ShapeStyle::from(colour::PLATFORM_EDGE).stroke_width(2);
    arrow(
        area,
        view.pixel(frame.c),
        view.pixel(frame.nose),
        10.0,
        edge,
    )?;
    let ink = ShapeStyle::from(colour::INK).stroke_width(1);
    let dot = (0.06 * view.scale()).clamp(2.0, 5.0) as i32;
    for u in &frame.units {
        area.draw(&PathElement::new(
            vec![view.pixel(u.axis), view.pixel(u.centre)],
            ink.stroke_width(2),
        ))
        .map_err(err)?;
        let [r, g, b] = load_colour(u.load);
        polygon(area, view, &u.wheel, RGBColor(r, g, b), colour::INK)?;
        if u.slip {
            // A slipping wheel: ringed in red and named so.
            let (x, y) = view.pixel(u.centre);
            let reach = u.wheel.iter().map(|&p| {
                let q = view.pixel(p);
                (((q.0 - x) as f64).hypot((q.1 - y) as f64)).round() as i32
            });
            let radius = reach.max().unwrap_or(0) + 5;
            let red = ShapeStyle::from(colour::MASS_CENTRE).stroke_width(2);
            area.draw(&Circle::new((x, y), radius, red)).map_err(err)?;
            area.draw(&Text::new(
                "slip",
                (x + radius - 2, y - radius - 12),
                ("sans-serif", 14).into_font().color(&colour::MASS_CENTRE),
            ))
            .map_err(err)?;
        }
        area.draw(&Circle::new(view.pixel(u.axis), dot, colour::INK.filled()))
            .map_err(err)?;
    }
    if mass_centre {
        let (x, y) = view.pixel(frame.mass_centre);
        let style = ShapeStyle::from(colour::MASS_CENTRE).stroke_width(2);
        area.draw(&Circle::new((x, y), dot + 2, style))
            .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x - dot - 5, y), (x + dot + 5, y)],
            style,
        ))
        .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x, y - dot - 5), (x, y + dot + 5)],
            style,
        ))
        .map_err(err)?;
    }
    if let Some(p) = frame.icr.filter(|p| view.bounds.contains(*p)) {
        let (x, y) = view.pixel(p);
        let style = ShapeStyle::from(colour::ICR).stroke_width(2);
        area.draw(&PathElement::new(
            vec![(x - 6, y - 6), (x + 6, y + 6)],
            style,
        ))
        .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x - 6, y + 6), (x + 6, y - 6)],
            style,
        ))
        .map_err(err)?;
        area.draw(&Text::new(
            "ICR",
            (x + 8, y - 18),
            ("sans-serif", 13).into_font().color(&colour::ICR),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The key in the lower-right corner: the reference path dashed grey, the traced path
/// blue, and the wheels' colour ramp of drive torque relative to that motor's peak.
pub fn key<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, view: &Viewport) -> DrawResult {
    let (w, h) = (view.size.0 as i32, view.size.1 as i32);
    let font = ("sans-serif", 13).into_font().color(&colour::INK);
    let (x0, y1, y2) = (w - 300, h - 40, h - 18);
    area.draw(&DashedPathElement::new(
        vec![(x0, y1), (x0 + 28, y1)],
        8,
        6,
        ShapeStyle::from(colour::REFERENCE).stroke_width(2),
    ))
    .map_err(err)?;
    area.draw(&Text::new("reference", (x0 + 34, y1 - 7), font.clone()))
        .map_err(err)?;
    area.draw(&PathElement::new(
        vec![(x0 + 120, y1), (x0 + 148, y1)],
        ShapeStyle::from(colour::PATH).stroke_width(2),
    ))
    .map_err(err)?;
    area.draw(&Text::new("closed loop", (x0 + 154, y1 - 7), font.clone()))
        .map_err(err)?;
    let (bx, bw) = (w - 96, 64);
    area.draw(&Text::new(
        "wheel: |drive torque| / peak",
        (x0, y2 - 7),
        font.clone(),
    ))
    .map_err(err)?;
    area.draw(&Text::new("0", (bx - 11, y2 - 7), font.clone()))
        .map_err(err)?;
    for i in 0..bw {
        let [r, g, b] = load_colour(i as f64 / (bw - 1) as f64);
        area.draw(&Rectangle::new(
            [(bx + i, y2 - 6), (bx + i + 1, y2 + 6)],
            RGBColor(r, g, b).filled(),
        ))
        .map_err(err)?;
    }
    area.draw(&Text::new("1", (bx + bw + 4, y2 - 7), font))
        .map_err(err)
}

/// A clock face with one hand turning once per minute and the time, in the upper-right corner.
pub fn clock<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &Viewport,
    t: f64,
) -> DrawResult {
    let (w, radius) = (view.size.0 as i32, 16);
    let centre = (w - 24, 24);
    area.draw(&Circle::new(centre, radius, colour::BACKGROUND.filled()))
        .map_err(err)?;
    area.draw(&Circle::new(
        centre,
        radius,
        ShapeStyle::from(colour::INK).stroke_width(2),
    ))
    .map_err(err)?;
    let a = std::f64::consts::TAU * (t / 60.0);
    let tip = (
        centre.0 + (0.8 * radius as f64 * a.sin()).round() as i32,
        centre.1 - (0.8 * radius as f64 * a.cos()).round() as i32,
    );
    area.draw(&PathElement::new(
        vec![centre, tip],
        ShapeStyle::from(colour::INK).stroke_width(2),
    ))
    .map_err(err)?;
    area.draw(&Text::new(
        format!("t = {t:.1} s"),
        (w - 140, 14),
        ("sans-serif", 16).into_font().color(&colour::INK),
    ))
    .map_err(err)
}

/// The slope's mark in the top-left corner (docs/model.md §19): an arrow pointing downhill
/// (phi from the X axis, on screen y up), with the slope in degrees; nothing on level ground.
pub fn downhill<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    ground: &wmr::manoeuvre::Ground,
) -> DrawResult {
    if ground.is_level() {
        return Ok(());
    }
    let (centre, half) = ((40.0, 44.0), 18.0);
    let (s, c) = ground.downhill().sin_cos();
    let at = |along: f64, across: f64| {
        (
            (centre.0 + along * c - across * s).round() as i32,
            (centre.1 - along * s - across * c).round() as i32,
        )
    };
    let style = ShapeStyle::from(colour::INK).stroke_width(2);
    let (tail, tip) = (at(-half, 0.0), at(half, 0.0));
    area.draw(&PathElement::new(vec![tail, tip], style))
        .map_err(err)?;
    area.draw(&PathElement::new(
        vec![at(half - 8.0, 6.0), tip, at(half - 8.0, -6.0)],
        style,
    ))
    .map_err(err)?;
    area.draw(&Text::new(
        format!("downhill, {} deg", trim(ground.slope_degrees())),
        (8, 72),
        ("sans-serif", 14).into_font().color(&colour::INK),
    ))
    .map_err(err)
}
