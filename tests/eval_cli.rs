//! `wmr eval` as a user runs it: the built program on JSON lines, good and bad,
//! every output line checked (docs/model.md §9).

mod common;

use common::*;
use nalgebra::{DMatrix, Dim, Matrix, RawStorage};
use serde_json::Value;
use wmr::reference::{Reference, COND_LIMIT};
use wmr_model::{Evaluation, Model};

/// Output numbers against the library's own values, relative to each matrix's
/// largest entry: the program prints shortest round-trip decimals, and reading
/// them back (and reading the input angles) may be off by an ulp; at the
/// cond(J_b) < 1e3 of the chosen states that moves no entry by more than ~1e-13.
const TOL: f64 = 1e-12;

fn paper_file() -> String {
    format!("{}/vehicles/paper.toml", env!("CARGO_MANIFEST_DIR"))
}

/// A JSON array of rows from an output line, checked to be `rows` x `cols`.
fn matrix(v: &Value, key: &str, rows: usize, cols: usize) -> Vec<f64> {
    let list = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is not an array: {v}"));
    assert_eq!(list.len(), rows, "{key}: rows");
    let mut out = Vec::new();
    for r in list {
        let r = r
            .as_array()
            .unwrap_or_else(|| panic!("{key}: a row is not an array"));
        assert_eq!(r.len(), cols, "{key}: columns");
        out.extend(r.iter().map(|x| x.as_f64().expect("a number")));
    }
    out
}

/// The row-major entries of a matrix.
fn row_major<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect()
}

/// Checks one good output line against an evaluation and cond(J_b); returns the worst difference.
fn check_good(line: &Value, e: &Evaluation, cond: f64) -> f64 {
    let mut worst = 0.0f64;
    let mut cmp = |key: &str, want: Vec<f64>, rows: usize, cols: usize| {
        let got = matrix(line, key, rows, cols);
        let d = rel_diff(&got, &want);
        assert!(d <= TOL, "{key} differs by {d:e}: {line}");
        worst = worst.max(d);
    };
    cmp("Ja", row_major(&e.j_a), e.j_a.nrows(), 3);
    cmp("Jb", row_major(&e.j_b), e.j_b.nrows(), e.j_b.ncols());
    cmp("G", row_major(&e.g), e.g.nrows(), 3);
    cmp("H", row_major(&e.h), 2, 3);
    cmp("Tp", row_major(&e.tp), 3, 3);
    cmp("Tp_dot", row_major(&e.tp_dot), 3, 3);
    cmp("T", row_major(&e.t), e.t.nrows(), 3);
    cmp("T_dot", row_major(&e.t_dot), e.t_dot.nrows(), 3);
    cmp("I", row_major(&e.inertia), 3, 3);
    cmp("C", row_major(&e.c), 3, 3);
    let rates: Vec<f64> = line["C_rates"]
        .as_array()
        .expect("C_rates")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let d = rel_diff(&rates, e.c_rates.as_slice());
    assert!(d <= TOL, "C_rates differs by {d:e}");
    let got_cond = line["cond_Jb"].as_f64().expect("cond_Jb");
    assert!(
        ((got_cond - cond) / cond).abs() <= 1e-9,
        "cond_Jb {got_cond} vs {cond}"
    );
    assert_eq!(
        line.as_object().unwrap().len(),
        13,
        "exactly the 12 keys of docs/model.md §9 and \"line\""
    );
    worst.max(d)
}

/// What an input line should produce.
enum Want {
    /// A good state: its psi and rates.
    Good(Vec<f64>, [f64; 3]),
    /// An error whose message contains every one of these words.
    Error(&'static [&'static str]),
}

/// `count` seeded random states of the paper vehicle (the generator of `stream`) at which
/// cond(J_b) < 1e3, where every printed matrix is within TOL of the library's.
fn well_conditioned(
    reference: &Reference,
    stream: (&str, u64),
    count: usize,
) -> Vec<(Vec<f64>, [f64; 3])> {
    let mut rng = rng(stream.0, stream.1);
    let mut states = Vec::with_capacity(count);
    while states.len() < count {
        let (psi, rates) = random_state(&mut rng, 4);
        if reference.cond_jb(&psi) < 1e3 {
            states.push((psi, rates));
        }
    }
    states
}

