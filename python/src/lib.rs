//! `deorbit._deorbit`: the Python extension (PyO3, abi3 from Python 3.9). The Python package
//! `deorbit` (`python/deorbit/__init__.py`) wraps it; its docstrings and type stubs are the API's
//! documentation. Everything here converts: Python values to the library's inputs (with clear
//! `ValueError`s for wrong shapes), the library's errors to the package's exception classes, and
//! results to dicts and numpy arrays. No physics is written here.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

use deorbit::control::{DesignParams, ImpedanceDesign, Measurement};
use deorbit::dynamics::DynamicsWorkspace;
use deorbit::kinematics::{ChaserModel, EndEffector, RootJoint};
use deorbit::scenario::ScenarioFile;
use deorbit::sim::{ControlReport, Controller, RunModel, SimError, Step};
use faer::Mat;
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

create_exception!(deorbit, Error, PyException, "Every error deorbit raises.");
create_exception!(
    deorbit,
    ScenarioError,
    Error,
    "A scenario, a design or one of its values is refused (the message names the key)."
);
create_exception!(
    deorbit,
    ModelError,
    Error,
    "A chaser model cannot be loaded or evaluated (URDF, link names, a state it cannot take)."
);
create_exception!(
    deorbit,
    SimulationError,
    Error,
    "A run failed: it diverged, used up its budget, or its controller raised."
);

fn scenario_err(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn model_err(e: impl std::fmt::Display) -> PyErr {
    ModelError::new_err(e.to_string())
}

/// A JSON value as a Python object (dicts keep their order).
fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        serde_json::Value::Null => py.None(),
        serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if n.is_i64() || n.is_u64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => PyFloat::new(py, f).into_any().unbind(),
            _ => py.None(),
        },
        serde_json::Value::String(s) => PyString::new(py, s).into_any().unbind(),
        serde_json::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A Python value as a TOML value (for `Scenario.set`).
fn py_to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            PyValueError::new_err(format!("{key}: the integer does not fit in 64 bits"))
        })?));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract()?;
            let sub = py_to_toml(&x, &format!("{key}.{k}"))?;
            t.insert(k, sub);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.try_iter() {
        let mut a = Vec::new();
        for (i, x) in items.enumerate() {
            a.push(py_to_toml(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a scenario value is a number, a bool, a string, a list or a dict, not {}",
        v.get_type().name()?
    )))
}

/// A TOML value as a Python object (for `Scenario.get`).
fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any().unbind(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any().unbind(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A 1-D array of `len` numbers from any array-like (lists, numpy arrays of any numeric dtype).
fn vec1(v: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let a: PyArrayLike1<'_, f64, AllowTypeChange> = v.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a 1-D array of {len} numbers, got {}",
            describe(v)
        ))
    })?;
    let a = a.as_array();
    if a.len() != len {
        return Err(PyValueError::new_err(format!(
            "{name} must have {len} entries, got {}",
            a.len()
        )));
    }
    Ok(a.iter().copied().collect())
}

fn describe(v: &Bound<'_, PyAny>) -> String {
    match v.getattr("shape") {
        Ok(shape) => format!(
            "an array of shape {}",
            shape.str().map(|s| s.to_string()).unwrap_or_default()
        ),
        Err(_) => v
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "an object".into()),
    }
}

fn matrix<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyAny> {
    let a = Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]);
    a.into_pyarray(py).into_any()
}

fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn parse_root(root: &str) -> PyResult<RootJoint> {
    root.parse::<RootJoint>()
        .map_err(|m| PyValueError::new_err(format!("root: {m}")))
}

/// `deorbit design --json` as a dict.
#[pyfunction]
#[pyo3(signature = (zeta_f = 1.0, omega_nf = 0.6, k_d = 100.0, k_e = 1e4, f_d = 0.1))]
fn design(
    py: Python<'_>,
    zeta_f: f64,
    omega_nf: f64,
    k_d: f64,
    k_e: f64,
    f_d: f64,
) -> PyResult<Py<PyAny>> {
    let d = ImpedanceDesign::new(DesignParams {
        zeta_f,
        omega_nf,
        k_d,
        k_e,
        f_d,
    })
    .map_err(scenario_err)?;
    json_to_py(py, &deorbit::output::design_json(&d))
}

/// A scenario: its TOML file and the folder its relative paths resolve against.
#[pyclass(module = "deorbit._deorbit")]
#[derive(Clone)]
struct Scenario {
    file: ScenarioFile,
    base_dir: PathBuf,
    label: String,
    /// The file compiled (shared by every run of it).
    model: RunModel,
}

