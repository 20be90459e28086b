//! Driving deorbit's plant with a controller of one's own.
//!
//! The controller below wraps the paper's impedance controller and low-pass filters the force
//! sensor (first order, 5 ms) before the law sees it; it runs sampled at 1 kHz on the paper's
//! planar example. Any type implementing `deorbit::sim::Controller` can drive the plant: it is
//! called with the sensors' `Measurement` at each control sample and writes the generalized
//! actuator force, held until the next sample.
//!
//! Run: `cargo run --release --example own_controller`

use deorbit::control::{ImpedanceController, Measurement};
use deorbit::sim::{ControlReport, Controller, RunModel, SimError, Simulation, Step};
use nalgebra::Vector3;

/// The impedance law behind a first-order filter on the measured contact force.
struct FilteredForce {
    inner: ImpedanceController,
    time_constant: f64,
    filtered: Vector3<f64>,
    last_t: Option<f64>,
}

impl Controller for FilteredForce {
    fn compute(
        &mut self,
        m: &Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError> {
        let dt = self.last_t.map_or(0.0, |t0| m.t - t0);
        let a = dt / (self.time_constant + dt);
        self.filtered += a * (m.f_ext - self.filtered);
        self.last_t = Some(m.t);
        let filtered = Measurement {
            f_ext: self.filtered,
            ..*m
        };
        Controller::compute(&mut self.inner, &filtered, q_act)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = deorbit::scenario::paper_planar()?.into_scenario();
    scenario.controller.period = Some(1e-3);
    scenario.trace.interval = None;
    let model = RunModel::compile(scenario)?;
    let inner = model.impedance_controller()?;
    let controller = FilteredForce {
        inner,
        time_constant: 5e-3,
        filtered: Vector3::zeros(),
        last_t: None,
    };
    let mut sim = Simulation::with_controller(&model, Box::new(controller))?;
    while let Step::Accepted(step) = sim.step()? {
        if let Some(event) = step.event {
            println!("t = {:.4} s: {event:?}", step.t1);
        }
    }
    let s = sim.summary();
    println!(
        "contact {}; first undershoot {:.4e} m (eq. 57: {:.4e} m); steady state {:.4e} m (eq. 46: {:.4e} m)",
        if s.contact_lost { "LOST" } else { "kept" },
        s.first_undershoot.map_or(f64::NAN, |u| u.0),
        s.design.undershoot().map_or(f64::NAN, |u| u.0),
        s.steady_state_error.unwrap_or(f64::NAN),
        s.design.e_ss,
    );
    Ok(())
}
