//! `wmr simulate`.

/// Arguments of `wmr simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `wmr simulate`.
pub fn run(_args: Args) -> Result<(), String> {
    Err("`wmr simulate` is not built yet".into())
}
