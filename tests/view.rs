//! The pictures of a run: the animation decodes with the documented frames, the report is
//! self-contained and carries the summary, the drawing names the units, and
//! `wmr simulate --no-animation` writes no GIF.

mod common;

use std::sync::OnceLock;

use common::{scratch, wmr};
use wmr::backend::{self, Backend};
use wmr::manoeuvre::Manoeuvre;
use wmr::output;
use wmr::sim::{simulate, Options, Simulation};
use wmr_cli::view::paint::colour;
use wmr_cli::view::scene::Shape;
use wmr_cli::view::{drawing, gif as anim, report};
use wmr_derive::Vehicle;

fn paper() -> &'static (Vehicle, Simulation) {
    static RUN: OnceLock<(Vehicle, Simulation)> = OnceLock::new();
    RUN.get_or_init(|| {
        let vehicle = backend::vehicle("paper").unwrap();
        let model = backend::load("paper", Backend::Generated).unwrap();
        let sim = simulate(
            model.as_ref(),
            &vehicle,
            &Manoeuvre::paper(),
            &Options::default(),
            &mut |_, _| {},
        )
        .unwrap();
        (vehicle, sim)
    })
}

#[test]
fn animation_decodes_with_the_documented_frames() {
    let (vehicle, sim) = paper();
    let bytes = anim::animation(vehicle, sim).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(bytes.as_slice()).unwrap();
    assert_eq!(
        (decoder.width() as u32, decoder.height() as u32),
        anim::SIZE
    );
    // 60 s at one frame per 0.4 s: floor(60 / 0.4) + 1 frames.
    let expected = (60.0f64 / anim::FRAME_INTERVAL).floor() as usize + 1;
    assert_eq!(expected, 151);
    let first = decoder.read_next_frame().unwrap().unwrap().clone();
    assert_eq!(
        (first.width as u32, first.height as u32),
        anim::SIZE,
        "the first frame is whole"
    );
    assert_eq!(first.delay, 100 / anim::FPS);
    let mut count = 1;
    while decoder.read_next_frame().unwrap().is_some() {
        count += 1;
    }
    assert_eq!(count, expected);
    assert_eq!(count, anim::frame_samples(sim).len());

    // Beside C (the origin at t = 0) the platform's fill; from C the heading arrow along
    // the platform's x axis, to the right at beta = 0.
    let view = anim::viewport(&Shape::new(vehicle), sim, anim::SIZE);
    let (x, y) = view.pixel([sim.samples[0].pose[0], sim.samples[0].pose[1]]);
    let at = |x: i32, y: i32| {
        let i = 4 * (y as usize * first.width as usize + x as usize);
        [first.buffer[i], first.buffer[i + 1], first.buffer[i + 2]]
    };
    let (fill, edge) = (colour::PLATFORM_FILL, colour::PLATFORM_EDGE);
    assert_eq!(at(x, y - 6), [fill.0, fill.1, fill.2]);
    assert_eq!(at(x + 20, y), [edge.0, edge.1, edge.2]);
    assert_eq!(at(x - 20, y), [fill.0, fill.1, fill.2]);
}

#[test]
fn palette_holds_the_drawing_colours() {
    let palette = anim::palette();
    assert_eq!(palette.len(), 256);
    for c in [
        colour::BACKGROUND,
        colour::GRID,
        colour::PLATFORM_FILL,
        colour::PLATFORM_EDGE,
        colour::INK,
        colour::PATH,
        colour::REFERENCE,
        colour::ICR,
    ] {
        let rgb = [c.0, c.1, c.2];
        assert_eq!(palette[anim::nearest(rgb) as usize], rgb, "{rgb:?}");
    }
    for (k, &rgb) in palette.iter().enumerate().take(226) {
        assert_eq!(anim::nearest(rgb) as usize, k, "{rgb:?}");
    }
}

