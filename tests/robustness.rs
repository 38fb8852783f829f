//! Randomised robustness: structured mutations of the bundled vehicle and manoeuvre files
//! and of eval and odometry lines, through the library (100,000 cases) and the program
//! (about 2,000 lines and 100 runs). Zero panics; every failure an error value; every
//! answer finite. Every command also runs on mutated input with its standard output read,
//! closed or `/dev/full`, and the file-writing ones into a nearly full file system holding
//! an earlier output: exit 0 or 1, never a panic, no temporary left, the earlier output
//! byte for byte when the run fails. The seed is fixed and printed;
//! `WMR_ROBUSTNESS_SEED=<n>` replays another.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::os::unix::process::ExitStatusExt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

mod common;
use common::{is_temporary, scratch, snapshot, wmr_command, Tmpfs};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr::manoeuvre::Manoeuvre;
use wmr::reference::Reference;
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
fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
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
fn vehicle_case(rng: &mut ChaCha8Rng, base: &str) -> Result<bool, String> {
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

fn manoeuvre_case(rng: &mut ChaCha8Rng, base: &str, paper: &Vehicle) -> Result<bool, String> {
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
    let mut rng = ChaCha8Rng::seed_from_u64(seed());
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
                        wmr_codegen::Config::new()
                            .emit(&v, &text)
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
    let mut child = wmr_command()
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
fn mutate_line(rng: &mut ChaCha8Rng, line: &str) -> String {
    let m = mutate(rng, line);
    m.replace('\n', " ")
}

#[test]
fn mutated_lines_and_files_through_the_program() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() ^ 0x5eed);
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
    let dir = scratch("robust");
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

/// Where a case's standard output goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sink {
    /// A pipe read to its end.
    Read,
    /// A pipe whose reading end is closed before the program starts: writes fail with EPIPE.
    Closed,
    /// `/dev/full`: writes fail with ENOSPC.
    Full,
    /// Read, with the output files on a nearly full file system holding an earlier output.
    Disk,
}

/// The commands of the program, as the cases run them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Eval,
    Odometry,
    /// `derive` printing its statistics or the Rust module.
    Derive,
    /// `derive --emit c --out c`.
    DeriveC,
    DrawPng,
    DrawSvg,
    /// `simulate` writing the CSV and JSON only.
    Simulate,
    /// `simulate` with plots, animation and report.
    SimulateViews,
    /// `plan` on a coarse grid, with its figure.
    Plan,
}

/// A hang fails the case that hung, by name.
const CASE_TIMEOUT: Duration = Duration::from_secs(120);

/// What a run of the program gave.
struct Outcome {
    status: std::process::ExitStatus,
    stdout: String,
    stderr: String,
}

/// The program with `args` in `cwd`, `input` on standard input and standard output `sink`;
/// killed, and an error naming `case`, after `CASE_TIMEOUT`.
fn run_in(
    cwd: &Path,
    args: &[String],
    input: &str,
    sink: Sink,
    case: &str,
) -> Result<Outcome, String> {
    let stdout: Stdio = match sink {
        Sink::Read | Sink::Disk => Stdio::piped(),
        Sink::Closed => {
            let (reader, writer) = std::io::pipe().unwrap();
            drop(reader);
            writer.into()
        }
        Sink::Full => std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
            .into(),
    };
    let mut child = wmr_command()
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::piped())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_string();
    // The program may end before reading it all.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(input.as_bytes());
    });
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = r.read_to_end(&mut bytes);
            String::from_utf8_lossy(&bytes).into_owned()
        })
    };
    let out = child
        .stdout
        .take()
        .map(|s| drain(Box::new(s) as Box<dyn Read + Send>));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    writer.join().unwrap();
    let stdout = out.map(|t| t.join().unwrap()).unwrap_or_default();
    let stderr = err.join().unwrap();
    match status {
        Some(status) => Ok(Outcome {
            status,
            stdout,
            stderr,
        }),
        None => Err(format!(
            "{case}: no end within {CASE_TIMEOUT:?}, killed; standard error so far: {stderr}"
        )),
    }
}

