//! What every part of the module shares: the exception of a singular state, the ValueError of
//! a library error, and the models loaded once per vehicle and backend.

use std::sync::Mutex;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    wmr,
    SingularError,
    pyo3::exceptions::PyValueError,
    "A state at which the model is singular or ill-conditioned: J_b (docs/model.md §4) has \
     no usable inverse for the vehicle's independent joints, so the joint-coordinate \
     functions are undefined there. A subclass of ValueError; the platform coordinates \
     (coordinates=\"platform\") have no singular state."
);

/// A model loaded once per vehicle and backend and kept for the life of the process, so
/// that a `Vehicle` can hand `&'static dyn Model` to the threads of a batch.
struct Loaded {
    backend: wmr::backend::Backend,
    vehicle: wmr_derive::Vehicle,
    model: &'static dyn wmr_model::Model,
}

/// Every model loaded so far: loading the same vehicle again on the same backend reuses it.
static LOADED: Mutex<Vec<Loaded>> = Mutex::new(Vec::new());

/// The model of `vehicle` (read from `spec`) on `backend`, loaded once.
pub fn model_for(
    spec: &str,
    vehicle: &wmr_derive::Vehicle,
    backend: wmr::backend::Backend,
) -> PyResult<&'static dyn wmr_model::Model> {
    let mut loaded = LOADED.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(l) = loaded
        .iter()
        .find(|l| l.backend == backend && &l.vehicle == vehicle)
    {
        return Ok(l.model);
    }
    let model = wmr::backend::load(spec, backend).map_err(value_error)?;
    let model: &'static dyn wmr_model::Model = Box::leak(model);
    loaded.push(Loaded {
        backend,
        vehicle: vehicle.clone(),
        model,
    });
    Ok(model)
}

/// A library error as a ValueError carrying its message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}
