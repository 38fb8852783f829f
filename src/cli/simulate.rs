//! `wmr simulate`: inverse kinematics (15-18) and dynamics (32), load distribution (38),
//! forward dynamics (33) closed and open loop, and the paper's Figures 4 and 5.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

use wmr::backend::{self, Backend};
use wmr::loads::distribute::Distribution;
use wmr::manoeuvre::Manoeuvre;
use wmr::output;
use wmr::reference::Reference;
use wmr::sim::{simulate, Options};
use wmr_cli::view::{self, plot};

use super::choice;

/// Arguments of `wmr simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or a vehicle file.
    pub vehicle: String,
    /// A manoeuvre file (TOML, see manoeuvres/); default: the paper's (docs/model.md §8).
    #[arg(long, value_name = "FILE")]
    pub manoeuvre: Option<PathBuf>,
    /// Ground slope, degrees, at least 0 and below 45 (docs/model.md §19); overrides the
    /// manoeuvre file's `[ground]`.
    #[arg(long, value_name = "DEG")]
    pub slope: Option<f64>,
    /// The direction the slope descends towards, degrees from the X axis (counter-clockwise);
    /// overrides the manoeuvre file's `[ground]`.
    #[arg(long, value_name = "DEG")]
    pub downhill: Option<f64>,
    /// Which implementation of the model to use.
    #[arg(long, value_enum, default_value = "generated")]
    pub backend: choice::Backend,
    /// Sample interval: samples at t = k dt.
    #[arg(long, value_name = "SECONDS", default_value_t = Options::default().dt)]
    pub dt: f64,
    /// Output folder; default out/<vehicle> (out/<vehicle>-<manoeuvre> for a manoeuvre file).
    /// Replaced whole, and only when absent, empty or an earlier run's (marker `.wmr-output`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the output folder even when it holds files this program did not write.
    #[arg(long)]
    pub force: bool,
    /// Proportional gain of the computed-torque loop, 1/s^2.
    #[arg(long, default_value_t = Options::default().kp)]
    pub kp: f64,
    /// Derivative gain of the computed-torque loop, 1/s.
    #[arg(long, default_value_t = Options::default().kd)]
    pub kd: f64,
    /// Relative tolerance of the forward dynamics (Dormand-Prince).
    #[arg(long, default_value_t = Options::default().rtol)]
    pub rtol: f64,
    /// Absolute tolerance of the forward dynamics (Dormand-Prince).
    #[arg(long, default_value_t = Options::default().atol)]
    pub atol: f64,
    /// Integrator of the forward dynamics.
    #[arg(long, value_enum, default_value_t = choice::Integrator::from(Options::default().integrator))]
    pub integrator: choice::Integrator,
    /// Step of the fixed-step integrator (rk4).
    #[arg(long, value_name = "SECONDS", default_value_t = Options::default().step)]
    pub step: f64,
    /// The generalized speeds: joint rates, platform twist, or auto (joint coordinates where
    /// J_b stays well conditioned along the path; docs/model.md §10).
    #[arg(long, value_enum, default_value_t = choice::CoordinateChoice::from(Options::default().coordinates))]
    pub coordinates: choice::CoordinateChoice,
    /// Which open loops to run (docs/model.md §8): the generalized forces of the
    /// inverse dynamics held, the 2n motor torques of the split held, or both.
    #[arg(long, value_enum, default_value_t = choice::OpenLoops::from(Options::default().open_loops))]
    pub open_loop: choice::OpenLoops,
    /// How the generalized forces are split over the 2n motors (docs/model.md §6, §12).
    #[arg(long, value_enum, default_value = "minimum-norm")]
    pub distribution: DistributionChoice,
    /// Write the CSV and JSON only, no plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Write no top-down animation (animation.gif).
    #[arg(long)]
    pub no_animation: bool,
    /// Write no report page (report.html).
    #[arg(long)]
    pub no_report: bool,
    /// Run the closed-loop, open-loop and stability passes in turn rather than on
    /// threads of their own (the results are the same).
    #[arg(long)]
    pub serial: bool,
}

/// The load distributions of the command line (docs/model.md §6, §12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DistributionChoice {
    /// x = B^+ tau, as the paper (38).
    MinimumNorm,
    /// Each motor loaded in proportion to its torque limit (1 N m where none is given).
    Weighted,
    /// The largest friction utilisation minimised within the motor limits.
    Traction,
}