/// `snapshot` of a filled file system without its filler, which the runs do not touch.
fn disk_snapshot(disk: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    let mut all = snapshot(disk);
    all.remove(Path::new("filler"));
    all
}

/// The temporaries and staging folders of this program anywhere under `dir`.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    snapshot(dir)
        .into_keys()
        .filter(|p| is_temporary(&p.file_name().unwrap_or_default().to_string_lossy()))
        .collect()
}

/// The partial folder a failed simulation keeps and names in its error (docs/limits.md:
/// "the failed run says where its partial output is").
fn kept_partial(stderr: &str) -> Option<PathBuf> {
    let rest = stderr.split("partial output is in ").nth(1)?;
    let path = rest.split(" (the next run").next()?;
    Some(PathBuf::from(path))
}

/// A vehicle's units, from its unmutated text.
fn units(text: &str) -> usize {
    Vehicle::from_toml(text, Path::new("v.toml"), "v")
        .unwrap()
        .n()
}

/// Steering angles for `draw --psi`, some of them hostile.
const ANGLES: &[&str] = &[
    "0", "0.5", "-3", "1e308", "nan", "inf", "-0", "1e-320", "6.3",
];

/// How a case's inputs are mutated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mutation {
    /// Not at all: the earlier output of a full-disk case.
    None,
    /// Any way `mutate` goes.
    Any,
    /// Only into files the library parses (up to 200 tries).
    Parsable,
}

/// The first of up to 200 mutations of `base` that `accept` takes, else `base`.
fn mutated_until(rng: &mut ChaCha8Rng, base: &str, accept: impl Fn(&str) -> bool) -> String {
    (0..200)
        .map(|_| mutate(rng, base))
        .find(|t| accept(t))
        .unwrap_or_else(|| base.to_string())
}

