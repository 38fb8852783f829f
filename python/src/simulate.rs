//! `wmr.simulate`, `wmr.plan` and `wmr.traction`: the simulator, the planner and the contact
//! analysis, their results keyed as the program's CSV columns and summary.json.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wmr::loads::contact::{contacts, ContactModel};
use wmr::loads::distribute::Distribution;
use wmr::manoeuvre::{Ground, Manoeuvre};
use wmr::output;
use wmr::plan::{output as plan_output, plan_with, PlanModel};
use wmr::sim::coordinates::CoordinateChoice;
use wmr::sim::run::OpenLoops;
use wmr::sim::Options;

use crate::batch::{self, count, rows, Failure, Field};
use crate::vehicle::Vehicle;

/// The manoeuvre: the paper's (docs/model.md §8) when None or `"paper"`, else a file.
fn manoeuvre(path: Option<&str>) -> PyResult<Manoeuvre> {
    match path {
        None => Ok(Manoeuvre::paper()),
        Some("paper") if !std::path::Path::new("paper").exists() => Ok(Manoeuvre::paper()),
        Some(p) => Manoeuvre::from_file(p).map_err(crate::shared::value_error),
    }
}

/// The manoeuvre's ground with `slope` and `downhill` (degrees) in place of its own where
/// given, as the program's `--slope` and `--downhill` (docs/model.md §19).
fn ground(slope: Option<f64>, downhill: Option<f64>, file: &Ground) -> PyResult<Ground> {
    if slope.is_none() && downhill.is_none() {
        return Ok(*file);
    }
    Ground::from_degrees(
        slope.unwrap_or(file.slope_degrees()),
        downhill.unwrap_or(file.downhill_degrees()),
    )
    .map_err(crate::shared::value_error)
}

/// simulate(vehicle, manoeuvre=None, *, slope=None, downhill=None, dt=0.1, kp=25.0, kd=10.0, rtol=1e-10, atol=1e-11, coordinates="auto", distribution="minimum-norm", open_loop="both", parallel=True) -> dict
///
/// Runs a manoeuvre as ``wmr simulate`` does (docs/model.md §8, §10, §12, §19): inverse
/// kinematics and dynamics at every sample, the split over the 2n motors, then forward
/// dynamics closed loop (computed torque) and open loop, and the linearised growth rate.
///
/// vehicle: a :class:`Vehicle`. manoeuvre: the path of a manoeuvre file (TOML,
/// manoeuvres/), default the paper's (a circle of 1 m, the heading turning once in 60 s).
/// slope, downhill: degrees, override the file's ``[ground]``. dt: sample interval, s. kp
/// (1/s^2), kd (1/s): the computed-torque gains. rtol, atol: the forward integration's
/// tolerances. coordinates: ``"auto"``, ``"joints"`` or ``"platform"``. distribution:
/// ``"minimum-norm"``, ``"weighted"`` (by the motors' torque limits) or ``"traction"``.
/// open_loop: ``"generalized"``, ``"motors"`` or ``"both"``. parallel: the closed and open
/// loops on threads of their own (the results are the same).
///
/// Returns a dict whose keys are the columns of timeseries.csv, each an (N,) float array
/// over the N samples (``t`` s, ``X``, ``Y`` m, ``beta``, ``theta_i``, ``psi_i`` rad, rates
/// rad/s, ``tau_*`` N m, ``f_long_i`` N, ...; NaN where the CSV cell is empty, after a forward
/// run stopped), plus ``"summary"``: summary.json as a dict (without the program's own
/// wall times of plots and views), and ``"failure"``: None, or why a forward run failed (the
/// program then exits with an error after writing the same files). A setup error (bad
/// manoeuvre file, options) is a ValueError. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (vehicle, manoeuvre = None, *, slope = None, downhill = None, dt = 0.1, kp = 25.0, kd = 10.0, rtol = 1e-10, atol = 1e-11, coordinates = "auto", distribution = "minimum-norm", open_loop = "both", parallel = true))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, Vehicle>,
    manoeuvre: Option<&str>,
    slope: Option<f64>,
    downhill: Option<f64>,
    dt: f64,
    kp: f64,
    kd: f64,
    rtol: f64,
    atol: f64,
    coordinates: &str,
    distribution: &str,
    open_loop: &str,
    parallel: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let data = vehicle.data();
    let mut m = self::manoeuvre(manoeuvre)?;
    m.ground = ground(slope, downhill, &m.ground)?;
    let coordinates = match coordinates {
        "auto" => CoordinateChoice::Auto,
        "joints" => CoordinateChoice::Joints,
        "platform" => CoordinateChoice::Platform,
        other => {
            return Err(PyValueError::new_err(format!(
                "coordinates must be \"auto\", \"joints\" or \"platform\", got {other:?}"
            )))
        }
    };
    let distribution = match distribution {
        "minimum-norm" => Distribution::MinimumNorm,
        "weighted" => Distribution::Weighted(
            data.torque_limits()
                .iter()
                .map(|l| l.unwrap_or(1.0).powi(2))
                .collect(),
        ),
        "traction" => Distribution::Traction,
        other => {
            return Err(PyValueError::new_err(format!(
                "distribution must be \"minimum-norm\", \"weighted\" or \"traction\", got {other:?}"
            )))
        }
    };
    let open_loops = match open_loop {
        "generalized" => OpenLoops::Generalized,
        "motors" => OpenLoops::Motors,
        "both" => OpenLoops::Both,
        other => {
            return Err(PyValueError::new_err(format!(
                "open_loop must be \"generalized\", \"motors\" or \"both\", got {other:?}"
            )))
        }
    };
    let options = Options {
        dt,
        rtol,
        atol,
        kp,
        kd,
        coordinates,
        distribution,
        open_loops,
        parallel,
        ..Options::default()
    };
    let (model, backend) = (vehicle.model(), vehicle.backend_name());
    let run = py.detach(|| {
        wmr::sim::simulate(model, data, &m, &options, &mut |_, _| {}).map(|sim| {
            let csv = output::csv(&sim);
            let summary = output::summary(&sim, backend);
            let failure = sim.failure().map(|e| e.to_string());
            (csv, summary, failure)
        })
    });
    let (csv, summary, failure) = run.map_err(crate::shared::value_error)?;
    let d = PyDict::new(py);
    crate::table::csv_columns(py, &csv, &[], &d)?;
    d.set_item("summary", crate::table::json(py, &summary)?)?;
    d.set_item("failure", failure)?;
    Ok(d)
}

