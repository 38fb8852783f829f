//! `wmr eval`: the model on JSON lines from standard input (docs/model.md §9).
//!
//! Each input line `{"psi": [n numbers], "rates": [3 numbers]}` gives one output
//! line with J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C (arrays of rows),
//! `C_rates` and `cond_Jb`, or `{"error": "..."}` when the line cannot be
//! evaluated; the stream goes on either way. With `--coordinates platform` the rates
//! are t_a = [w, v_Cx, v_Cy] and the output holds Q, T, T_dot, I, C, C_rates of
//! docs/model.md §10. Every output line carries `"line"`, the 1-based input line; a
//! blank line is answered with an error.

use std::num::NonZeroUsize;

use nalgebra::{DMatrix, Dim, Matrix, RawStorage};
use serde::Serialize;
use serde_json::Value;
use wmr_model::{Evaluation, Model, ModelError, PlatformEvaluation};

use wmr::backend::{load, Backend};
use wmr::parallel::available_threads;
use wmr::reference::kinematics::condition_number;
use wmr::reference::COND_LIMIT;

/// The largest magnitude of an input angle (rad) or rate (rad/s, m/s): beyond it the
/// model's products can overflow, and both backends refuse it alike.
const LARGEST_INPUT: f64 = 1e6;

/// The longest piece of an offending value an error quotes.
const QUOTE: usize = 40;

/// A value as an error quotes it: at most [`QUOTE`] characters.
fn quote(value: &Value) -> String {
    let text = value.to_string();
    match text.char_indices().nth(QUOTE) {
        Some((i, _)) => format!("{}... ({} characters)", &text[..i], text.len()),
        None => text,
    }
}

/// Arguments of `wmr eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or the path of a vehicle file.
    pub vehicle: String,
    /// Which implementation evaluates the model.
    #[arg(long, value_enum, default_value_t = Backend::Generated)]
    pub backend: Backend,
    /// The generalized speeds: the independent joint rates (docs/model.md §3) or the
    /// platform twist t_a (docs/model.md §10).
    #[arg(long, value_enum, default_value_t = Coordinates::Joints)]
    pub coordinates: Coordinates,
    /// Threads that answer lines arriving together (default: every core); the output
    /// is the same, in the same order, with any number.
    #[arg(long)]
    pub threads: Option<NonZeroUsize>,
}

/// The generalized speeds of `wmr eval` (docs/model.md §3, §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Coordinates {
    /// theta_dot_a, the vehicle file's independent joint rates.
    Joints,
    /// t_a = [w, v_Cx, v_Cy], the platform twist in B components.
    Platform,
}

/// One output line in platform coordinates (docs/model.md §10).
#[derive(Serialize)]
struct PlatformOutput {
    line: usize,
    #[serde(rename = "Q")]
    q: Vec<Vec<f64>>,
    #[serde(rename = "T")]
    t: Vec<Vec<f64>>,
    #[serde(rename = "T_dot")]
    t_dot: Vec<Vec<f64>>,
    #[serde(rename = "I")]
    inertia: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    #[serde(rename = "C_rates")]
    c_rates: Vec<f64>,
}

/// One output line (docs/model.md §9), keys in the contract's order.
#[derive(Serialize)]
struct Output {
    line: usize,
    #[serde(rename = "Ja")]
    j_a: Vec<Vec<f64>>,
    #[serde(rename = "Jb")]
    j_b: Vec<Vec<f64>>,
    #[serde(rename = "G")]
    g: Vec<Vec<f64>>,
    #[serde(rename = "H")]
    h: Vec<Vec<f64>>,
    #[serde(rename = "Tp")]
    tp: Vec<Vec<f64>>,
    #[serde(rename = "Tp_dot")]
    tp_dot: Vec<Vec<f64>>,
    #[serde(rename = "T")]
    t: Vec<Vec<f64>>,
    #[serde(rename = "T_dot")]
    t_dot: Vec<Vec<f64>>,
    #[serde(rename = "I")]
    inertia: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    #[serde(rename = "C_rates")]
    c_rates: Vec<f64>,
    #[serde(rename = "cond_Jb")]
    cond_jb: f64,
}