impl Scenario {
    fn checked(file: ScenarioFile, base_dir: PathBuf, label: String) -> PyResult<Self> {
        let model = file.build(&base_dir, &label).map_err(scenario_err)?;
        Ok(Self {
            file,
            base_dir,
            label,
            model,
        })
    }
}

#[pymethods]
impl Scenario {
    /// Loads and checks a scenario file (every check of `deorbit check`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| ScenarioError::new_err(format!("{label}: {e}")))?;
        let file = ScenarioFile::parse(&text, &label).map_err(scenario_err)?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::checked(file, base, label)
    }

    /// A scenario from TOML text; relative URDF paths resolve against `base_dir` (default the
    /// current folder).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let file = ScenarioFile::parse(text, "<toml>").map_err(scenario_err)?;
        Self::checked(
            file,
            base_dir.unwrap_or_else(|| PathBuf::from(".")),
            "<toml>".into(),
        )
    }

    /// The paper's planar example (the embedded default of `deorbit simulate`).
    #[staticmethod]
    fn paper_planar() -> PyResult<Self> {
        let file = ScenarioFile::parse(
            deorbit::scenario::PAPER_PLANAR_TOML,
            "examples/paper_planar.toml",
        )
        .map_err(scenario_err)?;
        Self::checked(file, PathBuf::from("."), "paper_planar".into())
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> String {
        self.file.to_toml()
    }

    /// Sets a key (`"design.k_d"`) to a value (`None` removes it) and checks the whole scenario
    /// as `deorbit check` does; on an error the scenario is unchanged.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = if value.is_none() {
            None
        } else {
            Some(py_to_toml(value, key)?)
        };
        let mut file = self.file.clone();
        file.set(key, v).map_err(scenario_err)?;
        *self = Self::checked(file, self.base_dir.clone(), self.label.clone())?;
        Ok(())
    }

    /// The value of a key (`KeyError` if the file does not set it).
    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        match self.file.get(key) {
            Some(v) => toml_to_py(py, &v),
            None => Err(PyKeyError::new_err(key.to_string())),
        }
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.file.name.clone()
    }

    /// The scenario's chaser (with its end-effector frame).
    fn chaser(&self) -> PyResult<Chaser> {
        let s = self.model.scenario();
        Ok(Chaser::new(s.chaser.clone(), Some(s.ee.clone())))
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?} from {})", self.file.name, self.label)
    }
}

