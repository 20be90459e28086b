//! `simulate`: a whole run without the GIL, its `RunResult` and `Trace`.

use numpy::IntoPyArray;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::json_to_py;
use crate::errors::{SimulationError, scenario_err};
use crate::scenario::Scenario;
use crate::simulation::{Stop, drive, internal_error};

/// A run's trace: column names and row-major values.
#[pyclass(module = "deorbit._deorbit")]
pub(crate) struct Trace {
    pub(crate) columns: Vec<String>,
    pub(crate) data: Vec<f64>,
}

#[pymethods]
impl Trace {
    /// The column names (`docs/outputs.md`, `traces.csv`).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.columns.clone()
    }

    /// Number of rows.
    fn __len__(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    fn __contains__(&self, name: &str) -> bool {
        self.columns.iter().any(|c| c == name)
    }

    /// The trace as a pandas DataFrame (pandas is not a dependency: `ImportError` without it).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "Trace.to_pandas needs pandas (pip install pandas); the columns are numpy arrays without it",
            )
        })?;
        let d = PyDict::new(py);
        for c in &self.columns {
            d.set_item(c, self.__getitem__(py, c)?)?;
        }
        pandas.call_method1("DataFrame", (d,))
    }

    /// One column as a numpy array.
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let j = self.columns.iter().position(|c| c == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "{name}: no such trace column (columns: {})",
                self.columns.join(", ")
            ))
        })?;
        let w = self.columns.len();
        let col: Vec<f64> = self.data.iter().skip(j).step_by(w).copied().collect();
        Ok(col.into_pyarray(py).into_any())
    }
}

/// What `simulate` returns: the summary (the `summary.json` fields) and the trace.
#[pyclass(module = "deorbit._deorbit")]
pub(crate) struct RunResult {
    /// The run's summary: a dict of the `summary.json` fields (`docs/outputs.md`).
    #[pyo3(get)]
    pub(crate) summary: Py<PyAny>,
    /// The run's trace: each `traces.csv` column as a numpy array (`trace["contact_error"]`).
    #[pyo3(get)]
    pub(crate) trace: Py<Trace>,
}

/// Runs `scenario` to its end without the GIL; `callback(t)` (if given) is called with the
/// simulated time about five times a second, with the GIL, and once more with the end time when
/// the run has finished. Ctrl-C, or an exception the callback raises, stops the run within about
/// 50 ms and is raised as it is. The scenario is read once at the start: it may be changed
/// (`Scenario.set`) while the run goes on.
#[pyfunction]
#[pyo3(signature = (scenario, trace = true, callback = None))]
pub(crate) fn simulate(
    py: Python<'_>,
    scenario: Py<Scenario>,
    trace: bool,
    callback: Option<Py<PyAny>>,
) -> PyResult<RunResult> {
    let model = {
        let scenario = scenario.borrow(py);
        if trace {
            scenario.model.clone()
        } else {
            let mut s = scenario.model.scenario().clone();
            s.trace.interval = None;
            deorbit::scenario::compile(s, &scenario.label).map_err(scenario_err)?
        }
    };
    let name = model.scenario().name.clone();
    let failed = |e: &deorbit::sim::SimError| {
        SimulationError::new_err(format!(
            "simulating {name}: {}",
            deorbit::scenario::explain(e)
        ))
    };
    let mut rows = deorbit::sim::Trace {
        columns: model.schema().names().to_vec(),
        data: Vec::new(),
    };
    let summary = {
        let mut sim = deorbit::sim::Simulation::new(&model).map_err(|e| failed(&e))?;
        if let Some(dt) = model.scenario().trace.interval {
            sim.set_trace_sink(dt, Box::new(&mut rows))
                .map_err(|e| failed(&e))?;
        }
        drive(py, &mut sim, f64::INFINITY, callback.as_ref()).map_err(|stop| match stop {
            Stop::Failed(e) => failed(&e),
            Stop::Interrupted(e) => e,
            Stop::Panicked(message) => internal_error(&name, &message),
        })?;
        sim.summary()
    };
    // The last word of the progress display is the run's end, however short the run was.
    if let Some(f) = &callback {
        f.call1(py, (summary.end_time,))?;
    }
    let summary = json_to_py(py, &deorbit::output::summary_json(&summary))?;
    let trace = Py::new(
        py,
        Trace {
            columns: rows.columns,
            data: rows.data,
        },
    )?;
    Ok(RunResult { summary, trace })
}
