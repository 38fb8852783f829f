//! `animation.gif`: the run from above. One frame every [`FRAME_INTERVAL`] s of simulated time,
//! played at [`FPS`] frames per second, so a 60 s manoeuvre plays in 15 s: 151 frames of
//! [`SIZE`] px, `floor(T / 0.4) + 1` for a run that reaches T seconds; a run shorter than
//! 16 s gets at least [`MIN_FRAMES`] frames where it has the samples (one per sample
//! at most), so that a short dash is not a slide show of four pictures.
//!
//! Each frame is painted with plotters into an RGB buffer and mapped to a fixed palette by
//! nearest colour: the 6 x 6 x 6 cube of the levels 0, 51, ..., 255, the greys 17 k, and one
//! transparent entry. After the first frame only the rectangle that changed is stored, its
//! unchanged pixels transparent.

use crate::view::DrawFailure;
use std::borrow::Cow;
use std::path::Path;

use plotters::prelude::*;

use super::paint::{self, Viewport};
use super::scene::{Bounds, Frame, Point, Shape};
use super::ViewError;
use wmr::sim::run::Simulation;
use wmr_derive::Vehicle;

/// Simulated time between frames, s.
pub const FRAME_INTERVAL: f64 = 0.4;

/// The most frames of one animation (a minute of playback): longer runs space their
/// frames further apart.
pub const MAX_FRAMES: usize = 600;

/// The fewest frames of a run that has the samples for them.
pub const MIN_FRAMES: usize = 40;

/// Simulated time between frames for a run of this length sampled every `dt`, s:
/// [`FRAME_INTERVAL`], shorter (down to `dt`) where that would give fewer than
/// [`MIN_FRAMES`], longer where it would exceed [`MAX_FRAMES`].
pub fn frame_interval(duration: f64, dt: f64) -> f64 {
    let short = FRAME_INTERVAL
        .min(duration / (MIN_FRAMES - 1) as f64)
        .max(dt);
    short.max(duration / (MAX_FRAMES - 1) as f64)
}

/// Frames per second when played.
pub const FPS: u16 = 10;

/// The animation's size, px.
pub const SIZE: (u32, u32) = (600, 600);

/// The palette index left transparent in the frames after the first.
pub const TRANSPARENT: u8 = 255;

/// The fixed palette, 256 RGB entries: the colour cube, the greys, then black padding.
pub fn palette() -> Vec<[u8; 3]> {
    let mut p = Vec::with_capacity(256);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.push([51 * r, 51 * g, 51 * b]);
            }
        }
    }
    for k in (1..15u8).filter(|k| k % 3 != 0) {
        p.push([17 * k; 3]);
    }
    p.resize(256, [0, 0, 0]);
    p
}

/// The palette index nearest to a colour: the nearer of the nearest cube colour and the
/// nearest grey.
pub fn nearest(rgb: [u8; 3]) -> u8 {
    let level = |c: u8| (c as u32 + 25) / 51;
    let [r, g, b] = rgb.map(level);
    let cube = (36 * r + 6 * g + b) as u8;
    let dist = |q: [u32; 3]| -> u32 {
        rgb.iter()
            .zip(q)
            .map(|(&c, q)| (c as i32 - q as i32).pow(2) as u32)
            .sum()
    };
    let d_cube = dist([51 * r, 51 * g, 51 * b]);
    let mean = rgb.iter().map(|&c| c as u32).sum::<u32>() / 3;
    let k = ((mean + 8) / 17).min(15);
    if k % 3 == 0 {
        return cube; // that grey is in the cube, and the cube colour is at least as near
    }
    let d_grey = dist([17 * k; 3]);
    if d_grey < d_cube {
        // The greys follow the cube in the order k = 1, 2, 4, 5, 7, ...
        216 + (k - 1 - (k - 1) / 3) as u8
    } else {
        cube
    }
}

