//! Helpers shared by the integration tests: vehicle and manoeuvre files, the `wmr`
//! program, scratch folders, seeded random states, matrix differences, a small file system
//! to fill.
//!
//! Each test binary uses a subset of them, hence `dead_code` is allowed.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use nalgebra::{DMatrix, Matrix3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr::manoeuvre::Manoeuvre;
use wmr::reference::Reference;
use wmr_derive::Vehicle;

/// Random states per vehicle in the property tests.
pub const STATES: usize = 10_000;

/// States whose cond_2(J_b) exceeds this are skipped (and counted): near a singularity
/// every matrix grows like the condition number and so does its rounding error.
pub const COND_SKIP: f64 = 1e6;

/// The project's folder, where `vehicles/` and `manoeuvres/` are.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The vehicle files bundled with the project, `vehicles/*.toml`, sorted by name.
pub fn vehicle_files() -> Vec<PathBuf> {
    let dir = root().join("vehicles");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no vehicle files in {}", dir.display());
    files
}

/// Every vehicle in `vehicles/`, parsed.
pub fn vehicles() -> Vec<Vehicle> {
    vehicle_files()
        .iter()
        .map(|p| Vehicle::from_file(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// The vehicle of `vehicles/{name}.toml`, parsed.
pub fn vehicle(name: &str) -> Vehicle {
    Vehicle::from_file(root().join(format!("vehicles/{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's reference vehicle (docs/model.md §7), from `vehicles/paper.toml`.
pub fn paper() -> Vehicle {
    vehicle("paper")
}

/// The text of `vehicles/paper.toml`.
pub fn paper_text() -> String {
    std::fs::read_to_string(root().join("vehicles/paper.toml"))
        .unwrap_or_else(|e| panic!("paper.toml: {e}"))
}

/// The manoeuvre of `manoeuvres/{name}.toml`, parsed.
pub fn manoeuvre(name: &str) -> Manoeuvre {
    Manoeuvre::from_file(root().join(format!("manoeuvres/{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The numeric reference model of the vehicle of `vehicles/{name}.toml`.
pub fn reference(name: &str) -> Reference {
    Reference::new(&vehicle(name))
}

/// The `wmr` program built with these tests, as a command to add arguments to.
pub fn wmr_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wmr"))
}

/// Runs `wmr args` in the project's folder, with no standard input.
pub fn wmr(args: &[&str]) -> Output {
    wmr_command()
        .args(args)
        .current_dir(root())
        .output()
        .expect("the wmr program runs")
}

/// Runs `wmr args` with `input` on its standard input: whether it succeeded, the lines of
/// its standard output and its standard error.
pub fn wmr_piped(args: &[&str], input: &str) -> (bool, Vec<String>, String) {
    let mut child = wmr_command()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run wmr");
    // A program that refuses its arguments may exit before it reads: a closed pipe then.
    match child.stdin.take().unwrap().write_all(input.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        other => other.expect("write stdin"),
    }
    let out = child.wait_with_output().expect("wait for wmr");
    let stdout = String::from_utf8(out.stdout).expect("stdout is UTF-8");
    (
        out.status.success(),
        stdout.lines().map(str::to_string).collect(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A new empty folder `wmr-{name}-{pid}` in the system's temporary folder; names need only
/// differ within one test binary.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wmr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to the file `name` in this test binary's temporary folder and returns its path.
pub fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wmr-test-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Every path under `dir` (relative to it) with its bytes: `None` for a folder, the target
/// for a symbolic link.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    let mut all = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            if m.is_dir() {
                todo.push(p);
                all.insert(rel, None);
            } else if m.file_type().is_symlink() {
                let to = std::fs::read_link(&p).unwrap();
                all.insert(rel, Some(to.to_string_lossy().as_bytes().to_vec()));
            } else {
                all.insert(rel, Some(std::fs::read(&p).unwrap()));
            }
        }
    }
    all
}

/// Whether a file name is one of the program's temporaries (a partial file, an old file
/// being replaced, a staging folder).
pub fn is_temporary(name: &str) -> bool {
    name.contains(".partial-") || name.contains(".old-") || name.contains(".tmp-")
}

/// A seeded ChaCha8 generator, different per vehicle and per test.
pub fn rng(vehicle: &str, test: u64) -> ChaCha8Rng {
    let seed = vehicle
        .bytes()
        .fold(test.wrapping_mul(0x9e37_79b9_7f4a_7c15), |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random state: psi uniform in [-pi, pi] per unit, theta_dot_a uniform in [-5, 5].
pub fn random_state(rng: &mut ChaCha8Rng, units: usize) -> (Vec<f64>, [f64; 3]) {
    use std::f64::consts::PI;
    let psi = (0..units).map(|_| rng.gen_range(-PI..=PI)).collect();
    let rates = [
        rng.gen_range(-5.0..=5.0),
        rng.gen_range(-5.0..=5.0),
        rng.gen_range(-5.0..=5.0),
    ];
    (psi, rates)
}

/// Largest magnitude of a slice of numbers.
pub fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// max |a - b| relative to the largest-magnitude entry of b (or of a, whichever is larger); 0 for two zero matrices.
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "shapes differ");
    let scale = max_abs(a).max(max_abs(b));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

/// `rel_diff` of two dynamic matrices, which must have the same shape.
pub fn rel_diff_m(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape(), "shapes differ");
    rel_diff(a.as_slice(), b.as_slice())
}

/// The worst value seen and where, for the report of a test.
#[derive(Debug, Clone, Default)]
pub struct Worst {
    /// The largest value.
    pub value: f64,
    /// A description of the state it was seen at.
    pub at: String,
}

impl Worst {
    /// Records a value, keeping the largest; a NaN is kept as the worst possible.
    pub fn see(&mut self, value: f64, at: impl FnOnce() -> String) {
        if self.value.is_nan() {
            return;
        }
        if value.is_nan() || value > self.value || self.at.is_empty() {
            self.value = value;
            self.at = at();
        }
    }
}

/// The worst value seen per decade of cond_2(J_b), from [1, 10) up to [1e5, 1e6].
#[derive(Debug, Clone, Default)]
pub struct ByDecade {
    worst: [f64; 6],
    count: [usize; 6],
}

impl ByDecade {
    /// Records a value seen at a state of condition number `cond`.
    pub fn see(&mut self, cond: f64, value: f64) {
        let d = (cond.max(1.0).log10().floor() as usize).min(5);
        self.count[d] += 1;
        if !self.worst[d].is_nan() && (value.is_nan() || value > self.worst[d]) {
            self.worst[d] = value;
        }
    }
}

impl std::fmt::Display for ByDecade {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = (0..6)
            .filter(|&d| self.count[d] > 0)
            .map(|d| {
                format!(
                    "cond 1e{d}..1e{}: {:.1e} ({})",
                    d + 1,
                    self.worst[d],
                    self.count[d]
                )
            })
            .collect();
        write!(f, "{}", parts.join(", "))
    }
}

/// A 64-bit linear congruential generator with Knuth's MMIX constants (multiplier
/// 6364136223846793005, increment 1442695040888963407, modulus 2^64), its top 53 bits mapped
/// onto [-1, 1). Its stream for a seed is fixed by these constants.
pub struct Lcg(pub u64);

impl Lcg {
    /// The next number.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// cond_2 of a 3x3 matrix, from its singular values.
pub fn cond3(m: &Matrix3<f64>) -> f64 {
    let s = m.singular_values();
    s.max() / s.min()
}

/// A tmpfs mounted on a folder, unmounted on drop.
pub struct Tmpfs(pub PathBuf);

impl Tmpfs {
    /// A `size` tmpfs on `dir`, or why there is none (not root, or no mount allowed).
    pub fn mount(dir: &Path, size: &str) -> Result<Tmpfs, String> {
        let uid = Command::new("id")
            .arg("-u")
            .output()
            .map_err(|e| e.to_string())?;
        if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
            return Err("not running as root".into());
        }
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .output()
            .map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(format!(
                "mount failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Ok(Tmpfs(dir.to_path_buf()))
    }

    /// The file that `fill` writes.
    pub fn filler(&self) -> PathBuf {
        self.0.join("filler")
    }

    /// Fills the file system to the last byte.
    pub fn fill(&self) {
        let mut f = std::fs::File::create(self.filler()).unwrap();
        let block = vec![0u8; 4096];
        while f.write_all(&block).is_ok() {}
        let mut byte = [0u8; 1];
        while f.write_all(&byte).is_ok() {
            byte[0] = byte[0].wrapping_add(1);
        }
        let _ = f.sync_all();
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// The paper vehicle standing still for `duration` s with its wheels turned, on a 10 deg slope
/// descending towards +y (docs/model.md §19).
pub fn at_rest_on_a_slope(duration: f64) -> wmr::manoeuvre::Manoeuvre {
    let text = format!(
        "description = \"standing on a slope\"\nduration = {duration:?}\n[twist]\n[initial]\nsteering = [0.3, -0.2, 0.1, 0.5]\n[ground]\nslope = 10.0\ndownhill = 90.0\n"
    );
    wmr::manoeuvre::Manoeuvre::from_toml(&text, Path::new("rest.toml"), "rest").unwrap()
}
