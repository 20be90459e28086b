//! The exception classes of the package and the conversions of errors to them.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(deorbit, Error, PyException, "Every error deorbit raises.");
pyo3::create_exception!(
    deorbit,
    ScenarioError,
    Error,
    "A scenario, a design or one of its values is refused (the message names the key)."
);
pyo3::create_exception!(
    deorbit,
    ModelError,
    Error,
    "A chaser model cannot be loaded or evaluated (URDF, link names, a state it cannot take)."
);
pyo3::create_exception!(
    deorbit,
    SimulationError,
    Error,
    "A run failed: it diverged, used up its budget, or its controller raised."
);

pub(crate) fn scenario_err(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

pub(crate) fn model_err(e: impl std::fmt::Display) -> PyErr {
    ModelError::new_err(e.to_string())
}
