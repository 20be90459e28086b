//! A test fixture, built only with the `test-fixtures` feature (the Python tests' wheel):
//! a joint-space PD law in Rust, the reference the Python-controller test compares with.

use deorbit::control::Measurement;
use deorbit::sim::{ControlReport, Controller, SimError};
use pyo3::prelude::*;

use crate::convert::vec1;
use crate::errors::{ScenarioError, SimulationError};
use crate::scenario::Scenario;
use crate::simulation::{Run, Simulation};

/// A joint-space PD law through the engine's `Controller` trait, written in Rust: joint torques
/// `kp (q_ref - q) - kd u` on every joint, zero base wrench. For comparing a controller written
/// in Python with the same law in Rust.
pub(crate) struct JointPd {
    pub(crate) kp: f64,
    pub(crate) kd: f64,
    pub(crate) q_ref: Vec<f64>,
    pub(crate) nb: usize,
    pub(crate) nbq: usize,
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
pub(crate) fn joint_pd_simulation(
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
        run: std::sync::Mutex::new(Run::new(sim)),
        name: s.name.clone(),
    })
}