/// A matrix as an array of rows.
fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// An array of numbers under `key`, every entry finite, of length `expected`.
fn numbers(
    obj: &serde_json::Map<String, Value>,
    key: &str,
    expected: usize,
    what: &str,
) -> Result<Vec<f64>, String> {
    let value = obj.get(key).ok_or_else(|| {
        format!("missing key \"{key}\": expected {{\"psi\": [n numbers], \"rates\": [3 numbers]}}")
    })?;
    let list = value.as_array().ok_or_else(|| {
        format!(
            "\"{key}\" must be an array of {expected} numbers ({what}), got {}",
            quote(value)
        )
    })?;
    let mut out = Vec::with_capacity(list.len());
    for (k, x) in list.iter().enumerate() {
        let v = x
            .as_f64()
            .ok_or_else(|| format!("\"{key}\"[{k}] must be a number, got {}", quote(x)))?;
        if !v.is_finite() {
            return Err(format!("\"{key}\"[{k}] is not a finite number"));
        }
        if v.abs() > LARGEST_INPUT {
            return Err(format!(
                "\"{key}\"[{k}] = {v:e} is out of range: angles and rates of a vehicle are at \
                 most {LARGEST_INPUT:e} in magnitude"
            ));
        }
        out.push(v);
    }
    if out.len() != expected {
        return Err(format!(
            "\"{key}\" has {} numbers, expected {expected} ({what})",
            out.len()
        ));
    }
    Ok(out)
}

/// Why a line is not JSON, with a hint for the non-finite numbers JSON cannot spell.
pub fn parse_error(e: &serde_json::Error, line: &str) -> String {
    let msg = e.to_string();
    if msg.contains("number out of range") {
        return format!(
            "a number is not finite: it overflows a 64-bit float ({msg}); every number must be finite"
        );
    }
    let lower = line.to_ascii_lowercase();
    if lower.contains("nan") || lower.contains("inf") {
        return format!(
            "not valid JSON ({msg}); NaN and Infinity are not JSON numbers, and every number must be finite"
        );
    }
    format!("not valid JSON: {msg}")
}

/// The steering angles and rates of one input line; `rates_are` says what the rates mean.
fn parse_state(line: &str, units: usize, rates_are: &str) -> Result<(Vec<f64>, [f64; 3]), String> {
    let value: Value = serde_json::from_str(line).map_err(|e| parse_error(&e, line))?;
    let obj = value.as_object().ok_or_else(|| {
        format!(
            "expected a JSON object {{\"psi\": [n numbers], \"rates\": [3 numbers]}}, got {}",
            quote(&value)
        )
    })?;
    let psi = numbers(
        obj,
        "psi",
        units,
        "one steering angle per wheel unit, in unit order",
    )?;
    let rates = numbers(obj, "rates", 3, rates_are)?;
    Ok((psi, [rates[0], rates[1], rates[2]]))
}

/// The output of one input line in platform coordinates, or why there is none.
fn evaluate_platform_line(
    model: &dyn Model,
    number: usize,
    line: &str,
    out: &mut PlatformEvaluation,
) -> Result<PlatformOutput, String> {
    let (psi, twist) = parse_state(line, model.layout().units(), "t_a = [w, v_Cx, v_Cy]")?;
    model
        .platform_evaluate(&psi, &twist, out)
        .map_err(|e| match e {
            ModelError::NonFinite { what, .. } if what != "psi" && what != "rates" => {
                format!("the evaluation overflowed ({e}): the rates are too large")
            }
            other => other.to_string(),
        })?;
    let finite = out
        .q
        .iter()
        .chain(out.t.iter())
        .chain(out.t_dot.iter())
        .chain(out.inertia.iter())
        .chain(out.c.iter())
        .chain(out.c_rates.iter())
        .all(|x| x.is_finite());
    if !finite {
        return Err(
            "the evaluation overflowed (non-finite results): the rates are too large".into(),
        );
    }
    Ok(PlatformOutput {
        line: number,
        q: rows(&out.q),
        t: rows(&out.t),
        t_dot: rows(&out.t_dot),
        inertia: rows(&out.inertia),
        c: rows(&out.c),
        c_rates: out.c_rates.iter().copied().collect(),
    })
}

