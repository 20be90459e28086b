//! A whole run: [`simulate`] over the stepping engine.

use crate::plant::PlantState;
use crate::simulation::{Simulation, Step};
use crate::summary::Summary;
use crate::trace::Trace;
use crate::{IntoRunModel, SimError};

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Summary figures.
    pub summary: Summary,
    /// The trace (empty if disabled).
    pub trace: Trace,
    /// Final plant state.
    pub final_state: PlantState,
}

/// Runs a compiled model (or a scenario, compiled here) to its end time with its impedance controller, recording the trace in memory
/// (if the scenario asks for one). `progress(t)` is called after every accepted step.
pub fn simulate(
    model: impl IntoRunModel,
    mut progress: impl FnMut(f64),
) -> Result<RunResult, SimError> {
    let model = model.into_run_model()?;
    let mut trace = Trace {
        columns: model.schema().names().to_vec(),
        data: Vec::new(),
    };
    let (summary, final_state) = {
        let mut sim = Simulation::new(&model)?;
        if let Some(dt) = model.scenario().trace.interval {
            sim.set_trace_sink(dt, Box::new(&mut trace))?;
        }
        while let Step::Accepted(_) = sim.step()? {
            progress(sim.time());
        }
        (sim.summary(), sim.state_in_own_frame())
    };
    Ok(RunResult {
        summary,
        trace,
        final_state,
    })
}
