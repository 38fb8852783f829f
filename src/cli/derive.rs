//! `wmr derive`.

/// Arguments of `wmr derive`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `wmr derive`.
pub fn run(_args: Args) -> Result<(), String> {
    Err("`wmr derive` is not built yet".into())
}
