//! The bundled vehicles, generated at build time from `vehicles/*.toml`.

use wmr_model::Model;

/// Names of the bundled vehicles.
pub const NAMES: &[&str] = &[];

/// The vehicle file a bundled model was generated from.
pub fn source(_name: &str) -> Option<&'static str> {
    None
}

/// A bundled model by name.
pub fn model(_name: &str) -> Option<Box<dyn Model>> {
    None
}
