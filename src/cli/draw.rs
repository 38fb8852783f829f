//! `wmr draw`: a vehicle's geometry from above, as SVG or PNG.

use std::path::PathBuf;

use wmr::backend;
use wmr_cli::view::drawing;

/// Arguments of `wmr draw`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or a vehicle file.
    pub vehicle: String,
    /// The picture to write: a name ending in .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Steering angles psi_1,psi_2,... in rad; missing ones are 0.
    #[arg(
        long,
        value_name = "A,B,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub psi: Vec<f64>,
}

/// Runs `wmr draw`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let vehicle = backend::vehicle(&args.vehicle)?;
    if args.psi.len() > vehicle.n() {
        return Err(anyhow::anyhow!(
            "--psi has {} angles but vehicle `{}` has {} units",
            args.psi.len(),
            vehicle.name,
            vehicle.n()
        ));
    }
    if let Some((k, a)) = args.psi.iter().enumerate().find(|(_, a)| !a.is_finite()) {
        return Err(anyhow::anyhow!(
            "--psi: angle {} (psi_{}) is {a}; every steering angle must be a finite number of rad",
            k + 1,
            k + 1
        ));
    }
    drawing::write(&vehicle, &args.psi, &args.out)?;
    super::print::line(args.out.display())
}