/// plan(vehicle, manoeuvre=None, *, samples=400, model="full", slope=None, downhill=None) -> dict
///
/// The fastest rest-to-rest timing of a manoeuvre's path that no wheel slips on and no motor
/// or rate limit is exceeded, as ``wmr plan`` (docs/model.md §20): one second-order cone
/// program over ``samples`` intervals uniform in arc length.
///
/// vehicle: a :class:`Vehicle` whose file has the traction keys (heights, friction, torque
/// limits). manoeuvre: a manoeuvre file's path, default the paper's. model: ``"full"`` or
/// ``"point-mass"`` (the common planner's model, then evaluated in the full model). slope,
/// downhill: degrees, override the file's ``[ground]``.
///
/// Returns a dict whose keys are the columns of plan.csv, each an (K+1,) float array over
/// the grid points (``s``, ``t`` s, ``sdot`` 1/s, ``sddot`` 1/s^2, the pose, ``psi_i`` rad,
/// the twist and its derivative, joint rates rad/s, motor torques N m, ``normal_i`` N,
/// ``util_i``), but ``binding``: a list of strings (the constraints binding at each point,
/// separated by ``;``); plus ``"summary"`` (summary.json as a dict) and ``"planned"`` (the
/// retimed run as manoeuvre-file text, planned.toml). A vehicle or manoeuvre the planner
/// cannot take is a ValueError with the library's message.
#[pyfunction]
#[pyo3(signature = (vehicle, manoeuvre = None, *, samples = wmr::plan::DEFAULT_INTERVALS, model = "full", slope = None, downhill = None))]
pub fn plan<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, Vehicle>,
    manoeuvre: Option<&str>,
    samples: usize,
    model: &str,
    slope: Option<f64>,
    downhill: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let data = vehicle.data();
    let mut m = self::manoeuvre(manoeuvre)?;
    m.ground = ground(slope, downhill, &m.ground)?;
    let which = match model {
        "full" => PlanModel::Full,
        "point-mass" => PlanModel::PointMass,
        other => {
            return Err(PyValueError::new_err(format!(
                "model must be \"full\" or \"point-mass\", got {other:?}"
            )))
        }
    };
    let engine = vehicle.model();
    let run = py.detach(|| -> Result<_, String> {
        let p = plan_with(engine, data, &m, samples, which).map_err(|e| e.to_string())?;
        let limits = data.torque_limits();
        let summary = plan_output::summary(&p, (&data.name, &limits), &m.name, &m.ground);
        let planned = p.manoeuvre(&m).map_err(|e| e.to_string())?.to_toml();
        Ok((plan_output::csv(&p, data.n()), summary, planned))
    });
    let (csv, summary, planned) = run.map_err(PyValueError::new_err)?;
    let d = PyDict::new(py);
    crate::table::csv_columns(py, &csv, &["binding"], &d)?;
    d.set_item("summary", crate::table::json(py, &summary)?)?;
    d.set_item("planned", planned)?;
    Ok(d)
}

