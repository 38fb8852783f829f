//! Randomised robustness: structured mutations of the bundled vehicle and manoeuvre files
//! and of eval and odometry lines, through the library (100,000 cases) and the program
//! (about 2,000 lines and 100 runs). Zero panics; every failure an error value; every
//! answer finite. The seed is fixed and printed; `WMR_ROBUSTNESS_SEED=<n>` replays another.

use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::process::{Command, Stdio};

use rand::{rngs::StdRng, Rng, SeedableRng};
use wmr::reference::Reference;
use wmr::sim::Manoeuvre;
use wmr_derive::Vehicle;
use wmr_model::Model;

fn seed() -> u64 {
    let seed = std::env::var("WMR_ROBUSTNESS_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261215);
    println!("robustness seed {seed} (WMR_ROBUSTNESS_SEED to replay another)");
    seed
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

/// Values a mutated number is replaced by: extreme, tiny, negative, non-finite, wrong-typed.
const REPLACEMENTS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "\"text\"",
    "[]",
    "[1, 2]",
    "true",
    "1e6",
    "1e7",
    "-1",
    "1e-7",
    "1e-300",
    "123456789012345678901234567890",
    "{}",
    "0.05",
    "-0.4",
    "3.0",
];

/// Byte ranges of the numbers in a text (a digit run with its sign, point and exponent).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = vec![];
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (b[i] == b'-' && b.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        if starts && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"+-.eE".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// One to three structured mutations of a text.
fn mutate(rng: &mut StdRng, text: &str) -> String {
    let mut t = text.to_string();
    for _ in 0..rng.gen_range(1..=3) {
        let lines: Vec<&str> = t.lines().collect();
        t = match rng.gen_range(0..8) {
            0..=2 => {
                let nums = numbers(&t);
                if nums.is_empty() {
                    continue;
                }
                let (s, e) = nums[rng.gen_range(0..nums.len())];
                let r = REPLACEMENTS[rng.gen_range(0..REPLACEMENTS.len())];
                format!("{}{r}{}", &t[..s], &t[e..])
            }
            3 => {
                let k = rng.gen_range(0..lines.len().max(1));
                lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| format!("{l}\n"))
                    .collect()
            }
            4 => {
                let k = rng.gen_range(0..lines.len().max(1));
                lines
                    .iter()
                    .enumerate()
                    .flat_map(|(i, l)| if i == k { vec![*l, *l] } else { vec![*l] })
                    .map(|l| format!("{l}\n"))
                    .collect()
            }
            5 => {
                let k = rng.gen_range(0..=lines.len());
                let mut v: Vec<String> = lines.iter().map(|l| format!("{l}\n")).collect();
                v.insert(k.min(v.len()), "bogus = 1\n".into());
                v.concat()
            }
            6 => {
                // Flip one byte to another printable ASCII character (the text stays UTF-8).
                let ascii: Vec<usize> = t
                    .char_indices()
                    .filter(|(_, c)| c.is_ascii())
                    .map(|(i, _)| i)
                    .collect();
                if ascii.is_empty() {
                    continue;
                }
                let i = ascii[rng.gen_range(0..ascii.len())];
                let c = rng.gen_range(0x20u8..0x7f) as char;
                format!("{}{c}{}", &t[..i], &t[i + 1..])
            }
            _ => {
                let cut = rng.gen_range(0..=t.len());
                let cut = (0..=cut)
                    .rev()
                    .find(|&i| t.is_char_boundary(i))
                    .unwrap_or(0);
                t[..cut].to_string()
            }
        };
    }
    t
}

fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// A mutated vehicle: parse; where it parses, the reference at two states must answer
/// with finite numbers or an error value.
fn vehicle_case(rng: &mut StdRng, base: &str) -> Result<bool, String> {
    let text = mutate(rng, base);
    let v = match Vehicle::from_toml(&text, Path::new("mutated.toml"), "mutated") {
        Ok(v) => v,
        Err(e) => {
            if e.message.is_empty() || e.file.as_os_str().is_empty() {
                return Err(format!("an unclear error: {e:?} for\n{text}"));
            }
            return Ok(false);
        }
    };
    let r = Reference::new(&v);
    let n = v.n();
    for _ in 0..2 {
        let psi: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.2..3.2)).collect();
        let rates = [0; 3].map(|_| rng.gen_range(-5.0..5.0));
        if let Ok(s) = r.platform_state(&psi, &rates) {
            if !finite(s.inertia.as_slice()) || !finite(s.c_rates.as_slice()) {
                return Err(format!("non-finite platform result for\n{text}"));
            }
        }
        if let Ok(s) = r.state(&psi, &rates) {
            if !finite(s.inertia.as_slice()) || !finite(s.g.as_slice()) {
                return Err(format!("non-finite joint result for\n{text}"));
            }
        }
    }
    let _ = Model::layout(&r);
    Ok(true)
}

fn manoeuvre_case(rng: &mut StdRng, base: &str, paper: &Vehicle) -> Result<bool, String> {
    let text = mutate(rng, base);
    let m = match Manoeuvre::from_toml(&text, Path::new("mutated.toml"), "mutated") {
        Ok(m) => m,
        Err(_) => return Ok(false),
    };
    let t = rng.gen_range(0.0..m.duration);
    if !finite(&m.twist(t)) || !finite(&m.twist_dot(t)) {
        return Err(format!("non-finite twist for\n{text}"));
    }
    if let Ok(psi) = m.initial_steering(paper) {
        if !finite(&psi) {
            return Err(format!("non-finite steering for\n{text}"));
        }
    }
    Ok(true)
}

