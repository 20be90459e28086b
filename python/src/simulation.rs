//! `Simulation`: a run stepped from Python, with the impedance controller or a Python one.

use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::time::{Duration, Instant};

use deorbit::control::Measurement;
use deorbit::scenario::explain;
use deorbit::sim::{ControlReport, Controller, Setting, SimError, Step};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, json_to_py, vec1};
use crate::errors::{ScenarioError, SimulationError};
use crate::scenario::Scenario;

/// A Python callable as the engine's controller: called at each control sample with the
/// measurements, it returns the generalized force `[base wrench; joint torques]`.
pub(crate) struct PyController {
    pub(crate) f: Py<PyAny>,
    pub(crate) nv: usize,
    pub(crate) error: Arc<Mutex<Option<PyErr>>>,
}

pub(crate) fn measurement_dict<'py>(
    py: Python<'py>,
    m: &Measurement<'_>,
) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn target_items(
    d: &Bound<'_, PyDict>,
    t: &deorbit::contact::TargetState,
) -> PyResult<()> {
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
                *lock(&self.error) = Some(e);
                Err(SimError::invalid(
                    Setting::Controller,
                    "the Python controller raised",
                ))
            }
        }
    }
}

/// The value behind `m`, whether or not a panic elsewhere poisoned it (what it holds is a plain
/// value, never left half-written).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A stepped run and the error it failed with, if it did.
pub(crate) struct Run {
    pub(crate) sim: deorbit::sim::Simulation<'static>,
    /// Where the Python controller leaves the exception it raised.
    pub(crate) controller_error: Arc<Mutex<Option<PyErr>>>,
    /// The error the run failed with: every later call raises it again.
    pub(crate) failed: Option<PyErr>,
}

impl Run {
    pub(crate) fn new(sim: deorbit::sim::Simulation<'static>) -> Self {
        Self::with_error_slot(sim, Arc::default())
    }

    fn with_error_slot(
        sim: deorbit::sim::Simulation<'static>,
        controller_error: Arc<Mutex<Option<PyErr>>>,
    ) -> Self {
        Self {
            sim,
            controller_error,
            failed: None,
        }
    }
}

/// A run stepped from Python (the engine's stepping API). One call at a time uses it, from any
/// thread; a call while another is stepping it (from another thread, or from its own Python
/// controller) raises `SimulationError`.
#[pyclass(module = "deorbit._deorbit", frozen)]
pub(crate) struct Simulation {
    pub(crate) run: Mutex<Run>,
    pub(crate) name: String,
}

impl Simulation {
    /// The run, or the error of using it while it is in use.
    fn run(&self) -> PyResult<MutexGuard<'_, Run>> {
        match self.run.try_lock() {
            Ok(run) => Ok(run),
            Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(TryLockError::WouldBlock) => Err(SimulationError::new_err(format!(
                "simulating {}: this Simulation is in use (being stepped by another thread, or by the call whose controller is running); use it after that call returns",
                self.name
            ))),
        }
    }

    /// Steps `run` (without the GIL) until `until` or the end, then the error it failed with
    /// (kept, and raised again by every later call).
    fn drive(&self, py: Python<'_>, until: f64) -> PyResult<Option<deorbit::sim::StepInfo>> {
        let mut run = self.run()?;
        if let Some(e) = &run.failed {
            return Err(e.clone_ref(py));
        }
        let Run {
            sim,
            controller_error,
            failed,
        } = &mut *run;
        match drive(py, sim, until, None) {
            Ok(last) => Ok(last),
            Err(stop) => {
                let e = match stop {
                    Stop::Interrupted(e) => return Err(e),
                    Stop::Failed(e) => match lock(controller_error).take() {
                        Some(raised) => raised,
                        None => {
                            let name = &self.name;
                            SimulationError::new_err(format!("simulating {name}: {}", explain(&e)))
                        }
                    },
                    Stop::Panicked(message) => internal_error(&self.name, &message),
                };
                *failed = Some(e.clone_ref(py));
                Err(e)
            }
        }
    }
}

/// Why [`drive`] stopped before its time.
pub(crate) enum Stop {
    /// The run failed.
    Failed(SimError),
    /// Ctrl-C, or the progress callback raised: the run can go on.
    Interrupted(PyErr),
    /// A bug: the engine panicked (the message).
    Panicked(String),
}

/// The exception of a bug in deorbit (a panic caught before it reached Python).
pub(crate) fn internal_error(name: &str, message: &str) -> PyErr {
    SimulationError::new_err(format!(
        "simulating {name}: internal error in deorbit (a bug; please report it with the scenario): {message}"
    ))
}

/// How often a run without the GIL takes it to look for Ctrl-C (and to call the progress
/// callback, every fourth time).
const SIGNAL_CHECK: Duration = Duration::from_millis(50);