/// traction(vehicle, psi, twist, twist_dot, torques, *, slope=0.0, downhill=0.0, beta=0.0) -> dict
///
/// Contact forces, normal loads and friction utilisation of every wheel for a motion and the
/// 2n motor torques (docs/model.md §12, §19), as the simulator's contact columns.
///
/// psi: (n,) or (N, n) steering angles, rad. twist: (3,) or (N, 3), t_a = [w rad/s, v_Cx,
/// v_Cy m/s]; twist_dot: its B-component derivative, rad/s^2 and m/s^2. torques: (2n,) or
/// (N, 2n) motor torques in canonical order, N m (net of damping as the motors give them).
/// slope, downhill: the ground's slope and the direction it descends towards, degrees;
/// beta: the heading, rad, a number or (N,) (it matters only on a slope).
///
/// Returns the CSV's contact columns ``f_long_i``, ``f_lat_i`` (N, along u_i and e_i),
/// ``normal_i`` (N) and ``util_i`` (|F_i| / (mu_i N_i); inf where the wheel lifts off),
/// i = 1..n, each a float (one state) or an (N,) array. A vehicle file without the
/// traction keys, or wheel centres on one line, is a ValueError.
#[pyfunction]
#[pyo3(signature = (vehicle, psi, twist, twist_dot, torques, *, slope = 0.0, downhill = 0.0, beta = None))]
#[allow(clippy::too_many_arguments)]
pub fn traction<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, Vehicle>,
    psi: &Bound<'py, PyAny>,
    twist: &Bound<'py, PyAny>,
    twist_dot: &Bound<'py, PyAny>,
    torques: &Bound<'py, PyAny>,
    slope: f64,
    downhill: f64,
    beta: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let data = vehicle.data();
    let n = data.n();
    let contact = ContactModel::new(data).map_err(crate::shared::value_error)?;
    let ground = Ground::from_degrees(slope, downhill).map_err(crate::shared::value_error)?;
    let psi = rows(psi, "psi", n)?;
    let (twist, twist_dot) = (rows(twist, "twist", 3)?, rows(twist_dot, "twist_dot", 3)?);
    let torques = rows(torques, "torques", 2 * n)?;
    let beta = match beta.filter(|b| !b.is_none()) {
        None => batch::Rows::zeros(1),
        Some(b) => batch::numbers(b, "beta")?,
    };
    let (states, batched) = count(&[
        ("psi", &psi),
        ("twist", &twist),
        ("twist_dot", &twist_dot),
        ("torques", &torques),
        ("beta", &beta),
    ])?;
    let fields: Vec<Field> = ["f_long", "f_lat", "normal", "util"]
        .iter()
        .map(|q| Field::new(q, &[n]))
        .collect();
    let flat = batch::evaluate_fields(
        py,
        states,
        &batch::sizes(&fields),
        batched,
        || (),
        |_, k, out| {
            let units = contact
                .units_on_slope(
                    psi.row(k),
                    &twist.row3(k),
                    &twist_dot.row3(k),
                    &ground,
                    beta.row(k)[0],
                )
                .ok_or_else(|| {
                    Failure::value(
                        "the wheel centres are on one line: the normal loads are undetermined \
                         (docs/model.md §12)",
                    )
                })?;
            let c = contacts(&units, torques.row(k));
            for (q, column) in out.chunks_mut(n).enumerate() {
                for (slot, c) in column.iter_mut().zip(&c) {
                    *slot = [c.f_long, c.f_lat, c.normal, c.util][q];
                }
            }
            Ok(())
        },
    )?;
    let arrays = batch::split(py, &fields, flat, states, batched)?;
    let d = PyDict::new(py);
    let names = wmr::output::contact::header(n);
    for (q, a) in arrays.iter().enumerate() {
        for i in 0..n {
            let column = if batched {
                a.get_item((pyo3::types::PySlice::full(py), i))?
            } else {
                a.get_item(i)?
            };
            d.set_item(&names[q * n + i], column)?;
        }
    }
    Ok(d)
}
