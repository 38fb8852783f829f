//! `wmr.Vehicle`: one vehicle's model on either backend, evaluated on NumPy arrays.

use nalgebra::Vector3;
use numpy::{PyArray, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use wmr::backend::{self, Backend, Source};
use wmr::controller::{Branch, Kinematics, Odometry};
use wmr::reference::kinematics::condition_number;
use wmr::reference::COND_LIMIT;
use wmr::sim::coordinates::Coordinates;
use wmr::sim::dynamics::ForwardAccelerations;
use wmr_model::{
    DynamicsJacobian, DynamicsTerms, Evaluation, Model, ModelError, PlatformEvaluation,
    PlatformTerms,
};

use crate::batch::{self, count, rows, Failure, Field, Rows, Writer};

/// The generalized speeds a function is asked in: `"joints"` (theta_dot_a, the vehicle
/// file's independent joint rates, docs/model.md §3) or `"platform"` (t_a = [w, v_Cx, v_Cy],
/// §10).
pub fn coordinates(text: &str) -> PyResult<Coordinates> {
    match text {
        "joints" => Ok(Coordinates::Joints),
        "platform" => Ok(Coordinates::Platform),
        other => Err(PyValueError::new_err(format!(
            "coordinates must be \"joints\" or \"platform\", got {other:?}"
        ))),
    }
}

/// A wheeled mobile robot: its model (generated closed form or numeric reference), kinematics
/// and dynamics on NumPy arrays.
///
/// ``vehicle`` is a bundled vehicle's name (see :func:`wmr.vehicles`, e.g. ``"paper"``) or the
/// path of a vehicle file (TOML, SI units, docs/vehicle-file.md). A bundled name uses its
/// generated closed-form model and any file the numeric reference; ``backend="reference"``
/// forces the reference for a bundled vehicle, ``backend="generated"`` asks for the compiled
/// model of a file that describes a bundled vehicle exactly. An unknown name or a bad file is
/// a ValueError carrying the library's message (the file, line and field).
///
/// Conventions (docs/model.md): angles in rad, rates in rad/s, lengths in m, torques in N m,
/// forces in N. ``psi`` holds the n steering angles in unit order. In joint coordinates the
/// rates are theta_dot_a, the three independent joint rates in the order of
/// :attr:`independent`; in platform coordinates they are the twist t_a = [w (rad/s), v_Cx,
/// v_Cy (m/s)] in platform axes. All 2n joints (and motors) are in canonical order
/// theta_1, psi_1, ..., theta_n, psi_n.
///
/// Every evaluation takes one state (``psi`` of shape (n,), rates (3,)) or a batch (``psi``
/// (N, n), rates (N, 3)) and returns the results with the same leading N, or none for one
/// state; an input given as one state goes with every state of a batch. Batches run on every
/// core with the GIL released. Bad shapes, NaN or inf raise ValueError; a singular state
/// raises :class:`wmr.SingularError` (a ValueError) naming the state's index in the batch.
#[pyclass(frozen, module = "wmr", name = "Vehicle")]
pub struct Vehicle {
    spec: String,
    vehicle: wmr_derive::Vehicle,
    model: &'static dyn Model,
    backend: Backend,
    kinematics: Kinematics,
    damping: Vec<f64>,
}

impl Vehicle {
    /// The vehicle file's data.
    pub fn data(&self) -> &wmr_derive::Vehicle {
        &self.vehicle
    }

    /// The model.
    pub fn model(&self) -> &'static dyn Model {
        self.model
    }

    /// The backend's name.
    pub fn backend_name(&self) -> &'static str {
        match self.backend {
            Backend::Generated => "generated",
            Backend::Reference => "reference",
        }
    }

    fn n(&self) -> usize {
        self.vehicle.n()
    }

    fn psi(&self, obj: &Bound<'_, PyAny>) -> PyResult<Rows> {
        rows(obj, "psi", self.n())
    }

    /// An error for joint coordinates on a vehicle whose file names no independent set.
    fn check_coordinates(&self, c: Coordinates) -> PyResult<()> {
        if c == Coordinates::Joints && self.model.layout().independent().is_none() {
            return Err(PyValueError::new_err(format!(
                "{}; use coordinates=\"platform\"",
                ModelError::NoIndependentSet
            )));
        }
        Ok(())
    }

    fn optional(
        obj: Option<&Bound<'_, PyAny>>,
        what: &str,
        width: usize,
    ) -> PyResult<Option<Rows>> {
        obj.filter(|o| !o.is_none())
            .map(|o| rows(o, what, width))
            .transpose()
    }
}

