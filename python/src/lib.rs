//! The `wmr` Python package's native module `wmr._wmr`: the vehicle models, the controller
//! kinematics and odometry, the simulator, the planner and the traction analysis of the `wmr`
//! library on NumPy arrays. Batches of states are evaluated in Rust on every core with the GIL
//! released. The Python side (`python/wmr/`) re-exports everything and adds type stubs.

use pyo3::prelude::*;

mod batch;
mod shared;
mod simulate;
mod table;
mod vehicle;

/// The names of the bundled vehicles, whose generated closed-form models are compiled into
/// this package (e.g. ``["carrier6", "paper", "tricycle"]``). Any of them, or the path of any
/// vehicle file, can be given to :class:`Vehicle`.
#[pyfunction]
fn vehicles() -> Vec<String> {
    wmr_generated::NAMES.iter().map(|s| s.to_string()).collect()
}

/// The native module; `wmr/__init__.py` re-exports it.
#[pymodule]
fn _wmr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(vehicles, m)?)?;
    m.add_class::<vehicle::Vehicle>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::plan, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::traction, m)?)?;
    m.add("SingularError", m.py().get_type::<shared::SingularError>())?;
    m.add(
        "DEFAULT_SLIP_THRESHOLD",
        wmr::controller::DEFAULT_SLIP_THRESHOLD,
    )?;
    Ok(())
}
