//! `Simulation`: a run stepped from Python, with the impedance controller or a Python one.

use std::cell::RefCell;
use std::rc::Rc;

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
    pub(crate) error: Rc<RefCell<Option<PyErr>>>,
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
                *self.error.borrow_mut() = Some(e);
                Err(SimError::invalid(
                    Setting::Controller,
                    "the Python controller raised",
                ))
            }
        }
    }
}

/// A run stepped from Python (the engine's stepping API).
#[pyclass(module = "deorbit._deorbit", unsendable)]
pub(crate) struct Simulation {
    pub(crate) sim: deorbit::sim::Simulation<'static>,
    pub(crate) controller_error: Rc<RefCell<Option<PyErr>>>,
    pub(crate) name: String,
}

impl Simulation {
    pub(crate) fn fail(&self, e: SimError) -> PyErr {
        if let Some(err) = self.controller_error.borrow_mut().take() {
            return err;
        }
        SimulationError::new_err(format!("simulating {}: {}", self.name, explain(&e)))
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