/// A run's trace: column names and row-major values.
#[pyclass(module = "deorbit._deorbit")]
struct Trace {
    columns: Vec<String>,
    data: Vec<f64>,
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
struct RunResult {
    #[pyo3(get)]
    summary: Py<PyAny>,
    #[pyo3(get)]
    trace: Py<Trace>,
}

/// Runs `scenario` to its end without the GIL; `callback(t)` (if given) is called with the
/// simulated time about five times a second, with the GIL, where Ctrl-C is also noticed, and
/// once more with the end time when the run has finished.
#[pyfunction]
#[pyo3(signature = (scenario, trace = true, callback = None))]
fn simulate(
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
    let r = outcome.map_err(|e| SimulationError::new_err(format!("simulating {name}: {e}")))?;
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

/// A Python callable as the engine's controller: called at each control sample with the
/// measurements, it returns the generalized force `[base wrench; joint torques]`.
struct PyController {
    f: Py<PyAny>,
    nv: usize,
    error: Rc<RefCell<Option<PyErr>>>,
}

fn measurement_dict<'py>(py: Python<'py>, m: &Measurement<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", m.t)?;
    d.set_item("q", array(py, m.q))?;
    d.set_item("u", array(py, m.u))?;
    d.set_item("f_ext", array(py, m.f_ext.as_slice()))?;
    d.set_item("f_ext_rate", array(py, m.f_ext_rate.as_slice()))?;
    match m.ee_pose {
        Some((p, r)) => {
            d.set_item("ee_position", array(py, p.as_slice()))?;
            let rows: Vec<f64> = (0..3)
                .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
                .collect();
            let a = Array2::from_shape_vec((3, 3), rows).expect("3 x 3");
            d.set_item("ee_rotation", a.into_pyarray(py))?;
        }
        None => {
            d.set_item("ee_position", py.None())?;
            d.set_item("ee_rotation", py.None())?;
        }
    }
    match m.ee_twist {
        Some(w) => d.set_item("ee_twist", array(py, w.as_slice()))?,
        None => d.set_item("ee_twist", py.None())?,
    }
    target_items(&d, &m.target)?;
    Ok(d)
}

/// The target's state as `target_*` entries of `d`.
fn target_items(d: &Bound<'_, PyDict>, t: &deorbit::contact::TargetState) -> PyResult<()> {
    let py = d.py();
    let q = t.attitude;
    d.set_item("target_position", array(py, t.position.as_slice()))?;
    d.set_item("target_velocity", array(py, t.velocity.as_slice()))?;
    d.set_item("target_attitude_wxyz", array(py, &[q.w, q.i, q.j, q.k]))?;
    d.set_item(
        "target_angular_velocity",
        array(py, t.angular_velocity.as_slice()),
    )
}

impl Controller for PyController {
    fn compute(
        &mut self,
        m: &Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError> {
        let result = Python::attach(|py| -> PyResult<Vec<f64>> {
            let d = measurement_dict(py, m)?;
            let out = self.f.call1(py, (d,))?;
            vec1(out.bind(py), "the controller's return value", self.nv)
        });
        match result {
            Ok(v) => {
                q_act.copy_from_slice(&v);
                Ok(ControlReport::default())
            }
            Err(e) => {
                *self.error.borrow_mut() = Some(e);
                Err(SimError::invalid(
                    "controller",
                    "the Python controller raised".into(),
                ))
            }
        }
    }
}

/// A run stepped from Python (the engine's stepping API).
#[pyclass(module = "deorbit._deorbit", unsendable)]
struct Simulation {
    sim: deorbit::sim::Simulation<'static>,
    controller_error: Rc<RefCell<Option<PyErr>>>,
    name: String,
}

impl Simulation {
    fn fail(&self, e: SimError) -> PyErr {
        if let Some(err) = self.controller_error.borrow_mut().take() {
            return err;
        }
        SimulationError::new_err(format!("simulating {}: {e}", self.name))
    }
}

#[pymethods]
impl Simulation {
    /// A run of `scenario` at t = 0, with its impedance controller or `controller(m)`.
    #[new]
    #[pyo3(signature = (scenario, controller = None))]
    fn new(scenario: &Scenario, controller: Option<Py<PyAny>>) -> PyResult<Self> {
        let model = &scenario.model;
        let s = model.scenario();
        let error = Rc::new(RefCell::new(None));
        let sim = match controller {
            None => deorbit::sim::Simulation::new(model),
            Some(f) => {
                if s.controller.period.is_none() {
                    return Err(ScenarioError::new_err(
                        "controller.period: a Python controller needs a control period (it is called once per sample; a call per right-hand side would be slow and hold the GIL)",
                    ));
                }
                let ctl = PyController {
                    f,
                    nv: s.chaser.nv(),
                    error: error.clone(),
                };
                deorbit::sim::Simulation::with_controller(model, Box::new(ctl))
            }
        }
        .map_err(|e| SimulationError::new_err(format!("setting up {}: {e}", s.name)))?;
        Ok(Self {
            sim,
            controller_error: error,
            name: s.name.clone(),
        })
    }

    /// One accepted step: a dict (`t0`, `t1`, `rejected`, `control_sample`, `event`,
    /// `finished`), or `None` when the run has ended.
    fn step(&mut self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        match self.sim.step() {
            Ok(Step::Finished) => Ok(None),
            Ok(Step::Accepted(i)) => {
                let d = PyDict::new(py);
                d.set_item("t0", i.t0)?;
                d.set_item("t1", i.t1)?;
                d.set_item("rejected", i.rejected)?;
                d.set_item("control_sample", i.control_sample)?;
                d.set_item("finished", i.finished)?;
                let event = match i.event {
                    None => py.None(),
                    Some(deorbit::sim::ContactEvent::Onset {
                        time,
                        impact_velocity,
                    }) => {
                        let e = PyDict::new(py);
                        e.set_item("kind", "onset")?;
                        e.set_item("time", time)?;
                        e.set_item("impact_velocity", impact_velocity)?;
                        e.into_any().unbind()
                    }
                    Some(deorbit::sim::ContactEvent::Loss { time }) => {
                        let e = PyDict::new(py);
                        e.set_item("kind", "loss")?;
                        e.set_item("time", time)?;
                        e.into_any().unbind()
                    }
                };
                d.set_item("event", event)?;
                Ok(Some(d.into_any().unbind()))
            }
            Err(e) => Err(self.fail(e)),
        }
    }

