//! `design_robust`: the robust design of an uncertainty set file and its certificate
//! (`docs/robust.md`), as the dict `robust.json` holds.

use std::path::PathBuf;

use pyo3::prelude::*;

use crate::convert::json_to_py;
use crate::errors::{Error, SimulationError, scenario_err};
use deorbit::robust::{RobustError, RobustSet, design_robust as run, robust_json, write_robust};

/// Searches the set at `path` for its robust design, certifies it and the scenario's own one
/// (`samples` space-filling points, the set's number unless given; the GIL is released), writes
/// `robust.json`, `margins.svg/png` and `robust_scenario.toml` into `out` if given (an unwritable
/// folder raises `Error`), and returns the dict `robust.json` holds.
#[pyfunction]
#[pyo3(signature = (path, out = None, samples = None))]
pub(crate) fn design_robust(
    py: Python<'_>,
    path: PathBuf,
    out: Option<PathBuf>,
    samples: Option<usize>,
) -> PyResult<Py<PyAny>> {
    let set = RobustSet::load(&path).map_err(robust_err)?;
    let result = py.detach(|| run(&set, (samples, None), &|_| {}, &|_, _| {}));
    let result = result.map_err(robust_err)?;
    if let Some(dir) = out {
        write_robust(&dir, &set, &result).map_err(|e| Error::new_err(e.to_string()))?;
    }
    json_to_py(py, &robust_json(&set, &result))
}

/// A set the library refuses, or no design meeting it: `ScenarioError`; a run the engine failed
/// outside the runs the certificate counts: `SimulationError`.
fn robust_err(e: RobustError) -> PyErr {
    match e {
        RobustError::Run { .. } => SimulationError::new_err(e.to_string()),
        _ => scenario_err(e),
    }
}
