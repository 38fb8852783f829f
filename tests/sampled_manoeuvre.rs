//! Sampled manoeuvres (docs/model.md §21): `[[sample]]` tables of the twist and its rate,
//! cubic Hermite between them. The interpolant takes the samples exactly, is C1 and
//! reproduces a cubic; a sampled copy of a polynomial manoeuvre drives as the polynomial
//! one; every bad input is refused with its file, field and line; a manoeuvre written by
//! `to_toml` reads back the same.

mod common;

use std::path::Path;

use common::{manoeuvre, temp_file, vehicle, wmr_command};
use wmr::manoeuvre::{Ground, Manoeuvre};
use wmr::manoeuvre::{InitialSteering, Sample, Samples, Twist};
use wmr::reference::Reference;
use wmr::sim::{simulate, Options};

fn parse(text: &str) -> Result<Manoeuvre, wmr_derive::FileError> {
    Manoeuvre::from_toml(text, Path::new("s.toml"), "s")
}

/// Irregular samples of an arbitrary smooth-looking history, none of them zero.
fn irregular() -> Vec<Sample> {
    let times = [0.0, 0.3, 0.35, 1.1, 2.0, 2.25, 4.0];
    times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let k = k as f64;
            Sample::new(
                t,
                [0.1 * k.sin(), 0.5 + 0.2 * k.cos(), -0.05 * k],
                [0.3 * (2.0 * k).cos(), -0.4 * k.sin(), 0.02 * k * k],
            )
        })
        .collect()
}

/// The samples of a manoeuvre every `h` seconds (`h` dividing the duration), with the
/// exact twist and rate there.
fn sampled_copy(m: &Manoeuvre, pieces: usize) -> Manoeuvre {
    let samples = (0..=pieces)
        .map(|k| {
            let t = m.duration * k as f64 / pieces as f64;
            Sample::new(t, m.twist(t), m.twist_dot(t))
        })
        .collect();
    let mut s =
        Manoeuvre::sampled(&m.name, &m.description, samples, m.pose, m.steering.clone()).unwrap();
    s.ground = m.ground;
    s
}

/// At each knot the twist and its rate are the sample's, bit for bit; the segment that
/// ends there (its cubic's Taylor coefficients at tau = h) takes them to round-off.
#[test]
fn the_interpolant_takes_every_sample_and_its_rate_at_the_knots() {
    let list = irregular();
    let samples = Samples::new(list.clone()).unwrap();
    for (k, s) in list.iter().enumerate() {
        assert_eq!(samples.value(s.t), s.twist, "sample {k}");
        assert_eq!(samples.derivative(s.t), s.twist_dot, "sample {k}");
        if k > 0 {
            let h = s.t - list[k - 1].t;
            for (j, c) in samples.taylor(k - 1).iter().enumerate() {
                let value = c[0] + h * (c[1] + h * (c[2] + h * c[3]));
                let rate = c[1] + h * (2.0 * c[2] + h * 3.0 * c[3]);
                assert!((value - s.twist[j]).abs() < 1e-13, "sample {k}, {j}");
                assert!((rate - s.twist_dot[j]).abs() < 1e-12, "sample {k}, {j}");
            }
        }
    }
}

/// C1: on both sides of every interior knot, 1e-7 s away, value and rate differ by
/// O(1e-7) only (the rates here are below 1 and the second derivatives below 1000).
#[test]
fn the_interpolant_is_c1() {
    let list = irregular();
    let samples = Samples::new(list.clone()).unwrap();
    let delta = 1e-7;
    for s in &list[1..list.len() - 1] {
        let (before, after) = (s.t - delta, s.t + delta);
        for j in 0..3 {
            let jump = samples.value(after)[j] - samples.value(before)[j];
            assert!(
                jump.abs() < 2.0 * delta * 1.0 + 1e-14,
                "value at {}: {jump}",
                s.t
            );
            let jump = samples.derivative(after)[j] - samples.derivative(before)[j];
            assert!(jump.abs() < 2.0 * delta * 1000.0, "rate at {}: {jump}", s.t);
        }
    }
}

