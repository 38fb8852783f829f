//! Generates the tricycle's module, and the tricycle without an independent set, into
//! OUT_DIR, as any crate using wmr-codegen would.

use std::path::Path;

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = here.ancestors().nth(2).unwrap_or(here);
    let tricycle = root.join("vehicles").join("tricycle.toml");
    let platform_only = here.join("vehicles").join("tricycle_platform.toml");
    let config = wmr_codegen::Config::new()
        .vehicle(tricycle)
        .vehicle(platform_only);
    if let Err(e) = config.generate() {
        panic!("vehicle generation failed: {e}");
    }
}