/// The weight's generalized force of one state (docs/model.md §19): gamma and d gamma / d psi.
fn weight(
    model: &dyn Model,
    c: Coordinates,
    psi: &[f64],
    g: &[f64; 2],
) -> Result<(Vector3<f64>, nalgebra::DMatrix<f64>), Failure> {
    Ok(match c {
        Coordinates::Joints => model.gravity_jacobian(psi, g)?,
        Coordinates::Platform => model.platform_gravity_jacobian(psi, g)?,
    })
}

/// One state's joint-coordinate evaluation (docs/model.md §9) in `eval`'s order, with
/// cond(J_b); a `Singular` failure beyond `COND_LIMIT` as `wmr eval` reports it.
fn write_joint(
    model: &dyn Model,
    psi: &[f64],
    rates: &[f64; 3],
    e: &mut Evaluation,
    w: &mut Writer,
) -> Result<(), Failure> {
    model.evaluate(psi, rates, e)?;
    let cond = condition_number(&e.j_b);
    if cond.is_nan() || cond > COND_LIMIT {
        return Err(Failure::singular(format!(
            "singular or ill-conditioned state: {}",
            ModelError::IllConditioned {
                cond,
                limit: COND_LIMIT
            }
        )));
    }
    finite(
        e.j_a
            .iter()
            .chain(e.j_b.iter())
            .chain(e.g.iter())
            .chain(e.h.iter())
            .chain(e.tp.iter())
            .chain(e.tp_dot.iter())
            .chain(e.t.iter())
            .chain(e.t_dot.iter())
            .chain(e.inertia.iter())
            .chain(e.c.iter())
            .chain(e.c_rates.iter()),
    )?;
    w.matrix(&e.j_a);
    w.matrix(&e.j_b);
    w.matrix(&e.g);
    w.matrix(&e.h);
    w.matrix(&e.tp);
    w.matrix(&e.tp_dot);
    w.matrix(&e.t);
    w.matrix(&e.t_dot);
    w.matrix(&e.inertia);
    w.matrix(&e.c);
    w.numbers(e.c_rates.iter());
    w.number(cond);
    Ok(())
}

/// One state's platform-coordinate evaluation (docs/model.md §10) in `eval`'s order.
fn write_platform(
    model: &dyn Model,
    psi: &[f64],
    twist: &[f64; 3],
    e: &mut PlatformEvaluation,
    w: &mut Writer,
) -> Result<(), Failure> {
    model.platform_evaluate(psi, twist, e)?;
    finite(
        e.q.iter()
            .chain(e.t.iter())
            .chain(e.t_dot.iter())
            .chain(e.inertia.iter())
            .chain(e.c.iter())
            .chain(e.c_rates.iter()),
    )?;
    w.matrix(&e.q);
    w.matrix(&e.t);
    w.matrix(&e.t_dot);
    w.matrix(&e.inertia);
    w.matrix(&e.c);
    w.numbers(e.c_rates.iter());
    Ok(())
}

/// Whether every number is finite; else the overflow error of `wmr eval`.
fn finite<'a>(xs: impl IntoIterator<Item = &'a f64>) -> Result<(), Failure> {
    if xs.into_iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Failure::value(
            "the evaluation overflowed (non-finite results): the rates are too large",
        ))
    }
}