/// Samples of cubics (with their exact rates) at irregular times give the cubics back
/// everywhere in between, to round-off.
#[test]
fn a_cubic_is_reproduced() {
    let cubic = |c: [f64; 4], t: f64| c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    let rate = |c: [f64; 4], t: f64| c[1] + t * (2.0 * c[2] + t * 3.0 * c[3]);
    let c = [
        [0.1, -0.3, 0.25, -0.04],
        [0.5, 0.2, -0.1, 0.01],
        [0.0, 0.0, 0.03, -0.002],
    ];
    let times = [0.0, 0.4, 1.7, 2.0, 3.3, 5.0];
    let list = times
        .iter()
        .map(|&t| {
            Sample::new(
                t,
                [0, 1, 2].map(|j| cubic(c[j], t)),
                [0, 1, 2].map(|j| rate(c[j], t)),
            )
        })
        .collect();
    let samples = Samples::new(list).unwrap();
    for i in 0..=1000 {
        let t = 5.0 * i as f64 / 1000.0;
        let (v, d) = (samples.value(t), samples.derivative(t));
        for j in 0..3 {
            assert!((v[j] - cubic(c[j], t)).abs() < 1e-14, "t = {t}, {j}");
            assert!((d[j] - rate(c[j], t)).abs() < 1e-13, "t = {t}, {j}");
        }
    }
}

/// The paper's manoeuvre starts at rest with w_dot(0) = 0 too: the first segment's cubic
/// gives the direction at its lowest nonzero order (t^2), and "steady" steers the wheels
/// as for the polynomials.
#[test]
fn a_sampled_start_at_rest_steers_steady() {
    let poly = Manoeuvre::paper();
    let sampled = sampled_copy(&poly, 600);
    assert_eq!(sampled.twist(0.0), [0.0; 3]);
    let d = sampled.initial_twist_direction().unwrap();
    let p = poly.initial_twist_direction().unwrap();
    // Both are t^2 coefficients, in the ratio v_x / w = R = 1 m.
    assert_eq!(d[0], d[1]);
    assert_eq!(d[2], 0.0);
    // The quartic and quintic terms move the cubic's t^2 coefficient by O(h^2) only.
    assert!((d[0] - p[0]).abs() < 1e-5 * p[0], "{d:?} vs {p:?}");
    let v = vehicle("paper");
    let (a, b) = (
        sampled.initial_steering(&v).unwrap(),
        poly.initial_steering(&v).unwrap(),
    );
    assert_eq!(a, b);
}

/// The lane change sampled every 0.05 s (201 samples, exact rates) against its quintic w:
/// the Hermite error is at most h^4 / 384 max|w''''| = 0.05^4 / 384 * 0.138 = 2.25e-9
/// rad/s (w'''' = 3b (120 T - 240 t), largest at the ends); measured 2.24e-9. Of one sign
/// on each segment, it moves the heading by far less than that times the 10 s. Measured
/// on the reference backend at the default tolerances: pose 9.2e-9, angles 1.3e-8,
/// torques 1.3e-9, closed loop 1.3e-8: within the integrators' tolerances, which the
/// twist's kinks in rate at the knots change the steps of; held to 5e-8 (3e-8 for the
/// pose, 1e-8 for the torques).
#[test]
fn a_sampled_lane_change_drives_as_the_polynomial_one() {
    let poly = manoeuvre("lane_change");
    let sampled = sampled_copy(&poly, 200);
    let mut worst_twist = 0.0_f64;
    for i in 0..=10_000 {
        let t = 10.0 * i as f64 / 10_000.0;
        for j in 0..3 {
            worst_twist = worst_twist.max((sampled.twist(t)[j] - poly.twist(t)[j]).abs());
        }
    }
    assert!(worst_twist < 2.3e-9, "{worst_twist:e}");
    let v = vehicle("paper");
    let model = Reference::new(&v);
    let opts = Options::default();
    let a = simulate(&model, &v, &poly, &opts, &mut |_, _| {}).unwrap();
    let b = simulate(&model, &v, &sampled, &opts, &mut |_, _| {}).unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    assert!(b.ik_halt.is_none() && b.closed.halt.is_none());
    let (mut pose, mut angle, mut tau, mut closed) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        for k in 0..3 {
            pose = pose.max((x.pose[k] - y.pose[k]).abs());
        }
        for (p, q) in x.angles.iter().zip(&y.angles) {
            angle = angle.max((p - q).abs());
        }
        for (p, q) in x.point.tau.iter().zip(&y.point.tau) {
            tau = tau.max((p - q).abs());
        }
    }
    for (x, y) in a.closed.angles.iter().zip(&b.closed.angles) {
        for (p, q) in x.iter().zip(y) {
            closed = closed.max((p - q).abs());
        }
    }
    eprintln!(
        "twist {worst_twist:.2e}, pose {pose:.2e}, angles {angle:.2e}, tau {tau:.2e}, closed {closed:.2e}"
    );
    assert!(pose < 3e-8, "pose {pose:e}");
    assert!(angle < 5e-8, "angles {angle:e}");
    assert!(tau < 1e-8, "tau {tau:e}");
    assert!(closed < 5e-8, "closed loop {closed:e}");
}

