//! `wmr derive`: derives and emits a vehicle's model at run time.
//!
//! `--stats` prints the operation counts of every generated function and the
//! derivation and emission times (`--json`: one JSON object keyed by function
//! name, plus `derive_seconds` and `emit_seconds`); `--emit rust` prints the
//! generated module's source; `--emit c --out DIR` writes `<name>.h` and `<name>.c`
//! (C99, double and float) into DIR and prints their paths. A bad vehicle file is
//! reported with its file, field and line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};
use wmr_codegen::Module;
use wmr_derive::Vehicle;

/// What `--emit` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Emit {
    /// The generated Rust module.
    Rust,
    /// C99 `<name>.h` and `<name>.c` (needs `--out`).
    C,
}

/// Arguments of `wmr derive`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The path of a vehicle file, or a bundled vehicle's name (e.g. `paper`).
    pub vehicle: String,
    /// Print each generated function's operation counts and the derivation and emission times (the default).
    #[arg(long, conflicts_with = "emit")]
    pub stats: bool,
    /// With `--stats`: print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Print the generated code instead of the statistics.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// With `--emit c`: the folder to write `<name>.h` and `<name>.c` into (created if
    /// missing; other vehicles' files in it are left alone).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `wmr derive`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.json && args.emit.is_some() {
        anyhow::bail!("--json goes with --stats, not with --emit");
    }
    match (args.emit, &args.out) {
        (Some(Emit::C), Some(dir)) => return emit_c(&args.vehicle, dir),
        (Some(Emit::C), None) => anyhow::bail!("--emit c needs --out DIR"),
        (_, Some(_)) => anyhow::bail!("--out goes with --emit c"),
        _ => {}
    }
    let module = with_progress(&args.vehicle, || derive(&args.vehicle))?;
    // `--emit c` was written above; what is left prints to standard output.
    if args.emit == Some(Emit::Rust) {
        super::print::out(&module.source)
    } else if args.json {
        super::print::line(stats_json(&module))
    } else {
        super::print::out(&stats_table(&module))
    }
}

/// Runs `work`; on a terminal, a line on standard error says what is going on once it has
/// taken more than a second (large vehicles take seconds), and is cleared at the end.
fn with_progress<T>(what: &str, work: impl FnOnce() -> T) -> T {
    use std::io::IsTerminal;
    use std::sync::mpsc;
    if !std::io::stderr().is_terminal() {
        return work();
    }
    let (done, wait) = mpsc::channel::<()>();
    let label = what.to_string();
    let note = std::thread::spawn(move || {
        let start = std::time::Instant::now();
        let mut shown = false;
        while wait
            .recv_timeout(std::time::Duration::from_millis(250))
            .is_err()
        {
            if start.elapsed().as_secs_f64() > 1.0 {
                eprint!(
                    "\r\x1b[2Kderiving and emitting {label}: {:.0} s",
                    start.elapsed().as_secs_f64()
                );
                shown = true;
            }
        }
        if shown {
            eprint!("\r\x1b[2K");
        }
    });
    let result = work();
    let _ = done.send(());
    let _ = note.join();
    result
}

/// Derives and emits a vehicle: a bundled one by name, or a vehicle file (`wmr::backend::resolve`).
pub fn derive(spec: &str) -> anyhow::Result<Module> {
    let (vehicle, text) = vehicle(spec)?;
    Ok(wmr_codegen::Config::new().emit_from(&vehicle, &text, &vehicle_file(spec))?)
}

/// The vehicle file a spec names, for the generated files' `@generated` line: a bundled
/// vehicle's `vehicles/<name>.toml`, or the path.
fn vehicle_file(spec: &str) -> PathBuf {
    match wmr::backend::resolve(spec) {
        wmr::backend::Source::Bundled(name) => PathBuf::from(format!("vehicles/{name}.toml")),
        wmr::backend::Source::File(path) => path.to_path_buf(),
    }
}

/// A vehicle and its text, named as every command names one (`wmr::backend::resolve`).
fn vehicle(spec: &str) -> anyhow::Result<(Vehicle, String)> {
    Ok(wmr::backend::vehicle_with_text(spec)?)
}

/// `--emit c --out DIR`: writes the vehicle's `<name>.h` and `<name>.c` and prints their
/// paths. Both are written beside their targets and renamed into place once complete, so a
/// failure (e.g. a full disk) leaves the earlier pair byte for byte and no temporary behind.
fn emit_c(spec: &str, dir: &Path) -> anyhow::Result<()> {
    let (vehicle, _) = vehicle(spec)?;
    let file = vehicle_file(spec);
    let module = with_progress(spec, || {
        wmr_codegen::Config::new().emit_c_from(&vehicle, &file)
    })?;
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", dir.display()))?;
    let paths = wmr_codegen::write_c(&module, dir).map_err(|e| match e {
        wmr_codegen::Error::Io(file, error) => {
            anyhow::anyhow!("cannot write {}: {error}", file.display())
        }
        e => anyhow::Error::new(e),
    })?;
    let listing: String = paths.iter().map(|p| format!("{}\n", p.display())).collect();
    super::print::out(&listing)
}

/// The statistics as an aligned table: one row per generated function, then the timings.
pub fn stats_table(module: &Module) -> String {
    let width = module
        .functions
        .iter()
        .map(|f| f.name.len())
        .chain(["function".len()])
        .max()
        .unwrap_or(0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<width$}  {:>7}  {:>7}  {:>5}  {:>5}  {:>7}  {:>7}",
        "function", "add/sub", "mul", "div", "sqrt", "sin_cos", "total"
    );
    for f in &module.functions {
        let o = &f.ops;
        let _ = writeln!(
            s,
            "{:<width$}  {:>7}  {:>7}  {:>5}  {:>5}  {:>7}  {:>7}",
            f.name,
            o.add,
            o.mul,
            o.div,
            o.sqrt,
            o.sin_cos,
            o.total()
        );
    }
    let _ = writeln!(
        s,
        "\n{}: derivation {:.6} s, emission {:.6} s",
        module.name,
        module.derive_time.as_secs_f64(),
        module.emit_time.as_secs_f64()
    );
    s
}

/// The statistics as one JSON object: each function's op counts by name, then the timings.
pub fn stats_json(module: &Module) -> Value {
    let mut map = Map::new();
    for f in &module.functions {
        let o = &f.ops;
        map.insert(
            f.name.clone(),
            json!({
                "add": o.add,
                "mul": o.mul,
                "div": o.div,
                "sqrt": o.sqrt,
                "sin_cos": o.sin_cos,
                "total": o.total(),
            }),
        );
    }
    map.insert(
        "derive_seconds".into(),
        json!(module.derive_time.as_secs_f64()),
    );
    map.insert("emit_seconds".into(), json!(module.emit_time.as_secs_f64()));
    Value::Object(map)
}