/// The test input for a vehicle of 4 units: good lines, every kind of bad line, a good line last.
fn paper_input(refm: &Reference) -> Vec<(String, Want)> {
    let good = well_conditioned(refm, ("eval", 30), 4);
    let line =
        |psi: &[f64], rates: &[f64]| serde_json::json!({"psi": psi, "rates": rates}).to_string();
    // J_b is singular at psi = (0, 0, pi/2, 0) (argument in tests/reference_identities.rs).
    let singular = [0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
    assert!(refm.cond_jb(&singular) > COND_LIMIT);
    let mut v = Vec::new();
    for (psi, rates) in &good[..3] {
        v.push((line(psi, rates), Want::Good(psi.clone(), *rates)));
    }
    v.push((
        line(&[0.1, 0.2, 0.3], &[1.0, 2.0, 3.0]),
        Want::Error(&["\"psi\"", "3 numbers", "expected 4"]),
    ));
    v.push((
        line(&[0.1, 0.2, 0.3, 0.4], &[1.0, 2.0]),
        Want::Error(&["\"rates\"", "2 numbers", "expected 3"]),
    ));
    v.push((String::new(), Want::Error(&["blank line"])));
    v.push((
        r#"{"psi": [0.1, 1e999, 0.3, 0.4], "rates": [1, 2, 3]}"#.into(),
        Want::Error(&["not finite"]),
    ));
    v.push((
        r#"{"psi": [0.1, NaN, 0.3, 0.4], "rates": [1, 2, 3]}"#.into(),
        Want::Error(&["not valid JSON", "NaN", "finite"]),
    ));
    v.push((
        r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, -1e999, 3]}"#.into(),
        Want::Error(&["not finite"]),
    ));
    v.push((
        line(&singular, &[1.0, -0.5, 0.3]),
        Want::Error(&["singular or ill-conditioned"]),
    ));
    v.push((
        r#"{"psi": [0.1, 0.2"#.into(),
        Want::Error(&["not valid JSON"]),
    ));
    v.push((
        r#"{"rates": [1, 2, 3]}"#.into(),
        Want::Error(&["missing key \"psi\""]),
    ));
    v.push((
        r#"{"psi": [0.1, 0.2, 0.3, "x"], "rates": [1, 2, 3]}"#.into(),
        Want::Error(&["\"psi\"[3]", "number"]),
    ));
    v.push(("   ".into(), Want::Error(&["blank line"])));
    let (psi, rates) = &good[3];
    v.push((line(psi, rates), Want::Good(psi.clone(), *rates)));
    v
}

/// Runs `wmr eval <vehicle> <backend args>` on the paper input; checks every line against `model`.
fn check_stream(vehicle: &str, backend: &[&str], model: &dyn Model, refm: &Reference) {
    let input = paper_input(refm);
    let text: String = input.iter().map(|(l, _)| format!("{l}\n")).collect();
    let mut args = vec!["eval", vehicle];
    args.extend_from_slice(backend);
    let (ok, lines, stderr) = wmr_piped(&args, &text);
    assert!(ok, "wmr {args:?} failed: {stderr}");
    let expected: Vec<(usize, &Want)> = input
        .iter()
        .enumerate()
        .map(|(k, (_, w))| (k + 1, w))
        .collect();
    assert_eq!(
        lines.len(),
        expected.len(),
        "one output line per input line, blank lines included:\n{}",
        lines.join("\n")
    );
    let (mut good, mut bad, mut worst) = (0, 0, 0.0f64);
    for (out, (number, want)) in lines.iter().zip(&expected) {
        let v: Value =
            serde_json::from_str(out).unwrap_or_else(|e| panic!("output is not JSON ({e}): {out}"));
        assert_eq!(v["line"].as_u64(), Some(*number as u64), "{out}");
        match want {
            Want::Good(psi, rates) => {
                assert!(
                    v.get("error").is_none(),
                    "line {number}: unexpected error {v}"
                );
                let mut e = Evaluation::new(4);
                model.evaluate(psi, rates, &mut e).unwrap();
                worst = worst.max(check_good(&v, &e, refm.cond_jb(psi)));
                good += 1;
            }
            Want::Error(words) => {
                let msg = v["error"]
                    .as_str()
                    .unwrap_or_else(|| panic!("line {number}: no error: {out}"));
                assert_eq!(
                    v.as_object().unwrap().len(),
                    2,
                    "an error line holds only the line and the error"
                );
                assert!(
                    msg.starts_with(&format!("line {number}: ")),
                    "line number in {msg:?}"
                );
                for w in *words {
                    assert!(
                        msg.contains(w),
                        "line {number}: {msg:?} does not mention {w:?}"
                    );
                }
                println!("  {msg}");
                bad += 1;
            }
        }
    }
    println!(
        "wmr {}: {good} good lines match the library's {} evaluation to {worst:.1e} (rel), {bad} bad lines \
         answered with an error, stream continued",
        args.join(" "),
        model.name()
    );
}

