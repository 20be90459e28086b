//! `[simulation]`: the integrator, the end time, the trace and the run budgets.

use deorbit_sim::{Accuracy, IntegratorKind, TraceOptions};
use serde::{Deserialize, Serialize};

use super::common::{Keys, ScenarioError};

/// `simulation.integrator`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorFile {
    /// Dormand-Prince 5(4), adaptive (default).
    Dopri5,
    /// Dormand-Prince 8(5,3), adaptive.
    Dop853,
    /// Classical RK4, fixed step.
    Rk4,
}

/// Integration and output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationFile {
    /// End time (s).
    pub duration: f64,
    /// `dopri5` (default), `dop853` or `rk4`.
    #[serde(default)]
    pub integrator: Option<IntegratorFile>,
    /// Relative tolerance (dopri5, dop853).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (dopri5, dop853).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Largest step (dopri5, dop853) (s).
    #[serde(default)]
    pub max_step: Option<f64>,
    /// Integration error allowed per step, as a fraction of the design's e_ss at the default
    /// rtol (dopri5; default [`deorbit_sim::SCENARIO_STEP_TOLERANCE`]): the error scales follow
    /// the design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_tolerance: Option<f64>,
    /// Step (rk4) (s).
    #[serde(default)]
    pub dt: Option<f64>,
    /// Trace interval (s); 0 disables the trace.
    #[serde(default)]
    pub trace_interval: Option<f64>,
    /// Whether trace rows carry the configuration a replay is rebuilt from (`deorbit replay`):
    /// `q_1 ... q_nq`, the target's attitude quaternion and, in orbit, the LVLH attitude.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub trace_configuration: bool,
    /// Step budget (accepted steps); default: ten times the fewest steps the run can take, at
    /// least 1e6, at most 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<usize>,
    /// Trace-row budget; default 1e7.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_trace_rows: Option<usize>,
    /// Without an orbit: how far the target may drift from the world origin before the origin
    /// moves onto it (m); default [`deorbit_sim::DRIFT_RECENTRE_DISTANCE`] (1e5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recentre_distance: Option<f64>,
}

/// The default relative tolerance of dopri5 (`simulation.rtol`): the step tolerance is defined
/// at it, and a tighter rtol tightens every scale in proportion.
const DEFAULT_RTOL: f64 = 1e-8;

impl SimulationFile {
    /// How the run measures its integration error: for dopri5 (or whenever
    /// `simulation.step_tolerance` is given) scales from the design, derived when the scenario is
    /// compiled: each step's error is about `step_tolerance` of e_ss at the default rtol, and
    /// scales with rtol; without `simulation.atol`, the absolute tolerance becomes 1e-3 of the
    /// step's error (so it never dominates, however small e_ss).
    pub(crate) fn accuracy(
        &self,
        integrator: &IntegratorKind,
        k: &Keys,
    ) -> Result<Accuracy, ScenarioError> {
        if integrator.tolerances().is_none() {
            if self.step_tolerance.is_some() {
                return Err(k.invalid(
                    "simulation.step_tolerance",
                    "applies to dopri5 and dop853 only (rk4 takes a fixed dt)".into(),
                ));
            }
            return Ok(Accuracy::StateRelative);
        }
        Ok(Accuracy::Design {
            step_tolerance: self
                .step_tolerance
                .unwrap_or(deorbit_sim::SCENARIO_STEP_TOLERANCE),
            reference_rtol: DEFAULT_RTOL,
            derive_atol: self.atol.is_none(),
        })
    }

    /// The integrator and the trace options.
    pub(crate) fn integrator_and_trace(
        &self,
        k: &Keys,
    ) -> Result<(IntegratorKind, TraceOptions), ScenarioError> {
        let s = self;
        let IntegratorKind::Dopri5 {
            rtol,
            atol,
            max_step,
        } = IntegratorKind::default()
        else {
            unreachable!("the default integrator is Dormand-Prince 5(4)")
        };
        let (rtol, atol, max_step) = (
            s.rtol.unwrap_or(rtol),
            s.atol.unwrap_or(atol),
            s.max_step.unwrap_or(max_step),
        );
        let integrator = match s.integrator {
            None | Some(IntegratorFile::Dopri5) => IntegratorKind::Dopri5 {
                rtol,
                atol,
                max_step,
            },
            Some(IntegratorFile::Dop853) => IntegratorKind::Dop853 {
                rtol,
                atol,
                max_step,
            },
            Some(IntegratorFile::Rk4) => IntegratorKind::Rk4 {
                dt: s.dt.ok_or_else(|| {
                    k.invalid("simulation.dt", "required with integrator = \"rk4\"".into())
                })?,
            },
        };
        let trace = TraceOptions {
            interval: match s.trace_interval {
                Some(0.0) => None,
                Some(x) => Some(x),
                None => Some(0.01),
            },
            configuration: s.trace_configuration,
        };
        Ok((integrator, trace))
    }

    /// The run budgets.
    pub(crate) fn limits(&self) -> deorbit_sim::RunLimits {
        deorbit_sim::RunLimits {
            max_steps: self.max_steps,
            max_trace_rows: self.max_trace_rows,
            recentre_distance: self.recentre_distance,
            ..deorbit_sim::RunLimits::default()
        }
    }
}
