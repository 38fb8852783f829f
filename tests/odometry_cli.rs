//! `wmr odometry` as a user runs it: the built program on JSON lines, good and bad, every
//! output line checked against the library (docs/model.md §11).

mod common;

use common::wmr_piped;
use serde_json::{json, Value};
use wmr::controller::{Branch, Kinematics, Odometry};

/// Runs `wmr <args>` with `input` on standard input: (success, stdout lines, stderr).
fn wmr(args: &[&str], input: &str) -> (bool, Vec<Value>, String) {
    let (ok, lines, stderr) = wmr_piped(args, input);
    let values = lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l}: {e}")))
        .collect();
    (ok, values, stderr)
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A sample of a steady turn: psi held by the twist, the exact joint rates, unit 3's
/// drive reading `slip` rad/s too fast.
fn sample(k: &Kinematics, twist: [f64; 3], slip: f64) -> (Vec<f64>, Vec<f64>) {
    let mut psi = vec![0.0; k.n()];
    k.steady_steering(&twist, Branch::Forward, &mut psi)
        .unwrap();
    let mut rates = vec![0.0; k.joints()];
    k.joint_rates(&psi, &twist, &mut rates).unwrap();
    rates[4] += slip;
    (psi, rates)
}

fn line(dt: f64, psi: &[f64], rates: &[f64]) -> String {
    json!({"dt": dt, "psi": psi, "rates": rates}).to_string()
}

#[test]
fn every_line_is_answered_in_order_and_good_lines_match_the_library() {
    let vehicle = wmr::backend::vehicle("paper").unwrap();
    let k = Kinematics::new(&vehicle);
    let twists = [[0.3, 0.3, 0.0], [0.4, 0.35, 0.05], [0.5, 0.4, 0.1]];
    let good: Vec<(Vec<f64>, Vec<f64>)> = twists
        .iter()
        .enumerate()
        .map(|(i, t)| sample(&k, *t, if i == 1 { 0.5 } else { 0.0 }))
        .collect();
    let (psi, rates) = &good[0];
    let mut input = vec![
        line(0.0, &good[0].0, &good[0].1), // 1: the first line's dt is ignored
        line(0.01, &good[1].0, &good[1].1), // 2
        String::new(),                     // 3: blank
        "{\"dt\": 0.01, \"psi\": [".into(), // 4: not JSON
        line(0.0, psi, rates),             // 5: dt = 0
        line(-0.01, psi, rates),           // 6: dt < 0
        "{\"dt\": 1e999, \"psi\": [0, 0, 0, 0], \"rates\": [0, 0, 0, 0, 0, 0, 0, 0]}".into(), // 7
        line(0.01, &psi[..3], rates),      // 8: three angles; its 0.01 s still passes
        json!({"psi": psi, "rates": rates}).to_string(), // 9: no dt
        json!({"dt": 0.01, "psi": psi, "rates": [1, 2, "x", 4, 5, 6, 7, 8]}).to_string(), // 10: also passes
        "[1, 2, 3]".into(), // 11: not an object
    ];
    input.push(line(0.01, &good[2].0, &good[2].1)); // 12: 0.01 s + the 0.01 s of lines 8 and 10
    let text = input.join("\n") + "\n";
    let (ok, raw, stderr) = wmr_piped(&["odometry", "paper"], &text);
    assert!(ok, "{stderr}");
    let out: Vec<Value> = raw
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(out.len(), input.len());
    for (i, o) in out.iter().enumerate() {
        assert_eq!(o["line"], json!(i + 1), "{o}");
    }
    let errors: Vec<(usize, &str)> = out
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.get("error").map(|e| (i + 1, e.as_str().unwrap())))
        .collect();
    let expect = [
        (3, "blank line"),
        (4, "not valid JSON"),
        (5, "\"dt\" must be a finite number of seconds > 0"),
        (6, "\"dt\" must be a finite number of seconds > 0"),
        (7, "not finite"),
        (8, "\"psi\" has 3 numbers, expected 4"),
        (9, "missing key \"dt\""),
        (10, "\"rates\"[2] must be a number"),
        (11, "expected a JSON object"),
    ];
    assert_eq!(errors.len(), expect.len(), "{errors:?}");
    for ((line, msg), (want_line, want)) in errors.iter().zip(expect) {
        assert_eq!(*line, want_line);
        assert!(msg.contains(want), "line {line}: {msg}");
    }
    // The library on the good lines, with the 0.01 s of lines 8 and 10 carried into line 12.
    let mut odo = Odometry::new(&vehicle);
    let mut expected = Vec::new();
    for (dt, (psi, rates)) in [0.0, 0.01, 0.03].iter().zip(&good) {
        expected.push(odo.update(*dt, psi, rates).unwrap().clone());
    }
    for (i, e) in [0, 1, 11].into_iter().zip(&expected) {
        let o = &out[i];
        // Keys in the contract's order.
        let at: Vec<usize> = [
            "line",
            "t",
            "twist",
            "twist_cov",
            "pose",
            "residual",
            "slip",
        ]
        .iter()
        .map(|k| raw[i].find(&format!("\"{k}\":")).unwrap())
        .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{}", raw[i]);
        assert_eq!(o.as_object().unwrap().len(), 7);
        assert_eq!(o["t"].as_f64().unwrap(), e.t);
        assert_eq!(numbers(&o["twist"]), e.twist);
        assert_eq!(numbers(&o["pose"]), e.pose);
        assert_eq!(numbers(&o["residual"]), e.residual);
        let cov: Vec<Vec<f64>> = o["twist_cov"]
            .as_array()
            .unwrap()
            .iter()
            .map(numbers)
            .collect();
        assert_eq!(cov, e.twist_cov.map(|r| r.to_vec()));
        assert_eq!(o["slip"], json!(e.slip().collect::<Vec<_>>()));
    }
    assert_eq!(out[0]["t"], json!(0.0));
    assert_eq!(out[0]["pose"], json!([0.0, 0.0, 0.0]));
    assert_eq!(out[1]["slip"], json!([3]));
    assert_eq!(out[11]["slip"], json!([]));
    assert!((out[11]["t"].as_f64().unwrap() - 0.04).abs() < 1e-15);
}