/// The unmutated inputs a case starts from.
struct Bases {
    vehicles: [(&'static str, String); 3],
    manoeuvre: String,
}

/// Writes the case's input files into `dir` (mutated or not) and returns the arguments and
/// the standard input of one run. The outputs' names do not depend on the mutation, so that
/// an unmutated run leaves the earlier output a mutated one may replace.
fn prepare(
    rng: &mut ChaCha8Rng,
    bases: &Bases,
    kind: Kind,
    dir: &Path,
    mutated: Mutation,
) -> (Vec<String>, String) {
    // The planner refuses damped joints (carrier6, tricycle): a plan case's unmutated run
    // needs the paper vehicle to succeed.
    let pick = rng.gen_range(0..bases.vehicles.len());
    let (name, base) = &bases.vehicles[if kind == Kind::Plan { 0 } else { pick }];
    let vehicle = dir.join("veh.toml");
    let manoeuvre = dir.join("m.toml");
    // A mutated case mutates the vehicle, the manoeuvre (simulate) or the lines (streams).
    let (mutate_vehicle, mutate_other) = match (mutated, rng.gen_range(0..3)) {
        (Mutation::None, _) => (false, false),
        (_, 0) => (true, false),
        (_, 1) => (false, true),
        (_, _) => (true, true),
    };
    // Mutations the parser accepts reach the writing of the outputs more often.
    let parsable = mutated == Mutation::Parsable;
    let vehicle_text = if mutate_vehicle {
        mutated_until(rng, base, |t| {
            !parsable || Vehicle::from_toml(t, Path::new("veh.toml"), "veh").is_ok()
        })
    } else {
        base.clone()
    };
    std::fs::write(&vehicle, &vehicle_text).unwrap();
    let manoeuvre_text =
        if mutate_other && matches!(kind, Kind::Simulate | Kind::SimulateViews | Kind::Plan) {
            mutated_until(rng, &bases.manoeuvre, |t| {
                !parsable || Manoeuvre::from_toml(t, Path::new("m.toml"), "m").is_ok()
            })
        } else {
            bases.manoeuvre.clone()
        };
    std::fs::write(&manoeuvre, manoeuvre_text).unwrap();
    let v = vehicle.to_str().unwrap().to_string();
    // An unmutated vehicle goes by its bundled name and the generated backend as often.
    let by_name = !mutate_vehicle && rng.gen_bool(0.5);
    let spec = if by_name { name.to_string() } else { v.clone() };
    let s = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<String>>();
    let lines = |rng: &mut ChaCha8Rng, line: &str| -> String {
        (0..12)
            .map(|_| {
                if mutate_other || (mutate_vehicle && rng.gen_bool(0.3)) {
                    mutate_line(rng, line) + "\n"
                } else {
                    format!("{line}\n")
                }
            })
            .collect()
    };
    let n = units(base);
    let list = |k: usize, x: f64| vec![format!("{x}"); k].join(", ");
    match kind {
        Kind::Eval => {
            let mut args = s(&["eval", &spec]);
            if !by_name {
                args.extend(s(&["--backend", "reference"]));
            }
            args.extend(s(match rng.gen_range(0..3) {
                0 => &[][..],
                1 => &["--coordinates", "platform"][..],
                _ => &["--jacobians"][..],
            }));
            let line = format!(
                r#"{{"psi": [{}], "rates": [1.0, 0.5, -0.25], "tau": [0.1, 0.2, 0.3]}}"#,
                list(n, 0.1)
            );
            (args, lines(rng, &line))
        }
        Kind::Odometry => {
            let line = format!(
                r#"{{"dt": 0.01, "psi": [{}], "rates": [{}]}}"#,
                list(n, 0.1),
                list(2 * n, 0.5)
            );
            (s(&["odometry", &spec]), lines(rng, &line))
        }
        Kind::Derive => {
            let mut args = s(&["derive", &v]);
            args.extend(s(match rng.gen_range(0..3) {
                0 => &["--stats"][..],
                1 => &["--stats", "--json"][..],
                _ => &["--emit", "rust"][..],
            }));
            (args, String::new())
        }
        Kind::DeriveC => (
            s(&["derive", &v, "--emit", "c", "--out", "c"]),
            String::new(),
        ),
        Kind::DrawPng | Kind::DrawSvg => {
            let psi: Vec<&str> = (0..rng.gen_range(0..=n))
                .map(|_| {
                    if mutated != Mutation::None {
                        ANGLES[rng.gen_range(0..ANGLES.len())]
                    } else {
                        "0.25"
                    }
                })
                .collect();
            let out = if kind == Kind::DrawPng {
                "pic.png"
            } else {
                "pic.svg"
            };
            let mut args = s(&["draw", &spec, "--out", out]);
            if !psi.is_empty() {
                args.push(format!("--psi={}", psi.join(",")));
            }
            (args, String::new())
        }
        Kind::Simulate | Kind::SimulateViews => {
            let dt = ["0.1", "0.2", "0.25"][rng.gen_range(0..3)];
            let mut args = s(&["simulate", &spec, "--dt", dt, "--out", "run"]);
            args.extend([
                "--manoeuvre".to_string(),
                manoeuvre.to_str().unwrap().into(),
            ]);
            if !by_name {
                args.extend(s(&["--backend", "reference"]));
            }
            if kind == Kind::Simulate {
                args.extend(s(&["--no-plots", "--no-animation", "--no-report"]));
            }
            (args, String::new())
        }
        Kind::Plan => {
            let mut args = s(&["plan", &spec, "--samples", "40", "--out", "run"]);
            args.extend([
                "--manoeuvre".to_string(),
                manoeuvre.to_str().unwrap().into(),
            ]);
            if !by_name {
                args.extend(s(&["--backend", "reference"]));
            }
            (args, String::new())
        }
    }
}

/// The checks every run passes: exit 0 or 1 (1 for a failed standard output), one
/// `error: ` line first on failure, no panic, and no temporary or staging folder left in
/// `dir` but the partial output a failed simulation names.
fn check(case: &str, o: &Outcome, sink: Sink, dir: &Path) -> Result<(), String> {
    let err = &o.stderr;
    let code = match o.status.code() {
        Some(c @ (0 | 1)) => c,
        Some(c) => return Err(format!("{case}: exit {c}: {err}")),
        None => {
            return Err(format!(
                "{case}: killed by signal {:?}: {err}",
                o.status.signal()
            ))
        }
    };
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        return Err(format!("{case}: a panic: {err}"));
    }
    if code == 1 && !err.lines().next().is_some_and(|l| l.starts_with("error: ")) {
        return Err(format!(
            "{case}: exit 1 without an `error: ` line first: {err}"
        ));
    }
    // Every command writes to standard output when it succeeds: a failed one must fail it.
    if matches!(sink, Sink::Closed | Sink::Full) && code != 1 {
        return Err(format!(
            "{case}: exit {code} with standard output {sink:?}: {err}"
        ));
    }
    let kept = kept_partial(err);
    let left: Vec<PathBuf> = leftovers(dir)
        .into_iter()
        .filter(|p| kept.as_ref().is_none_or(|k| k.file_name() != p.file_name()))
        .collect();
    if !left.is_empty() {
        return Err(format!(
            "{case}: left behind {left:?}; standard error: {err}"
        ));
    }
    Ok(())
}

/// One case whose output goes into a nearly full tmpfs on `dir/disk` that holds an earlier,
/// unmutated output: the run ends 0 or 1 and, when it fails, leaves that output byte for
/// byte. `Ok(Err(why))` when no tmpfs can be mounted.
fn disk_case(
    rng: &mut ChaCha8Rng,
    bases: &Bases,
    kind: Kind,
    dir: &Path,
    case: &str,
) -> Result<Result<Outcome, String>, String> {
    let disk = dir.join("disk");
    std::fs::create_dir(&disk).unwrap();
    let size = if matches!(kind, Kind::SimulateViews | Kind::Plan) {
        "8m"
    } else {
        "2m"
    };
    let fs = match Tmpfs::mount(&disk, size) {
        Ok(fs) => fs,
        Err(why) => return Ok(Err(why)),
    };
    let (args, input) = prepare(rng, bases, kind, dir, Mutation::None);
    let earlier = run_in(&disk, &args, &input, Sink::Read, case)?;
    if earlier.status.code() != Some(0) {
        return Err(format!(
            "{case}: the earlier, unmutated run {args:?} failed: {}",
            earlier.stderr
        ));
    }
    let mutation = if rng.gen_bool(0.75) {
        Mutation::Parsable
    } else {
        Mutation::Any
    };
    let (args, input) = prepare(rng, bases, kind, dir, mutation);
    fs.fill();
    // A few pages left free: enough to start writing, not to finish.
    let free = 4096 * rng.gen_range(1..=6u64);
    let filler = std::fs::OpenOptions::new()
        .write(true)
        .open(fs.filler())
        .unwrap();
    let len = filler.metadata().unwrap().len();
    filler.set_len(len.saturating_sub(free)).unwrap();
    drop(filler);
    let before = disk_snapshot(&disk);
    let case = format!("{case} {args:?} with {} KiB free", free / 1024);
    let o = run_in(&disk, &args, &input, Sink::Disk, &case)?;
    check(&case, &o, Sink::Disk, &disk)?;
    if o.status.code() == Some(1) {
        let mut after = disk_snapshot(&disk);
        if let Some(k) = kept_partial(&o.stderr) {
            after.retain(|p, _| !p.starts_with(k.file_name().unwrap()));
        }
        if after != before {
            let changed: Vec<&PathBuf> = before
                .keys()
                .chain(after.keys())
                .filter(|p| before.get(*p) != after.get(*p))
                .collect();
            return Err(format!(
                "{case}: failed ({}) and changed the earlier output: {changed:?}",
                o.stderr.trim()
            ));
        }
    }
    drop(fs);
    Ok(Ok(o))
}

#[test]
fn every_command_on_mutated_input_with_closed_or_full_outputs() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() ^ 0xd15c);
    let bases = Bases {
        vehicles: [
            ("paper", read("vehicles/paper.toml")),
            ("tricycle", read("vehicles/tricycle.toml")),
            ("carrier6", read("vehicles/carrier6.toml")),
        ],
        // The lane change cut to 2 s: a few dozen samples at the coarse dt of the cases.
        manoeuvre: read("manoeuvres/lane_change.toml").replace("duration = 10.0", "duration = 2.0"),
    };
    assert!(bases.manoeuvre.contains("duration = 2.0"));
    use Sink::*;
    // (command, [read, closed, /dev/full, full disk] case counts)
    let plan = [
        (Kind::Eval, [4, 3, 3, 0]),
        (Kind::Odometry, [4, 3, 3, 0]),
        (Kind::Derive, [4, 2, 2, 0]),
        (Kind::DeriveC, [2, 2, 2, 4]),
        (Kind::DrawPng, [2, 1, 1, 3]),
        (Kind::DrawSvg, [2, 1, 1, 3]),
        (Kind::Simulate, [3, 2, 2, 4]),
        (Kind::SimulateViews, [1, 1, 0, 2]),
        (Kind::Plan, [2, 1, 1, 2]),
    ];
    let root = std::env::temp_dir().join(format!("wmr-robust-outputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let start = Instant::now();
    let (mut failures, mut skipped, mut tally) = (Vec::new(), Vec::new(), BTreeMap::new());
    let mut k = 0;
    for (kind, per_sink) in plan {
        for (sink, count) in [Read, Closed, Full, Disk].into_iter().zip(per_sink) {
            for _ in 0..count {
                k += 1;
                let dir = root.join(format!("case{k}"));
                std::fs::create_dir_all(&dir).unwrap();
                let case = format!("case {k} ({kind:?}, {sink:?})");
                let result = if sink == Disk {
                    match disk_case(&mut rng, &bases, kind, &dir, &case) {
                        Ok(Err(why)) => {
                            skipped.push(format!("{case}: {why}"));
                            continue;
                        }
                        Ok(Ok(o)) => Ok(o),
                        Err(e) => Err(e),
                    }
                } else {
                    let mutation = if rng.gen_bool(0.5) {
                        Mutation::Parsable
                    } else {
                        Mutation::Any
                    };
                    let (args, input) = prepare(&mut rng, &bases, kind, &dir, mutation);
                    let case = format!("{case} {args:?}");
                    run_in(&dir, &args, &input, sink, &case).and_then(|o| {
                        check(&case, &o, sink, &dir)?;
                        // A stream read to its end answers every line.
                        let stream = matches!(kind, Kind::Eval | Kind::Odometry);
                        if stream && sink == Read && o.status.code() == Some(0) {
                            let (asked, answered) =
                                (input.lines().count(), o.stdout.lines().count());
                            if asked != answered {
                                return Err(format!("{case}: {answered} answers to {asked} lines"));
                            }
                        }
                        Ok(o)
                    })
                };
                match result {
                    Ok(o) => {
                        // Exit 0, exit 1, and of those a full disk or standard output.
                        let t = tally.entry(format!("{kind:?} {sink:?}")).or_insert([0; 4]);
                        t[usize::from(o.status.code() == Some(1))] += 1;
                        t[2] += usize::from(o.stderr.contains("No space left on device"));
                        t[3] += usize::from(o.stderr.contains("cannot write standard output"));
                    }
                    Err(e) => failures.push(e),
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&root);
    println!(
        "{k} cases in {:.1} s; per command and output [exit 0, exit 1, ENOSPC, standard output failed]: {tally:?}",
        start.elapsed().as_secs_f64()
    );
    if !skipped.is_empty() {
        println!(
            "note: {} full-disk cases skipped (no tmpfs):\n  {}",
            skipped.len(),
            skipped.join("\n  ")
        );
    }
    assert!(
        failures.is_empty(),
        "{} of {k} cases failed:\n{}",
        failures.len(),
        failures.join("\n---\n")
    );
    // Both verdicts, failed standard outputs and (where mounted) full disks were reached.
    let sum = |sink: Sink, i: usize| -> usize {
        tally
            .iter()
            .filter(|(name, _)| name.ends_with(&format!(" {sink:?}")))
            .map(|(_, t)| t[i])
            .sum()
    };
    assert!(sum(Read, 0) > 0 && sum(Read, 1) > 0, "{tally:?}");
    assert!(sum(Closed, 3) > 0 && sum(Full, 3) > 0, "{tally:?}");
    if sum(Disk, 0) + sum(Disk, 1) > 0 {
        assert!(
            sum(Disk, 2) > 0,
            "no full-disk case hit the full disk: {tally:?}"
        );
    }
}
