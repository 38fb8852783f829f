//! Hostile inputs from the probe of the command-line program: each row a regression test.
//! Every one is a clear error value naming the file, field or option, never a panic,
//! hang or a silent wrong answer.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};

use common::{paper_text, scratch, temp_file, wmr_command, wmr_piped};
use wmr::manoeuvre::Manoeuvre;
use wmr::reference::Reference;
use wmr::sim::integrate::Integrator;
use wmr::sim::{simulate, Options, SetupError};
use wmr_derive::Vehicle;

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

#[test]
fn row_11_a_file_whose_stem_is_not_a_module_name_loads_on_the_reference() {
    let path = temp_file(
        "my-robot.toml",
        &paper_text().replace("name = \"paper\"\n", ""),
    );
    let line = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, 2, 3]}"#;
    let (ok, lines, _) = wmr_piped(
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
    let (ok, lines, _) = wmr_piped(&["eval", "paper"], &big);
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
        .map(|b| wmr_piped(&["eval", "paper", "--backend", b], huge).1[0].clone())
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
    let summary = wmr::output::summary(&sim, "reference");
    assert_eq!(
        summary.growth_rate.as_ref().unwrap().max_real_part,
        f64::NEG_INFINITY
    );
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
    let out = wmr_command().args(args).output().unwrap();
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
    let changed = temp_file("paper.toml", &paper_with("trail", "trail = 0.06"));
    let (ok, lines, _) = wmr_piped(&["eval", changed.to_str().unwrap()], "");
    assert!(!ok && lines.is_empty());
    let out = wmr_command()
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

/// The documented bound on an input line and on a vehicle or manoeuvre file: 1 MiB.
const LIMIT: usize = 1 << 20;

/// Runs the program in `dir` with `stdin`: (success, stdout, stderr).
fn wmr_in(dir: &Path, args: &[&str], stdin: Stdio) -> (bool, String, String) {
    let out = wmr_command()
        .args(args)
        .current_dir(dir)
        .stdin(stdin)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A field of /proc/PID/status in kB.
fn status_kb(pid: u32, field: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    line[field.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

#[test]
fn row_20_an_endless_line_on_standard_input_runs_in_bounded_memory() {
    // The peak resident memory after 1 s of /dev/zero. Measured: about 5 MB (the program
    // and its libraries about 4 MB, the 1 MiB line and the 64 KiB read buffer). Reading the
    // line whole instead grows at the speed of memory, gigabytes within the second, until an
    // allocation aborts the program; 64 MB is ten times the bounded figure and far below that.
    const MOST_KB: u64 = 64 * 1024;
    for command in ["eval", "odometry"] {
        let mut child = wmr_command()
            .args([command, "paper"])
            .stdin(std::fs::File::open("/dev/zero").unwrap())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_secs(1));
        let running = child.try_wait().unwrap().is_none();
        let peak = status_kb(child.id(), "VmHWM:");
        let _ = child.kill();
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(running, "{command} ended on /dev/zero: {stderr}");
        let peak = peak.expect("VmHWM of a running process");
        assert!(peak < MOST_KB, "{command}: peak RSS {peak} kB");
        // One line, answered as soon as it passed the bound, and nothing else.
        let stdout = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines.len(), 1, "{command}: {stdout}");
        let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
        assert_eq!(v["line"], 1, "{v}");
        let e = v["error"].as_str().unwrap();
        assert!(
            e.contains(&format!("line longer than {LIMIT} bytes")),
            "{e}"
        );
    }
}

#[test]
fn row_21_dev_zero_as_a_file_is_refused_at_once_and_a_fifo_still_works() {
    let dir = scratch("hostile-files");
    let start = std::time::Instant::now();
    for args in [
        &["eval", "/dev/zero", "--backend", "reference"][..],
        &["derive", "/dev/zero"],
        &["odometry", "/dev/zero"],
        &["simulate", "paper", "--manoeuvre", "/dev/zero"],
    ] {
        let (ok, _, err) = wmr_in(&dir, args, Stdio::null());
        assert!(!ok, "{args:?}");
        assert!(
            err.contains("/dev/zero") && err.contains(&format!("more than {LIMIT} bytes")),
            "{args:?}: {err}"
        );
    }
    // Four refusals, each after reading 1 MiB: well under a second each; reading /dev/zero
    // to its end never finishes.
    assert!(
        start.elapsed().as_secs_f64() < 20.0,
        "{:?}",
        start.elapsed()
    );
    // A file of exactly the limit loads; one byte more is refused.
    let mut text = paper_text();
    text += "#";
    while text.len() < LIMIT - 1 {
        text += "#";
    }
    text += "\n";
    assert_eq!(text.len(), LIMIT);
    let at = dir.join("at_limit.toml");
    std::fs::write(&at, &text).unwrap();
    let line = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, 2, 3]}"#;
    let (ok, lines, _) = wmr_piped(
        &["eval", at.to_str().unwrap(), "--backend", "reference"],
        line,
    );
    assert!(ok && lines[0].contains("\"Ja\""), "{lines:?}");
    text.insert(text.len() - 1, '#');
    std::fs::write(&at, &text).unwrap();
    let (ok, _, err) = wmr_in(&dir, &["eval", "at_limit.toml"], Stdio::null());
    assert!(
        !ok && err.contains("at_limit.toml") && err.contains("more than"),
        "{err}"
    );
    // A FIFO is read to its end, as a file.
    let fifo = dir.join("fifo.toml");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::write(fifo, paper_text()).unwrap())
    };
    let (ok, lines, _) = wmr_piped(
        &["eval", fifo.to_str().unwrap(), "--backend", "reference"],
        line,
    );
    writer.join().unwrap();
    assert!(ok && lines[0].contains("\"Ja\""), "{lines:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The error of one odometry line after a good first line.
fn odometry_error(line: &str) -> String {
    let first = r#"{"dt": 0, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#;
    let (ok, lines, _) = wmr_piped(&["odometry", "paper"], &format!("{first}\n{line}\n"));
    assert!(ok && lines.len() == 2, "{lines:?}");
    let v: serde_json::Value = serde_json::from_str(&lines[1]).unwrap();
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("{v}"))
        .to_string()
}