#[pymethods]
impl Vehicle {
    #[new]
    #[pyo3(signature = (vehicle, backend = None))]
    fn new(vehicle: &str, backend: Option<&str>) -> PyResult<Self> {
        let bundled = matches!(backend::resolve(vehicle), Source::Bundled(_));
        let backend = match backend {
            None if bundled => Backend::Generated,
            None => Backend::Reference,
            Some("generated") => Backend::Generated,
            Some("reference") => Backend::Reference,
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "backend must be \"generated\", \"reference\" or None, got {other:?}"
                )))
            }
        };
        let data = backend::vehicle(vehicle).map_err(crate::shared::value_error)?;
        let model = crate::shared::model_for(vehicle, &data, backend)?;
        Ok(Vehicle {
            spec: vehicle.to_string(),
            kinematics: Kinematics::new(&data),
            damping: data.damping(),
            vehicle: data,
            model,
            backend,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle({:?}, backend={:?})  # n = {} units",
            self.spec,
            self.backend_name(),
            self.n()
        )
    }

    /// The vehicle's name (the vehicle file's stem unless the file sets ``name``).
    #[getter]
    fn name(&self) -> &str {
        &self.vehicle.name
    }

    /// The vehicle file's one-line description.
    #[getter]
    fn description(&self) -> &str {
        &self.vehicle.description
    }

    /// What the vehicle was loaded from: the bundled name or the file's path as given.
    #[getter]
    fn source(&self) -> &str {
        &self.spec
    }

    /// ``"generated"`` (the closed-form code compiled in) or ``"reference"`` (the numeric
    /// reference, from any vehicle file at run time).
    #[getter]
    fn backend(&self) -> &'static str {
        self.backend_name()
    }

    /// The number of wheel units n.
    #[getter(n)]
    fn units(&self) -> usize {
        self.n()
    }

    /// The wheel units' names, in unit order (the order of ``psi``).
    #[getter]
    fn unit_names(&self) -> Vec<String> {
        self.model.layout().unit_names().to_vec()
    }

    /// The 2n joints in canonical order: ``["theta_1", "psi_1", ..., "theta_n", "psi_n"]``.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        (0..2 * self.n())
            .map(|j| wmr_model::Joint::from_canonical(j).to_string())
            .collect()
    }

    /// The 2n motors in canonical order, as the CSV columns name them: ``["tau_drive_1",
    /// "tau_steer_1", ...]``.
    #[getter]
    fn motor_names(&self) -> Vec<String> {
        (0..2 * self.n())
            .map(wmr::output::contact::motor_name)
            .collect()
    }

    /// The independent joints theta_dot_a of the joint coordinates, in the vehicle file's
    /// order (e.g. ``["theta_1", "theta_2", "psi_3"]``), or None where the file names none
    /// (then only ``coordinates="platform"`` works).
    #[getter]
    fn independent(&self) -> Option<Vec<String>> {
        self.model
            .layout()
            .independent()
            .map(|set| set.iter().map(|j| j.to_string()).collect())
    }

    /// The per-joint viscous damping coefficients in canonical order, N m s/rad.
    #[getter]
    fn damping(&self) -> Vec<f64> {
        self.damping.clone()
    }

    /// The motors' torque limits in canonical order, N m (None where the file gives none).
    #[getter]
    fn torque_limits(&self) -> Vec<Option<f64>> {
        self.vehicle.torque_limits()
    }

    /// evaluate(psi, rates, *, coordinates="joints", g_body=None) -> dict[str, ndarray]
    ///
    /// Every matrix of the model at the states, as ``wmr eval`` gives them (docs/model.md §9,
    /// §10, §19), keyed as its JSON: in joint coordinates ``Ja`` (2n-2, 3), ``Jb`` (2n-2,
    /// 2n-2), ``G`` (2n-2, 3), ``H`` (2, 3), ``Tp``, ``Tp_dot`` (3, 3), ``T``, ``T_dot``
    /// (6p, 3, p = 2n+1 bodies), ``I`` (3, 3, kg m^2 resp. the generalized inertia),
    /// ``C`` (3, 3), ``C_rates`` (3, C theta_dot_a) and ``cond_Jb`` (a number); in platform
    /// coordinates ``Q`` (2n, 3), ``T``, ``T_dot``, ``I``, ``C``, ``C_rates``.
    ///
    /// psi: (n,) or (N, n) steering angles, rad. rates: (3,) or (N, 3): theta_dot_a (rad/s)
    /// or t_a = [w rad/s, v_Cx m/s, v_Cy m/s]. g_body: (2,) or (N, 2), the in-plane gravity in
    /// platform axes on a slope, m/s^2; where given, ``Gamma`` (3, 2) and ``gamma`` (3) are
    /// added. A state with cond_Jb > 1e12 is singular (SingularError), as in ``wmr eval``.
    #[pyo3(signature = (psi, rates, *, coordinates = "joints", g_body = None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        coordinates: &str,
        g_body: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = self::coordinates(coordinates)?;
        self.check_coordinates(c)?;
        let (n, model) = (self.n(), self.model);
        let (psi, rates) = (self.psi(psi)?, rows(rates, "rates", 3)?);
        let g = Self::optional(g_body, "g_body", 2)?;
        let mut inputs = vec![("psi", &psi), ("rates", &rates)];
        if let Some(g) = &g {
            inputs.push(("g_body", g));
        }
        let (states, batched) = count(&inputs)?;
        let (m, p) = (2 * n - 2, 2 * n + 1);
        let mut fields = match c {
            Coordinates::Joints => vec![
                Field::new("Ja", &[m, 3]),
                Field::new("Jb", &[m, m]),
                Field::new("G", &[m, 3]),
                Field::new("H", &[2, 3]),
                Field::new("Tp", &[3, 3]),
                Field::new("Tp_dot", &[3, 3]),
                Field::new("T", &[6 * p, 3]),
                Field::new("T_dot", &[6 * p, 3]),
                Field::new("I", &[3, 3]),
                Field::new("C", &[3, 3]),
                Field::new("C_rates", &[3]),
                Field::new("cond_Jb", &[]),
            ],
            Coordinates::Platform => vec![
                Field::new("Q", &[2 * n, 3]),
                Field::new("T", &[6 * p, 3]),
                Field::new("T_dot", &[6 * p, 3]),
                Field::new("I", &[3, 3]),
                Field::new("C", &[3, 3]),
                Field::new("C_rates", &[3]),
            ],
        };
        if g.is_some() {
            fields.push(Field::new("Gamma", &[3, 2]));
            fields.push(Field::new("gamma", &[3]));
        }
        let flat = batch::evaluate_fields(
            py,
            states,
            &batch::sizes(&fields),
            batched,
            || (Evaluation::new(n), PlatformEvaluation::new(n)),
            |(joint, platform), k, out| {
                let (psi, rates) = (psi.row(k), rates.row3(k));
                let mut w = Writer::new(out);
                match c {
                    Coordinates::Joints => write_joint(model, psi, &rates, joint, &mut w)?,
                    Coordinates::Platform => write_platform(model, psi, &rates, platform, &mut w)?,
                }
                if let Some(g) = &g {
                    let map = match c {
                        Coordinates::Joints => model.gravity(psi)?,
                        Coordinates::Platform => model.platform_gravity(psi)?,
                    };
                    let (gamma, _) = weight(model, c, psi, &g.row2(k))?;
                    w.matrix(&map);
                    w.numbers(gamma.iter());
                }
                Ok(())
            },
        )?;
        batch::dict(py, &fields, flat, states, batched)
    }

    /// dynamics(psi, rates, *, coordinates="joints") -> dict[str, ndarray]
    ///
    /// What one forward-dynamics step needs (docs/model.md §5, §10). Joint coordinates
    /// (rates = theta_dot_a, rad/s): ``G`` (2n-2, 3, theta_dot_b = G theta_dot_a), ``Tp`` (3,
    /// 3, t_a = Tp theta_dot_a), ``I`` (3, 3, the generalized inertia of (28)) and ``C_rates``
    /// (3, C theta_dot_a, N m). Platform coordinates (rates = t_a = [w rad/s, v_Cx, v_Cy
    /// m/s]): ``Q`` (2n, 3, all joint rates q_dot = Q t_a), ``I`` (3, 3, I_P) and ``C_rates``
    /// (3, C_P t_a). psi: (n,) or (N, n), rad; rates: (3,) or (N, 3).
    #[pyo3(signature = (psi, rates, *, coordinates = "joints"))]
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (fields, flat, states, batched) = self.dynamics_terms(py, psi, rates, coordinates)?;
        batch::dict(py, &fields, flat, states, batched)
    }

    /// inertia_and_c_rates(psi, rates, *, coordinates="joints") -> tuple[ndarray, ndarray]
    ///
    /// The generalized inertia I (3, 3, or (N, 3, 3)) and C times the rates (3, or (N, 3)) of
    /// the equation of motion I qdd = C rates + tau (docs/model.md §5 eq. 28, 32; §10 in
    /// platform coordinates). Joint coordinates: rates = theta_dot_a (rad/s), I in the units
    /// of the joint rates (kg m^2), C theta_dot_a in N m. Platform coordinates: rates = t_a =
    /// [w rad/s, v_Cx, v_Cy m/s], I_P and C_P t_a. psi: (n,) or (N, n), rad.
    #[pyo3(signature = (psi, rates, *, coordinates = "joints"))]
    fn inertia_and_c_rates<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (fields, flat, states, batched) = self.dynamics_terms(py, psi, rates, coordinates)?;
        let arrays = batch::split(py, &fields, flat, states, batched)?;
        let last = arrays.len();
        PyTuple::new(py, [arrays[last - 2].clone(), arrays[last - 1].clone()])
    }

    /// accelerations(psi, rates, tau=None, *, coordinates="joints", g_body=None) -> ndarray
    ///
    /// The forward dynamics: the generalized accelerations (3, or (N, 3)) under generalized
    /// forces tau, with the vehicle's joint damping (docs/model.md §5 eq. 33, §10, §16).
    /// Joint coordinates: theta_ddot_a (rad/s^2) for rates theta_dot_a (rad/s) and tau (N m)
    /// on the independent joints. Platform coordinates: t_a_dot = [w_dot rad/s^2, v_Cx_dot,
    /// v_Cy_dot m/s^2] for the twist t_a = [w, v_Cx, v_Cy] (WPILib and ROS order the same
    /// three as v_x, v_y, w) and the platform force tau_P = [N m, N, N]. tau: (3,) or (N,
    /// 3), default 0. g_body: (2,) or (N, 2), in-plane gravity in platform axes on a slope,
    /// m/s^2 (docs/model.md §19), default level ground. These are the accelerations the simulator
    /// integrates (``wmr.sim.dynamics.ForwardAccelerations``).
    #[pyo3(signature = (psi, rates, tau = None, *, coordinates = "joints", g_body = None))]
    fn accelerations<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
        coordinates: &str,
        g_body: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self::coordinates(coordinates)?;
        self.check_coordinates(c)?;
        let (psi, rates) = (self.psi(psi)?, rows(rates, "rates", 3)?);
        let tau = Self::optional(tau, "tau", 3)?.unwrap_or_else(|| Rows::zeros(3));
        let g = Self::optional(g_body, "g_body", 2)?.unwrap_or_else(|| Rows::zeros(2));
        let (states, batched) = count(&[
            ("psi", &psi),
            ("rates", &rates),
            ("tau", &tau),
            ("g_body", &g),
        ])?;
        let (model, damping) = (self.model, &self.damping);
        let flat = batch::evaluate(
            py,
            states,
            3,
            batched,
            || ForwardAccelerations::in_coordinates(c, model, damping),
            |forward, k, out| {
                let tau = Vector3::from(tau.row3(k));
                let a =
                    forward.accelerations_on_slope(psi.row(k), &rates.row3(k), &tau, &g.row2(k))?;
                finite(a.iter())?;
                out.copy_from_slice(a.as_slice());
                Ok(())
            },
        )?;
        batch::array(py, flat, states, &[3], batched)
    }

    /// jacobians(psi, rates, tau=None, *, coordinates="joints", g_body=None) -> dict
    ///
    /// The forward dynamics and its Jacobians (docs/model.md §13), as ``wmr eval
    /// --jacobians``: ``qdd`` (3; theta_ddot_a rad/s^2, or t_a_dot in platform coordinates),
    /// ``dqdd_dpsi`` (3, n; per rad), ``dqdd_drates`` (3, 3; per unit of rate) and
    /// ``dqdd_dtau`` (3, 3; = I^-1, resp. I_P^-1), damping included. tau: (3,) or (N, 3),
    /// the generalized force (N m, or tau_P), default 0. g_body: (2,) or (N, 2), m/s^2: on a
    /// slope the weight's force gamma joins tau and its derivative dqdd_dpsi (§19).
    #[pyo3(signature = (psi, rates, tau = None, *, coordinates = "joints", g_body = None))]
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
        coordinates: &str,
        g_body: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = self::coordinates(coordinates)?;
        self.check_coordinates(c)?;
        let (n, model) = (self.n(), self.model);
        let (psi, rates) = (self.psi(psi)?, rows(rates, "rates", 3)?);
        let tau = Self::optional(tau, "tau", 3)?.unwrap_or_else(|| Rows::zeros(3));
        let g = Self::optional(g_body, "g_body", 2)?;
        let mut inputs = vec![("psi", &psi), ("rates", &rates), ("tau", &tau)];
        if let Some(g) = &g {
            inputs.push(("g_body", g));
        }
        let (states, batched) = count(&inputs)?;
        let fields = [
            Field::new("qdd", &[3]),
            Field::new("dqdd_dpsi", &[3, n]),
            Field::new("dqdd_drates", &[3, 3]),
            Field::new("dqdd_dtau", &[3, 3]),
        ];
        let flat = batch::evaluate_fields(
            py,
            states,
            &batch::sizes(&fields),
            batched,
            || DynamicsJacobian::new(n),
            |j, k, out| {
                let (psi, rates) = (psi.row(k), rates.row3(k));
                let mut tau = tau.row3(k);
                let w = g
                    .as_ref()
                    .map(|g| weight(model, c, psi, &g.row2(k)))
                    .transpose()?;
                if let Some((gamma, _)) = &w {
                    tau = [0, 1, 2].map(|i| tau[i] + gamma[i]);
                }
                let result = match c {
                    Coordinates::Joints => model.dynamics_jacobian(psi, &rates, &tau, j),
                    Coordinates::Platform => model.platform_dynamics_jacobian(psi, &rates, &tau, j),
                };
                result.map_err(|e| match e {
                    ModelError::NonFinite { what: "result", .. } => Failure::value(format!(
                        "the Jacobians overflowed ({e}): the rates or tau are too large"
                    )),
                    other => other.into(),
                })?;
                // qdd is linear in the forces: d qdd / d psi gains I^-1 d gamma / d psi.
                if let Some((_, d_gamma)) = &w {
                    j.dqdd_dpsi += j.dqdd_dtau * d_gamma;
                }
                let mut w = Writer::new(out);
                w.numbers(j.qdd.iter());
                w.matrix(&j.dqdd_dpsi);
                w.matrix(&j.dqdd_drates);
                w.matrix(&j.dqdd_dtau);
                Ok(())
            },
        )?;
        batch::dict(py, &fields, flat, states, batched)
    }

    /// gravity(psi, *, coordinates="joints") -> ndarray
    ///
    /// The weight's map Gamma (3, 2, or (N, 3, 2)) on a slope (docs/model.md §19): the
    /// generalized force of gravity is gamma = Gamma g_B, g_B the in-plane gravity in platform
    /// axes (m/s^2); in kg m (joint coordinates, gamma in N m) or kg resp. kg m (platform
    /// coordinates, Gamma_P: rows w, v_Cx, v_Cy). psi: (n,) or (N, n), rad.
    #[pyo3(signature = (psi, *, coordinates = "joints"))]
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self::coordinates(coordinates)?;
        self.check_coordinates(c)?;
        let psi = self.psi(psi)?;
        let (states, batched) = count(&[("psi", &psi)])?;
        let model = self.model;
        let flat = batch::evaluate(
            py,
            states,
            6,
            batched,
            || (),
            |_, k, out| {
                let map = match c {
                    Coordinates::Joints => model.gravity(psi.row(k))?,
                    Coordinates::Platform => model.platform_gravity(psi.row(k))?,
                };
                Writer::new(out).matrix(&map);
                Ok(())
            },
        )?;
        batch::array(py, flat, states, &[3, 2], batched)
    }

    /// q_matrix(psi) -> ndarray
    ///
    /// Q(psi) (2n, 3, or (N, 2n, 3)): all joint rates for a platform twist, q_dot = Q t_a,
    /// canonical joint order (docs/model.md §10, §11): the columns of w are dimensionless
    /// (rad/s per rad/s), those of v_Cx and v_Cy in rad/m (rad/s per m/s). psi: (n,) or
    /// (N, n), rad.
    fn q_matrix<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        let psi = self.psi(psi)?;
        let (states, batched) = count(&[("psi", &psi)])?;
        let kin = &self.kinematics;
        let flat = batch::evaluate(
            py,
            states,
            6 * n,
            batched,
            || vec![[0.0; 3]; 2 * n],
            |q, k, out| {
                kin.q_matrix(psi.row(k), q)?;
                Writer::new(out).numbers(q.iter().flatten());
                Ok(())
            },
        )?;
        batch::array(py, flat, states, &[2 * n, 3], batched)
    }

    /// joint_rates(psi, twist) -> ndarray
    ///
    /// All 2n joint rates (rad/s, canonical order; (2n,) or (N, 2n)) that a commanded
    /// platform twist t_a = [w rad/s, v_Cx m/s, v_Cy m/s] needs at steering angles psi (rad):
    /// q_dot = Q(psi) t_a (docs/model.md §11). twist: (3,) or (N, 3); psi: (n,) or (N, n).
    fn joint_rates<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        let (psi, twist) = (self.psi(psi)?, rows(twist, "twist", 3)?);
        let (states, batched) = count(&[("psi", &psi), ("twist", &twist)])?;
        let kin = &self.kinematics;
        let flat = batch::evaluate(
            py,
            states,
            2 * n,
            batched,
            || (),
            |_, k, out| Ok(kin.joint_rates(psi.row(k), &twist.row3(k), out)?),
        )?;
        batch::array(py, flat, states, &[2 * n], batched)
    }

    /// joint_accelerations(psi, twist, twist_dot) -> ndarray
    ///
    /// All 2n joint accelerations (rad/s^2, canonical order; (2n,) or (N, 2n)) for a twist
    /// t_a (rad/s, m/s) and its B-component derivative t_a_dot (rad/s^2, m/s^2):
    /// q_ddot = Q t_a_dot + Q_dot t_a (docs/model.md §11).
    fn joint_accelerations<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        twist_dot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        let psi = self.psi(psi)?;
        let (twist, twist_dot) = (rows(twist, "twist", 3)?, rows(twist_dot, "twist_dot", 3)?);
        let (states, batched) =
            count(&[("psi", &psi), ("twist", &twist), ("twist_dot", &twist_dot)])?;
        let kin = &self.kinematics;
        let flat = batch::evaluate(
            py,
            states,
            2 * n,
            batched,
            || (),
            |_, k, out| {
                Ok(kin.joint_accelerations(psi.row(k), &twist.row3(k), &twist_dot.row3(k), out)?)
            },
        )?;
        batch::array(py, flat, states, &[2 * n], batched)
    }

    /// steady_steering(twist, branch="forward", *, current=None) -> ndarray
    ///
    /// The steering angles psi (rad; (n,) or (N, n)) at which the twist t_a = [w rad/s,
    /// v_Cx, v_Cy m/s] keeps every steering rate zero (docs/model.md §11): on the chosen
    /// branch (``"forward"``: wheels rolling forwards, or ``"reverse"``), or, with
    /// ``current`` (n,) or (N, n) given, the solution nearest to the current angles (within
    /// pi of them). A twist that no steering can hold (|d_i w| > |v_A|) is a ValueError.
    #[pyo3(signature = (twist, branch = "forward", *, current = None))]
    fn steady_steering<'py>(
        &self,
        py: Python<'py>,
        twist: &Bound<'py, PyAny>,
        branch: &str,
        current: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        let branch = match branch {
            "forward" => Branch::Forward,
            "reverse" => Branch::Reverse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "branch must be \"forward\" or \"reverse\", got {other:?}"
                )))
            }
        };
        let twist = rows(twist, "twist", 3)?;
        let current = Self::optional(current, "current", n)?;
        let mut inputs = vec![("twist", &twist)];
        if let Some(c) = &current {
            inputs.push(("current", c));
        }
        let (states, batched) = count(&inputs)?;
        let kin = &self.kinematics;
        let flat = batch::evaluate(
            py,
            states,
            n,
            batched,
            || (),
            |_, k, out| {
                let t = twist.row3(k);
                match &current {
                    Some(c) => kin.steady_steering_nearest(&t, c.row(k), out),
                    None => kin.steady_steering(&t, branch, out),
                }
                .map_err(|e| Failure::value(e.to_string()))
            },
        )?;
        batch::array(py, flat, states, &[n], batched)
    }

    /// odometry(dt, psi, rates, *, slip_threshold=0.02, exclusion=True, pose=None) -> dict
    ///
    /// Slip-robust odometry over a recorded stream of N encoder samples (docs/model.md §11),
    /// as ``wmr odometry``: each sample's twist is the weighted least-squares fit to the
    /// measured joint rates, a unit whose residual exceeds ``slip_threshold`` (m/s) is
    /// flagged and (with ``exclusion``) left out of the fit, and the pose advances by the
    /// SE(2) exponential of the mean twist of consecutive samples.
    ///
    /// dt: seconds since the previous sample, a number or (N,) (the first is ignored; every
    /// other must be > 0). psi: (N, n) measured steering angles, rad. rates: (N, 2n) measured
    /// joint rates, rad/s, canonical order. pose: the initial [X m, Y m, beta rad], default 0.
    /// Returns the output keys of ``wmr odometry``: ``t`` (N,) s, ``twist`` (N, 3) [w rad/s,
    /// v_Cx, v_Cy m/s], ``twist_cov`` (N, 3, 3), ``pose`` (N, 3), ``residual`` (N, 2n) m/s
    /// and ``slip`` (N, n) booleans (unit i slipping). A bad sample (dt <= 0, a degenerate fit)
    /// is a ValueError naming it: unlike the stream, the arrays have no gaps.
    #[pyo3(signature = (dt, psi, rates, *, slip_threshold = wmr::controller::DEFAULT_SLIP_THRESHOLD, exclusion = true, pose = None))]
    #[allow(clippy::too_many_arguments)]
    fn odometry<'py>(
        &self,
        py: Python<'py>,
        dt: &Bound<'py, PyAny>,
        psi: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        slip_threshold: f64,
        exclusion: bool,
        pose: Option<[f64; 3]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.n();
        let (psi, rates) = (self.psi(psi)?, rows(rates, "rates", 2 * n)?);
        let (states, batched) = count(&[("psi", &psi), ("rates", &rates)])?;
        let dt = batch::numbers(dt, "dt")?;
        if dt.batched && dt.rows != states {
            return Err(PyValueError::new_err(format!(
                "dt has {} samples but psi and rates have {states}",
                dt.rows
            )));
        }
        let dt: Vec<f64> = (0..states).map(|k| dt.row(k)[0]).collect();
        let mut odometry = Odometry::from_kinematics(self.kinematics.clone())
            .with_slip_threshold(slip_threshold)
            .map_err(|e| PyValueError::new_err(format!("slip_threshold: {e}")))?
            .with_exclusion(exclusion);
        if let Some(p) = pose {
            odometry = odometry.with_pose(p).map_err(crate::shared::value_error)?;
        }
        let columns = py.detach(|| -> Result<_, (usize, String)> {
            let mut t = Vec::with_capacity(states);
            let mut twist = Vec::with_capacity(3 * states);
            let mut cov = Vec::with_capacity(9 * states);
            let mut poses = Vec::with_capacity(3 * states);
            let mut residual = Vec::with_capacity(2 * n * states);
            let mut slip: Vec<bool> = Vec::with_capacity(n * states);
            for (k, &dt) in dt.iter().enumerate() {
                let s = odometry
                    .update(dt, psi.row(k), rates.row(k))
                    .map_err(|e| (k, e.to_string()))?;
                t.push(s.t);
                twist.extend(s.twist);
                cov.extend(s.twist_cov.iter().flatten());
                poses.extend(s.pose);
                residual.extend(&s.residual);
                slip.extend(&s.slipping);
            }
            Ok((t, twist, cov, poses, residual, slip))
        });
        let (t, twist, cov, poses, residual, slip) = columns.map_err(|(k, e)| {
            PyValueError::new_err(if batched {
                format!("sample {k}: {e}")
            } else {
                e
            })
        })?;
        let d = PyDict::new(py);
        d.set_item("t", batch::array(py, t, states, &[], batched)?)?;
        d.set_item("twist", batch::array(py, twist, states, &[3], batched)?)?;
        d.set_item(
            "twist_cov",
            batch::array(py, cov, states, &[3, 3], batched)?,
        )?;
        d.set_item("pose", batch::array(py, poses, states, &[3], batched)?)?;
        d.set_item(
            "residual",
            batch::array(py, residual, states, &[2 * n], batched)?,
        )?;
        let dims: Vec<usize> = if batched { vec![states, n] } else { vec![n] };
        d.set_item(
            "slip",
            PyArray::from_vec(py, slip).reshape(dims.as_slice())?,
        )?;
        Ok(d)
    }
}

