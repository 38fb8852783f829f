//! `wmr eval`: the model on JSON lines from standard input (docs/model.md §9).
//!
//! Each input line `{"psi": [n numbers], "rates": [3 numbers]}` gives one output
//! line with J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C (arrays of rows),
//! `C_rates` and `cond_Jb`, or `{"error": "..."}` when the line cannot be
//! evaluated; the stream goes on either way. With `--coordinates platform` the rates
//! are t_a = [w, v_Cx, v_Cy] and the output holds Q, T, T_dot, I, C, C_rates of
//! docs/model.md §10. With `--jacobians` the line may carry `"tau": [3 numbers]` (default
//! 0) and the output adds qdd, dqdd_dpsi, dqdd_drates, dqdd_dtau (docs/model.md §13). A line
//! may carry `"g_body": [2 numbers]`, the in-plane gravity in platform axes on a slope; the
//! output then adds `Gamma` and `gamma`, and qdd and its Jacobians include the weight (§19).
//! Every output line carries `"line"`, the 1-based input line; a
//! blank line is answered with an error.

use std::num::NonZeroUsize;

use nalgebra::{DMatrix, Dim, Matrix, RawStorage, Vector3};
use serde::Serialize;
use serde_json::Value;
use wmr_model::{DynamicsJacobian, Evaluation, Model, ModelError, PlatformEvaluation};

use wmr::backend::load;
use wmr::parallel::available_threads;
use wmr::reference::kinematics::condition_number;
use wmr::reference::COND_LIMIT;

use super::stream::fields;

/// The object an input line holds.
const FORMAT: &str = "{\"psi\": [n numbers], \"rates\": [3 numbers]}";

/// Arguments of `wmr eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or the path of a vehicle file.
    pub vehicle: String,
    /// Which implementation evaluates the model.
    #[arg(long, value_enum, default_value_t = super::choice::Backend::Generated)]
    pub backend: super::choice::Backend,
    /// The generalized speeds: the independent joint rates (docs/model.md §3) or the
    /// platform twist t_a (docs/model.md §10).
    #[arg(long, value_enum, default_value_t = Coordinates::Joints)]
    pub coordinates: Coordinates,
    /// Threads that answer lines arriving together (default: every core); the output
    /// is the same, in the same order, with any number.
    #[arg(long)]
    pub threads: Option<NonZeroUsize>,
    /// Also the forward dynamics and its Jacobians (docs/model.md §13): qdd, dqdd_dpsi,
    /// dqdd_drates, dqdd_dtau at the line's "tau" (3 numbers, default 0).
    #[arg(long)]
    pub jacobians: bool,
}

/// The keys `--jacobians` adds (docs/model.md §13).
#[derive(Serialize)]
struct JacobianOutput {
    qdd: Vec<f64>,
    dqdd_dpsi: Vec<Vec<f64>>,
    dqdd_drates: Vec<Vec<f64>>,
    dqdd_dtau: Vec<Vec<f64>>,
}

/// The keys a line's `"g_body"` adds (docs/model.md §19): the gravity map and its force.
#[derive(Serialize)]
struct GravityOutput {
    #[serde(rename = "Gamma")]
    gravity: Vec<Vec<f64>>,
    gamma: Vec<f64>,
}

/// The weight's generalized force on one state (docs/model.md §19): the gravity map, gamma
/// and d gamma / d psi, in the coordinates asked for.
fn gravity(
    model: &dyn Model,
    coordinates: Coordinates,
    psi: &[f64],
    g_body: &[f64; 2],
) -> Result<(GravityOutput, Vector3<f64>, DMatrix<f64>), String> {
    let (map, jacobian) = match coordinates {
        Coordinates::Joints => (model.gravity(psi), model.gravity_jacobian(psi, g_body)),
        Coordinates::Platform => (
            model.platform_gravity(psi),
            model.platform_gravity_jacobian(psi, g_body),
        ),
    };
    let singular = |e: ModelError| match e {
        ModelError::Singular(_) | ModelError::IllConditioned { .. } => {
            format!("singular or ill-conditioned state: {e}")
        }
        other => other.to_string(),
    };
    let map = map.map_err(singular)?;
    let (gamma, d_psi) = jacobian.map_err(singular)?;
    let output = GravityOutput {
        gravity: rows(&map),
        gamma: gamma.iter().copied().collect(),
    };
    Ok((output, gamma, d_psi))
}

/// The forward dynamics and its Jacobians of one state (docs/model.md §13), either coordinate
/// system; on a slope (a line's `g_body`, §19) with the weight's force `gamma` in the forces
/// and its derivative `gamma_d_psi` in dqdd/dpsi.
fn jacobians(
    model: &dyn Model,
    coordinates: Coordinates,
    state: &LineState,
    weight: Option<(&Vector3<f64>, &DMatrix<f64>)>,
    out: &mut DynamicsJacobian,
) -> Result<JacobianOutput, String> {
    let tau = match weight {
        Some((gamma, _)) => [0, 1, 2].map(|k| state.tau[k] + gamma[k]),
        None => state.tau,
    };
    let result = match coordinates {
        Coordinates::Joints => model.dynamics_jacobian(&state.psi, &state.rates, &tau, out),
        Coordinates::Platform => {
            model.platform_dynamics_jacobian(&state.psi, &state.rates, &tau, out)
        }
    };
    result.map_err(|e| match e {
        ModelError::Singular(_) | ModelError::IllConditioned { .. } => {
            format!("singular or ill-conditioned state: {e}")
        }
        ModelError::NonFinite { what: "result", .. } => {
            format!("the Jacobians overflowed ({e}): the rates or tau are too large")
        }
        other => other.to_string(),
    })?;
    // qdd is linear in the forces: at tau + gamma it holds gamma, and d qdd / d psi gains
    // I^-1 d gamma / d psi = dqdd_dtau d gamma / d psi.
    if let Some((_, d_gamma)) = weight {
        out.dqdd_dpsi += out.dqdd_dtau * d_gamma;
    }
    Ok(JacobianOutput {
        qdd: out.qdd.iter().copied().collect(),
        dqdd_dpsi: rows(&out.dqdd_dpsi),
        dqdd_drates: rows(&out.dqdd_drates),
        dqdd_dtau: rows(&out.dqdd_dtau),
    })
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
    #[serde(flatten)]
    gravity: Option<GravityOutput>,
    #[serde(flatten)]
    jacobians: Option<JacobianOutput>,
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
    #[serde(flatten)]
    gravity: Option<GravityOutput>,
    #[serde(flatten)]
    jacobians: Option<JacobianOutput>,
}

