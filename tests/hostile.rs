//! Hostile inputs from the probe of the command-line program: each row a regression test.
//! Every one is a clear error value naming the file, field or option, never a panic,
//! hang or a silent wrong answer.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use wmr::reference::Reference;
use wmr::sim::integrate::Integrator;
use wmr::sim::{simulate, Manoeuvre, Options, SetupError};
use wmr_derive::Vehicle;

fn paper_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/paper.toml"))
        .unwrap()
}

/// The paper vehicle with the first line starting with `key` replaced by `line`.
fn paper_with(key: &str, line: &str) -> String {
    let mut done = false;
    paper_text()
        .lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(key) {
                done = true;
                format!("{line}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect()
}

fn vehicle_error(text: &str) -> wmr_derive::FileError {
    Vehicle::from_toml(text, Path::new("hostile.toml"), "hostile").unwrap_err()
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wmr-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn row_1_2_10_lengths_and_masses_outside_any_vehicle() {
    for (key, line, field) in [
        ("radius", "radius = 1e200", "unit[0].radius"),
        ("radius", "radius = 1e-300", "unit[0].radius"),
        ("trail", "trail = 1e-12", "unit[0].trail"),
        ("trail", "trail = 1e200", "unit[0].trail"),
        (
            "mass_centre",
            "mass_centre = [1e154, 0.0]",
            "platform.mass_centre[0]",
        ),
        ("axis", "axis = [1e154, 0.4]", "unit[0].axis[0]"),
    ] {
        let e = vehicle_error(&paper_with(key, line));
        assert_eq!(e.field, field, "{line}: {e}");
        assert!(e.line.is_some(), "{e}");
    }
}

#[test]
fn row_9_a_set_singular_wherever_the_vehicle_drives_is_rejected() {
    let e = vehicle_error(&paper_with(
        "independent",
        r#"independent = ["psi_1", "psi_2", "psi_3"]"#,
    ));
    assert_eq!(e.field, "independent");
    assert!(e.message.contains("instantaneous centre"), "{e}");
}

#[test]
fn row_18_more_units_than_the_limit() {
    let text = paper_text();
    let start = text.find("[[unit]]").unwrap();
    let unit = text[start..].split("[[unit]]").nth(1).unwrap();
    let mut many = text[..start].to_string();
    for k in 0..65 {
        many += &format!(
            "[[unit]]{}",
            unit.replacen("rear_left", &format!("u{k}"), 1)
        );
    }
    let many = many.replace(r#"independent = ["theta_1", "theta_2", "psi_3"]"#, "");
    let e = vehicle_error(&many);
    assert_eq!(e.field, "unit", "{e}");
    assert!(e.message.contains("64"), "{e}");
}

#[test]
fn row_3_4_absurd_manoeuvres_are_file_errors() {
    let m = |text: &str| Manoeuvre::from_toml(text, Path::new("m.toml"), "m").unwrap_err();
    assert_eq!(
        m("duration = 1.0\n[twist]\nv_x = [1e300]\n").field,
        "twist.v_x"
    );
    assert_eq!(
        m("duration = 1e12\n[twist]\nv_x = [0.1]\n").field,
        "duration"
    );
}

fn setup_error(opts: Options, m: &Manoeuvre) -> SetupError {
    let v = Vehicle::from_toml(&paper_text(), Path::new("paper.toml"), "paper").unwrap();
    let model = Reference::new(&v);
    simulate(&model, &v, m, &opts, &mut |_, _| {}).unwrap_err()
}

#[test]
fn row_4_5_15_16_options_that_cannot_run() {
    let m = Manoeuvre::paper();
    let e = setup_error(
        Options {
            dt: 1e-9,
            ..Options::default()
        },
        &m,
    );
    assert!(matches!(e, SetupError::TooLarge { .. }), "{e}");
    let e = setup_error(
        Options {
            integrator: Integrator::Rk4,
            step: 1e-12,
            ..Options::default()
        },
        &m,
    );
    assert!(matches!(e, SetupError::TooLarge { .. }), "{e}");
    for (kp, kd) in [
        (f64::NAN, 10.0),
        (f64::INFINITY, 10.0),
        (-25.0, 10.0),
        (25.0, -10.0),
        (25.0, f64::NAN),
    ] {
        let e = setup_error(
            Options {
                kp,
                kd,
                ..Options::default()
            },
            &m,
        );
        match e {
            SetupError::Option { name, .. } => assert!(name == "kp" || name == "kd", "{e}"),
            other => panic!("{other}"),
        }
    }
}

fn eval(args: &[&str], input: &str) -> (bool, Vec<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    (
        out.status.success(),
        text.lines().map(String::from).collect(),
    )
}

#[test]
fn row_11_a_file_whose_stem_is_not_a_module_name_loads_on_the_reference() {
    let path = temp(
        "my-robot.toml",
        &paper_text().replace("name = \"paper\"\n", ""),
    );
    let line = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, 2, 3]}"#;
    let (ok, lines) = eval(
        &["eval", path.to_str().unwrap(), "--backend", "reference"],
        line,
    );
    assert!(ok);
    assert!(lines[0].contains("\"Ja\""), "{}", lines[0]);
}

#[test]
fn row_13_14_long_lines_and_huge_rates() {
    // A 1 MB value: the error quotes a short prefix only.
    let big = format!(
        r#"{{"psi": "{}", "rates": [1, 2, 3]}}"#,
        "x".repeat(1_000_000)
    );
    let (ok, lines) = eval(&["eval", "paper"], &big);
    assert!(ok && lines.len() == 1);
    assert!(
        lines[0].len() < 400 && lines[0].contains("error"),
        "{} bytes",
        lines[0].len()
    );
    // Rates far beyond any vehicle: both backends refuse them alike.
    let huge = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1e154, 1e154, 1e154]}"#;
    let verdicts: Vec<String> = ["generated", "reference"]
        .iter()
        .map(|b| eval(&["eval", "paper", "--backend", b], huge).1[0].clone())
        .collect();
    assert_eq!(verdicts[0], verdicts[1]);
    assert!(verdicts[0].contains("out of range"), "{}", verdicts[0]);
}