/// The fields of a batch, their buffers, the number of states and whether it is batched.
type Terms = (Vec<Field>, Vec<Vec<f64>>, usize, bool);

impl Vehicle {
    /// The terms of `dynamics` and `inertia_and_c_rates`: fields, flat results, states, batched.
    fn dynamics_terms(
        &self,
        py: Python<'_>,
        psi: &Bound<'_, PyAny>,
        rates: &Bound<'_, PyAny>,
        coordinates: &str,
    ) -> PyResult<Terms> {
        let c = self::coordinates(coordinates)?;
        self.check_coordinates(c)?;
        let (n, model) = (self.n(), self.model);
        let (psi, rates) = (self.psi(psi)?, rows(rates, "rates", 3)?);
        let (states, batched) = count(&[("psi", &psi), ("rates", &rates)])?;
        let fields = match c {
            Coordinates::Joints => vec![
                Field::new("G", &[2 * n - 2, 3]),
                Field::new("Tp", &[3, 3]),
                Field::new("I", &[3, 3]),
                Field::new("C_rates", &[3]),
            ],
            Coordinates::Platform => vec![
                Field::new("Q", &[2 * n, 3]),
                Field::new("I", &[3, 3]),
                Field::new("C_rates", &[3]),
            ],
        };
        let flat = batch::evaluate_fields(
            py,
            states,
            &batch::sizes(&fields),
            batched,
            || (DynamicsTerms::new(n), PlatformTerms::new(n)),
            |(joint, platform), k, out| {
                let (psi, rates) = (psi.row(k), rates.row3(k));
                let mut w = Writer::new(out);
                match c {
                    Coordinates::Joints => {
                        model.dynamics(psi, &rates, joint)?;
                        w.matrix(&joint.g);
                        w.matrix(&joint.tp);
                        w.matrix(&joint.inertia);
                        w.numbers(joint.c_rates.iter());
                    }
                    Coordinates::Platform => {
                        model.platform_dynamics(psi, &rates, platform)?;
                        w.matrix(&platform.q);
                        w.matrix(&platform.inertia);
                        w.numbers(platform.c_rates.iter());
                    }
                }
                Ok(())
            },
        )?;
        Ok((fields, flat, states, batched))
    }
}