#[test]
fn report_is_self_contained_and_complete() {
    let (vehicle, sim) = paper();
    let summary = output::summary(sim, "generated");
    let text = backend::vehicle_text("paper").unwrap();
    let origin = report::Origin::default();
    let html = report::html(vehicle, &text, sim, &summary, &origin, &Default::default()).unwrap();
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
    assert!(!html.contains("http://") && !html.contains("https://"));
    for attr in ["src=\"", "href=\""] {
        assert!(!html.contains(attr), "{attr}");
    }
    let c = &summary.closed_loop;
    let o = summary.open_loop.as_ref().unwrap();
    let mut figures = vec![
        report::number(c.max_abs_difference_all),
        report::number(o.max_abs_difference_first_5s),
        report::number(o.max_abs_difference_all),
        report::time(o.first_above),
        report::time(c.first_above),
        report::number(summary.growth_rate.as_ref().unwrap().max_real_part),
    ];
    figures.extend(
        summary
            .peak_torque
            .actuators
            .values()
            .map(|v| report::number(*v)),
    );
    for f in figures {
        assert!(html.contains(&format!("<td>{f}</td>")), "{f}");
    }
    for name in summary.peak_torque.actuators.keys() {
        assert!(html.contains(name.as_str()), "{name}");
    }
    for u in &vehicle.units {
        assert!(html.contains(&u.name), "{}", u.name);
    }
    assert!(html.contains(&vehicle.name) && html.contains(&sim.manoeuvre.description));
    // The title names the vehicle and the manoeuvre; the first paragraphs say what happened.
    assert!(html.contains("<h1>Vehicle paper (bundled) on manoeuvre paper (built in"));
    assert!(html.contains("<p>The closed loop follows the path: max |forward - inverse|"));
    assert!(html.contains("The open loop (generalized forces held) leaves the path"));
    assert!(html.contains("No wheel slips with the minimum-norm split"));
    // The vehicle has friction data: the traction table, with the motors against their limits.
    assert!(html.contains("<h2>Traction</h2>") && html.contains("% of the limit 2.00 N m"));
    assert!(
        html.contains(">torque (mN m)</text>"),
        "the torque plot's axis in mN m"
    );
    assert!(html.contains("id=\"slider\"") && html.contains("id=\"marker\""));
    // The embedded samples parse as JSON.
    let start = html
        .find("<script type=\"application/json\" id=\"data\">")
        .unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let data: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(
        data["frames"].as_array().unwrap().len(),
        sim.samples.len().min(report::MAX_FRAMES)
    );
}

