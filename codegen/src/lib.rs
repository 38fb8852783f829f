//! wmr-codegen: turns the expression graphs of `wmr-derive` into flat,
//! allocation-free Rust (f64, and with `Config::f32` an f32 variant) or C99
//! (`Config::emit_c`, `Config::c`), and offers the build-script API.
//!
//! A crate that generates its vehicles at build time needs `wmr-model` as a
//! dependency (the generated code names only `::wmr_model::...` paths) and
//! `wmr-codegen` as a build-dependency:
//!
//! ```no_run
//! // build.rs
//! wmr_codegen::Config::new()
//!     .vehicle("vehicles/robot.toml")
//!     .generate()
//!     .unwrap_or_else(|e| panic!("{e}"));
//! // lib.rs: include!(concat!(env!("OUT_DIR"), "/vehicles.rs"));
//! ```

// Every public item carries a doc comment; the lint flags any that does not.
#![warn(missing_docs)]

mod accelerations;
mod batch;
mod c;
mod closed_form;
mod derived;
mod emit;
mod flat;
mod function;
mod jacobian;
mod layout;
mod module;
mod ops;
mod order;
mod origin;
mod parallel;
mod plan;
mod rust_f32;
mod spec;
mod target;

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use wmr_derive::{Vehicle, VehicleError};

use derived::{Derived, Plans};
use flat::Bodies;

pub use c::CModule;
pub use function::FunctionStats;
pub use ops::Ops;

/// A vehicle's generated module: formatted source, op counts and timings.
#[derive(Debug, Clone)]
pub struct Module {
    /// The vehicle's name (the module's name).
    pub name: String,
    /// The formatted Rust source of the module's items.
    pub source: String,
    /// Op counts per generated function.
    pub functions: Vec<FunctionStats>,
    /// Time to derive the expressions.
    pub derive_time: Duration,
    /// Time to plan, emit, parse back and format the code.
    pub emit_time: Duration,
}

/// Why generation failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A vehicle file is invalid.
    Vehicle(VehicleError),
    /// A file could not be read or written.
    Io(PathBuf, std::io::Error),
    /// The generator produced something malformed: a bug of the generator.
    Emit {
        /// The vehicle being emitted.
        vehicle: String,
        /// The function being emitted; `None` when the module as a whole does not parse.
        function: Option<&'static str>,
        /// What is wrong.
        reason: String,
    },
    /// A vehicle's name cannot name a generated module (a `Vehicle` built in code; a
    /// vehicle file is checked when it is read).
    Name {
        /// The name.
        name: String,
        /// Why it cannot.
        reason: String,
    },
    /// Two vehicle files give one module name, so one's generated code would replace the other's.
    Collision {
        /// The module name.
        name: String,
        /// The file read first.
        first: PathBuf,
        /// The file read second.
        second: PathBuf,
    },
    /// No vehicle was configured.
    NoVehicles,
    /// Neither `Config::out_dir` was called nor is `OUT_DIR` set (outside a build script).
    NoOutDir,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Vehicle(e) => e.fmt(f),
            Error::Io(p, e) => write!(f, "{}: {e}", p.display()),
            Error::Emit {
                vehicle,
                function: Some(function),
                reason,
            } => write!(
                f,
                "generator bug while emitting `{vehicle}::{function}`: {reason}"
            ),
            Error::Emit {
                vehicle,
                function: None,
                reason,
            } => write!(f, "generator bug while emitting `{vehicle}`: {reason}"),
            Error::Name { name, reason } => {
                write!(f, "`{name}` cannot name a generated module: {reason}")
            }
            Error::Collision {
                name,
                first,
                second,
            } if first == second => write!(
                f,
                "{}: the vehicle file is listed twice (module `{name}`); list it once",
                first.display()
            ),
            Error::Collision {
                name,
                first,
                second,
            } => write!(
                f,
                "{} and {} both give the module name `{name}` (from the file's stem or its \
                 `name` field), so one's generated code would replace the other's: rename one \
                 file or add `name = \"...\"` to it",
                first.display(),
                second.display()
            ),
            Error::NoVehicles => write!(f, "no vehicle files to generate"),
            Error::NoOutDir => write!(f, "OUT_DIR is not set; call Config::out_dir()"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Vehicle(e) => Some(e),
            Error::Io(_, e) => Some(e),
            _ => None,
        }
    }
}