/// `wmr simulate paper --manoeuvre FILE` runs a sampled file.
#[test]
fn the_cli_runs_a_sampled_file() {
    let sampled = sampled_copy(&manoeuvre("accelerating_turn"), 30);
    let file = temp_file("accelerating_sampled.toml", &sampled.to_toml());
    let dir = std::env::temp_dir().join(format!("wmr-sampled-cli-{}", std::process::id()));
    let out = wmr_command()
        .args(["simulate", "paper", "--backend", "reference", "--manoeuvre"])
        .arg(&file)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("timeseries.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A manoeuvre written by `to_toml` reads back identical: sampled (on a slope, given
/// steering, a description with quotes) and polynomial (the paper's, the bundled files).
#[test]
fn to_toml_round_trips() {
    let mut sampled = sampled_copy(&manoeuvre("lane_change"), 200);
    sampled.description = "a \"quoted\" line\twith a tab".into();
    sampled.ground = Ground::from_degrees(10.0, 123.456).unwrap();
    sampled.steering = InitialSteering::Given(vec![0.1, -0.2, 1.0 / 3.0, 1e-17]);
    sampled.pose = [1.0 / 7.0, -2.5e-5, std::f64::consts::PI];
    let mut all = vec![sampled, sampled_copy(&Manoeuvre::paper(), 600)];
    all.push(Manoeuvre::paper());
    for name in [
        "lane_change",
        "figure_eight",
        "crab",
        "accelerating_turn",
        "slope_traverse",
    ] {
        all.push(manoeuvre(name));
    }
    for m in &all {
        let text = m.to_toml();
        let back = Manoeuvre::from_toml(&text, Path::new("back.toml"), &m.name)
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(&back, m, "{text}");
        assert_eq!(back.to_toml(), text);
    }
    // The slope file's ground is written and read back.
    assert!(manoeuvre("slope_traverse").to_toml().contains("[ground]"));
    assert!(matches!(all[0].twist, Twist::Samples(_)));
}

/// Three samples of a gentle turn, to break one key at a time.
const GOOD: &str = "description = \"three samples\"
[[sample]]
t = 0.0
w = 0.0
v_x = 0.5
v_y = 0.0
w_dot = 0.1
v_x_dot = 0.0
v_y_dot = 0.0

[[sample]]
t = 1.0
w = 0.1
v_x = 0.5
v_y = 0.0
w_dot = 0.1
v_x_dot = 0.0
v_y_dot = 0.0

[[sample]]
t = 2.0
w = 0.2
v_x = 0.5
v_y = 0.0
w_dot = 0.1
v_x_dot = 0.0
v_y_dot = 0.0
";

/// GOOD with `key = ...` of the sample-th table (0-based) replaced by `line`.
fn with(sample: usize, key: &str, line: &str) -> String {
    let mut count = 0;
    let mut out = String::new();
    let mut current = None;
    for l in GOOD.lines() {
        if l == "[[sample]]" {
            current = Some(count);
            count += 1;
        }
        if current == Some(sample) && l.starts_with(&format!("{key} =")) {
            out.push_str(line);
        } else {
            out.push_str(l);
        }
        out.push('\n');
    }
    out
}

/// The 1-based line of `key = ` in the sample-th table of GOOD.
fn line_of(sample: usize, key: &str) -> usize {
    // Each table is a header, 7 keys and a blank line; the description is line 1.
    2 + 9 * sample
        + 1
        + wmr::manoeuvre::sampled::KEYS
            .iter()
            .position(|k| *k == key)
            .unwrap()
}

fn refused(text: &str, field: &str, line: usize, words: &str) {
    let e = parse(text).unwrap_err();
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.message.contains(words), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("s.toml:{line}: field `{field}`")),
        "{e}"
    );
}