#[test]
fn eval_reference_backend_on_a_vehicle_file() {
    let refm = Reference::new(&paper());
    check_stream(&paper_file(), &["--backend", "reference"], &refm, &refm);
}

#[test]
fn eval_bundled_paper_on_both_backends() {
    let refm = Reference::new(&paper());
    check_stream("paper", &["--backend", "reference"], &refm, &refm);
    let gen =
        wmr_generated::model("paper").expect("the bundled paper vehicle has a generated model");
    check_stream("paper", &["--backend", "generated"], gen.as_ref(), &refm);
    // The default backend is the generated one.
    check_stream("paper", &[], gen.as_ref(), &refm);
}

#[test]
fn eval_of_an_unknown_vehicle_fails_with_a_message() {
    let (ok, lines, stderr) = wmr_piped(&["eval", "no_such_vehicle", "--backend", "reference"], "");
    println!("wmr eval no_such_vehicle: {}", stderr.trim());
    assert!(!ok && lines.is_empty());
    assert!(stderr.contains("no_such_vehicle"), "{stderr}");
}

#[test]
fn platform_coordinates_answer_every_state_on_both_backends() {
    // Random states, the crab configuration (J_b singular for the paper's set) and the
    // singular state of the joint test: in platform coordinates every one is answered.
    let refm = Reference::new(&wmr::backend::vehicle("paper").unwrap());
    let mut rng = rng("eval-platform", 31);
    let mut states: Vec<(Vec<f64>, [f64; 3])> =
        (0..20).map(|_| random_state(&mut rng, 4)).collect();
    states.push((vec![std::f64::consts::FRAC_PI_2; 4], [0.0, 0.0, 0.3]));
    states.push((
        vec![0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0],
        [1.0, -0.5, 0.3],
    ));
    let text: String = states
        .iter()
        .map(|(psi, r)| format!("{}\n", serde_json::json!({"psi": psi, "rates": r})))
        .collect();
    for backend in ["generated", "reference"] {
        let (ok, lines, stderr) = wmr_piped(
            &[
                "eval",
                "paper",
                "--coordinates",
                "platform",
                "--backend",
                backend,
            ],
            &text,
        );
        assert!(ok, "{stderr}");
        assert_eq!(lines.len(), states.len());
        for (k, (out, (psi, twist))) in lines.iter().zip(&states).enumerate() {
            let v: Value = serde_json::from_str(out).unwrap();
            assert_eq!(v["line"].as_u64(), Some(k as u64 + 1));
            assert!(v.get("error").is_none(), "{out}");
            assert_eq!(
                v.as_object().unwrap().len(),
                7,
                "line, Q, T, T_dot, I, C, C_rates"
            );
            let s = refm.platform_state(psi, twist).unwrap();
            let flat = |key: &str| -> Vec<f64> {
                v[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|r| match r.as_array() {
                        Some(row) => row.iter().map(|x| x.as_f64().unwrap()).collect(),
                        None => vec![r.as_f64().unwrap()],
                    })
                    .collect()
            };
            let row_major = |m: &DMatrix<f64>| -> Vec<f64> {
                (0..m.nrows())
                    .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
                    .collect()
            };
            let inertia = DMatrix::from_column_slice(3, 3, s.inertia.as_slice());
            for (key, want) in [
                ("Q", row_major(&s.q)),
                ("T_dot", row_major(&s.t_dot)),
                ("I", row_major(&inertia)),
                ("C_rates", s.c_rates.iter().copied().collect()),
            ] {
                let got = flat(key);
                let scale = want.iter().fold(1e-300f64, |a, x| a.max(x.abs()));
                let d = got
                    .iter()
                    .zip(&want)
                    .fold(0.0f64, |a, (g, w)| a.max((g - w).abs()));
                assert!(
                    got.len() == want.len() && d <= 1e-10 * scale,
                    "{key}: {d:e}"
                );
            }
        }
    }
}