impl From<VehicleError> for Error {
    fn from(e: VehicleError) -> Self {
        Error::Vehicle(e)
    }
}

/// What a generated Rust module contains beyond the f64 functions.
#[derive(Debug, Clone, Default)]
struct Options {
    /// The feature the `Model` implementation needs, if any.
    std_feature: Option<String>,
    /// Whether to add the nested module `f32`.
    f32: bool,
}

/// An error unless the vehicle's name can name a module and its files.
fn check_name(vehicle: &Vehicle) -> Result<(), Error> {
    match wmr_derive::vehicle::name_problem(&vehicle.name) {
        Some(reason) => Err(Error::Name {
            name: vehicle.name.clone(),
            reason,
        }),
        None => Ok(()),
    }
}

/// Derives and emits one vehicle, the `@generated` line naming `origin`.
fn emit(vehicle: &Vehicle, toml: &str, options: &Options, origin: &str) -> Result<Module, Error> {
    check_name(vehicle)?;
    let t0 = Instant::now();
    let derived = Derived::new(vehicle);
    let derive_time = t0.elapsed();
    let t1 = Instant::now();
    let plans = Plans::new(&derived);
    let module = rust_module(vehicle, toml, options, origin, &derived, &plans, true)?;
    Ok(Module {
        derive_time,
        emit_time: t1.elapsed(),
        ..module
    })
}

/// The Rust module of a derived vehicle; its timings are zero. On the fast path (`fast`), its
/// parts are emitted and formatted on two threads and their `let`s and closing expressions
/// laid out apart (flat.rs); otherwise the whole module goes through prettyplease at once.
fn rust_module(
    vehicle: &Vehicle,
    toml: &str,
    options: &Options,
    origin: &str,
    derived: &Derived,
    plans: &Plans,
    fast: bool,
) -> Result<Module, Error> {
    let input = module::Input {
        v: vehicle,
        derived,
        plans,
        source: toml,
        std_feature: options.std_feature.as_deref(),
    };
    let parts = module::parts(options.f32);
    let mut source = origin::line(origin);
    let mut functions = vec![];
    if fast {
        let texts = parallel::map(&parts, |&part| -> Result<_, Error> {
            let mut bodies = Bodies::new(true);
            let (tokens, stats) =
                module::part(part, input, &mut bodies).map_err(|e| emit_error(vehicle, e))?;
            Ok((format(vehicle, tokens, &bodies)?, stats))
        });
        for text in texts {
            let (text, stats) = text?;
            source += &text;
            functions.extend(stats);
        }
    } else {
        let mut bodies = Bodies::new(false);
        let mut tokens = proc_macro2::TokenStream::new();
        for part in parts {
            let (t, stats) =
                module::part(part, input, &mut bodies).map_err(|e| emit_error(vehicle, e))?;
            tokens.extend(t);
            functions.extend(stats);
        }
        source += &format(vehicle, tokens, &bodies)?;
    }
    Ok(Module {
        name: vehicle.name.clone(),
        source,
        functions,
        derive_time: Duration::ZERO,
        emit_time: Duration::ZERO,
    })
}

/// Items formatted by prettyplease, the runs and tails of `bodies` spliced in.
fn format(
    vehicle: &Vehicle,
    tokens: proc_macro2::TokenStream,
    bodies: &Bodies,
) -> Result<String, Error> {
    let file: syn::File = syn::parse2(tokens).map_err(|e| Error::Emit {
        vehicle: vehicle.name.clone(),
        function: None,
        reason: e.to_string(),
    })?;
    bodies
        .splice(&prettyplease::unparse(&file))
        .map_err(|fault| Error::Emit {
            vehicle: vehicle.name.clone(),
            function: None,
            reason: fault.to_string(),
        })
}

/// A function that could not be emitted, as this crate's error.
fn emit_error(vehicle: &Vehicle, e: function::FunctionError) -> Error {
    Error::Emit {
        vehicle: vehicle.name.clone(),
        function: Some(e.function),
        reason: e.reason,
    }
}

/// Reads, derives and emits one vehicle file with the default options: the shorthand of
/// `Config::new().emit_file(path)`.
pub fn emit_file(path: impl AsRef<Path>) -> Result<Module, Error> {
    Config::new().emit_file(path)
}

/// Reads (at most `wmr_derive::vehicle::MAX_FILE_BYTES`) and parses a vehicle file (its
/// name is the file stem); returns it with its text.
pub fn read_vehicle(path: &Path) -> Result<(Vehicle, String), Error> {
    Ok(Vehicle::read(path)?)
}