#[test]
fn the_options_change_the_fit_and_bad_ones_are_refused() {
    let vehicle = wmr::backend::vehicle("paper").unwrap();
    let k = Kinematics::new(&vehicle);
    let (psi, rates) = sample(&k, [0.3, 0.3, 0.0], 0.5);
    let input = line(0.0, &psi, &rates) + "\n";
    let file = format!("{}/vehicles/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let (ok, robust, _) = wmr(&["odometry", &file], &input);
    assert!(ok);
    assert_eq!(robust[0]["slip"], json!([3]));
    assert!((numbers(&robust[0]["twist"])[0] - 0.3).abs() < 1e-12);
    let (ok, plain, _) = wmr(&["odometry", "paper", "--no-exclusion"], &input);
    assert!(ok);
    assert!((numbers(&plain[0]["twist"])[0] - 0.3).abs() > 1e-4);
    let (ok, loose, _) = wmr(&["odometry", "paper", "--slip-threshold", "0.1"], &input);
    assert!(ok);
    assert_eq!(loose[0]["slip"], json!([]));
    let (ok, out, stderr) = wmr(&["odometry", "paper", "--slip-threshold=-1"], &input);
    assert!(!ok && out.is_empty());
    assert!(stderr.contains("slip threshold"), "{stderr}");
    let (ok, _, stderr) = wmr(&["odometry", "no_such_vehicle"], &input);
    assert!(!ok);
    assert!(stderr.contains("neither a bundled vehicle"), "{stderr}");
}

#[test]
fn a_line_over_the_bound_is_one_error_and_the_next_line_is_answered() {
    // The documented bound: 1 MiB before the newline.
    const LIMIT: usize = 1 << 20;
    let vehicle = wmr::backend::vehicle("paper").unwrap();
    let k = Kinematics::new(&vehicle);
    let (psi, rates) = sample(&k, [0.3, 0.3, 0.0], 0.0);
    let good = line(0.01, &psi, &rates);
    let run = "x".repeat(2 * LIMIT + 17);
    let input = [good.as_str(), &run, &good].join("\n") + "\n";
    let (ok, out, stderr) = wmr(&["odometry", "paper"], &input);
    assert!(ok, "{stderr}");
    assert_eq!(out.len(), 3, "{out:?}");
    let e = out[1]["error"].as_str().unwrap();
    assert!(
        e.contains(&format!("line longer than {LIMIT} bytes")),
        "{e}"
    );
    // The third line is answered, as if the second had been any other bad line: its time
    // is the first line's plus its own 0.01 s.
    assert_eq!(out[2]["line"], json!(3));
    assert!(
        (out[2]["t"].as_f64().unwrap() - 0.01).abs() < 1e-15,
        "{}",
        out[2]
    );
}

#[test]
fn a_bad_line_between_good_ones_leaves_every_later_pose_as_without_it() {
    let vehicle = wmr::backend::vehicle("paper").unwrap();
    let k = Kinematics::new(&vehicle);
    let twists = [
        [0.3, 0.3, 0.0],
        [0.4, 0.35, 0.05],
        [0.5, 0.4, 0.1],
        [0.2, 0.1, 0.0],
    ];
    let good: Vec<String> = twists
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (psi, rates) = sample(&k, *t, 0.0);
            line(if i == 0 { 0.0 } else { 0.01 }, &psi, &rates)
        })
        .collect();
    let (_, clean, _) = wmr(&["odometry", "paper"], &(good.join("\n") + "\n"));
    let mut longer = good.clone();
    let (psi, rates) = sample(&k, twists[2], 0.0);
    longer[2] = line(0.02, &psi, &rates);
    let (_, carried_clean, _) = wmr(&["odometry", "paper"], &(longer.join("\n") + "\n"));
    let (psi, rates) = sample(&k, twists[1], 0.0);
    // Bad lines: beyond the bounds, not numbers, not JSON. Only the third has a good dt.
    let mut wild = rates.clone();
    wild[0] = 1e300;
    let bad = [
        line(1e308, &psi, &rates),
        line(1e7, &psi, &rates),
        json!({"dt": 0.01, "psi": [1e300, 0, 0, 0], "rates": rates}).to_string(),
        json!({"dt": "soon", "psi": psi, "rates": wild}).to_string(),
        "{\"dt\": 1e999}".to_string(),
        "not json".to_string(),
    ];
    for b in &bad {
        // The bad line after the second good one; a bad dt carries no time, a good one is
        // added to the next good line's interval.
        let carried = b.contains("\"dt\":0.01");
        let mut input = good.clone();
        input.insert(2, b.clone());
        let (ok, out, stderr) = wmr(&["odometry", "paper"], &(input.join("\n") + "\n"));
        assert!(ok, "{stderr}");
        assert!(out[2].get("error").is_some(), "{b}: {}", out[2]);
        // With the time carried, the stream without the bad line has 0.02 s on the next.
        let want = if carried { &carried_clean } else { &clean };
        for (later, want) in out[3..].iter().zip(&want[2..]) {
            for key in ["t", "twist", "twist_cov", "pose", "residual", "slip"] {
                assert_eq!(later[key], want[key], "{b}: {key}");
            }
        }
    }
}
