//! `wmr plan`: the fastest rest-to-rest timing of a manoeuvre's path that no wheel slips on
//! and no motor or rate limit is exceeded (docs/model.md §20).

use std::path::PathBuf;
use std::time::Instant;

use wmr::backend;
use wmr::manoeuvre::Manoeuvre;
use wmr::plan::{output, plan_with, PlanModel, DEFAULT_INTERVALS};

/// Arguments of `wmr plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or a vehicle file.
    pub vehicle: String,
    /// The manoeuvre whose path is retimed (TOML, see manoeuvres/); default: the paper's.
    #[arg(long, value_name = "FILE")]
    pub manoeuvre: Option<PathBuf>,
    /// Grid intervals K, uniform in arc length.
    #[arg(long, value_name = "K", default_value_t = DEFAULT_INTERVALS)]
    pub samples: usize,
    /// Ground slope, degrees (docs/model.md §19); overrides the manoeuvre file's `[ground]`.
    #[arg(long, value_name = "DEG")]
    pub slope: Option<f64>,
    /// The direction the slope descends towards, degrees from X; overrides the file's.
    #[arg(long, value_name = "DEG")]
    pub downhill: Option<f64>,
    /// The model planned with: the full dynamics, or the common planner's point mass with
    /// massless wheels (then evaluated in the full model; docs/model.md §20).
    #[arg(long, value_enum, default_value = "full")]
    pub model: ModelChoice,
    /// Which implementation of the model to use.
    #[arg(long, value_enum, default_value = "generated")]
    pub backend: super::choice::Backend,
    /// Output folder; default out/<vehicle>-<manoeuvre>-plan. Replaced whole, and only when
    /// absent, empty or an earlier run's (marker `.wmr-output`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the output folder even when it holds files this program did not write.
    #[arg(long)]
    pub force: bool,
}

/// The planning models of the command line (docs/model.md §20).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelChoice {
    /// Sections 10, 12 and 19: full dynamics, contact model, internal forces.
    Full,
    /// The whole mass at C, massless wheels, each with mu m g cos(alpha) / n of friction.
    PointMass,
}

/// Runs `work`, with a line on a terminal's standard error that counts the seconds once it
/// takes more than one (the cone program is solved in one call: there is no fraction to show).
fn with_progress<T>(work: impl FnOnce() -> T) -> T {
    use std::io::{IsTerminal, Write};
    use std::sync::atomic::{AtomicBool, Ordering};
    if !std::io::stderr().is_terminal() {
        return work();
    }
    let done = AtomicBool::new(false);
    let start = Instant::now();
    std::thread::scope(|scope| {
        let shown = scope.spawn(|| {
            let mut shown = false;
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(100));
                let seconds = start.elapsed().as_secs_f64();
                if seconds > 1.0 && !done.load(Ordering::Relaxed) {
                    let mut err = std::io::stderr().lock();
                    let _ = write!(err, "\r\x1b[2Kplanning: {seconds:.1} s");
                    let _ = err.flush();
                    shown = true;
                }
            }
            shown
        });
        let result = work();
        done.store(true, Ordering::Relaxed);
        if shown.join().unwrap_or(false) {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[2K");
            let _ = err.flush();
        }
        result
    })
}

/// Runs `wmr plan`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let vehicle = backend::vehicle(&args.vehicle)?;
    let model = backend::load(&args.vehicle, args.backend.into())?;
    let mut manoeuvre = match &args.manoeuvre {
        None => Manoeuvre::paper(),
        Some(p) => Manoeuvre::from_file(p)?,
    };
    manoeuvre.ground = super::choice::ground(args.slope, args.downhill, &manoeuvre.ground)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("{}-{}-plan", vehicle.name, manoeuvre.name))
    });
    let staging = wmr::output::Staging::new(&out, args.force)?;
    let dir = staging.dir().to_path_buf();
    let which = match args.model {
        ModelChoice::Full => PlanModel::Full,
        ModelChoice::PointMass => PlanModel::PointMass,
    };
    let p = with_progress(|| plan_with(model.as_ref(), &vehicle, &manoeuvre, args.samples, which))?;
    let limits = vehicle.torque_limits();
    let summary = output::summary(
        &p,
        (&vehicle.name, &limits),
        &manoeuvre.name,
        &manoeuvre.ground,
    );
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    let planned = p.manoeuvre(&manoeuvre)?.to_toml();
    let mut written = vec![];
    for (name, text) in [
        ("plan.csv", output::csv(&p, vehicle.n())),
        ("summary.json", json),
        ("planned.toml", planned),
    ] {
        let file = dir.join(name);
        wmr_files::write_atomic(&file, text.as_bytes())?;
        written.push(name);
    }
    let figure = wmr_cli::view::plan_plot::write(&dir, &p, &vehicle.name, &manoeuvre.name)?;
    let out = staging.commit()?;
    let listing: String = written
        .iter()
        .map(|name| out.join(name))
        .chain(
            figure
                .iter()
                .filter_map(|f| f.file_name().map(|n| out.join(n))),
        )
        .map(|f| format!("{}\n", f.display()))
        .collect();
    super::print::out(&listing)?;
    if let Some(f) = &summary.in_full_model {
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        eprintln!(
            "the point-mass plan in the full model: peak util per wheel {} (traction split), {} (minimum-norm split); peak |torque| / limit per motor {}",
            fmt(&f.peak_util_traction),
            fmt(&f.peak_util_minimum_norm),
            fmt(&f.peak_torque_over_limit)
        );
    }
    let [friction, motor, rate] = p.bound_counts();
    eprintln!(
        "T = {:.4} s for the path of {} (originally {} s, length {:.4}); bound at {friction} grid points by friction, {motor} by a motor, {rate} by a rate limit of {}; duality gap {:.1e}; {:.3} s",
        p.time,
        manoeuvre.name,
        p.duration,
        p.length,
        p.points.len(),
        p.gap,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
