//! The program never loses a user's files and never panics on its output streams: output
//! folders it did not write are refused before any work, every file is replaced atomically
//! (a full disk leaves the earlier one byte for byte), SIGTERM/SIGINT remove the run's
//! temporaries, staging of dead runs is removed and of live ones kept, and a closed or full
//! standard output ends every command with one line on standard error and exit 1.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{is_temporary, scratch, snapshot, wmr_command, Tmpfs};

/// Simulation without the slow outputs.
const FAST: [&str; 3] = ["--no-plots", "--no-animation", "--no-report"];

/// A sample interval that makes the paper's manoeuvre take seconds (~100,000 samples; over
/// 3 s of CPU on the development machine), against well under a second for a refusal.
const SLOW_DT: &str = "0.0002";

/// A refusal "before any work" must come back within this, far below the slow run's time.
const REFUSAL_BOUND: Duration = Duration::from_millis(2000);

/// The program with `args` in folder `cwd`, no standard input.
fn wmr_in(cwd: &Path, args: &[&str]) -> Output {
    wmr_command()
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// The names directly in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// The names in `dir` that look like a temporary or staging folder of this program.
fn leftovers(dir: &Path) -> Vec<String> {
    names(dir).into_iter().filter(|n| is_temporary(n)).collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A PID that belonged to a process now gone (a reaped child).
fn dead_pid() -> u32 {
    let mut child = Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

/// Asserts a refusal: exit 1, one line naming `what`, quickly, and no summary of a run.
fn assert_refused(o: &Output, took: Duration, what: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.starts_with("error: refusing to replace "), "{err}");
    assert!(err.contains(what), "{what} not in {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!err.contains("closed loop"), "the run went ahead: {err}");
    assert!(took < REFUSAL_BOUND, "refused only after {took:?}: {err}");
}

#[test]
fn a_folder_with_a_users_files_is_refused_before_any_work_and_left_byte_for_byte() {
    let dir = scratch("users");
    let out = dir.join("results");
    std::fs::create_dir_all(out.join("sub")).unwrap();
    std::fs::write(out.join("precious.txt"), b"irreplaceable\n").unwrap();
    std::fs::write(out.join("sub/notes.md"), b"# notes\n").unwrap();
    let before = snapshot(&dir);
    let start = Instant::now();
    let o = wmr_in(
        &dir,
        &["simulate", "paper", "--dt", SLOW_DT, "--out", "results"],
    );
    assert_refused(&o, start.elapsed(), "precious.txt");
    let err = stderr(&o);
    assert!(err.contains("results") && err.contains("--force"), "{err}");
    assert_eq!(snapshot(&dir), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_regular_file_is_refused_and_left_byte_for_byte() {
    let dir = scratch("file");
    std::fs::write(dir.join("results"), b"a file of mine").unwrap();
    let before = snapshot(&dir);
    let start = Instant::now();
    let o = wmr_in(
        &dir,
        &["simulate", "paper", "--dt", SLOW_DT, "--out", "results"],
    );
    assert_refused(&o, start.elapsed(), "is a file");
    assert_eq!(snapshot(&dir), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_current_folder_its_parents_the_root_and_links_are_refused_before_any_work() {
    let dir = scratch("names");
    let cwd = dir.join("here");
    std::fs::create_dir_all(cwd.join("kept")).unwrap();
    std::fs::write(cwd.join("kept/file"), b"mine").unwrap();
    std::os::unix::fs::symlink("kept", cwd.join("link")).unwrap();
    // An empty folder behind a link is refused as a link too (the link is not followed).
    std::fs::create_dir(cwd.join("empty")).unwrap();
    std::os::unix::fs::symlink("empty", cwd.join("link-to-empty")).unwrap();
    let before = snapshot(&dir);
    let cwd_full = cwd.to_str().unwrap();
    for (out, what) in [
        (".", "current folder"),
        ("./", "current folder"),
        ("..", "current folder"),
        ("/", "current folder"),
        ("x/..", "current folder"),
        ("kept/..", "current folder"),
        (cwd_full, "current folder"),
        ("link", "symbolic link"),
        ("link-to-empty", "symbolic link"),
    ] {
        let start = Instant::now();
        let o = wmr_in(
            &cwd,
            &[
                "simulate", "paper", "--dt", SLOW_DT, "--force", "--out", out,
            ],
        );
        assert_refused(&o, start.elapsed(), what);
        assert_eq!(snapshot(&dir), before, "--out {out}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_empty_folder_and_an_earlier_runs_folder_are_replaced_and_force_replaces_a_users() {
    let dir = scratch("replace");
    let out = dir.join("run");
    std::fs::create_dir(&out).unwrap();
    let run = |dt: &str, force: bool| {
        let mut args = vec!["simulate", "paper", "--dt", dt, "--out", "run"];
        args.extend(FAST);
        if force {
            args.push("--force");
        }
        wmr_in(&dir, &args)
    };
    let dt_of = || -> f64 {
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["dt_s"].as_f64().unwrap()
    };
    // Empty: accepted.
    let o = run("0.1", false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&out),
        [".wmr-output", "summary.json", "timeseries.csv"]
    );
    assert_eq!(dt_of(), 0.1);
    // An earlier run's (its marker lists what it holds): replaced.
    let o = run("0.05", false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(dt_of(), 0.05);
    // A file the user added to it: refused, and everything stays.
    std::fs::write(out.join("notes.txt"), b"my notes").unwrap();
    let before = snapshot(&dir);
    let o = run("0.1", false);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("notes.txt"), "{}", stderr(&o));
    assert_eq!(snapshot(&dir), before);
    // --force: replaced whole, nothing beside it.
    let o = run("0.1", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("notes.txt").exists());
    assert_eq!(dt_of(), 0.1);
    assert_eq!(names(&dir), ["run"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn staging_of_a_dead_run_is_removed_and_of_a_live_one_kept() {
    let dir = scratch("stale");
    let dead = format!(".run.partial-{}", dead_pid());
    let live = format!(".run.partial-{}", std::process::id());
    let other = format!(".other.partial-{}", dead_pid());
    for name in [&dead, &live, &other] {
        std::fs::create_dir(dir.join(name)).unwrap();
        std::fs::write(dir.join(name).join("timeseries.csv"), b"t\n").unwrap();
    }
    let mut args = vec!["simulate", "paper", "--out", "run"];
    args.extend(FAST);
    let o = wmr_in(&dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut expected = vec![live.clone(), other.clone(), "run".to_string()];
    expected.sort();
    assert_eq!(names(&dir), expected);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Starts a slow simulation into `dir/run`, waits until its staging folder exists and it
/// is well into the run, sends `signal` and returns the exit code and standard error.
fn signalled_run(dir: &Path, signal: &str) -> (Option<i32>, String) {
    let mut child = wmr_command()
        .args(["simulate", "paper", "--dt", SLOW_DT, "--out", "run"])
        .args(FAST)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.join(format!(".run.partial-{}", child.id()));
    let start = Instant::now();
    while !partial.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no staging folder"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the signal; make it slower"
    );
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    (out.status.code(), stderr(&out))
}

#[test]
fn sigterm_and_sigint_during_a_run_remove_its_staging_and_exit_143_and_130() {
    let dir = scratch("signal");
    let mut args = vec!["simulate", "paper", "--out", "run"];
    args.extend(FAST);
    let o = wmr_in(&dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let earlier = snapshot(&dir);
    for (signal, code) in [("-TERM", 143), ("-INT", 130)] {
        let (status, err) = signalled_run(&dir, signal);
        assert_eq!(status, Some(code), "{signal}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("stopped by SIG"), "{err}");
        assert!(leftovers(&dir).is_empty(), "{:?}", names(&dir));
        assert_eq!(snapshot(&dir), earlier, "the earlier run is untouched");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Where the program's standard output goes in the stream tests.
#[derive(Debug, Clone, Copy)]
enum Closed {
    /// A pipe whose reading end is closed: writes fail with EPIPE.
    Pipe,
    /// `/dev/full`: writes fail with ENOSPC.
    Full,
}

/// The program with `args`, `input` on standard input, standard output `closed`.
fn with_closed_stdout(cwd: &Path, args: &[&str], input: &str, closed: Closed) -> Output {
    let stdout: Stdio = match closed {
        Closed::Pipe => {
            let (reader, writer) = std::io::pipe().unwrap();
            drop(reader);
            writer.into()
        }
        Closed::Full => std::fs::OpenOptions::new()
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
    // The program may end before reading it all.
    let _ = stdin.write_all(input.as_bytes());
    drop(stdin);
    child.wait_with_output().unwrap()
}

#[test]
fn a_closed_or_full_standard_output_ends_every_command_with_one_line_and_exit_1() {
    let dir = scratch("streams");
    let eval_line = "{\"q\": [0, 0, 0, 0, 0, 0, 0, 0]}\n".repeat(4);
    let odometry_line =
        "{\"dt\": 0.01, \"psi\": [0, 0, 0, 0], \"rates\": [1, 1, 1, 1, 0, 0, 0, 0]}\n";
    let commands: Vec<(Vec<&str>, &str)> = vec![
        (vec!["derive", "paper", "--emit", "rust"], ""),
        (vec!["derive", "paper", "--stats"], ""),
        (vec!["derive", "paper", "--stats", "--json"], ""),
        (vec!["derive", "paper", "--emit", "c", "--out", "c"], ""),
        (vec!["draw", "paper", "--out", "paper.svg"], ""),
        (
            vec![
                "simulate",
                "paper",
                "--out",
                "run",
                "--no-plots",
                "--no-animation",
                "--no-report",
            ],
            "",
        ),
        (vec!["eval", "paper"], &eval_line),
        (vec!["odometry", "paper"], odometry_line),
        (vec!["--help"], ""),
        (vec!["--version"], ""),
    ];
    for closed in [Closed::Pipe, Closed::Full] {
        for (args, input) in &commands {
            let o = with_closed_stdout(&dir, args, input, closed);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{args:?} {closed:?}: {err}");
            assert!(!err.contains("panicked"), "{args:?} {closed:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{args:?} {closed:?}: {err}");
            let reason = match closed {
                Closed::Pipe => "Broken pipe",
                Closed::Full => "No space left on device",
            };
            assert!(
                err.starts_with("error: cannot write standard output: ") && err.contains(reason),
                "{args:?} {closed:?}: {err}"
            );
        }
    }
    // The files were written all the same (standard output failed only after them).
    assert!(dir.join("paper.svg").is_file() && dir.join("c/paper.h").is_file());
    assert!(dir.join("run/summary.json").is_file());
    assert!(leftovers(&dir).is_empty() && leftovers(&dir.join("run")).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A copy of the paper vehicle under its own name with another mass, so that its emitted
/// files differ from the bundled paper's but have the same names.
fn changed_paper(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/paper.toml"))
        .unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("mass ="))
        .unwrap();
    let changed = text.replacen(line, "mass = 123.0", 1);
    assert_ne!(changed, text);
    let path = dir.join("paper.toml");
    std::fs::write(&path, changed).unwrap();
    path
}

#[test]
fn a_full_disk_leaves_every_earlier_file_byte_for_byte_and_no_temporary() {
    // Whatever the machine allows, the library's path is exercised with a writer that
    // fails as a full disk does, part-way through the file.
    let dir = scratch("full");
    let file = dir.join("paper.h");
    std::fs::write(&file, b"the earlier header\n").unwrap();
    struct FullDisk(std::fs::File, usize);
    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.1 == 0 {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            let n = buf.len().min(self.1);
            self.1 -= n;
            self.0.write(&buf[..n])
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.0.flush()
        }
    }
    impl wmr_files::Sink for FullDisk {
        fn sync(&mut self) -> std::io::Result<()> {
            self.0.sync_all()
        }
    }
    let e = wmr_files::write_atomic_via(&file, &[b'x'; 100_000], |p| {
        Ok(FullDisk(std::fs::File::create(p)?, 65_536))
    })
    .unwrap_err();
    assert_eq!(e.error.raw_os_error(), Some(28));
    assert_eq!(std::fs::read(&file).unwrap(), b"the earlier header\n");
    assert_eq!(names(&dir), ["paper.h"]);
    std::fs::remove_dir_all(&dir).unwrap();

    // Through the program and the build-script API, on a real full file system.
    let dir = scratch("tmpfs");
    let disk = dir.join("disk");
    std::fs::create_dir(&disk).unwrap();
    let fs = match Tmpfs::mount(&disk, "4m") {
        Ok(fs) => fs,
        Err(why) => {
            println!("note: the full-disk run through the program is skipped ({why}); the library path above ran");
            std::fs::remove_dir_all(&dir).unwrap();
            return;
        }
    };
    let changed = changed_paper(&dir);
    let changed = changed.to_str().unwrap();
    let run_args = |out: &'static str| {
        let mut a = vec!["simulate", "paper", "--out", out];
        a.extend(FAST);
        a
    };
    for args in [
        vec!["derive", "paper", "--emit", "c", "--out", "c"],
        vec!["draw", "paper", "--out", "paper.png"],
        vec!["draw", "paper", "--out", "paper.svg"],
        run_args("run"),
    ] {
        let o = wmr_in(&disk, &args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    wmr_codegen::Config::new()
        .vehicle(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/vehicles/tricycle.toml"
        ))
        .out_dir(disk.join("c"))
        .rerun_if_changed(false)
        .c(true)
        .generate()
        .unwrap();
    fs.fill();
    let earlier = snapshot(&disk);
    for (args, file) in [
        (
            vec!["derive", changed, "--emit", "c", "--out", "c"],
            "paper.",
        ),
        (
            vec!["draw", "paper", "--psi", "0.5", "--out", "paper.png"],
            "paper.png",
        ),
        (
            vec!["draw", "paper", "--psi", "0.5", "--out", "paper.svg"],
            "paper.svg",
        ),
        (
            vec![
                "simulate",
                "paper",
                "--dt",
                "0.05",
                "--out",
                "run",
                "--no-plots",
                "--no-animation",
                "--no-report",
            ],
            "run",
        ),
    ] {
        let o = wmr_in(&disk, &args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("error: cannot write ") && err.contains(file),
            "{args:?}: {err}"
        );
        assert!(err.contains("No space left on device"), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert_eq!(snapshot(&disk), earlier, "{args:?}");
    }
    // The build-script API: a changed vehicle's files fail to be written, the earlier ones stay.
    let tricycle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/vehicles/tricycle.toml"
    ))
    .unwrap();
    let line = tricycle
        .lines()
        .find(|l| l.trim_start().starts_with("mass ="))
        .unwrap();
    std::fs::write(
        dir.join("tricycle.toml"),
        tricycle.replacen(line, "mass = 77.0", 1),
    )
    .unwrap();
    let e = wmr_codegen::Config::new()
        .vehicle(dir.join("tricycle.toml"))
        .out_dir(disk.join("c"))
        .rerun_if_changed(false)
        .c(true)
        .generate()
        .unwrap_err();
    assert!(e.to_string().contains("No space left on device"), "{e}");
    assert_eq!(snapshot(&disk), earlier);
    drop(fs);
    std::fs::remove_dir_all(&dir).unwrap();
}