/// A matrix as an array of rows.
fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The numbers under `key`: `expected` of them, each bounded as every command bounds them.
fn numbers(
    obj: &serde_json::Map<String, Value>,
    key: &str,
    expected: usize,
    what: &str,
) -> Result<Vec<f64>, String> {
    let mut out = Vec::with_capacity(expected);
    fields::numbers(obj, key, expected, what, FORMAT, &mut out)?;
    Ok(out)
}

/// One input line: steering angles, rates, the generalized force (0 when not given) and the
/// in-plane gravity in platform axes (docs/model.md §19; level ground when not given).
struct LineState {
    psi: Vec<f64>,
    rates: [f64; 3],
    tau: [f64; 3],
    g_body: Option<[f64; 2]>,
}

/// The state of one input line; `rates_are` says what the rates mean.
fn parse_state(line: &str, units: usize, rates_are: &str) -> Result<LineState, String> {
    let obj = &fields::object(line, FORMAT)?;
    let psi = numbers(
        obj,
        "psi",
        units,
        "one steering angle per wheel unit, in unit order",
    )?;
    let rates = numbers(obj, "rates", 3, rates_are)?;
    let tau = match obj.get("tau") {
        Some(_) => {
            let t = numbers(obj, "tau", 3, "the generalized force (docs/model.md §13)")?;
            [t[0], t[1], t[2]]
        }
        None => [0.0; 3],
    };
    let g_body = match obj.get("g_body") {
        Some(_) => {
            let g = numbers(
                obj,
                "g_body",
                2,
                "gravity's in-plane part in platform axes, m/s^2 (docs/model.md §19)",
            )?;
            Some([g[0], g[1]])
        }
        None => None,
    };
    Ok(LineState {
        psi,
        rates: [rates[0], rates[1], rates[2]],
        tau,
        g_body,
    })
}

/// The output of one input line in platform coordinates, or why there is none.
fn evaluate_platform_line(
    model: &dyn Model,
    number: usize,
    line: &str,
    out: &mut PlatformEvaluation,
    jacobian: Option<&mut DynamicsJacobian>,
) -> Result<PlatformOutput, String> {
    let state = parse_state(line, model.layout().n(), "t_a = [w, v_Cx, v_Cy]")?;
    let (psi, twist) = (&state.psi, &state.rates);
    model
        .platform_evaluate(psi, twist, out)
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
    let weight = state
        .g_body
        .map(|g| gravity(model, Coordinates::Platform, psi, &g))
        .transpose()?;
    let jacobians = jacobian
        .map(|j| {
            let w = weight.as_ref().map(|(_, gamma, d)| (gamma, d));
            jacobians(model, Coordinates::Platform, &state, w, j)
        })
        .transpose()?;
    Ok(PlatformOutput {
        gravity: weight.map(|w| w.0),
        jacobians,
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
    jacobian: Option<&mut DynamicsJacobian>,
) -> Result<Output, String> {
    let Some(set) = model.layout().independent() else {
        return Err(format!(
            "{}; use --coordinates platform",
            ModelError::NoIndependentSet
        ));
    };
    let independent: Vec<String> = set.iter().map(|j| j.to_string()).collect();
    let rates_are = format!("theta_dot_a = [{}]", independent.join(", "));
    let state = parse_state(line, model.layout().n(), &rates_are)?;
    model
        .evaluate(&state.psi, &state.rates, out)
        .map_err(|e| match e {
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
    let weight = state
        .g_body
        .map(|g| gravity(model, Coordinates::Joints, &state.psi, &g))
        .transpose()?;
    let jacobians = jacobian
        .map(|j| {
            let w = weight.as_ref().map(|(_, gamma, d)| (gamma, d));
            jacobians(model, Coordinates::Joints, &state, w, j)
        })
        .transpose()?;
    Ok(Output {
        gravity: weight.map(|w| w.0),
        jacobians,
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
pub fn run(args: Args) -> anyhow::Result<()> {
    let model = load(&args.vehicle, args.backend.into())?;
    let model = model.as_ref();
    let units = model.layout().n();
    let (coordinates, with_jacobians) = (args.coordinates, args.jacobians);
    super::stream::json_lines_parallel(
        args.threads.unwrap_or_else(available_threads),
        || {
            (
                Evaluation::new(units),
                PlatformEvaluation::new(units),
                DynamicsJacobian::new(units),
            )
        },
        |(out, platform, jacobian), number, text| {
            let j = with_jacobians.then_some(jacobian);
            let json = match coordinates {
                Coordinates::Joints => {
                    evaluate_line(model, number, text, out, j).map(|o| serde_json::to_string(&o))
                }
                Coordinates::Platform => evaluate_platform_line(model, number, text, platform, j)
                    .map(|o| serde_json::to_string(&o)),
            }?;
            json.map_err(|e| format!("cannot write JSON: {e}"))
        },
        |number, e| format!("line {number}: {e}"),
    )
}
