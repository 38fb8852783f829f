//! The vehicle drawn from above in its platform frame B (x forward to the right, y to the
//! left upwards): platform outline, steering axes, trails, wheels, the platform's mass
//! centre, the frame's axes at C, unit names with their indices (the order of `--psi`),
//! and the track and wheelbase as dimension lines; no text overlaps another. SVG or PNG;
//! the report embeds the SVG.

use crate::view::DrawFailure;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::paint::{self, colour, DrawResult, Viewport};
use super::scene::{Bounds, Frame, Shape};
use super::ViewError;
use wmr_derive::Vehicle;

/// The drawing's size, px.
pub const SIZE: (u32, u32) = (640, 560);

/// The steering angles of the drawing: the given ones, missing ones 0.
pub fn steering(vehicle: &Vehicle, psi: &[f64]) -> Vec<f64> {
    (0..vehicle.n())
        .map(|i| psi.get(i).copied().unwrap_or(0.0))
        .collect()
}

/// A text of the drawing: the string, its anchor pixel, alignment and font size (px).
#[derive(Clone)]
struct Label {
    text: String,
    at: (i32, i32),
    h: HPos,
    v: VPos,
    size: u32,
}

impl Label {
    fn new(text: impl Into<String>, at: (i32, i32), h: HPos, v: VPos, size: u32) -> Label {
        Label {
            text: text.into(),
            at,
            h,
            v,
            size,
        }
    }

    /// The box it covers, [x0, y0, x1, y1] px, estimated at 0.62 em a character, 1 em high.
    fn bounds(&self) -> [f64; 4] {
        let (size, (x, y)) = (self.size as f64, (self.at.0 as f64, self.at.1 as f64));
        let w = 0.62 * size * self.text.chars().count() as f64;
        let x0 = match self.h {
            HPos::Left => x,
            HPos::Center => x - 0.5 * w,
            HPos::Right => x - w,
        };
        let y0 = match self.v {
            VPos::Top => y,
            VPos::Center => y - 0.5 * size,
            VPos::Bottom => y - size,
        };
        [x0, y0, x0 + w, y0 + size]
    }
}

/// Whether two boxes [x0, y0, x1, y1] overlap.
fn overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// The label moved to its anchor or the nearest of a spiral of shifts (6 px steps) where
/// it overlaps no box in `placed` and stays in the picture; its box is added to `placed`.
fn place(placed: &mut Vec<[f64; 4]>, label: Label) -> Label {
    let fits = |l: &Label| {
        let b = l.bounds();
        b[0] >= 0.0
            && b[1] >= 0.0
            && b[2] <= SIZE.0 as f64
            && b[3] <= SIZE.1 as f64
            && !placed.iter().any(|p| overlap(*p, b))
    };
    let shifts = (0..=12).flat_map(|r: i32| {
        let d = 6 * r;
        [
            (0, 0),
            (0, d),
            (0, -d),
            (d, 0),
            (-d, 0),
            (d, d),
            (-d, d),
            (d, -d),
            (-d, -d),
        ]
    });
    let moved = |(dx, dy): (i32, i32)| Label {
        at: (label.at.0 + dx, label.at.1 + dy),
        ..label.clone()
    };
    let best = shifts.map(moved).find(|l| fits(l)).unwrap_or(label.clone());
    placed.push(best.bounds());
    best
}

/// A viewport of the picture in which ground box `b` fills the pixel rectangle `rect`
/// ([x0, y0, x1, y1]) as far as its aspect allows, centred.
fn view_into(b: Bounds, rect: [f64; 4]) -> Viewport {
    let (bw, bh) = (
        (b.max[0] - b.min[0]).max(1e-9),
        (b.max[1] - b.min[1]).max(1e-9),
    );
    let s = ((rect[2] - rect[0]) / bw).min((rect[3] - rect[1]) / bh);
    let centre = [0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1])];
    let (px, py) = (0.5 * (rect[0] + rect[2]), 0.5 * (rect[1] + rect[3]));
    let (w, h) = (SIZE.0 as f64, SIZE.1 as f64);
    let min = [centre[0] - px / s, centre[1] - (h - py) / s];
    Viewport {
        bounds: Bounds {
            min,
            max: [min[0] + w / s, min[1] + h / s],
        },
        size: SIZE,
    }
}

/// The drawing's texts, placed so that none overlaps another: title, footnote, dimensions,
/// unit names with their indices, the frame's axis names; and the lines of the dimensions
/// and the frame's axes (pairs of pixels, arrows last).
struct Layout {
    view: Viewport,
    labels: Vec<Label>,
    lines: Vec<[(i32, i32); 2]>,
    arrows: Vec<[(i32, i32); 2]>,
}