/// Steps `sim` without the GIL until its time reaches `until` (one step, with `until` = NaN) or
/// the run ends; every 50 ms of wall time it takes the GIL to look for Ctrl-C and, every 200 ms,
/// to call `callback(t)`. The last accepted step's report, `None` if the run had ended.
pub(crate) fn drive(
    py: Python<'_>,
    sim: &mut deorbit::sim::Simulation<'_>,
    until: f64,
    callback: Option<&Py<PyAny>>,
) -> Result<Option<deorbit::sim::StepInfo>, Stop> {
    py.detach(|| {
        let mut checked = Instant::now();
        let mut called = Instant::now();
        loop {
            let step = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| sim.step()))
                .map_err(|p| Stop::Panicked(panic_message(&*p)))?;
            let info = match step.map_err(Stop::Failed)? {
                Step::Finished => return Ok(None),
                Step::Accepted(info) => info,
            };
            // `until` NaN: one step.
            if info.finished || until.is_nan() || info.t1 >= until {
                return Ok(Some(info));
            }
            if checked.elapsed() >= SIGNAL_CHECK {
                checked = Instant::now();
                let call = callback.filter(|_| called.elapsed() >= 4 * SIGNAL_CHECK);
                if call.is_some() {
                    called = checked;
                }
                Python::attach(|py| {
                    py.check_signals()?;
                    call.map_or(Ok(()), |f| f.call1(py, (info.t1,)).map(drop))
                })
                .map_err(Stop::Interrupted)?;
            }
        }
    })
}

/// The text of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

fn step_dict(py: Python<'_>, i: &deorbit::sim::StepInfo) -> PyResult<Py<PyAny>> {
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
    Ok(d.into_any().unbind())
}

#[pymethods]
impl Simulation {
    /// A run of `scenario` at t = 0, with its impedance controller or `controller(m)`.
    #[new]
    #[pyo3(signature = (scenario, controller = None))]
    fn new(scenario: &Scenario, controller: Option<Py<PyAny>>) -> PyResult<Self> {
        let model = &scenario.model;
        let s = model.scenario();
        let error = Arc::new(Mutex::new(None));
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
            run: Mutex::new(Run::with_error_slot(sim, error)),
            name: s.name.clone(),
        })
    }

    /// One accepted step: a dict (`t0`, `t1`, `rejected`, `control_sample`, `event`,
    /// `finished`), or `None` when the run has ended.
    fn step(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        match self.drive(py, f64::NAN)? {
            None => Ok(None),
            Some(info) => step_dict(py, &info).map(Some),
        }
    }

    /// Steps until the first accepted step end at or past `t` (or the run's end); returns the
    /// time reached. Ctrl-C stops it between steps (the run can go on from there).
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<f64> {
        if self.run()?.sim.time() < t {
            self.drive(py, t)?;
        }
        Ok(self.run()?.sim.time())
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.run()?.sim.time())
    }

    /// The run's end time (s).
    #[getter]
    fn end_time(&self) -> PyResult<f64> {
        Ok(self.run()?.sim.end_time())
    }

    /// Whether the wrist touches the target now.
    #[getter]
    fn in_contact(&self) -> PyResult<bool> {
        Ok(self.run()?.sim.in_contact())
    }

    /// Whether the run has ended.
    #[getter]
    fn finished(&self) -> PyResult<bool> {
        Ok(self.run()?.sim.is_finished())
    }

    /// Accepted steps so far.
    #[getter]
    fn steps(&self) -> PyResult<usize> {
        Ok(self.run()?.sim.steps())
    }

    /// The plant state: `q`, `u` and the target's position, velocity, attitude (wxyz) and
    /// angular velocity; with friction also `friction_stretch` (the pad's offset from its anchor
    /// along the face's tangent axes, m), `friction_stuck`, `slip_distance` (m) and
    /// `friction_work` (J).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let run = self.run()?;
        let s = run.sim.state_in_own_frame();
        let d = PyDict::new(py);
        d.set_item("q", array(py, &s.q))?;
        d.set_item("u", array(py, &s.u))?;
        target_items(&d, &s.target)?;
        if run.sim.model().scenario().contact.friction.is_some() {
            let f = &s.friction;
            d.set_item("friction_stretch", array(py, &f.stretch))?;
            d.set_item(
                "friction_stuck",
                f.mode == deorbit::contact::FrictionMode::Stuck,
            )?;
            d.set_item("slip_distance", f.slip_distance)?;
            d.set_item("friction_work", f.work)?;
        }
        Ok(d)
    }

    /// The generalized force held now (`[base wrench; joint torques]`).
    #[getter]
    fn command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(array(py, self.run()?.sim.command().0))
    }

    /// The summary so far (the `summary.json` fields).
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let summary = self.run()?.sim.summary();
        json_to_py(py, &deorbit::output::summary_json(&summary))
    }
}