/// `--jacobians` (docs/model.md §13): the four keys against the library's own values on both
/// backends and in both coordinate systems; tau defaults to 0; a bad tau is that line's error.
#[test]
fn eval_jacobians_match_the_library() {
    let v = paper();
    let reference = Reference::new(&v);
    let states = well_conditioned(&reference, ("paper", 31), 20);
    let taus = |k: usize| [0.5 * k as f64, -1.0, 2.0];
    let mut input = String::new();
    for (k, (psi, rates)) in states.iter().enumerate() {
        // Every other line without "tau": the default 0.
        let tau = if k % 2 == 0 {
            format!(", \"tau\": {:?}", taus(k))
        } else {
            String::new()
        };
        input.push_str(&format!(
            "{{\"psi\": {psi:?}, \"rates\": {rates:?}{tau}}}\n"
        ));
    }
    input.push_str("{\"psi\": [0, 0, 0, 0], \"rates\": [1, 1, 1], \"tau\": [1, 2]}\n");
    for backend in ["generated", "reference"] {
        for platform in [false, true] {
            let mut args = vec!["eval", "paper", "--jacobians", "--backend", backend];
            if platform {
                args.extend(["--coordinates", "platform"]);
            }
            let (ok, lines, err) = wmr_piped(&args, &input);
            assert!(ok, "{err}");
            assert_eq!(lines.len(), states.len() + 1);
            let mut expected = wmr_model::DynamicsJacobian::new(4);
            for (k, (psi, rates)) in states.iter().enumerate() {
                let out: Value = serde_json::from_str(&lines[k]).unwrap();
                let tau = if k % 2 == 0 { taus(k) } else { [0.0; 3] };
                if platform {
                    reference.platform_dynamics_jacobian(psi, rates, &tau, &mut expected)
                } else {
                    reference.dynamics_jacobian(psi, rates, &tau, &mut expected)
                }
                .unwrap();
                let pairs: [(&str, usize, usize, Vec<f64>); 4] = [
                    ("dqdd_dpsi", 3, 4, row_major(&expected.dqdd_dpsi)),
                    ("dqdd_drates", 3, 3, row_major(&expected.dqdd_drates)),
                    ("dqdd_dtau", 3, 3, row_major(&expected.dqdd_dtau)),
                    ("qdd", 1, 3, expected.qdd.iter().copied().collect()),
                ];
                for (key, r, c, want) in pairs {
                    let got = if key == "qdd" {
                        out[key]
                            .as_array()
                            .unwrap()
                            .iter()
                            .map(|x| x.as_f64().unwrap())
                            .collect()
                    } else {
                        matrix(&out, key, r, c)
                    };
                    // The generated closed form agrees with the reference to ~1e-10 at
                    // cond(J_b) < 1e3 (tests/jacobians.rs); the printing adds an ulp.
                    let d = rel_diff(&got, &want);
                    assert!(d < 1e-9, "{backend} {platform} {key}: {d:e}");
                }
            }
            let last: Value = serde_json::from_str(lines.last().unwrap()).unwrap();
            let e = last["error"].as_str().unwrap();
            assert!(e.contains("\"tau\" has 2 numbers, expected 3"), "{e}");
        }
    }
}

#[test]
fn a_line_over_the_bound_is_one_error_and_the_next_line_is_answered() {
    // The documented bound: 1 MiB before the newline.
    const LIMIT: usize = 1 << 20;
    let good = r#"{"psi": [0.1, 0.2, 0.3, 0.4], "rates": [1, 2, 3]}"#;
    // A good line padded with spaces to exactly the bound is answered.
    let at = format!("{good}{}", " ".repeat(LIMIT - good.len()));
    assert_eq!(at.len(), LIMIT);
    // One byte more, and a run of 3 MiB with no newline in it at all.
    let over = format!("{at} ");
    let run = "x".repeat(3 * LIMIT);
    let input = [at.as_str(), &over, good, &run, good].join("\n") + "\n";
    let (ok, lines, stderr) = wmr_piped(&["eval", "paper"], &input);
    assert!(ok, "{stderr}");
    assert_eq!(lines.len(), 5, "{lines:?}");
    let v: Vec<Value> = lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for (k, v) in v.iter().enumerate() {
        assert_eq!(v["line"], k + 1);
    }
    let answer = |v: &Value| {
        let mut v = v.clone();
        v.as_object_mut().unwrap().remove("line");
        v
    };
    for k in [0, 2, 4] {
        assert!(v[k].get("Ja").is_some(), "{}", lines[k]);
        assert_eq!(answer(&v[k]), answer(&v[0]));
    }
    for k in [1, 3] {
        let e = v[k]["error"].as_str().unwrap();
        assert!(
            e.contains(&format!("line longer than {LIMIT} bytes")),
            "{e}"
        );
        assert!(lines[k].len() < 200, "{}", lines[k]);
    }
}

