//! `deorbit._deorbit`: the Python extension (PyO3, abi3 from Python 3.9). The Python package
//! `deorbit` (`python/deorbit/__init__.py`) wraps it; its docstrings and type stubs are the API's
//! documentation. Everything here converts: Python values to the library's inputs (with clear
//! `ValueError`s for wrong shapes), the library's errors to the package's exception classes, and
//! results to dicts and numpy arrays. No physics is written here.
//!
//! Modules: `errors` (the exception classes), `convert` (values in and out), `scenario`
//! (`Scenario`, `design`), `robust` (`design_robust`), `run` (`simulate`, `RunResult`, `Trace`), `simulation`
//! (`Simulation`, the Python controller), `chaser` (`Chaser`); `fixtures` only with the
//! `test-fixtures` feature.

mod chaser;
mod convert;
mod errors;
#[cfg(feature = "test-fixtures")]
mod fixtures;
mod robust;
mod run;
mod scenario;
mod simulation;

use pyo3::prelude::*;

use chaser::Chaser;
use errors::{Error, ModelError, ScenarioError, SimulationError};
use run::{RunResult, Trace};
use scenario::Scenario;
use simulation::Simulation;

#[pymodule]
fn _deorbit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(scenario::design, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(robust::design_robust, m)?)?;
    #[cfg(feature = "test-fixtures")]
    m.add_function(wrap_pyfunction!(fixtures::joint_pd_simulation, m)?)?;
    m.add_class::<Scenario>()?;
    m.add_class::<Trace>()?;
    m.add_class::<RunResult>()?;
    m.add_class::<Simulation>()?;
    m.add_class::<Chaser>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