impl DistributionChoice {
    /// The distribution for a vehicle: weights s_j^2 from the torque limits (§6).
    fn distribution(self, vehicle: &wmr_derive::Vehicle) -> Distribution {
        match self {
            DistributionChoice::MinimumNorm => Distribution::MinimumNorm,
            DistributionChoice::Weighted => Distribution::Weighted(
                vehicle
                    .torque_limits()
                    .iter()
                    .map(|l| l.unwrap_or(1.0).powi(2))
                    .collect(),
            ),
            DistributionChoice::Traction => Distribution::Traction,
        }
    }
}

/// A progress line on a terminal's standard error, for runs longer than a second.
struct Progress {
    start: Instant,
    last: Option<Instant>,
    tty: bool,
}

impl Progress {
    fn new() -> Self {
        Progress {
            start: Instant::now(),
            last: None,
            tty: std::io::stderr().is_terminal(),
        }
    }

    fn update(&mut self, phase: &str, fraction: f64) {
        if !self.tty || self.start.elapsed().as_secs_f64() < 1.0 {
            return;
        }
        let now = Instant::now();
        if self.last.is_some_and(|l| (now - l).as_secs_f64() < 0.1) {
            return;
        }
        self.last = Some(now);
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[2K{phase}: {:5.1} %",
            100.0 * fraction.clamp(0.0, 1.0)
        );
        let _ = err.flush();
    }

    fn finish(&self) {
        if self.last.is_some() {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[2K");
            let _ = err.flush();
        }
    }
}

/// Runs `wmr simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let vehicle = backend::vehicle(&args.vehicle)?;
    let model = load_model(&args)?;
    let mut manoeuvre = match &args.manoeuvre {
        None => Manoeuvre::paper(),
        Some(p) if p.as_os_str() == "paper" && !p.exists() => Manoeuvre::paper(),
        Some(p) => Manoeuvre::from_file(p)?,
    };
    manoeuvre.ground = super::choice::ground(args.slope, args.downhill, &manoeuvre.ground)?;
    let options = options(&args, &vehicle);
    let out = args.out.clone().unwrap_or_else(|| {
        if manoeuvre.name == "paper" {
            PathBuf::from("out").join(&vehicle.name)
        } else {
            PathBuf::from("out").join(format!("{}-{}", vehicle.name, manoeuvre.name))
        }
    });
    // Every file goes into a partial folder beside `out`, which replaces `out` only when the
    // run and all its files are complete: a failed or killed run leaves a good one untouched.
    // A folder that is not this program's, a file, a link, `.` or a parent of the current
    // folder is refused here, before any work.
    let staging = output::Staging::new(&out, args.force)?;
    let dir = staging.dir().to_path_buf();
    let mut progress = Progress::new();
    let sim = simulate(
        model.as_ref(),
        &vehicle,
        &manoeuvre,
        &options,
        &mut |phase, f| progress.update(phase, f),
    );
    progress.finish();
    let sim = sim?;
    let (written, summary, failure) = write_outputs(&args, &vehicle, &sim, &dir, start)?;
    if let Some(e) = failure {
        let kept = staging.keep();
        return Err(anyhow::anyhow!(
            "{e}; {} is unchanged, and this run's partial output is in {} (the next run into {} removes it)",
            out.display(),
            kept.display(),
            out.display()
        ));
    }
    let out = staging.commit()?;
    let listing: String = written
        .iter()
        .map(|p| {
            format!(
                "{}\n",
                out.join(p.file_name().unwrap_or_default()).display()
            )
        })
        .collect();
    super::print::out(&listing)?;
    report(&sim, &summary, start);
    Ok(())
}

/// The model of the chosen backend.
fn load_model(args: &Args) -> anyhow::Result<Box<dyn wmr_model::Model>> {
    match Backend::from(args.backend) {
        Backend::Reference => {
            let vehicle = backend::vehicle(&args.vehicle)?;
            Ok(Box::new(Reference::new(&vehicle)))
        }
        Backend::Generated => backend::load(&args.vehicle, Backend::Generated).map_err(|e| {
            if wmr_generated::NAMES.is_empty() {
                anyhow::anyhow!(
                    "the generated backend has no vehicles in this build ({e}); use --backend reference"
                )
            } else {
                anyhow::Error::new(e)
            }
        }),
    }
}

/// The simulation's options from the command line.
fn options(args: &Args, vehicle: &wmr_derive::Vehicle) -> Options {
    Options {
        dt: args.dt,
        rtol: args.rtol,
        atol: args.atol,
        kp: args.kp,
        kd: args.kd,
        integrator: args.integrator.into(),
        step: args.step,
        coordinates: args.coordinates.into(),
        open_loops: args.open_loop.into(),
        distribution: args.distribution.distribution(vehicle),
        parallel: !args.serial,
        ..Options::default()
    }
}