/// Runs a case, turning a panic into a failure with the case's number.
fn guarded(k: usize, f: impl FnOnce() -> Result<bool, String>) -> Result<bool, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| format!("case {k}: {e}")),
        Err(p) => Err(format!(
            "case {k} panicked: {}",
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
    }
}

#[test]
fn mutated_files_through_the_library() {
    let mut rng = StdRng::seed_from_u64(seed());
    let vehicles = [
        read("vehicles/paper.toml"),
        read("vehicles/tricycle.toml"),
        read("vehicles/carrier6.toml"),
    ];
    let manoeuvres = [
        read("manoeuvres/lane_change.toml"),
        read("manoeuvres/figure_eight.toml"),
        read("manoeuvres/crab.toml"),
    ];
    let paper = Vehicle::from_toml(&vehicles[0], Path::new("paper.toml"), "paper").unwrap();
    let start = std::time::Instant::now();
    let (mut accepted, mut failures) = (0usize, Vec::new());
    let mut emitted = 0usize;
    for k in 0..100_000 {
        let result = if k % 5 < 3 {
            let base = &vehicles[k % 3];
            let r = guarded(k, || vehicle_case(&mut rng, base));
            // Every 200th accepted case also sends a parsable mutation through the generator.
            if r == Ok(true) && accepted % 200 == 0 {
                let parsed = (0..50).find_map(|_| {
                    let text = mutate(&mut rng, base);
                    Vehicle::from_toml(&text, Path::new("m.toml"), "m")
                        .ok()
                        .map(|v| (v, text))
                });
                if let Some((v, text)) = parsed {
                    let e = guarded(k, || {
                        wmr_codegen::emit_vehicle(&v, &text)
                            .map(|_| true)
                            .map_err(|e| e.to_string())
                    });
                    if let Err(e) = e {
                        failures.push(e);
                    }
                    emitted += 1;
                }
            }
            r
        } else {
            guarded(k, || manoeuvre_case(&mut rng, &manoeuvres[k % 3], &paper))
        };
        match result {
            Ok(true) => accepted += 1,
            Ok(false) => {}
            Err(e) => failures.push(e),
        }
    }
    println!(
        "100000 mutated files: {accepted} accepted, {} refused with an error, {emitted} generated, {} failures, {:.1} s",
        100_000 - accepted - failures.len(),
        failures.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{}",
        failures[..failures.len().min(5)].join("\n---\n")
    );
    // The mutations are mostly fatal but not all: both verdicts are exercised.
    assert!(accepted > 1000, "{accepted}");
}

fn run(args: &[&str], input: &str) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_string();
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(input.as_bytes());
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Mutated JSON lines: numbers replaced, keys renamed, bytes flipped, lines cut.
fn mutate_line(rng: &mut StdRng, line: &str) -> String {
    let m = mutate(rng, line);
    m.replace('\n', " ")
}

#[test]
fn mutated_lines_and_files_through_the_program() {
    let mut rng = StdRng::seed_from_u64(seed() ^ 0x5eed);
    let eval_line = r#"{"psi": [0.1, -0.2, 0.3, 0.05], "rates": [1.0, 2.0, 0.5]}"#;
    let odo_line = r#"{"dt": 0.01, "psi": [0.1, -0.2, 0.3, 0.05], "rates": [1.0, 0.1, 1.0, 0.1, 1.0, 0.1, 1.0, 0.1]}"#;
    let mut lines = 0;
    for (args, base) in [
        (vec!["eval", "paper"], eval_line),
        (vec!["eval", "paper", "--backend", "reference"], eval_line),
        (
            vec!["eval", "paper", "--coordinates", "platform"],
            eval_line,
        ),
        (vec!["odometry", "paper"], odo_line),
    ] {
        let input: Vec<String> = (0..500).map(|_| mutate_line(&mut rng, base)).collect();
        let (code, out, err) = run(&args, &(input.join("\n") + "\n"));
        assert_eq!(code, Some(0), "{args:?}: {err}");
        let answers: Vec<&str> = out.lines().collect();
        assert_eq!(answers.len(), input.len(), "{args:?}: one answer per line");
        for (k, a) in answers.iter().enumerate() {
            let v: serde_json::Value = serde_json::from_str(a)
                .unwrap_or_else(|e| panic!("{args:?} line {}: {e}: {a}", k + 1));
            assert_eq!(v["line"].as_u64(), Some(k as u64 + 1), "{a}");
        }
        lines += input.len();
    }
    // Mutated vehicle files through `eval --backend reference` and `derive --stats`.
    let dir = std::env::temp_dir().join(format!("wmr-robust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = read("vehicles/tricycle.toml");
    let mut runs = 0;
    for k in 0..100 {
        let path = dir.join(format!("v{k}.toml"));
        std::fs::write(&path, mutate(&mut rng, &base)).unwrap();
        let p = path.to_str().unwrap();
        let args: Vec<&str> = if k % 2 == 0 {
            vec!["eval", p, "--backend", "reference"]
        } else {
            vec!["derive", p, "--stats"]
        };
        let (code, _out, err) = run(&args, r#"{"psi": [0.1, 0.2, 0.3], "rates": [1, 2, 3]}"#);
        // Exit 0, or 1 with a one-line `error:` naming the file: never 101 (a panic).
        match code {
            Some(0) => {}
            Some(1) => assert!(err.starts_with("error: ") && err.contains(p), "{err}"),
            other => panic!("{args:?} exited {other:?}: {err}"),
        }
        runs += 1;
    }
    println!("{lines} mutated lines and {runs} mutated files through the program: no panic");
}
