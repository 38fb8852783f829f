//! Which implementation evaluates a vehicle: the generated code or the numeric reference.

use std::path::Path;

use wmr_derive::Vehicle;
use wmr_model::Model;

use crate::reference::Reference;

/// The two implementations of [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The closed-form code generated at build time from `vehicles/*.toml`.
    Generated,
    /// The numeric reference (nalgebra, LU, dual numbers), from any vehicle file at run time.
    Reference,
}

/// Reads a vehicle: a bundled vehicle's name, or a path to a vehicle file.
pub fn vehicle(spec: &str) -> Result<Vehicle, String> {
    if let Some(source) = wmr_generated::source(spec) {
        let file = format!("vehicles/{spec}.toml");
        return Vehicle::from_toml(source, Path::new(&file), spec).map_err(|e| e.to_string());
    }
    let path = Path::new(spec);
    if path.exists() {
        return Vehicle::from_file(path).map_err(|e| e.to_string());
    }
    Err(format!(
        "`{spec}` is neither a bundled vehicle ({}) nor a vehicle file",
        wmr_generated::NAMES.join(", ")
    ))
}

/// A model of a vehicle (bundled name or file path) on the chosen backend.
pub fn load(spec: &str, backend: Backend) -> Result<Box<dyn Model>, String> {
    match backend {
        Backend::Reference => Ok(Box::new(Reference::new(&vehicle(spec)?))),
        Backend::Generated => {
            if let Some(model) = wmr_generated::model(spec) {
                return Ok(model);
            }
            // A file whose vehicle is compiled in under its own name also works.
            let v = vehicle(spec)?;
            match wmr_generated::model(&v.name) {
                Some(model)
                    if wmr_generated::source(&v.name).is_some_and(|s| {
                        Vehicle::from_toml(s, Path::new(spec), &v.name).as_ref() == Ok(&v)
                    }) =>
                {
                    Ok(model)
                }
                _ => Err(format!(
                    "vehicle `{}` is not compiled into this program: copy {spec} into vehicles/ \
                     and run `cargo build` to generate it, or use `--backend reference`",
                    v.name
                )),
            }
        }
    }
}