#[test]
fn row_17_non_finite_figures_are_strings_not_null() {
    // No linearisation at all: the largest growth rate is -inf, the smallest +inf.
    let v = Vehicle::from_toml(&paper_text(), Path::new("paper.toml"), "paper").unwrap();
    let model = Reference::new(&v);
    let mut m = Manoeuvre::paper();
    m.duration = 1.0;
    let opts = Options {
        stability_interval: 0.0,
        ..Options::default()
    };
    let sim = simulate(&model, &v, &m, &opts, &mut |_, _| {}).unwrap();
    let summary = wmr::sim::output::summary(&sim, "reference");
    assert_eq!(summary.growth_rate.max_real_part, f64::NEG_INFINITY);
    let json = serde_json::to_value(&summary).unwrap();
    assert_eq!(json["growth_rate"]["max_real_part"], "-inf");
    assert_eq!(json["growth_rate"]["min_over_path"], "inf");
    assert!(json["closed_loop"]["max_abs_difference_all"].is_number());
    // The only nulls left are the optional entries: a time never reached, no stop.
    fn nulls(v: &serde_json::Value, key: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Null => out.push(key.to_string()),
            serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| nulls(v, k, out)),
            serde_json::Value::Array(a) => a.iter().for_each(|v| nulls(v, key, out)),
            _ => {}
        }
    }
    let mut found = vec![];
    nulls(&json, "", &mut found);
    let optional = ["stopped", "first_sample_above_1e-6_s", "first_above_1e-6_s"];
    assert!(
        found.iter().all(|k| optional.contains(&k.as_str())),
        "{found:?}"
    );
}

fn simulate_cli(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn row_6_7_8_a_failed_run_leaves_the_good_output_alone_and_no_stale_files_remain() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("wmr-atomic-{}", std::process::id()));
    let out = dir.join("run");
    let out_s = out.to_str().unwrap();
    let lane = root.join("manoeuvres/lane_change.toml");
    let tight = root.join("manoeuvres/figure_eight_tight.toml");
    let (ok, err) = simulate_cli(&[
        "simulate",
        "paper",
        "--manoeuvre",
        lane.to_str().unwrap(),
        "--out",
        out_s,
        "--no-animation",
        "--no-report",
    ]);
    assert!(ok, "{err}");
    let good = std::fs::read(out.join("summary.json")).unwrap();
    assert!(out.join("figure4.png").exists());
    // A run that fails (the joint set turns singular) leaves the good output untouched.
    let (ok, err) = simulate_cli(&[
        "simulate",
        "paper",
        "--manoeuvre",
        tight.to_str().unwrap(),
        "--coordinates",
        "joints",
        "--out",
        out_s,
        "--no-animation",
        "--no-report",
    ]);
    assert!(!ok);
    assert!(
        err.contains("is unchanged") && err.contains("partial output is in"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), good);
    assert!(
        !err.contains("closed loop: max"),
        "no success-style summary line for a failed run: {err}"
    );
    // A good run without plots replaces the folder whole: no plots of the earlier run remain.
    let (ok, err) = simulate_cli(&[
        "simulate",
        "paper",
        "--manoeuvre",
        lane.to_str().unwrap(),
        "--out",
        out_s,
        "--no-plots",
        "--no-animation",
        "--no-report",
    ]);
    assert!(ok, "{err}");
    assert!(out.join("summary.json").exists() && !out.join("figure4.png").exists());
}

#[test]
fn row_19_type_errors_name_the_field_and_a_changed_bundled_file_says_it_differs() {
    let e = vehicle_error(&paper_with("mass", "mass = \"heavy\""));
    assert_eq!(e.field, "platform.mass", "{e}");
    let e = vehicle_error(&paper_with("trail", "trail = \"long\""));
    assert_eq!(e.field, "unit[0].trail", "{e}");
    let changed = temp("paper.toml", &paper_with("trail", "trail = 0.06"));
    let (ok, lines) = eval(&["eval", changed.to_str().unwrap()], "");
    assert!(!ok && lines.is_empty());
    let out = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(["eval", changed.to_str().unwrap()])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("differently from the `paper` compiled into this program"),
        "{err}"
    );
}