/// The frames' sample indices: the sample nearest to each multiple of the frame interval.
pub fn frame_samples(sim: &Simulation) -> Vec<usize> {
    let Some(last) = sim.samples.last() else {
        return Vec::new();
    };
    let dt = sim.options.dt;
    let interval = frame_interval(last.t, dt);
    let count = ((last.t / interval + 1e-9).floor() as usize + 1).min(MAX_FRAMES);
    (0..count)
        .map(|j| ((j as f64 * interval / dt).round() as usize).min(sim.samples.len() - 1))
        .collect()
}

/// The frames of a run: the vehicle at each sample, loads relative to each drive's peak,
/// the wheels the split in use drives to util >= 1 marked as slipping.
pub fn frames(shape: &Shape, sim: &Simulation) -> Vec<Frame> {
    let n = sim.units;
    let peaks: Vec<f64> = (0..n)
        .map(|i| {
            sim.samples
                .iter()
                .map(|s| s.split[2 * i].abs())
                .fold(0.0, f64::max)
        })
        .collect();
    (0..sim.samples.len())
        .map(|k| {
            let s = &sim.samples[k];
            let loads: Vec<f64> = (0..n)
                .map(|i| {
                    if peaks[i] > 0.0 {
                        s.split[2 * i].abs() / peaks[i]
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut frame = Frame::new(
                shape,
                s.t,
                s.pose,
                &s.angles[n..],
                &loads,
                sim.manoeuvre.twist(s.t),
            );
            if let Some(contacts) = sim.contact.as_ref().and_then(|c| c.contacts.get(k)) {
                for (u, c) in frame.units.iter_mut().zip(contacts) {
                    u.slip = c.util >= 1.0;
                }
            }
            frame
        })
        .collect()
}

/// The view of a run: the whole reference path and the forward path, plus the vehicle.
pub fn viewport(shape: &Shape, sim: &Simulation, size: (u32, u32)) -> Viewport {
    let reach = shape.reach();
    let points = sim
        .samples
        .iter()
        .map(|s| [s.pose[0], s.pose[1]])
        .chain(sim.closed.poses.iter().map(|p| [p[0], p[1]]));
    let bounds = Bounds::around(points, reach * 1.15);
    // Room for the clock and the scale bar.
    let b = Bounds {
        min: [
            bounds.min[0],
            bounds.min[1] - 0.08 * (bounds.max[1] - bounds.min[1]),
        ],
        max: [
            bounds.max[0],
            bounds.max[1] + 0.08 * (bounds.max[1] - bounds.min[1]),
        ],
    };
    Viewport::fit(b, size)
}

/// Paints frame `k` of a run into an RGB buffer of the view's size.
pub fn paint_frame(
    buffer: &mut [u8],
    view: &Viewport,
    frames: &[Frame],
    reference: &[Point],
    traced: &[Point],
    ground: &wmr::manoeuvre::Ground,
    k: usize,
) -> Result<(), DrawFailure> {
    let area = BitMapBackend::with_buffer(buffer, view.size).into_drawing_area();
    area.fill(&paint::colour::BACKGROUND)
        .map_err(|e| format!("{e:?}"))?;
    paint::ground(&area, view)?;
    let dashed = paint::Stroke::Dashed;
    paint::path(&area, view, reference, paint::colour::REFERENCE, 2, dashed)?;
    paint::path(
        &area,
        view,
        &traced[..(k + 1).min(traced.len())],
        paint::colour::PATH,
        2,
        paint::Stroke::Solid,
    )?;
    paint::vehicle(&area, view, &frames[k], false)?;
    paint::clock(&area, view, frames[k].t)?;
    paint::key(&area, view)?;
    paint::downhill(&area, ground)?;
    area.present().map_err(|e| DrawFailure(format!("{e:?}")))
}

/// Writes `animation.gif` of a run into a folder; returns its path.
pub fn write_animation(
    vehicle: &Vehicle,
    sim: &Simulation,
    dir: &Path,
) -> Result<std::path::PathBuf, ViewError> {
    let file = dir.join("animation.gif");
    let bytes = animation(vehicle, sim).map_err(|reason| ViewError::Draw {
        file: file.clone(),
        reason: reason.0,
    })?;
    wmr_files::write_atomic(&file, &bytes).map_err(super::io_error)?;
    Ok(file)
}

/// The GIF of a run, as bytes.
pub fn animation(vehicle: &Vehicle, sim: &Simulation) -> Result<Vec<u8>, DrawFailure> {
    super::ensure_font()?;
    let shape = Shape::new(vehicle);
    let view = viewport(&shape, sim, SIZE);
    let picks = frame_samples(sim);
    let all = frames(&shape, sim);
    let frames: Vec<Frame> = picks.iter().map(|&k| all[k].clone()).collect();
    let reference: Vec<Point> = all.iter().map(|f| f.c).collect();
    // The path of C as the closed-loop forward run traced it, at the frames' samples.
    let traced: Vec<Point> = picks
        .iter()
        .map(|&k| sim.closed.poses.get(k).map_or(all[k].c, |p| [p[0], p[1]]))
        .collect();
    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let flat: Vec<u8> = palette().into_iter().flatten().collect();
    let mut out = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut out, SIZE.0 as u16, SIZE.1 as u16, &flat)
            .map_err(DrawFailure::of)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(DrawFailure::of)?;
        let mut rgb = vec![0u8; 3 * w * h];
        let mut previous: Option<Vec<u8>> = None;
        for k in 0..frames.len() {
            let ground = &sim.manoeuvre.ground;
            paint_frame(&mut rgb, &view, &frames, &reference, &traced, ground, k)?;
            let mut memo = ([0u8; 3], nearest([0; 3]));
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|c| {
                    let c = [c[0], c[1], c[2]];
                    if c != memo.0 {
                        memo = (c, nearest(c));
                    }
                    memo.1
                })
                .collect();
            let delay = (100 / FPS) + if k + 1 == frames.len() { 200 } else { 0 };
            let frame = match &previous {
                None => gif::Frame {
                    width: SIZE.0 as u16,
                    height: SIZE.1 as u16,
                    buffer: Cow::Borrowed(&indices),
                    delay,
                    ..gif::Frame::default()
                },
                Some(prev) => changed(prev, &indices, w, h, delay),
            };
            encoder.write_frame(&frame).map_err(DrawFailure::of)?;
            previous = Some(indices);
        }
    }
    Ok(out)
}

