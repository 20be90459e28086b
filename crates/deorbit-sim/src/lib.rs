//! # deorbit-sim
//!
//! The closed loop: the plant (chaser dynamics, target, contact) integrated together with a
//! controller (the impedance controller of eq. 24 by default, or the caller's own
//! [`Controller`]), by fixed-step RK4 or adaptive Dormand-Prince 5(4), both with dense output and
//! contact-event location. Control is continuous (evaluated at every right-hand-side
//! evaluation) or sampled with a zero-order hold, optional measurement delay and seeded noise;
//! the controller's model may differ from the plant's.
//!
//! [`Simulation`] is the stepping engine (one accepted step per [`Simulation::step`]);
//! [`simulate`] runs a scenario to its end over it. Observers ([`Observer`]) receive every
//! accepted step with its dense output; the [`Summary`] comes from the built-in ones, and trace
//! rows go to a [`TraceSink`] as the run goes.
//!
//! Modules: `integrator` (the [`Integrator`] trait, RK4, Dormand-Prince), `events` (event
//! location), `sensing` (samples, delay line, noise models), `controller`, `observers`,
//! `trace` (the trace schema and sinks), `plant`, `simulation`, `summary` (the summary and
//! each of its fields' key, unit, meaning and value, declared once), `budget` (validation and
//! the run budgets), `setting` (the settings errors name, never a file key), `scales` (error
//! scales), `run` (`simulate`), `scenario`, `cases` (the parameterised cases and the design
//! space), `random` (the one seeded generator).
//!
//! It uses every layer below and never reads or writes files (the root package does).
//!
//! ```
//! use deorbit_sim::{PlanarCase, simulate};
//! // The paper's planar example, run to its end: contact is made at the planned velocity and kept.
//! let mut scenario = PlanarCase::paper().scenario().unwrap();
//! scenario.trace.interval = None;
//! let run = simulate(scenario, |_| {}).unwrap();
//! assert!(run.summary.contact_made && !run.summary.contact_lost);
//! ```

use std::borrow::Cow;

mod budget;
mod cases;
mod controller;
pub mod events;
mod integrator;
mod model;
mod observers;
mod orbit;
mod plant;
pub mod random;
mod run;
mod scales;
mod scenario;
pub mod sensing;
mod setting;
mod simulation;
mod stability;
mod summary;
mod trace;

pub use budget::{
    DEFAULT_MAX_STEPS_CEILING, DEFAULT_MAX_STEPS_FLOOR, DEFAULT_MAX_TRACE_ROWS, MAX_DELAY_PERIODS,
    RunBudget,
};
pub use cases::{CaseMethod, DEFAULT_STEP_TOLERANCE, DesignSpace, DrawnCase, PlanarCase};
pub use controller::{
    ControlReport, Controller, expected_contact_frame, push_cosine_of, target_model,
};
pub use deorbit_control::MAX_PUSH_ANGLE_DEG;
pub use integrator::{
    Dop853, Dopri5, Integrator, IntegratorKind, IntegratorMethod, RateFn, Rk4, Trial,
    hermite_offset,
};
pub use model::{IntoRunModel, RunModel};
pub use observers::{
    AttitudeDisturbance, ContactEvent, Dense, Observer, Peaks, RunEnd, SteadyState, StepView,
    TraceRows, Undershoot, continuous_measurement,
};
pub use orbit::{OrbitFigures, OrbitObserver, OrbitOutcome};
pub use plant::{ContactState, FrictionAt, FrictionState, Plant, PlantState, TangentLayout};
pub use random::SplitMix64;
pub use run::{RunResult, simulate};
pub use scenario::{
    Accuracy, BlendOptions, ControllerOptions, ErrorScales, NoiseOptions, OrbitOptions, RunLimits,
    SCENARIO_STEP_TOLERANCE, Scenario, SteadyStateOptions, TraceOptions, TrajectoryOptions,
    paper_initial_configuration,
};
pub use setting::{Message, Piece, Setting};
pub use simulation::{DRIFT_RECENTRE_DISTANCE, RunUntil, Simulation, Step, StepInfo};
pub use stability::{PhaseStability, SampledLoop};
pub use summary::{
    DESIGN_BOUNDS, DESIGN_FIELDS, Entry, FRICTION_FIELDS, Field, Figure, FrictionFigures,
    ORBIT_FIELDS, RUN_FIELDS, SUMMARY_SCHEMA_VERSION, Summary, design_figures,
    documented_design_bounds, documented_fields, documented_friction_fields,
    documented_orbit_fields, friction_figures, orbit_figures, summary_figures,
};
pub use trace::{
    Column, TRACE_SCHEMA_VERSION, Trace, TraceSchema, TraceSink, TraceSinkError, column,
    trace_columns,
};

