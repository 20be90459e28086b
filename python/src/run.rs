//! `simulate`: a whole run without the GIL, its `RunResult` and `Trace`.

use std::time::{Duration, Instant};

use numpy::IntoPyArray;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::json_to_py;
use crate::errors::{SimulationError, scenario_err};
use crate::scenario::Scenario;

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
    #[pyo3(get)]
    pub(crate) summary: Py<PyAny>,
    #[pyo3(get)]
    pub(crate) trace: Py<Trace>,
}

/// Runs `scenario` to its end without the GIL; `callback(t)` (if given) is called with the
/// simulated time about five times a second, with the GIL, where Ctrl-C is also noticed, and
/// once more with the end time when the run has finished.
#[pyfunction]
#[pyo3(signature = (scenario, trace = true, callback = None))]
pub(crate) fn simulate(
    py: Python<'_>,
    scenario: &Scenario,
    trace: bool,
    callback: Option<Py<PyAny>>,
) -> PyResult<RunResult> {
    let model = if trace {
        scenario.model.clone()
    } else {
        let mut s = scenario.model.scenario().clone();
        s.trace.interval = None;
        deorbit::scenario::compile(s, &scenario.label).map_err(scenario_err)?
    };
    let name = &model.scenario().name;
    let mut last = Instant::now();
    let mut interrupt: Option<PyErr> = None;
    let outcome = py.detach(|| {
        deorbit::sim::simulate(&model, |t| {
            if interrupt.is_some() || last.elapsed() < Duration::from_millis(200) {
                return;
            }
            last = Instant::now();
            Python::attach(|py| {
                let r = py.check_signals().and_then(|()| match &callback {
                    Some(f) => f.call1(py, (t,)).map(|_| ()),
                    None => Ok(()),
                });
                if let Err(e) = r {
                    interrupt = Some(e);
                }
            });
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    let r = outcome.map_err(|e| {
        SimulationError::new_err(format!(
            "simulating {name}: {}",
            deorbit::scenario::explain(&e)
        ))
    })?;
    // The last word of the progress display is the run's end, however short the run was.
    if let Some(f) = &callback {
        f.call1(py, (r.summary.end_time,))?;
    }
    let summary = json_to_py(py, &deorbit::output::summary_json(&r.summary))?;
    let trace = Py::new(
        py,
        Trace {
            columns: r.trace.columns,
            data: r.trace.data,
        },
    )?;
    Ok(RunResult { summary, trace })
}
