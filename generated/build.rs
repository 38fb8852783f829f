//! Regenerates one module per `vehicles/*.toml` whenever a vehicle file changes.

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles");
    let result = wmr_codegen::Config::new()
        .vehicles_in(dir)
        .and_then(|c| c.generate());
    if let Err(e) = result {
        // A broken vehicle file fails the build with its diagnostics.
        eprintln!("error: {e}");
        panic!("vehicle generation failed: {e}");
    }
}