/// Errors of a simulation run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario value is invalid.
    #[error("{setting}: {message}")]
    Invalid {
        /// The setting that is wrong.
        setting: Setting,
        /// What is wrong.
        message: Message,
    },
    /// A kinematics error.
    #[error(transparent)]
    Kinematics(#[from] deorbit_kinematics::KinematicsError),
    /// A dynamics error.
    #[error(transparent)]
    Dynamics(#[from] deorbit_dynamics::DynamicsError),
    /// A control error.
    #[error(transparent)]
    Control(#[from] deorbit_control::ControlError),
    /// A contact or target parameter error.
    #[error(transparent)]
    Contact(#[from] deorbit_contact::ContactError),
    /// A planner error.
    #[error(transparent)]
    Planner(#[from] deorbit_planner::PlannerError),
    /// The trace sink failed. Its text is in this message, not a source (a chain would say it
    /// twice).
    #[error("writing the trace: {0}")]
    TraceSink(TraceSinkError),
    /// A failure during the run, with the time and the original error as its source.
    #[error("the run failed at t = {time:.6} s")]
    AtTime {
        /// Simulation time (s).
        time: f64,
        /// What failed.
        #[source]
        source: Box<SimError>,
    },
    /// A state, rate or error estimate became NaN or infinite.
    #[error("the run diverged at t = {time:.6} s: {what} is not finite")]
    NonFinite {
        /// Simulation time (s).
        time: f64,
        /// What became non-finite.
        what: &'static str,
    },
    /// The adaptive step size fell below what the time's precision can resolve.
    #[error("{}", self.text(&Setting::field))]
    StepSizeUnderflow {
        /// Simulation time (s).
        time: f64,
        /// The step size reached (s).
        step: f64,
    },
    /// The run used up its step budget.
    #[error("{}", self.text(&Setting::field))]
    StepBudget {
        /// Simulation time (s).
        time: f64,
        /// Steps taken.
        steps: usize,
        /// What made the steps small, when known (starts with ". ").
        why: Message,
    },
    /// The run would need more steps or trace rows than its budget allows (refused at set-up).
    #[error("{}", self.text(&Setting::field))]
    TooLarge {
        /// What is counted.
        what: Count,
        /// What the run needs.
        needed: f64,
        /// The budget.
        cap: usize,
        /// The settings that set what the run needs and its budget.
        change: Message,
    },
    /// An observer attached with `Simulation::add_observer` failed (e.g. a replay could not be
    /// written); the run stops there.
    #[error("the run stopped at t = {time:.6} s: {what}")]
    Observer {
        /// Simulation time (s).
        time: f64,
        /// What failed.
        what: String,
    },
    /// The run produced NaN or infinity, or the step size collapsed (kept for callers matching
    /// on it; the engine reports [`SimError::NonFinite`], [`SimError::StepSizeUnderflow`] and
    /// [`SimError::StepBudget`]).
    #[error("simulation diverged at t = {time:.6} s: {what}")]
    Diverged {
        /// Simulation time (s).
        time: f64,
        /// What failed.
        what: Message,
    },
}

impl From<TraceSinkError> for SimError {
    fn from(e: TraceSinkError) -> Self {
        Self::TraceSink(e)
    }
}

/// What a run's budget counts ([`SimError::TooLarge`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Count {
    /// Accepted steps ([`Setting::MaxSteps`]).
    Steps,
    /// Trace rows ([`Setting::MaxTraceRows`]).
    TraceRows,
}

impl Count {
    /// The setting that caps the count.
    pub fn cap(self) -> Setting {
        match self {
            Count::Steps => Setting::MaxSteps,
            Count::TraceRows => Setting::MaxTraceRows,
        }
    }
}

impl std::fmt::Display for Count {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Count::Steps => "steps",
            Count::TraceRows => "trace rows",
        })
    }
}

