//! Regenerates one module per `vehicles/*.toml` (with its f32 variant, `<vehicle>::f32`)
//! whenever a vehicle file changes.

use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.parent().unwrap_or(root).join("vehicles");
    let config = wmr_codegen::Config::new()
        .vehicles_in(dir)
        .std_feature("std")
        .f32(true);
    if let Err(e) = config.generate() {
        // A broken vehicle file fails the build with its diagnostics.
        panic!("vehicle generation failed: {e}");
    }
}
