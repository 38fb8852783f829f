//! `wmr odometry`: slip-robust odometry on JSON lines from standard input (docs/model.md §11).
//!
//! Each input line `{"dt": s, "psi": [n], "rates": [2n, canonical order]}` is answered by
//! one output line `{"line", "t", "twist", "twist_cov", "pose", "residual", "slip"}`, or by
//! `{"line", "error"}` when it cannot be used (blank, not JSON, wrong lengths, a number that
//! is not finite, a number beyond eval's bound, dt <= 0 after the first sample, a degenerate
//! fit, a fit or pose that would not be finite); the stream goes on and the pose does not
//! move. The first line's dt is ignored. When a bad line has a valid dt, that time is added
//! to the next good line's interval, since every dt counts from the line before it.

use serde::Serialize;
use serde_json::Value;

use wmr::backend;
use wmr::controller::{Odometry, DEFAULT_SLIP_THRESHOLD};

use super::stream::fields;

/// Arguments of `wmr odometry`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or the path of a vehicle file.
    pub vehicle: String,
    /// A unit whose residual norm exceeds this is slipping, m/s.
    #[arg(long, value_name = "M_PER_S", default_value_t = DEFAULT_SLIP_THRESHOLD)]
    pub slip_threshold: f64,
    /// The plain least-squares fit: keep every unit, even a slipping one.
    #[arg(long)]
    pub no_exclusion: bool,
}

/// One output line, keys in the contract's order.
#[derive(Serialize)]
struct Output<'a> {
    line: usize,
    t: f64,
    twist: [f64; 3],
    twist_cov: [[f64; 3]; 3],
    pose: [f64; 3],
    residual: &'a [f64],
    slip: Vec<usize>,
}

const FORMAT: &str = "{\"dt\": s, \"psi\": [n numbers], \"rates\": [2n numbers]}";

/// The stream's state: the odometry, the time carried over bad lines, the input buffers.
struct Stream {
    odometry: Odometry,
    n: usize,
    started: bool,
    carried: f64,
    psi: Vec<f64>,
    rates: Vec<f64>,
}

impl Stream {
    /// The answer to one non-blank line: an output line, or why there is none. The whole
    /// line is checked before the odometry is updated; a bad line changes nothing but the
    /// time carried to the next good line, and only by a dt that is itself good.
    fn line(&mut self, number: usize, text: &str) -> Result<String, String> {
        let obj = fields::object(text, FORMAT)?;
        let dt = obj
            .get("dt")
            .ok_or_else(|| format!("missing key \"dt\": expected {FORMAT}"))?;
        let dt = if self.started {
            let dt = fields::number("\"dt\"", dt, "a number of seconds")?;
            if dt <= 0.0 {
                return Err(format!(
                    "\"dt\" must be a finite number of seconds > 0 (the time since the previous line), got {dt}"
                ));
            }
            dt
        } else {
            // The first line's dt is ignored, but must still be a number.
            dt.as_f64().ok_or_else(|| {
                format!(
                    "\"dt\" must be a number of seconds, got {}",
                    fields::quote(dt)
                )
            })?
        };
        let result = self.sample(number, &obj, dt);
        if result.is_err() && self.started {
            // The time still passed: the next good line's interval includes it.
            self.carried += dt;
        }
        result
    }

    /// The sample of a line whose dt is good: its numbers checked, then the odometry's update.
    fn sample(
        &mut self,
        number: usize,
        obj: &serde_json::Map<String, Value>,
        dt: f64,
    ) -> Result<String, String> {
        let n = self.n;
        fields::numbers(
            obj,
            "psi",
            n,
            "one steering angle per wheel unit, in unit order",
            FORMAT,
            &mut self.psi,
        )?;
        fields::numbers(
            obj,
            "rates",
            2 * n,
            "theta_dot_1, psi_dot_1, ..., theta_dot_n, psi_dot_n",
            FORMAT,
            &mut self.rates,
        )?;
        let interval = if self.started { dt + self.carried } else { dt };
        let s = self
            .odometry
            .update(interval, &self.psi, &self.rates)
            .map_err(|e| e.to_string())?;
        self.started = true;
        self.carried = 0.0;
        let out = Output {
            line: number,
            t: s.t,
            twist: s.twist,
            twist_cov: s.twist_cov,
            pose: s.pose,
            residual: &s.residual,
            slip: s.slip().collect(),
        };
        serde_json::to_string(&out).map_err(|e| format!("cannot write JSON: {e}"))
    }
}

/// Runs `wmr odometry`: JSON lines in on standard input, one JSON object per line out.
pub fn run(args: Args) -> anyhow::Result<()> {
    let vehicle = backend::vehicle(&args.vehicle)?;
    let odometry = Odometry::new(&vehicle)
        .with_slip_threshold(args.slip_threshold)
        .map_err(|e| anyhow::anyhow!("--slip-threshold: {e}"))?
        .with_exclusion(!args.no_exclusion);
    let n = vehicle.n();
    let mut stream = Stream {
        odometry,
        n,
        started: false,
        carried: 0.0,
        psi: Vec::with_capacity(n),
        rates: Vec::with_capacity(2 * n),
    };
    super::stream::json_lines(
        |number, text| stream.line(number, text),
        |_, e| e.to_string(),
    )
}