/// The layout of the drawing of `frame` (the vehicle at rest at the origin).
fn layout(vehicle: &Vehicle, shape: &Shape, frame: &Frame, psi: &[f64]) -> Layout {
    let (w, h) = (SIZE.0 as i32, SIZE.1 as i32);
    let points = frame
        .outline
        .iter()
        .copied()
        .chain(frame.units.iter().flat_map(|u| u.wheel));
    let b = Bounds::around(points, 0.0);
    // Bands: the title on top, the footnote and the wheelbase below, the track on the left.
    let view = view_into(b, [170.0, 72.0, w as f64 - 110.0, h as f64 - 104.0]);
    let mut placed = Vec::new();
    let mut labels = Vec::new();
    let mut lines = Vec::new();
    let angles = if psi.iter().all(|p| *p == 0.0) {
        "0".to_string()
    } else {
        let list: Vec<String> = psi.iter().map(|p| format!("{p:.2}")).collect();
        format!("({}) rad", list.join(", "))
    };
    let mut put = |l: Label, placed: &mut Vec<[f64; 4]>| labels.push(place(placed, l));
    put(
        Label::new(
            format!("{}: from above at psi = {angles}", vehicle.name),
            (w / 2, 8),
            HPos::Center,
            VPos::Top,
            18,
        ),
        &mut placed,
    );
    put(
        Label::new(
            "dots: steering axes A_i; +: mass centre; arrows: frame B at C",
            (w / 2, h - 6),
            HPos::Center,
            VPos::Bottom,
            13,
        ),
        &mut placed,
    );
    let xs = shape.units.iter().map(|u| u.axis[0]);
    let ys = shape.units.iter().map(|u| u.axis[1]);
    let (x_min, x_max) = (
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    );
    let (y_min, y_max) = (
        ys.clone().fold(f64::INFINITY, f64::min),
        ys.fold(f64::NEG_INFINITY, f64::max),
    );
    if x_max - x_min > 1e-9 {
        let y = h - 76;
        let (p0, p1) = (view.pixel([x_min, 0.0]).0, view.pixel([x_max, 0.0]).0);
        lines.extend([
            [(p0, y), (p1, y)],
            [(p0, y - 6), (p0, y + 6)],
            [(p1, y - 6), (p1, y + 6)],
        ]);
        let text = format!("wheelbase {:.3} m", x_max - x_min);
        put(
            Label::new(text, ((p0 + p1) / 2, y + 8), HPos::Center, VPos::Top, 14),
            &mut placed,
        );
    }
    if y_max - y_min > 1e-9 {
        let x = view.pixel([b.min[0], 0.0]).0 - 28;
        let (p0, p1) = (view.pixel([0.0, y_min]).1, view.pixel([0.0, y_max]).1);
        lines.extend([
            [(x, p0), (x, p1)],
            [(x - 6, p0), (x + 6, p0)],
            [(x - 6, p1), (x + 6, p1)],
        ]);
        let text = format!("track {:.3} m", y_max - y_min);
        put(
            Label::new(text, (x - 8, (p0 + p1) / 2), HPos::Right, VPos::Center, 14),
            &mut placed,
        );
    }
    // Unit names with their indices (the order of --psi), outward of each steering axis
    // from the axes' centroid.
    let n = shape.units.len() as f64;
    let centroid = [0, 1].map(|k| shape.units.iter().map(|u| u.axis[k]).sum::<f64>() / n);
    for (i, (u, f)) in shape.units.iter().zip(&frame.units).enumerate() {
        let l = name_label(format!("{} {}", i + 1, u.name), u, f.axis, centroid, &view);
        put(l, &mut placed);
    }
    // The platform frame B at C: x (drawn with the vehicle's heading) and y.
    let c = view.pixel(frame.c);
    let nose = view.pixel(frame.nose);
    // y as long as 0.6 of the shorter of x and the platform's half width, so that it
    // stays clear of the wheels.
    let top = view.pixel([0.0, b.max[1]]).1;
    let reach = (nose.0 - c.0).min(c.1 - top);
    let y_tip = (c.0, c.1 - (reach * 3 / 5).max(24));
    put(
        Label::new("x", (nose.0 + 4, nose.1 - 4), HPos::Left, VPos::Bottom, 14),
        &mut placed,
    );
    put(
        Label::new("y", (y_tip.0 + 6, y_tip.1), HPos::Left, VPos::Top, 14),
        &mut placed,
    );
    put(
        Label::new("C", (c.0 - 6, c.1 + 4), HPos::Right, VPos::Top, 14),
        &mut placed,
    );
    Layout {
        view,
        labels,
        lines,
        arrows: vec![[c, y_tip]],
    }
}