/// Derives and emits one vehicle as C99, the `@generated` lines naming `origin`.
fn c_module(vehicle: &Vehicle, origin: &str) -> Result<CModule, Error> {
    check_name(vehicle)?;
    let derived = Derived::new(vehicle);
    c::module(vehicle, &derived, &Plans::new(&derived), origin).map_err(|e| emit_error(vehicle, e))
}

/// Writes a C module's `<name>.h` and `<name>.c` into a folder (unchanged files are left
/// untouched; each file is replaced atomically, so a failure leaves the earlier one as it
/// was and no temporary behind); returns the two paths.
pub fn write_c(module: &CModule, dir: &Path) -> Result<[PathBuf; 2], Error> {
    let h = dir.join(format!("{}.h", module.name));
    let c = dir.join(format!("{}.c", module.name));
    // Both are written before either is put in place, so a failure leaves the pair as it was.
    let mut prepared = Vec::new();
    for (path, text) in [(&h, &module.header), (&c, &module.source)] {
        if !std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
            prepared.push(wmr_files::prepare(path, text.as_bytes()).map_err(io_error)?);
        }
    }
    for p in prepared {
        p.place().map_err(io_error)?;
    }
    Ok([h, c])
}

/// The build-script API: which vehicles to generate and where.
///
/// The builder only records; `generate()` reads folders, prints
/// `cargo:rerun-if-changed` lines and writes the files.
///
/// ```
/// let out = std::env::temp_dir().join(format!("wmr-codegen-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&out).unwrap();
/// let vehicles = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles");
/// let modules = wmr_codegen::Config::new()
///     .vehicle(format!("{vehicles}/tricycle.toml"))
///     .out_dir(&out)
///     .rerun_if_changed(false)
///     .generate()
///     .unwrap();
/// assert_eq!(modules[0].name, "tricycle");
/// assert!(out.join("tricycle.rs").exists() && out.join("vehicles.rs").exists());
/// std::fs::remove_dir_all(&out).unwrap();
/// ```
#[derive(Debug, Clone)]
pub struct Config {
    sources: Vec<Source>,
    out_dir: Option<PathBuf>,
    rerun: bool,
    options: Options,
    c: bool,
}

/// Where vehicle files come from, in the order they were added.
#[derive(Debug, Clone)]
enum Source {
    /// One vehicle file.
    File(PathBuf),
    /// Every `*.toml` file of a folder.
    Folder(PathBuf),
}

impl Default for Config {
    /// The same as [`Config::new`].
    fn default() -> Self {
        Config::new()
    }
}

impl Config {
    /// Derives and emits one parsed vehicle with this configuration's options (the std
    /// feature, the f32 module); `toml` is the file's text, kept in the module; the
    /// `@generated` line names the vehicle.
    pub fn emit(&self, vehicle: &Vehicle, toml: &str) -> Result<Module, Error> {
        emit(
            vehicle,
            toml,
            &self.options,
            &origin::of_vehicle(&vehicle.name),
        )
    }

    /// As [`Config::emit`], the `@generated` line naming the vehicle file `file` (its
    /// folder's name and its own) that `toml` was read from.
    pub fn emit_from(&self, vehicle: &Vehicle, toml: &str, file: &Path) -> Result<Module, Error> {
        emit(vehicle, toml, &self.options, &origin::of_file(file))
    }

    /// Reads, derives and emits one vehicle file with this configuration's options.
    pub fn emit_file(&self, path: impl AsRef<Path>) -> Result<Module, Error> {
        let path = path.as_ref();
        let (vehicle, text) = read_vehicle(path)?;
        self.emit_from(&vehicle, &text, path)
    }

    /// Derives one parsed vehicle and emits it as C99 (`<name>.h`, `<name>.c`), double
    /// and float; the `@generated` lines name the vehicle.
    pub fn emit_c(&self, vehicle: &Vehicle) -> Result<CModule, Error> {
        c_module(vehicle, &origin::of_vehicle(&vehicle.name))
    }

    /// As [`Config::emit_c`], the `@generated` lines naming the vehicle file `file`.
    pub fn emit_c_from(&self, vehicle: &Vehicle, file: &Path) -> Result<CModule, Error> {
        c_module(vehicle, &origin::of_file(file))
    }

