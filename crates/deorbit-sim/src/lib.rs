//! # deorbit-sim
//!
//! The closed loop: the plant (chaser dynamics, target, contact) integrated together with the
//! impedance controller, by fixed-step RK4 or adaptive Dormand-Prince 5(4) with dense output and
//! event location for contact onset and loss. Control is continuous (evaluated at every
//! right-hand-side evaluation) by default, or sampled with a zero-order hold, optional measurement
//! delay and seeded white noise; the controller's model may differ from the plant's. Runs produce
//! a decimated [`Trace`] and a [`Summary`] with DESIGN.md's figures.
//!
//! It uses every layer below and never reads or writes files (the root package does).

mod cases;
mod integrator;
mod plant;
mod run;
mod scenario;

pub use cases::{DEFAULT_STEP_TOLERANCE, PlanarCase};
pub use integrator::{IntegratorKind, RkStepper};
pub use plant::{ContactState, Plant, PlantState};
pub use run::{RunResult, Summary, Trace, controller_for, simulate, trace_columns, validate};
pub use scenario::{
    ControllerOptions, ErrorScales, NoiseOptions, RunLimits, Scenario, SteadyStateOptions,
    TraceOptions, TrajectoryOptions, paper_initial_configuration,
};

/// Errors of a simulation run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The scenario is inconsistent.
    #[error("scenario: {0}")]
    Scenario(String),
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
    /// The run produced NaN or infinity, or the step size collapsed.
    #[error("simulation diverged at t = {time:.6} s: {what}")]
    Diverged {
        /// Simulation time.
        time: f64,
        /// What failed.
        what: String,
    },
}