fn paint_drawing<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    vehicle: &Vehicle,
    psi: &[f64],
) -> DrawResult {
    let shape = Shape::new(vehicle);
    let psi = steering(vehicle, psi);
    let frame = Frame::new(&shape, 0.0, [0.0; 3], &psi, &[], [0.0; 3]);
    let layout = layout(vehicle, &shape, &frame, &psi);
    area.fill(&colour::BACKGROUND)
        .map_err(|e| format!("{e:?}"))?;
    paint::vehicle(area, &layout.view, &frame, true)?;
    let ink = ShapeStyle::from(colour::INK).stroke_width(1);
    for line in &layout.lines {
        area.draw(&PathElement::new(line.to_vec(), ink))
            .map_err(|e| format!("{e:?}"))?;
    }
    let edge = ShapeStyle::from(colour::PLATFORM_EDGE).stroke_width(2);
    for [from, to] in &layout.arrows {
        paint::arrow(area, *from, *to, 10.0, edge)?;
    }
    for l in &layout.labels {
        let font = ("sans-serif", l.size)
            .into_font()
            .color(&colour::INK)
            .pos(Pos::new(l.h, l.v));
        area.draw(&Text::new(l.text.clone(), l.at, font))
            .map_err(|e| format!("{e:?}"))?;
    }
    area.present().map_err(|e| DrawFailure(format!("{e:?}")))
}

/// A unit's name: outward of its steering axis `axis` (drawn position) from the axes'
/// centroid, above or below for units off the centre line or behind, else beside.
fn name_label(
    text: String,
    u: &super::scene::UnitShape,
    axis: [f64; 2],
    centroid: [f64; 2],
    view: &Viewport,
) -> Label {
    let d = [u.axis[0] - centroid[0], u.axis[1] - centroid[1]];
    let len = d[0].hypot(d[1]);
    let dir = if len > 1e-9 {
        [d[0] / len, d[1] / len]
    } else {
        [0.0, 1.0]
    };
    let (x, y) = view.pixel(axis);
    let reach = ((u.radius + u.trail.abs()) * view.scale()).round() as i32 + 8;
    // Left of the platform are the track's line and label: a unit there is named above.
    if dir[1].abs() > 0.3 || dir[0] < 0.0 {
        let (dy, v) = if dir[1] >= 0.0 {
            (-(0.3 * u.radius * view.scale()) as i32 - 8, VPos::Bottom)
        } else {
            ((0.3 * u.radius * view.scale()) as i32 + 8, VPos::Top)
        };
        Label::new(text, (x, y + dy), HPos::Center, v, 15)
    } else if dir[0] > 0.0 {
        Label::new(text, (x + reach, y), HPos::Left, VPos::Center, 15)
    } else {
        Label::new(text, (x - reach, y), HPos::Right, VPos::Center, 15)
    }
}

/// The drawing as SVG text.
pub fn svg(vehicle: &Vehicle, psi: &[f64]) -> Result<String, DrawFailure> {
    super::ensure_font()?;
    let mut text = String::new();
    {
        let area = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        paint_drawing(&area, vehicle, psi)?;
    }
    Ok(text)
}

/// Writes the drawing to a `.svg` or `.png` file.
pub fn write(vehicle: &Vehicle, psi: &[f64], file: &Path) -> Result<(), ViewError> {
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let draw_error = |reason: DrawFailure| ViewError::Draw {
        file: file.to_path_buf(),
        reason: reason.0,
    };
    match ext.as_deref() {
        // Both are written beside the file and renamed over it once complete: a failure
        // leaves an earlier picture byte for byte and no temporary behind.
        Some("svg") => {
            let text = svg(vehicle, psi).map_err(draw_error)?;
            wmr_files::write_atomic(file, text.as_bytes()).map_err(super::io_error)
        }
        Some("png") => {
            super::ensure_font().map_err(draw_error)?;
            wmr_files::write_by_path(file, |temp| {
                let area = BitMapBackend::new(temp, SIZE).into_drawing_area();
                paint_drawing(&area, vehicle, psi)
            })
            .map_err(|e| match e {
                wmr_files::ByPathError::Render(reason) => super::render_error(file, reason),
                wmr_files::ByPathError::File(e) => super::io_error(e),
            })
        }
        _ => Err(ViewError::Format {
            file: file.to_path_buf(),
        }),
    }
}