impl SimError {
    /// An invalid value of `setting`.
    pub fn invalid(setting: Setting, message: impl Into<Message>) -> SimError {
        SimError::Invalid {
            setting,
            message: message.into(),
        }
    }

    /// The error and its causes on one line (`error: cause: cause`), each setting named by
    /// `name` (the scenario file's keys, say; `Display` names the fields of `Scenario`).
    pub fn explain(&self, name: &dyn Fn(Setting) -> Cow<'static, str>) -> String {
        let mut out = self.text(name);
        let mut cause = std::error::Error::source(self);
        while let Some(e) = cause {
            out.push_str(": ");
            match e.downcast_ref::<SimError>() {
                Some(s) => out.push_str(&s.text(name)),
                None => out.push_str(&e.to_string()),
            }
            cause = e.source();
        }
        out
    }

    /// This error's own text (not its causes), each setting named by `name`.
    fn text(&self, name: &dyn Fn(Setting) -> Cow<'static, str>) -> String {
        match self {
            SimError::Invalid { setting, message } => {
                format!("{}: {}", name(*setting), message.render(name))
            }
            SimError::StepSizeUnderflow { time, step } => format!(
                "the run diverged at t = {time:.6} s: step size underflow ({step:e} s); the \
                 dynamics are too stiff for the tolerances ({}, {})",
                name(Setting::Rtol),
                name(Setting::Atol)
            ),
            SimError::StepBudget { time, steps, why } => format!(
                "the run stopped at t = {time:.6} s after {steps} accepted steps, its budget \
                 ({}): raise it, loosen the tolerances, or shorten {}{}",
                name(Setting::MaxSteps),
                name(Setting::Duration),
                why.render(name)
            ),
            SimError::TooLarge {
                what,
                needed,
                cap,
                change,
            } => format!(
                "the run needs {needed:e} {what}, more than its budget of {cap}; change {}",
                change.render(name)
            ),
            SimError::Diverged { time, what } => format!(
                "simulation diverged at t = {time:.6} s: {}",
                what.render(name)
            ),
            other => other.to_string(),
        }
    }

    /// `e` as a failure at time `t`: errors that carry their time already are kept as they are.
    pub fn at(t: f64, e: impl Into<SimError>) -> SimError {
        match e.into() {
            e @ (SimError::AtTime { .. }
            | SimError::NonFinite { .. }
            | SimError::StepSizeUnderflow { .. }
            | SimError::StepBudget { .. }
            | SimError::Observer { .. }
            | SimError::Diverged { .. }) => e,
            other => SimError::AtTime {
                time: t,
                source: Box::new(other),
            },
        }
    }

    /// The time of a failure during the run, if it is one.
    pub fn time(&self) -> Option<f64> {
        match self {
            SimError::AtTime { time, .. }
            | SimError::NonFinite { time, .. }
            | SimError::StepSizeUnderflow { time, .. }
            | SimError::StepBudget { time, .. }
            | SimError::Observer { time, .. }
            | SimError::Diverged { time, .. } => Some(*time),
            _ => None,
        }
    }
}
