//! `wmr eval`.

/// Arguments of `wmr eval`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `wmr eval`.
pub fn run(_args: Args) -> Result<(), String> {
    Err("`wmr eval` is not built yet".into())
}