    /// Reads, derives and emits one vehicle file as C99.
    pub fn emit_c_file(&self, path: impl AsRef<Path>) -> Result<CModule, Error> {
        let path = path.as_ref();
        self.emit_c_from(&read_vehicle(path)?.0, path)
    }

    /// A configuration with no vehicles; prints `cargo:rerun-if-changed` lines by default.
    pub fn new() -> Self {
        Config {
            sources: vec![],
            out_dir: None,
            rerun: true,
            options: Options::default(),
            c: false,
        }
    }

    /// Adds a vehicle file.
    pub fn vehicle(mut self, path: impl Into<PathBuf>) -> Self {
        self.sources.push(Source::File(path.into()));
        self
    }

    /// Adds every `*.toml` file of a folder (sorted by name), listed by `generate()`; the folder is watched too.
    pub fn vehicles_in(mut self, dir: impl Into<PathBuf>) -> Self {
        self.sources.push(Source::Folder(dir.into()));
        self
    }

    /// Where to write; defaults to `OUT_DIR`.
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` for every vehicle file and folder.
    pub fn rerun_if_changed(mut self, yes: bool) -> Self {
        self.rerun = yes;
        self
    }

    /// Puts each module's `wmr_model::Model` implementation (`ClosedForm`) and the index's
    /// `model(name)` behind `#[cfg(feature = "<name>")]` of the including crate, so that the
    /// crate builds `#![no_std]` without that feature; the free functions need only `core`.
    pub fn std_feature(mut self, name: impl Into<String>) -> Self {
        self.options.std_feature = Some(name.into());
        self
    }

    /// Adds to each module the nested module `f32`: every function again in f32, with its
    /// own `platform` module (docs/model.md §14).
    pub fn f32(mut self, yes: bool) -> Self {
        self.options.f32 = yes;
        self
    }

    /// Also writes each vehicle as C99, `<name>.h` and `<name>.c`, beside the Rust modules.
    pub fn c(mut self, yes: bool) -> Self {
        self.c = yes;
        self
    }

    /// Generates `<name>.rs` per vehicle and `vehicles.rs`, which declares one module per
    /// vehicle and the index functions `NAMES`, `source(name)`, `model(name)`. Every file is
    /// read first: a bad one, or two of one module name ([`Error::Collision`]), fails before
    /// anything is written.
    pub fn generate(self) -> Result<Vec<Module>, Error> {
        let out = self
            .out_dir
            .clone()
            .or_else(|| std::env::var_os("OUT_DIR").map(PathBuf::from))
            .ok_or(Error::NoOutDir)?;
        let files = self.files()?;
        if files.is_empty() {
            return Err(Error::NoVehicles);
        }
        // Every file is read and every name checked before anything is derived or written.
        let mut vehicles: Vec<(&PathBuf, Vehicle, String)> = vec![];
        for path in &files {
            self.watch(path);
            let (vehicle, text) = read_vehicle(path)?;
            if let Some((first, _, _)) = vehicles.iter().find(|(_, v, _)| v.name == vehicle.name) {
                let same = std::fs::canonicalize(first).ok() == std::fs::canonicalize(path).ok();
                return Err(Error::Collision {
                    name: vehicle.name,
                    first: first.to_path_buf(),
                    second: if same {
                        first.to_path_buf()
                    } else {
                        path.clone()
                    },
                });
            }
            vehicles.push((path, vehicle, text));
        }
        let mut modules = vec![];
        let mut c_modules = vec![];
        for (path, vehicle, text) in &vehicles {
            let from = origin::of_file(path);
            if !self.c {
                modules.push(emit(vehicle, text, &self.options, &from)?);
                continue;
            }
            // One derivation and one plan per function, for the Rust and the C alike.
            check_name(vehicle)?;
            let t0 = Instant::now();
            let derived = Derived::new(vehicle);
            let derive_time = t0.elapsed();
            let t1 = Instant::now();
            let plans = Plans::new(&derived);
            let module = rust_module(vehicle, text, &self.options, &from, &derived, &plans, true)?;
            modules.push(Module {
                derive_time,
                emit_time: t1.elapsed(),
                ..module
            });
            let c = c::module(vehicle, &derived, &plans, &from);
            c_modules.push(c.map_err(|e| emit_error(vehicle, e))?);
        }
        for m in &c_modules {
            write_c(m, &out)?;
        }
        for m in &modules {
            let p = out.join(format!("{}.rs", m.name));
            write_if_changed(&p, &m.source)?;
        }
        let from: Vec<String> = vehicles
            .iter()
            .map(|(p, _, _)| origin::of_file(p))
            .collect();
        write_if_changed(
            &out.join("vehicles.rs"),
            &index(&modules, &from, self.options.std_feature.as_deref()),
        )?;
        Ok(modules)
    }