    /// Steps until the first accepted step end at or past `t` (or the run's end); returns the
    /// time reached.
    fn run_until(&mut self, t: f64) -> PyResult<f64> {
        match self.sim.run_until(t) {
            Ok(
                deorbit::sim::RunUntil::Reached { time }
                | deorbit::sim::RunUntil::Finished { time },
            ) => Ok(time),
            Err(e) => Err(self.fail(e)),
        }
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The run's end time (s).
    #[getter]
    fn end_time(&self) -> f64 {
        self.sim.end_time()
    }

    /// Whether the wrist touches the target now.
    #[getter]
    fn in_contact(&self) -> bool {
        self.sim.in_contact()
    }

    /// Whether the run has ended.
    #[getter]
    fn finished(&self) -> bool {
        self.sim.is_finished()
    }

    /// Accepted steps so far.
    #[getter]
    fn steps(&self) -> usize {
        self.sim.steps()
    }

    /// The plant state: `q`, `u` and the target's position, velocity, attitude (wxyz) and
    /// angular velocity.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.sim.state();
        let d = PyDict::new(py);
        d.set_item("q", array(py, &s.q))?;
        d.set_item("u", array(py, &s.u))?;
        target_items(&d, &s.target)?;
        Ok(d)
    }

    /// The generalized force held now (`[base wrench; joint torques]`).
    #[getter]
    fn command<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, self.sim.command().0)
    }

    /// The summary so far (the `summary.json` fields).
    fn summary(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &deorbit::output::summary_json(&self.sim.summary()))
    }
}

/// A chaser model with a dynamics workspace: kinematics and dynamics at given states.
#[pyclass(module = "deorbit._deorbit")]
struct Chaser {
    model: ChaserModel,
    ee: Option<EndEffector>,
    dy: DynamicsWorkspace,
}

impl Chaser {
    fn new(model: ChaserModel, ee: Option<EndEffector>) -> Self {
        let dy = DynamicsWorkspace::new(&model);
        Self { model, ee, dy }
    }

    fn ee(&self) -> PyResult<&EndEffector> {
        self.ee.as_ref().ok_or_else(|| {
            ModelError::new_err("this chaser has no end-effector frame: give ee= when loading it")
        })
    }

    /// Validates and loads `q` (and `u`) into the workspace.
    fn load(&mut self, q: &Bound<'_, PyAny>, u: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let q = vec1(q, "q", self.model.nq())?;
        let u = match u {
            Some(u) => vec1(u, "u", self.model.nv())?,
            None => vec![0.0; self.model.nv()],
        };
        self.dy.update(&self.model, &q, &u).map_err(model_err)
    }
}

fn with_ee(model: ChaserModel, ee: Option<&str>) -> PyResult<Chaser> {
    let ee = match ee {
        Some(link) => Some(
            model
                .end_effector(link, nalgebra::Isometry3::identity())
                .map_err(model_err)?,
        ),
        None => None,
    };
    Ok(Chaser::new(model, ee))
}

#[pymethods]
impl Chaser {
    /// A chaser from a URDF file with a root joint (`"fixed"`, `"planar"` or `"free"`) and an
    /// optional end-effector link (its own frame).
    #[staticmethod]
    #[pyo3(signature = (path, root = "free", ee = None))]
    fn from_urdf(path: PathBuf, root: &str, ee: Option<&str>) -> PyResult<Self> {
        let m = ChaserModel::from_urdf_file(&path, parse_root(root)?)
            .map_err(|e| ModelError::new_err(format!("{}: {e}", path.display())))?;
        with_ee(m, ee)
    }

    /// A built-in chaser: `planar_table1`, `ur5_on_base` or `kinova_on_base`.
    #[staticmethod]
    #[pyo3(signature = (name, root = "free", ee = None))]
    fn builtin(name: &str, root: &str, ee: Option<&str>) -> PyResult<Self> {
        let m = deorbit::scenario::builtin_model(name, parse_root(root)?)
            .map_err(|m| ModelError::new_err(format!("{name}: {m}")))?;
        with_ee(m, ee)
    }