#[test]
fn drawing_names_every_unit() {
    for name in ["paper", "tricycle", "carrier6"] {
        let vehicle = backend::vehicle(name).unwrap();
        let svg = drawing::svg(&vehicle, &[0.3]).unwrap();
        for u in &vehicle.units {
            assert!(svg.contains(&u.name), "{name}: {}", u.name);
        }
        assert!(svg.contains("track") && svg.contains("wheelbase"));
    }
    let dir = scratch("view-draw");
    let vehicle = backend::vehicle("tricycle").unwrap();
    for file in ["t.svg", "t.png"] {
        drawing::write(&vehicle, &[], &dir.join(file)).unwrap();
        assert!(std::fs::metadata(dir.join(file)).unwrap().len() > 1000);
    }
    assert!(drawing::write(&vehicle, &[], &dir.join("t.jpg")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_writes_the_animation_unless_told_not_to() {
    let manoeuvre = concat!(env!("CARGO_MANIFEST_DIR"), "/manoeuvres/lane_change.toml");
    let with = scratch("view-with");
    let out = wmr(&[
        "simulate",
        "paper",
        "--manoeuvre",
        manoeuvre,
        "--no-plots",
        "--out",
        with.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(with.join("animation.gif").exists());
    assert!(with.join("report.html").exists());
    let without = scratch("view-without");
    let out = wmr(&[
        "simulate",
        "paper",
        "--manoeuvre",
        manoeuvre,
        "--no-plots",
        "--no-animation",
        "--out",
        without.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!without.join("animation.gif").exists());
    assert!(without.join("summary.json").exists());
    assert!(without.join("report.html").exists());
    let _ = std::fs::remove_dir_all(&with);
    let _ = std::fs::remove_dir_all(&without);
}

#[test]
fn draw_command_writes_the_picture() {
    let dir = scratch("view-cli");
    let file = dir.join("paper.svg");
    let out = wmr(&[
        "draw",
        "paper",
        "--out",
        file.to_str().unwrap(),
        "--psi",
        "0.1,-0.2,0,0.4",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&file).unwrap();
    assert!(svg.contains("front_right") && svg.contains("psi = (0.10, -0.20, 0.00, 0.40) rad"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A long run (here the paper's samples stretched to 24,000 s) keeps at most
/// `MAX_FRAMES` frames, spaced evenly in time and in order.
#[test]
fn a_long_run_has_a_bounded_animation() {
    let (_, sim) = paper();
    let mut long = sim.clone();
    long.options.dt *= 400.0;
    for s in &mut long.samples {
        s.t *= 400.0;
    }
    let picks = anim::frame_samples(&long);
    assert!(picks.len() <= anim::MAX_FRAMES && picks.len() > anim::MAX_FRAMES / 2);
    assert!(picks.windows(2).all(|w| w[0] < w[1]));
    assert!(*picks.last().unwrap() < long.samples.len());
    assert_eq!(
        anim::frame_samples(sim).len(),
        151,
        "a short run keeps its spacing"
    );
}

/// Thinning a series of 10^5 points keeps at most MAX_POINTS, in order, with its global
/// extremes; a short series is left as it is.
#[test]
fn long_series_are_thinned_to_their_envelope() {
    use wmr_cli::view::plot::{thin, thin_to_peaks, MAX_POINTS};
    let points: Vec<(f64, f64)> = (0..100_000)
        .map(|i| {
            let t = i as f64 * 1e-3;
            (
                t,
                (7.0 * t).sin() * (1.0 + 0.01 * t) + if i == 54_321 { 5.0 } else { 0.0 },
            )
        })
        .collect();
    let thinned = thin(points.iter().copied(), MAX_POINTS);
    assert!(thinned.len() <= MAX_POINTS && thinned.len() >= MAX_POINTS / 2);
    assert!(thinned.windows(2).all(|w| w[0].0 < w[1].0));
    let max = |p: &[(f64, f64)]| p.iter().map(|q| q.1).fold(f64::MIN, f64::max);
    let min = |p: &[(f64, f64)]| p.iter().map(|q| q.1).fold(f64::MAX, f64::min);
    assert_eq!(max(&thinned), max(&points), "the spike survives");
    assert_eq!(min(&thinned), min(&points));
    let short = &points[..100];
    assert_eq!(thin(short.iter().copied(), MAX_POINTS), short.to_vec());
    // A log panel keeps each run's peak: the upper envelope, in order, with the spike.
    let peaks = thin_to_peaks(points.iter().copied(), MAX_POINTS / 2);
    assert_eq!(peaks.len(), MAX_POINTS / 2);
    assert!(peaks.windows(2).all(|w| w[0].0 < w[1].0));
    assert_eq!(max(&peaks), max(&points));
}

/// A vehicle of `n` identical units evenly on a circle of radius 0.5 m, named `unit_i`.
fn ring(n: usize) -> Vehicle {
    let text = common::paper_text();
    let head = &text[..text.find("[[unit]]").unwrap()];
    let unit = &text[text.find("[[unit]]").unwrap()..];
    let unit = &unit[..unit[1..].find("[[unit]]").unwrap() + 1];
    let mut out = head
        .replace("independent = [\"theta_1\", \"theta_2\", \"psi_3\"]\n", "")
        .replace("Park et al.", "a ring");
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let (y, x) = a.sin_cos();
        out += &unit
            .replace("rear_left", &format!("unit_{}", i + 1))
            .replace("[-0.4, 0.4]", &format!("[{:.4}, {:.4}]", 0.5 * x, 0.5 * y));
    }
    let file = common::temp_file(&format!("ring{n}.toml"), &out);
    let vehicle = backend::vehicle(file.to_str().unwrap()).unwrap();
    let _ = std::fs::remove_file(&file);
    vehicle
}

/// The box of each text of an SVG the drawing writes, estimated from its anchor, font size
/// and length (0.6 em a character, 1 em high): [x0, y0, x1, y1].
fn text_boxes(svg: &str) -> Vec<(String, [f64; 4])> {
    let attr = |tag: &str, name: &str| -> Option<String> {
        let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        Some(tag[at..].split('"').next()?.to_string())
    };
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        let tag_end = start + rest[start..].find('>').unwrap();
        let tag = &rest[start..tag_end];
        let body_end = tag_end + rest[tag_end..].find("</text>").unwrap();
        let text = rest[tag_end + 1..body_end].trim().to_string();
        let num = |name: &str| attr(tag, name).unwrap().parse::<f64>().unwrap();
        let (x, y, size) = (num("x"), num("y"), num("font-size"));
        let w = 0.6 * size * text.chars().count() as f64;
        let x0 = match attr(tag, "text-anchor").as_deref() {
            Some("middle") => x - 0.5 * w,
            Some("end") => x - w,
            _ => x,
        };
        let y0 = match attr(tag, "dy").as_deref() {
            Some("0.76em") => y,
            Some("0.5ex") => y - 0.5 * size,
            Some("-0.5ex") => y - size,
            _ => y - 0.8 * size,
        };
        out.push((text, [x0, y0, x0 + w, y0 + size]));
        rest = &rest[body_end..];
    }
    out
}

/// The drawing of each bundled vehicle, of 3- and 6-unit rings, and of the paper's vehicle
/// steered, numbers every unit (the order of --psi), draws the frame's axes, and sets no
/// text over another or outside the picture.
#[test]
fn drawing_texts_do_not_overlap() {
    let mut cases: Vec<(Vehicle, Vec<f64>)> = ["paper", "tricycle", "carrier6"]
        .iter()
        .map(|name| (backend::vehicle(name).unwrap(), vec![]))
        .collect();
    cases.push((ring(3), vec![]));
    cases.push((ring(6), vec![0.3; 6]));
    cases.push((
        backend::vehicle("paper").unwrap(),
        vec![0.1, -0.2, 0.0, 0.4],
    ));
    for (vehicle, psi) in &cases {
        let svg = drawing::svg(vehicle, psi).unwrap();
        let boxes = text_boxes(&svg);
        let texts: Vec<&str> = boxes.iter().map(|b| b.0.as_str()).collect();
        for (i, u) in vehicle.units.iter().enumerate() {
            let name = format!("{} {}", i + 1, u.name);
            assert!(
                texts.contains(&name.as_str()),
                "{}: {name} in {texts:?}",
                vehicle.name
            );
        }
        for axis in ["x", "y", "C"] {
            assert!(texts.contains(&axis), "{}: axis {axis}", vehicle.name);
        }
        let (w, h) = (drawing::SIZE.0 as f64, drawing::SIZE.1 as f64);
        for (k, (a, p)) in boxes.iter().enumerate() {
            assert!(
                p[0] >= 0.0 && p[1] >= 0.0 && p[2] <= w && p[3] <= h,
                "{}: {a} at {p:?} leaves the picture",
                vehicle.name
            );
            for (b, q) in &boxes[k + 1..] {
                let apart = p[2] <= q[0] || q[2] <= p[0] || p[3] <= q[1] || q[3] <= p[1];
                assert!(apart, "{}: {a} {p:?} overlaps {b} {q:?}", vehicle.name);
            }
        }
    }
}

/// The figures of the paper's run show every curve: the wheels that turn alike are named
/// as lying on one another, zero curves say so, torques are in mN m, every decade of a log
/// axis is labelled, the closed loop's deviation is named noise, and the traction figure's
/// utilisation fits its peak of 0.009.
#[test]
fn figures_name_coinciding_curves_and_fit_their_axes() {
    let (_, sim) = paper();
    let dir = scratch("view-figures");
    wmr_cli::view::plot::write_plots(sim, &dir).unwrap();
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let texts =
        |svg: &str| -> Vec<String> { text_boxes(svg).into_iter().map(|(t, _)| t).collect() };
    let four = texts(&read("figure4.svg"));
    for label in [
        "theta_3 = theta_1",
        "theta_4 = theta_2",
        "dtheta_3/dt = dtheta_1/dt",
        "dpsi_1/dt = 0",
        "d2psi_3/dt2 = 0",
        "torque (mN m)",
    ] {
        assert!(
            four.iter().any(|t| t == label),
            "figure 4: {label} in {four:?}"
        );
    }
    assert!(four.iter().all(|t| !t.contains('`')));
    let five = texts(&read("figure5.svg"));
    for decade in -16..=-7 {
        let label = format!("1e{decade}");
        assert!(five.contains(&label), "figure 5: {label}");
    }
    assert!(five.iter().any(|t| t.ends_with("rad, noise")), "{five:?}");
    let traction = texts(&read("traction.svg"));
    assert!(
        traction
            .iter()
            .any(|t| t.ends_with("peak 0.009, slip at 1")),
        "{traction:?}"
    );
    assert!(!traction.iter().any(|t| t == "util = 1 (slip)"));
    assert!(traction.iter().any(|t| t == "drive 4 (peak 4.56 mN m)"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// With the traction split beside the minimum-norm one, each utilisation panel's title names
/// its own split's peak (the scale is shared): the traction split's is the lower, as the
/// split minimises it.
#[test]
fn each_utilisation_panel_names_its_own_peak() {
    let vehicle = backend::vehicle("paper").unwrap();
    let model = backend::load("paper", Backend::Generated).unwrap();
    let opts = Options {
        distribution: wmr::loads::distribute::Distribution::Traction,
        ..Options::default()
    };
    let sim = simulate(
        model.as_ref(),
        &vehicle,
        &Manoeuvre::paper(),
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let dir = scratch("view-traction-peaks");
    wmr_cli::view::plot::write_plots(&sim, &dir).unwrap();
    let svg = std::fs::read_to_string(dir.join("traction.svg")).unwrap();
    let peak = |split: &str| -> f64 {
        let prefix = format!("{split} split: peak ");
        let title = text_boxes(&svg)
            .into_iter()
            .map(|(t, _)| t)
            .find(|t| t.contains(&prefix) && t.ends_with(", slip at 1"))
            .unwrap_or_else(|| panic!("no {split} title"));
        let at = title.find(&prefix).unwrap() + prefix.len();
        title[at..].trim_end_matches(", slip at 1").parse().unwrap()
    };
    let (minimum_norm, traction) = (peak("minimum-norm"), peak("traction"));
    assert!(traction < minimum_norm, "{traction} {minimum_norm}");
    let _ = std::fs::remove_dir_all(&dir);
}