/// Writes the CSV, the figures, the animation, the report and the summary into `dir`;
/// returns the files written, the summary, and the first failure of the run or a view.
fn write_outputs(
    args: &Args,
    vehicle: &wmr_derive::Vehicle,
    sim: &wmr::sim::Simulation,
    dir: &std::path::Path,
    start: Instant,
) -> anyhow::Result<(Vec<PathBuf>, output::Summary, Option<String>)> {
    let backend_name = match Backend::from(args.backend) {
        Backend::Generated => "generated",
        Backend::Reference => "reference",
    };
    let mut written = vec![output::write_csv(sim, dir)?];
    let plots_start = Instant::now();
    let mut plot_error = None;
    if !args.no_plots {
        match plot::write_plots(sim, dir) {
            Ok(paths) => written.extend(paths),
            Err(e) => plot_error = Some(e),
        }
    }
    let plots_seconds = plots_start.elapsed().as_secs_f64();
    let mut summary = output::summary(sim, backend_name);
    summary.run_time_s.insert("plots".into(), plots_seconds);
    let views_start = Instant::now();
    let mut view_error = None;
    if !args.no_animation {
        match view::gif::write_animation(vehicle, sim, dir) {
            Ok(p) => written.push(p),
            Err(e) => view_error = Some(e),
        }
    }
    if !args.no_report {
        let text = backend::vehicle_text(&args.vehicle).unwrap_or_default();
        let origin = view::report::Origin {
            vehicle: args.vehicle.clone(),
            manoeuvre: args
                .manoeuvre
                .clone()
                .filter(|p| p.as_os_str() != "paper" || p.exists()),
        };
        match view::report::write_report(vehicle, &text, sim, &summary, &origin, dir) {
            Ok(p) => written.push(p),
            Err(e) => view_error = view_error.or(Some(e)),
        }
    }
    summary
        .run_time_s
        .insert("views".into(), views_start.elapsed().as_secs_f64());
    summary
        .run_time_s
        .insert("total".into(), start.elapsed().as_secs_f64());
    written.push(output::write_summary(&summary, dir)?);
    let failure = sim
        .failure()
        .map(|e| e.to_string())
        .or(plot_error.map(|e| format!("plots not written: {e}")))
        .or(view_error.map(|e| format!("animation or report not written: {e}")));
    Ok((written, summary, failure))
}

/// The run's figures on standard error: the traction analysis and one summary line.
fn report(sim: &wmr::sim::Simulation, summary: &output::Summary, start: Instant) {
    if let Some(t) = &summary.traction {
        for line in wmr::output::contact::report_lines(t) {
            eprintln!("warning: {line}");
        }
    }
    let c = &summary.closed_loop;
    let growth = |g: &output::GrowthSummary| {
        if g.samples.is_empty() {
            "no growth rate (not linearised on a slope)".to_string()
        } else {
            format!("growth rate up to {:.3} 1/s", g.max_real_part)
        }
    };
    let open = |what: &str, o: &output::RunSummary, g: &Option<output::GrowthSummary>| {
        format!(
            "; {what}: {:.3e} over the first {} s, above {:.0e} {}{}",
            o.max_abs_difference_first_5s,
            output::OPEN_LOOP_HORIZON,
            output::OPEN_LOOP_THRESHOLD,
            o.first_above
                .map(|t| format!("from t = {t:.2} s"))
                .unwrap_or_else(|| "never".into()),
            g.as_ref()
                .map(|g| format!("; {}", growth(g)))
                .unwrap_or_default()
        )
    };
    let mut loops = String::new();
    if let Some(o) = &summary.open_loop {
        loops += &open("open loop", o, &summary.growth_rate);
    }
    if let Some(o) = &summary.open_loop_motors {
        loops += &open("motors' open loop", o, &summary.growth_rate_motors);
    }
    eprintln!(
        "{} coordinates; closed loop: max |forward - inverse| = {:.3e}{loops}; {:.3} s",
        match sim.coordinates {
            wmr::sim::coordinates::Coordinates::Joints => "joint (rad)",
            wmr::sim::coordinates::Coordinates::Platform => "platform (rad, m)",
        },
        c.max_abs_difference_all,
        start.elapsed().as_secs_f64()
    );
}