/// A line's `g_body` (docs/model.md §19): the answer adds Gamma and gamma, qdd includes the
/// weight, and dqdd_dpsi its derivative. Gamma against the library's (printing costs an ulp);
/// dqdd_dpsi against central differences of the library's qdd with the weight at each psi,
/// step 1e-6 (truncation ~1e-12, round-off ~1e-10 of qdd's size; 1e-6 is the bound).
#[test]
fn eval_on_a_slope_adds_the_weight_and_its_derivatives() {
    let v = paper();
    let reference = Reference::new(&v);
    let states = well_conditioned(&reference, ("paper", 32), 10);
    let g_body = [1.2, -0.7];
    let tau = [0.3, -0.4, 0.5];
    let mut input = String::new();
    for (psi, rates) in &states {
        input.push_str(&format!(
            "{{\"psi\": {psi:?}, \"rates\": {rates:?}, \"tau\": {tau:?}, \"g_body\": {g_body:?}}}\n"
        ));
    }
    input.push_str("{\"psi\": [0, 0, 0, 0], \"rates\": [1, 1, 1], \"g_body\": [1]}\n");
    input.push_str("{\"psi\": [0.1, 0.2, 0.3, 0.4], \"rates\": [1, 1, 1]}\n");
    for backend in ["generated", "reference"] {
        for platform in [false, true] {
            let mut args = vec!["eval", "paper", "--jacobians", "--backend", backend];
            if platform {
                args.extend(["--coordinates", "platform"]);
            }
            let (ok, lines, err) = wmr_piped(&args, &input);
            assert!(ok, "{err}");
            assert_eq!(lines.len(), states.len() + 2);
            let qdd_at = |psi: &[f64], rates: &[f64; 3]| {
                let map = if platform {
                    reference.platform_gravity(psi)
                } else {
                    reference.gravity(psi)
                }
                .unwrap();
                let gamma = map * nalgebra::Vector2::from(g_body);
                let t = [0, 1, 2].map(|k| tau[k] + gamma[k]);
                let mut j = wmr_model::DynamicsJacobian::new(4);
                if platform {
                    reference.platform_dynamics_jacobian(psi, rates, &t, &mut j)
                } else {
                    reference.dynamics_jacobian(psi, rates, &t, &mut j)
                }
                .unwrap();
                (map, j.qdd)
            };
            for (k, (psi, rates)) in states.iter().enumerate() {
                let out: Value = serde_json::from_str(&lines[k]).unwrap();
                let (map, qdd) = qdd_at(psi, rates);
                let d = rel_diff(&matrix(&out, "Gamma", 3, 2), &row_major(&map));
                assert!(d < TOL, "{backend} {platform} Gamma: {d:e}");
                let gamma = map * nalgebra::Vector2::from(g_body);
                let got: Vec<f64> = out["gamma"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                assert!(
                    rel_diff(&got, gamma.as_slice()) < TOL,
                    "{backend} {platform} gamma"
                );
                let got: Vec<f64> = out["qdd"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                assert!(
                    rel_diff(&got, qdd.as_slice()) < 1e-9,
                    "{backend} {platform} qdd"
                );
                let dpsi = matrix(&out, "dqdd_dpsi", 3, 4);
                let h = 1e-6;
                for j in 0..4 {
                    let (mut p, mut m) = (psi.clone(), psi.clone());
                    p[j] += h;
                    m[j] -= h;
                    let fd = (qdd_at(&p, rates).1 - qdd_at(&m, rates).1) / (2.0 * h);
                    let col: Vec<f64> = (0..3).map(|r| dpsi[4 * r + j]).collect();
                    let scale = dpsi.iter().fold(1.0f64, |a, x| a.max(x.abs()));
                    let e = fd
                        .iter()
                        .zip(&col)
                        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
                        / scale;
                    assert!(e < 1e-6, "{backend} {platform} dqdd_dpsi column {j}: {e:e}");
                }
            }
            let bad: Value = serde_json::from_str(&lines[states.len()]).unwrap();
            let e = bad["error"].as_str().unwrap();
            assert!(e.contains("\"g_body\" has 1 numbers, expected 2"), "{e}");
            let level: Value = serde_json::from_str(&lines[states.len() + 1]).unwrap();
            assert!(
                level.get("Gamma").is_none() && level.get("gamma").is_none(),
                "{level}"
            );
        }
    }
}