    /// The vehicle files in the order they were added, each folder's sorted by name.
    fn files(&self) -> Result<Vec<PathBuf>, Error> {
        let mut files = vec![];
        for source in &self.sources {
            match source {
                Source::File(path) => files.push(path.clone()),
                Source::Folder(dir) => {
                    self.watch(dir);
                    files.extend(toml_files(dir)?);
                }
            }
        }
        Ok(files)
    }

    /// Prints `cargo:rerun-if-changed` for a path when enabled.
    fn watch(&self, path: &Path) {
        if self.rerun {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
}

/// The `*.toml` files of a folder, sorted by name.
fn toml_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::Io(dir.to_path_buf(), e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    found.sort();
    Ok(found)
}

/// A file error of `wmr-files` as this crate's.
fn io_error(e: wmr_files::FileError) -> Error {
    Error::Io(e.file, e.error)
}

/// Writes `text` to `path` unless it already holds it; the write is atomic (a temporary
/// beside it, renamed into place), so a failure leaves the earlier file as it was.
fn write_if_changed(path: &Path, text: &str) -> Result<(), Error> {
    wmr_files::write_if_changed(path, text.as_bytes())
        .map(|_| ())
        .map_err(io_error)
}

/// The index file: one `pub mod` per vehicle and lookups by name; `from` names the vehicle
/// files.
fn index(modules: &[Module], from: &[String], std_feature: Option<&str>) -> String {
    let mut s = origin::line(&from.join(", ")) + "\n";
    for m in modules {
        s += &format!(
            "#[doc = \"The `{0}` vehicle, generated from its vehicle file.\"]\npub mod {0} {{\n    include!(concat!(env!(\"OUT_DIR\"), \"/{0}.rs\"));\n}}\n\n",
            m.name
        );
    }
    let names: Vec<String> = modules.iter().map(|m| format!("\"{}\"", m.name)).collect();
    s += &format!(
        "/// Names of the generated vehicles.\npub const NAMES: &[&str] = &[{}];\n\n",
        names.join(", ")
    );
    s += "/// The vehicle file a generated model came from.\npub fn source(name: &str) -> Option<&'static str> {\n    match name {\n";
    for m in modules {
        s += &format!("        \"{0}\" => Some({0}::SOURCE),\n", m.name);
    }
    s += "        _ => None,\n    }\n}\n\n/// A generated model by name.\n";
    if let Some(f) = std_feature {
        // As a Rust string literal, whatever the name holds.
        s += &format!("#[cfg(feature = {f:?})]\n");
    }
    s += "pub fn model(name: &str) -> Option<Box<dyn ::wmr_model::Model>> {\n    match name {\n";
    for m in modules {
        s += &format!(
            "        \"{0}\" => Some(Box::new({0}::ClosedForm::new())),\n",
            m.name
        );
    }
    s += "        _ => None,\n    }\n}\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For every bundled vehicle, with and without the f32 module and the std feature, the
    /// fast path (the parts apart, their lets and closing expressions laid out by layout.rs)
    /// gives the module that prettyplease gives for the whole file, byte for byte.
    #[test]
    fn the_fast_path_is_prettyplease_byte_for_byte() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../vehicles");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|x| x != "toml") {
                continue;
            }
            let (vehicle, text) = read_vehicle(&path).unwrap();
            for (std_feature, f32) in [(None, false), (Some("std"), true)] {
                let options = Options {
                    std_feature: std_feature.map(str::to_string),
                    f32,
                };
                let derived = Derived::new(&vehicle);
                let plans = Plans::new(&derived);
                let [fast, tokens] = [true, false].map(|fast| {
                    rust_module(&vehicle, &text, &options, "test", &derived, &plans, fast)
                        .unwrap()
                        .source
                });
                let differ = fast.lines().zip(tokens.lines()).position(|(a, b)| a != b);
                assert!(
                    fast == tokens,
                    "{} ({options:?}): the fast path differs at line {differ:?}",
                    path.display()
                );
            }
            checked += 1;
        }
        assert!(checked >= 3, "only {checked} vehicles");
    }
}