#[test]
fn the_good_file_reads() {
    let m = parse(GOOD).unwrap();
    assert_eq!(m.duration, 2.0);
    let [w, vx, vy] = m.twist(1.5);
    assert!(
        (w - 0.15).abs() < 1e-15 && vx == 0.5 && vy == 0.0,
        "{w} {vx} {vy}"
    );
    assert_eq!(m.initial_twist_direction(), Some([0.0, 0.5, 0.0]));
    // The same with the duration given, equal to the last t.
    assert_eq!(parse(&format!("duration = 2.0\n{GOOD}")).unwrap(), m);
}

#[test]
fn a_repeated_time_is_refused() {
    refused(
        &with(2, "t", "t = 1.0"),
        "sample[2].t",
        line_of(2, "t"),
        "is not after sample[1].t = 1 s: the times must increase strictly",
    );
}

#[test]
fn an_unsorted_time_is_refused() {
    refused(
        &with(1, "t", "t = 2.5"),
        "sample[2].t",
        line_of(2, "t"),
        "t = 2 s is not after sample[1].t = 2.5 s",
    );
}

#[test]
fn a_first_time_other_than_zero_is_refused() {
    refused(
        &with(0, "t", "t = 0.5"),
        "sample[0].t",
        line_of(0, "t"),
        "the first sample must be at t = 0, got 0.5 s",
    );
}

#[test]
fn a_single_sample_is_refused() {
    let text: String = GOOD.lines().take(10).map(|l| format!("{l}\n")).collect();
    refused(&text, "sample", 2, "1 sample; at least 2 are needed");
}

#[test]
fn a_missing_key_is_refused_at_its_table() {
    refused(
        &with(1, "v_x_dot", ""),
        "sample[1].v_x_dot",
        line_of(1, "t") - 1,
        "missing: every [[sample]] gives t, w, v_x, v_y, w_dot, v_x_dot and v_y_dot",
    );
}

#[test]
fn an_unknown_key_is_refused() {
    let e = parse(&with(1, "w_dot", "w_ddot = 0.1")).unwrap_err();
    assert_eq!(e.field, "sample[1].w_ddot", "{e}");
    assert_eq!(e.line, Some(line_of(1, "w_dot")), "{e}");
}

#[test]
fn non_finite_values_are_refused() {
    refused(
        &with(1, "w", "w = nan"),
        "sample[1].w",
        line_of(1, "w"),
        "must be a finite number, got NaN",
    );
    refused(
        &with(2, "v_y_dot", "v_y_dot = -inf"),
        "sample[2].v_y_dot",
        line_of(2, "v_y_dot"),
        "must be a finite number, got -inf",
    );
}

#[test]
fn values_beyond_the_bounds_are_refused() {
    refused(
        &with(1, "v_x", "v_x = 150.0"),
        "sample[1].v_x",
        line_of(1, "v_x"),
        "1.5e2 m/s is beyond the bound of 100 m/s",
    );
    refused(
        &with(2, "w_dot", "w_dot = -2000.0"),
        "sample[2].w_dot",
        line_of(2, "w_dot"),
        "-2e3 rad/s/s is beyond the bound of 1000 rad/s/s",
    );
    let late = GOOD.replacen("t = 2.0", "t = 2e6", 1);
    refused(
        &late,
        "sample[2].t",
        line_of(2, "t"),
        "2e6 s is later than any manoeuvre",
    );
}

