//! Emits the paper and carrier6 vehicles as C through the build-script API and compiles
//! them with the system C compiler, with the flags a user would pass.

use std::path::{Path, PathBuf};

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let vehicles = here.ancestors().nth(2).unwrap_or(here).join("vehicles");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("a build script has OUT_DIR"));
    let names = ["paper", "carrier6"];
    let mut config = wmr_codegen::Config::new().c(true);
    for name in names {
        config = config.vehicle(vehicles.join(format!("{name}.toml")));
    }
    if let Err(e) = config.generate() {
        panic!("vehicle generation failed: {e}");
    }
    let mut build = cc::Build::new();
    build
        .std("c99")
        .opt_level(2)
        .warnings(true)
        .extra_warnings(true)
        .warnings_into_errors(true)
        // The same operations as the Rust module, so no contraction into fused multiply-adds.
        .flag_if_supported("-ffp-contract=off");
    for name in names {
        build.file(out.join(format!("{name}.c")));
    }
    build.compile("wmr_vehicles_c");
}