/// The output of one input line: the evaluation, or why there is none.
fn evaluate_line(
    model: &dyn Model,
    number: usize,
    line: &str,
    out: &mut Evaluation,
) -> Result<Output, String> {
    let Some(set) = model.layout().independent() else {
        return Err(format!(
            "{}; use --coordinates platform",
            ModelError::NoIndependentSet
        ));
    };
    let independent: Vec<String> = set.iter().map(|j| j.to_string()).collect();
    let rates_are = format!("theta_dot_a = [{}]", independent.join(", "));
    let (psi, rates) = parse_state(line, model.layout().units(), &rates_are)?;
    model.evaluate(&psi, &rates, out).map_err(|e| match e {
        ModelError::Singular(_) | ModelError::IllConditioned { .. } => {
            format!("singular or ill-conditioned state: {e}")
        }
        ModelError::NonFinite { what, .. } if what != "psi" && what != "rates" => {
            format!("the evaluation overflowed ({e}): the rates are too large")
        }
        other => other.to_string(),
    })?;
    let cond_jb = condition_number(&out.j_b);
    if cond_jb.is_nan() || cond_jb > COND_LIMIT {
        return Err(format!(
            "singular or ill-conditioned state: {}",
            ModelError::IllConditioned {
                cond: cond_jb,
                limit: COND_LIMIT
            }
        ));
    }
    let matrices: [&DMatrix<f64>; 5] = [&out.j_a, &out.j_b, &out.g, &out.t, &out.t_dot];
    let finite = matrices.iter().all(|m| m.iter().all(|x| x.is_finite()))
        && out
            .h
            .iter()
            .chain(out.tp.iter())
            .chain(out.tp_dot.iter())
            .all(|x| x.is_finite())
        && out
            .inertia
            .iter()
            .chain(out.c.iter())
            .chain(out.c_rates.iter())
            .all(|x| x.is_finite());
    if !finite {
        return Err(
            "the evaluation overflowed (non-finite results): the rates are too large".into(),
        );
    }
    Ok(Output {
        line: number,
        j_a: rows(&out.j_a),
        j_b: rows(&out.j_b),
        g: rows(&out.g),
        h: rows(&out.h),
        tp: rows(&out.tp),
        tp_dot: rows(&out.tp_dot),
        t: rows(&out.t),
        t_dot: rows(&out.t_dot),
        inertia: rows(&out.inertia),
        c: rows(&out.c),
        c_rates: out.c_rates.iter().copied().collect(),
        cond_jb,
    })
}

/// Runs `wmr eval`: JSON lines in on standard input, one JSON object per line out.
pub fn run(args: Args) -> Result<(), String> {
    let model = load(&args.vehicle, args.backend).map_err(|e| e.to_string())?;
    let model = model.as_ref();
    let units = model.layout().units();
    let coordinates = args.coordinates;
    super::stream::json_lines_parallel(
        args.threads.unwrap_or_else(available_threads),
        || (Evaluation::new(units), PlatformEvaluation::new(units)),
        |(out, platform), number, text| {
            let json = match coordinates {
                Coordinates::Joints => {
                    evaluate_line(model, number, text, out).map(|o| serde_json::to_string(&o))
                }
                Coordinates::Platform => evaluate_platform_line(model, number, text, platform)
                    .map(|o| serde_json::to_string(&o)),
            }?;
            json.map_err(|e| format!("cannot write JSON: {e}"))
        },
        |number, e| format!("line {number}: {e}"),
    )
}