/// Every sample within the bounds, the cubic between them not: w from 99 to 99 rad/s
/// leaving at +10 and arriving at -10 rad/s^2 peaks at 101.5 rad/s halfway; w from 0 to
/// 100 rad/s in 0.1 s at rest at both ends accelerates at 1500 rad/s^2 halfway.
#[test]
fn the_interpolant_between_samples_is_bounded() {
    let text = with(0, "w", "w = 99.0");
    let text = text.replacen("w_dot = 0.1", "w_dot = 10.0", 1);
    let text = text.replacen("w = 0.1", "w = 99.0", 1);
    let text = text.replacen("w_dot = 0.1", "w_dot = -10.0", 1);
    refused(
        &text,
        "sample[0].w",
        line_of(0, "w"),
        "between t = 0 s and sample[1] at t = 1 s the interpolated w reaches 1.015e2 rad/s at \
         t = 0.5000 s; at most 100 rad/s",
    );
    let fast = "[[sample]]\nt = 0.0\nw = 0.0\nv_x = 0.0\nv_y = 0.0\nw_dot = 0.0\nv_x_dot = 0.0\n\
                v_y_dot = 0.0\n[[sample]]\nt = 0.1\nw = 100.0\nv_x = 0.0\nv_y = 0.0\nw_dot = 0.0\n\
                v_x_dot = 0.0\nv_y_dot = 0.0\n";
    refused(
        fast,
        "sample[0].w_dot",
        6,
        "the rate of change of the interpolated w reaches 1.500e3 rad/s/s at t = 0.0500 s",
    );
}

#[test]
fn both_twist_and_samples_are_refused() {
    refused(
        &format!("duration = 2.0\n{GOOD}[twist]\nv_x = [0.5]\n"),
        "sample",
        3,
        "both as [twist] polynomials and as [[sample]] tables",
    );
}

#[test]
fn neither_twist_nor_samples_is_refused() {
    let e = parse("duration = 2.0\n[initial]\nsteering = \"steady\"\n").unwrap_err();
    assert_eq!(e.field, "twist");
    assert_eq!(e.line, None);
    assert!(
        e.message
            .contains("missing: give the twist as [twist] polynomials or as [[sample]] tables"),
        "{e}"
    );
    assert!(e.to_string().starts_with("s.toml: field `twist`"), "{e}");
}

#[test]
fn a_duration_other_than_the_last_time_is_refused() {
    refused(
        &format!("duration = 3.0\n{GOOD}"),
        "duration",
        1,
        "3 s, but the last sample is at t = 2 s",
    );
}

/// All samples at rest with "steady" steering: no direction to steer along.
#[test]
fn samples_at_rest_need_given_steering() {
    let rest = GOOD
        .replace("w = 0.1", "w = 0.0")
        .replace("w = 0.2", "w = 0.0")
        .replace("v_x = 0.5", "v_x = 0.0")
        .replace("w_dot = 0.1", "w_dot = 0.0");
    refused(&rest, "sample", 2, "every component is zero");
    let given = format!("{rest}[initial]\nsteering = [0.0, 0.0, 0.0, 0.0]\n");
    assert!(parse(&given).is_ok());
}

/// The constructor checks as the file does, and names the field the same way.
#[test]
fn the_constructor_refuses_bad_samples() {
    let mut list = irregular();
    list[3].t = list[2].t;
    let e = Manoeuvre::sampled("x", "", list, [0.0; 3], InitialSteering::Steady).unwrap_err();
    assert_eq!(e.field(), "sample[3].t");
    assert!(
        e.to_string()
            .starts_with("field `sample[3].t`: t = 0.35 s is not after"),
        "{e}"
    );
    let e = Manoeuvre::sampled(
        "x",
        "",
        irregular(),
        [f64::NAN, 0.0, 0.0],
        InitialSteering::Steady,
    )
    .unwrap_err();
    assert_eq!(e.field(), "initial.pose");
    let e = Manoeuvre::sampled(
        "x",
        "",
        irregular()[..1].to_vec(),
        [0.0; 3],
        InitialSteering::Steady,
    )
    .unwrap_err();
    assert_eq!(e.field(), "sample");
}
