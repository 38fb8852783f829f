//! What the codegen tests share: the bundled vehicle files.

use std::path::{Path, PathBuf};

/// The folder of the bundled vehicle files.
const VEHICLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles");

/// The bundled vehicle file `vehicles/<name>.toml`.
pub fn vehicle(name: &str) -> PathBuf {
    Path::new(VEHICLES).join(format!("{name}.toml"))
}

/// Every bundled vehicle file (`vehicles/*.toml`), sorted by path.
pub fn vehicle_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(VEHICLES)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "the bundled vehicles are found");
    files
}