    /// Configuration size (a free base's attitude is a quaternion, wxyz).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Velocity size.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Joint names, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Link names.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.link_names().to_vec()
    }

    /// Total mass (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// The joint-space inertia matrix H(q), nv x nv.
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, None)?;
        self.dy.compute_mass_matrix(&self.model);
        Ok(matrix(py, &self.dy.h))
    }

    /// The bias force c(q, u) (Coriolis and centrifugal; no gravity), nv.
    fn bias<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, Some(u))?;
        self.dy.compute_bias(&self.model);
        Ok(array(py, &self.dy.c))
    }

    /// The end-effector Jacobian J_v(q), 6 x nv (linear rows first, world).
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, None)?;
        let mut j = Mat::<f64>::zeros(6, self.model.nv());
        let ee = self.ee()?.clone();
        self.dy.kin.ee_jacobian(&self.model, &ee, j.as_mut());
        Ok(matrix(py, &j))
    }

    /// J_dot(q, u) u, 6 (linear first, world).
    fn jacobian_dot_times_u<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, Some(u))?;
        let ee = self.ee()?.clone();
        Ok(array(py, self.dy.kin.ee_bias_acceleration(&ee).as_slice()))
    }

    /// u_dot from H u_dot + c = [base_wrench; tau] (`deorbit inspect --state`'s convention:
    /// `tau` the joint torques, `base_wrench` the root's forces and moments, default zero).
    #[pyo3(signature = (q, u, tau = None, base_wrench = None))]
    fn forward_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
        base_wrench: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let nv = self.model.nv();
        let nb = self.model.root().base_dofs();
        let mut force = vec![0.0; nv];
        if let Some(t) = tau {
            force[nb..].copy_from_slice(&vec1(t, "tau", nv - nb)?);
        }
        if let Some(w) = base_wrench {
            force[..nb].copy_from_slice(&vec1(w, "base_wrench", nb)?);
        }
        if force.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err("tau and base_wrench must be finite"));
        }
        self.load(q, Some(u))?;
        let mut u_dot = vec![0.0; nv];
        self.dy
            .forward_dynamics(&self.model, &force, &mut u_dot)
            .map_err(model_err)?;
        Ok(array(py, &u_dot))
    }

    /// The end-effector pose at q: (position (3,), quaternion wxyz (4,)), world.
    fn ee_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        self.load(q, None)?;
        let pose = self.dy.kin.ee_pose(self.ee()?);
        let r = pose.rotation;
        Ok((
            array(py, pose.translation.vector.as_slice()),
            array(py, &[r.w, r.i, r.j, r.k]),
        ))
    }

    /// Centre of mass, linear momentum, angular momentum about the centre of mass, kinetic
    /// energy, as a dict.
    fn momentum<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.load(q, Some(u))?;
        let m = self.dy.momentum(&self.model);
        let d = PyDict::new(py);
        d.set_item("com", array(py, m.com.as_slice()))?;
        d.set_item("linear_momentum", array(py, m.linear.as_slice()))?;
        d.set_item("angular_momentum", array(py, m.angular.as_slice()))?;
        d.set_item("kinetic_energy", m.kinetic_energy)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Chaser({} root, {} joints, nq = {}, nv = {})",
            self.model.root().name(),
            self.model.num_joints(),
            self.model.nq(),
            self.model.nv()
        )
    }
}

/// A joint-space PD law through the engine's `Controller` trait, written in Rust: joint torques
/// `kp (q_ref - q) - kd u` on every joint, zero base wrench. For comparing a controller written
/// in Python with the same law in Rust.
struct JointPd {
    kp: f64,
    kd: f64,
    q_ref: Vec<f64>,
    nb: usize,
    nbq: usize,
}

impl Controller for JointPd {
    fn compute(
        &mut self,
        m: &Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError> {
        q_act.fill(0.0);
        for (j, r) in self.q_ref.iter().enumerate() {
            q_act[self.nb + j] = self.kp * (r - m.q[self.nbq + j]) - self.kd * m.u[self.nb + j];
        }
        Ok(ControlReport::default())
    }
}

/// A `Simulation` driven by the Rust `JointPd` law (the reference of the Python-controller
/// test): `q_ref` the joint positions to hold.
#[pyfunction]
fn joint_pd_simulation(
    scenario: &Scenario,
    kp: f64,
    kd: f64,
    q_ref: &Bound<'_, PyAny>,
) -> PyResult<Simulation> {
    let s = scenario.model.scenario();
    if s.controller.period.is_none() {
        return Err(ScenarioError::new_err(
            "controller.period: a joint PD controller is sampled; give a control period",
        ));
    }
    let root = s.chaser.root();
    let ctl = JointPd {
        kp,
        kd,
        q_ref: vec1(q_ref, "q_ref", s.chaser.num_joints())?,
        nb: root.base_dofs(),
        nbq: root.base_coords(),
    };
    let sim = deorbit::sim::Simulation::with_controller(&scenario.model, Box::new(ctl))
        .map_err(|e| SimulationError::new_err(format!("setting up {}: {e}", s.name)))?;
    Ok(Simulation {
        sim,
        controller_error: Rc::new(RefCell::new(None)),
        name: s.name.clone(),
    })
}

#[pymodule]
fn _deorbit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(joint_pd_simulation, m)?)?;
    m.add_class::<Scenario>()?;
    m.add_class::<Trace>()?;
    m.add_class::<RunResult>()?;
    m.add_class::<Simulation>()?;
    m.add_class::<Chaser>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
