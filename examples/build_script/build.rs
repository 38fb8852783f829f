//! Generates the tricycle's module into OUT_DIR, as any crate using wmr-codegen would.

use std::path::Path;

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = here.ancestors().nth(2).unwrap_or(here);
    let tricycle = root.join("vehicles").join("tricycle.toml");
    if let Err(e) = wmr_codegen::Config::new().vehicle(tricycle).generate() {
        panic!("vehicle generation failed: {e}");
    }
}