/// The error of one eval line on the paper vehicle.
fn eval_error(line: &str) -> String {
    let (_, lines, _) = wmr_piped(&["eval", "paper"], line);
    let v: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("{v}"))
        .to_string()
}

#[test]
fn row_22_odometry_applies_the_bounds_of_eval_in_its_words() {
    for (odometry, eval) in [
        (
            r#"{"dt": 0.1, "psi": [1e300, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#,
            r#"{"psi": [1e300, 0, 0, 0], "rates": [1, 2, 3]}"#,
        ),
        (
            r#"{"dt": 0.1, "psi": [0, 0, 0, 0], "rates": [1, 0, -1e300, 0, 1, 0, 1, 0]}"#,
            r#"{"psi": [0, 0, 0, 0], "rates": [1, 0, -1e300]}"#,
        ),
    ] {
        let (o, e) = (odometry_error(odometry), eval_error(eval));
        assert!(o.contains("out of range"), "{o}");
        // Eval's message is "line 1: " and the same words.
        assert_eq!(e, format!("line 1: {o}"));
    }
    // dt has the same bound, and what odometry quotes is as short as what eval quotes.
    let e =
        odometry_error(r#"{"dt": 1e308, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#);
    assert!(e.starts_with("\"dt\" = 1e308 is out of range"), "{e}");
    let long = format!(r#"{{"psi": "{}", "rates": [1, 2, 3]}}"#, "x".repeat(1000));
    let long_odometry = long.replace("{\"psi\"", "{\"dt\": 0.1, \"psi\"");
    let (o, e) = (odometry_error(&long_odometry), eval_error(&long));
    let quoted = |m: &str| m[m.find("got ").unwrap() + 4..].to_string();
    assert_eq!(quoted(&o), quoted(&e));
    assert!(
        quoted(&o).starts_with(&format!("\"{}...", "x".repeat(39))),
        "{o}"
    );
}

#[test]
fn row_23_odometry_prints_no_null_and_a_bad_line_leaves_the_pose_alone() {
    let good = |dt: f64| {
        format!(r#"{{"dt": {dt}, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}}"#)
    };
    let bad = [
        r#"{"dt": 1e308, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#.to_string(),
        r#"{"dt": 1e308, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#.to_string(),
        format!("[{}]", vec!["1"; 500].join(",")),
        format!(r#"{{"dt": 0.1, "psi": "{}"}}"#, "y".repeat(500_000)),
    ];
    let mut hostile = vec![good(0.0), good(0.1)];
    hostile.extend(bad.iter().cloned());
    hostile.push(good(0.1));
    let (ok, out, _) = wmr_piped(&["odometry", "paper"], &(hostile.join("\n") + "\n"));
    assert!(ok && out.len() == hostile.len(), "{out:?}");
    for line in &out {
        assert!(!line.contains("null"), "{line}");
        assert!(line.len() < 400, "{} bytes", line.len());
    }
    // The last line is answered as if the bad ones had not come, but for the 0.1 s of the
    // last bad line (its dt is good, so that time passed): dt 0.2 without them.
    let (_, clean, _) = wmr_piped(
        &["odometry", "paper"],
        &[good(0.0), good(0.1), good(0.2)].join("\n"),
    );
    assert_eq!(
        out.last().unwrap().replacen("\"line\":7", "", 1),
        clean[2].replacen("\"line\":3", "", 1)
    );
}

#[test]
fn row_24_draw_refuses_a_non_finite_angle_naming_it() {
    let dir = scratch("hostile-draw");
    for (psi, index) in [("0,nan", "psi_2"), ("inf", "psi_1"), ("0,0,-inf", "psi_3")] {
        let (ok, _, err) = wmr_in(
            &dir,
            &["draw", "paper", "--out", "a.svg", "--psi", psi],
            Stdio::null(),
        );
        assert!(!ok, "{psi}");
        assert!(err.contains("--psi") && err.contains(index), "{psi}: {err}");
        assert!(!dir.join("a.svg").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn row_25_a_tiny_inertia_is_judged_by_its_shape_not_its_scale() {
    // diag(1e-200) is positive definite; its minors 1e-400 and 1e-600 underflow to 0.
    let tiny = "inertia = [[1e-200, 0.0, 0.0], [0.0, 1e-200, 0.0], [0.0, 0.0, 1e-200]]";
    let v = Vehicle::from_toml(&paper_with("inertia", tiny), Path::new("t.toml"), "t").unwrap();
    assert_eq!(v.platform.inertia[2][2], 1e-200);
    let model = Reference::new(&v);
    let mut out = wmr_model::Evaluation::new(4);
    wmr_model::Model::evaluate(&model, &[0.1, 0.2, 0.3, 0.4], &[1.0, 2.0, 3.0], &mut out).unwrap();
    assert!(out.inertia.iter().all(|x| x.is_finite()));
    // As small and indefinite, it is refused as indefinite.
    let e = vehicle_error(&paper_with(
        "inertia",
        "inertia = [[1e-200, 0.0, 0.0], [0.0, -1e-200, 0.0], [0.0, 0.0, 1e-200]]",
    ));
    assert_eq!(e.field, "platform.inertia", "{e}");
    assert!(e.message.contains("positive definite"), "{e}");
}

#[test]
fn row_26_a_missing_table_or_key_is_named_as_the_field() {
    let text = paper_text();
    let no_units = text[..text.find("[[unit]]").unwrap()].to_string();
    assert_eq!(vehicle_error(&no_units).field, "unit");
    // The same with the description on the first line, which the error once blamed.
    let bare: String = no_units
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(bare.starts_with("description = "), "{bare}");
    let e = vehicle_error(&bare);
    assert_eq!(e.field, "unit", "{e}");
    let no_platform_mass = paper_with("mass = 5.0", "");
    assert_eq!(vehicle_error(&no_platform_mass).field, "platform.mass");
    // The second unit's radius.
    let second = text.match_indices("radius = ").nth(1).unwrap().0;
    let end = second + text[second..].find('\n').unwrap();
    let no_radius = format!("{}{}", &text[..second], &text[end..]);
    assert_eq!(vehicle_error(&no_radius).field, "unit[1].radius");
}

#[test]
fn row_27_a_symbolic_link_loop_is_reported_with_the_systems_reason() {
    let dir = scratch("hostile-loop");
    for (a, b) in [
        ("one.toml", "two.toml"),
        ("two.toml", "one.toml"),
        ("loopy", "loopy"),
    ] {
        std::os::unix::fs::symlink(b, dir.join(a)).unwrap();
    }
    // What the system says when the file is read, found independently of the program.
    let reason = std::fs::read(dir.join("one.toml")).unwrap_err().to_string();
    for name in ["one.toml", "loopy"] {
        for command in ["eval", "derive", "draw", "odometry"] {
            let (ok, _, err) = wmr_in(
                &dir,
                &[command, name, "--out", "x.svg"][..if command == "draw" { 4 } else { 2 }],
                Stdio::null(),
            );
            assert!(!ok);
            assert!(
                err.contains(name) && err.contains(&reason),
                "{command} {name}: {err}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn row_28_every_command_resolves_a_name_in_one_order() {
    use wmr::backend::{resolve, Source};
    assert_eq!(resolve("paper"), Source::Bundled("paper"));
    for file in ["paper.toml", "./paper", "vehicles/paper", "mybot"] {
        assert_eq!(resolve(file), Source::File(Path::new(file)));
    }
    // A folder `paper/` beside the program: every command takes the bundled vehicle.
    let dir = scratch("hostile-names");
    std::fs::create_dir(dir.join("paper")).unwrap();
    let odometry = r#"{"dt": 0, "psi": [0, 0, 0, 0], "rates": [1, 0, 1, 0, 1, 0, 1, 0]}"#;
    let eval = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, 2, 3]}"#;
    let stdin = |line: &str| {
        let p = dir.join("line.json");
        std::fs::write(&p, line).unwrap();
        Stdio::from(std::fs::File::open(p).unwrap())
    };
    for args in [
        &["derive", "paper", "--stats", "--json"][..],
        &["eval", "paper"],
        &["odometry", "paper"],
        &["draw", "paper", "--out", "p.svg"],
    ] {
        let line = if args[0] == "odometry" {
            odometry
        } else {
            eval
        };
        let (ok, out, err) = wmr_in(&dir, args, stdin(line));
        assert!(ok && !out.contains("error"), "{args:?}: {out} {err}");
        assert!(!out.is_empty(), "{args:?}");
    }
    // simulate reads its vehicle first: a refused manoeuvre shows the vehicle was found.
    let (ok, _, err) = wmr_in(
        &dir,
        &["simulate", "paper", "--manoeuvre", "/dev/zero"],
        Stdio::null(),
    );
    assert!(
        !ok && err.contains("/dev/zero") && !err.contains("paper"),
        "{err}"
    );
    // Written as a path, the folder is a folder, and the error says so.
    for command in ["derive", "eval", "odometry", "draw", "simulate"] {
        let args = [command, "./paper", "--out", "p.svg"];
        let (ok, _, err) = wmr_in(
            &dir,
            &args[..if command == "draw" { 4 } else { 2 }],
            Stdio::null(),
        );
        assert!(
            !ok && err.contains("./paper") && err.contains("is a directory"),
            "{command}: {err}"
        );
    }
    // A bare name that no bundled vehicle has is a file.
    std::fs::write(
        dir.join("mybot"),
        paper_text().replace("name = \"paper\"\n", ""),
    )
    .unwrap();
    let (ok, out, err) = wmr_in(
        &dir,
        &["eval", "mybot", "--backend", "reference"],
        stdin(eval),
    );
    assert!(ok && out.contains("\"Ja\""), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