/// The rectangle of `next` that differs from `prev`, unchanged pixels transparent (at least
/// one pixel, so that every frame keeps its delay).
fn changed(prev: &[u8], next: &[u8], w: usize, h: usize, delay: u16) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w;
        for x in 0..w {
            if prev[row + x] != next[row + x] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buffer = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            buffer.push(if prev[i] == next[i] {
                TRANSPARENT
            } else {
                next[i]
            });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: Cow::Owned(buffer),
        transparent: Some(TRANSPARENT),
        dispose: gif::DisposalMethod::Keep,
        delay,
        ..gif::Frame::default()
    }
}

#[cfg(test)]
mod frame_tests {
    use super::*;

    #[test]
    fn short_runs_get_more_frames_and_long_runs_fewer() {
        // The paper's 60 s: one frame per 0.4 s.
        assert_eq!(frame_interval(60.0, 0.1), FRAME_INTERVAL);
        // A 1.5 s dash: every 0.1 s sample is a frame.
        assert_eq!(frame_interval(1.5, 0.1), 0.1);
        // 8 s: 40 frames.
        assert_eq!(frame_interval(8.0, 0.1), 8.0 / 39.0);
        // 10,000 s: at most 600 frames.
        assert_eq!(frame_interval(1e4, 0.1), 1e4 / 599.0);
    }
}
