//! The compiled run: [`RunModel::compile`] turns a [`Scenario`] (from a file, from Python, from a
//! `PlanarCase`, or written in Rust) into an immutable model of the run, or a set-up error. It is
//! the only place a scenario is validated and the only place what a run derives from it is
//! computed: the gain design, the approach plan, the step and trace budgets, the integrator's
//! error scales, the trace schema, the controller's configuration (its model of the target, its
//! references) and the initial state.
//!
//! A [`RunModel`] is a handle: cloning it shares the compiled model (an `Arc`), so sweep workers,
//! a Python `Scenario` and every [`crate::Simulation`] stepped from it read one copy. What
//! changes while a run steps (state, contact history, sample-and-hold, delay line, scratch) is
//! the simulation's own.

use std::cell::Cell;
use std::sync::Arc;

use deorbit_control::{ControllerConfig, ImpedanceController, ImpedanceDesign};
use deorbit_kinematics::{check_configuration, check_velocity};
use deorbit_planner::ApproachPlan;

use crate::budget::RunBudget;
use crate::plant::PlantState;
use crate::scales::fill_physical_scale;
use crate::simulation::{MAX_RATE, MAX_SPEED};
use crate::stability::SampledLoop;
use crate::trace::TraceSchema;
use crate::{Accuracy, ErrorScales, IntegratorKind, Scenario, Setting, SimError};

/// A scenario compiled for running: validated, with everything derived from it (module docs).
/// Cheap to clone (the compiled model is shared); `Send + Sync`.
#[derive(Clone, Debug)]
pub struct RunModel {
    compiled: Arc<Compiled>,
}

/// The compiled model behind a [`RunModel`].
#[derive(Debug)]
struct Compiled {
    scenario: Scenario,
    budget: RunBudget,
    schema: TraceSchema,
    controller: ControllerConfig,
    init: PlantState,
    normal_body: nalgebra::Vector3<f64>,
    /// The face's tangent axes (body frame) and how many the friction uses.
    friction_axes: ([nalgebra::Vector3<f64>; 2], usize),
    scale: Vec<f64>,
    adaptive_scale: Option<(f64, f64)>,
    loop_changes: Vec<Setting>,
    sampled: Option<SampledLoop>,
}

thread_local! {
    static COMPILATIONS: Cell<usize> = const { Cell::new(0) };
}

impl RunModel {
    /// Validates `scenario` and derives everything a run of it needs; a value that cannot run is
    /// a [`SimError::Invalid`] (or a budget's [`SimError::TooLarge`]) before anything steps.
    pub fn compile(mut scenario: Scenario) -> Result<Self, SimError> {
        COMPILATIONS.with(|c| c.set(c.get() + 1));
        let design = ImpedanceDesign::new(scenario.design)?;
        check_configuration(&scenario.chaser, &scenario.q0)?;
        check_velocity(&scenario.chaser, &scenario.u0, "initial velocity u0")?;
        resolve_accuracy(&mut scenario, &design)?;
        crate::budget::validate(&scenario)?;
        let budget = RunBudget::of(&scenario)?;
        let planned_impact_velocity = scenario.trajectory.impact_velocity.unwrap_or(design.v_d);
        let controller =
            crate::controller::controller_config(&scenario, design, planned_impact_velocity)?;
        check_plan_speeds(&controller.plan, scenario.trajectory.impact_velocity)?;
        let own = scenario.controller.model.as_ref();
        controller.validate(own.unwrap_or(&scenario.chaser).num_joints())?;
        let init = PlantState {
            q: scenario.q0.clone(),
            u: scenario.u0.clone(),
            target: scenario.target_state,
            impulse: [0.0; 6],
            friction: Default::default(),
        };
        let scenario_normal = scenario.normal_body.normalize();
        let friction_axes = friction_axes(&scenario, &scenario_normal);
        let mut scale = vec![0.0; crate::TangentLayout::of(&scenario).dim()];
        let tolerances = scenario.integrator.tolerances();
        let adaptive_scale = match (tolerances, &scenario.accuracy) {
            (Some((rtol, atol)), Accuracy::Scales(es)) => {
                fill_physical_scale(&scenario.chaser, es, rtol, atol, &mut scale);
                None
            }
            (tolerances, _) => tolerances,
        };
        let loop_changes = loop_changes(&scenario);
        let sampled = SampledLoop::of(&scenario, &design);
        Ok(Self {
            compiled: Arc::new(Compiled {
                loop_changes,
                sampled,
                schema: scenario.trace_schema(),
                scenario,
                budget,
                controller,
                init,
                normal_body: scenario_normal,
                friction_axes,
                scale,
                adaptive_scale,
            }),
        })
    }

    /// The scenario, as validated.
    pub fn scenario(&self) -> &Scenario {
        &self.compiled.scenario
    }

    /// The scenario, to change and compile again (a copy when the model is shared).
    pub fn into_scenario(self) -> Scenario {
        match Arc::try_unwrap(self.compiled) {
            Ok(c) => c.scenario,
            Err(shared) => shared.scenario.clone(),
        }
    }

    /// The gain design (eqs. 29-30, 46, 49-50, 55) the controller runs and the summary reports.
    pub fn design(&self) -> &ImpedanceDesign {
        &self.compiled.controller.design
    }

    /// The impact velocity the approach is planned for: `trajectory.impact_velocity`, or the
    /// design's `v_d` (eq. 55).
    pub fn planned_impact_velocity(&self) -> f64 {
        // The plan's is along the push direction; the normal component is the planned one.
        let c = &self.compiled.controller;
        c.plan.impact_velocity * c.push_cosine()
    }

    /// The approach plan (relative to the target's contact frame).
    pub fn plan(&self) -> &ApproachPlan {
        &self.compiled.controller.plan
    }

    /// The settings that make the closed loop differ from the designed one (the controller's
    /// model errors, its target-mass estimate, its limits, sampled control and delay), in that
    /// order: what a divergence names as its likely cause.
    pub fn loop_changes(&self) -> &[Setting] {
        &self.compiled.loop_changes
    }

    /// The impedance loop under sampled control, assessed at set-up (`None` under continuous
    /// control): the spectral radius of each phase at `controller.period`, and its warning when
    /// a phase is unstable (`docs/sampled-control.md`).
    pub fn sampled_loop(&self) -> Option<&SampledLoop> {
        self.compiled.sampled.as_ref()
    }

    /// The step and trace-row budgets.
    pub fn budget(&self) -> RunBudget {
        self.compiled.budget
    }

    /// The trace columns of this run.
    pub fn schema(&self) -> &TraceSchema {
        &self.compiled.schema
    }

    /// The impedance controller's configuration (the plan, the target model, the references).
    pub fn controller_config(&self) -> &ControllerConfig {
        &self.compiled.controller
    }

    /// A fresh impedance controller of this run, with its own model of the chaser (the plant's
    /// unless `controller.model` gives one).
    pub fn impedance_controller(&self) -> Result<ImpedanceController, SimError> {
        let s = &self.compiled.scenario;
        let model = s.controller.model.as_ref().unwrap_or(&s.chaser);
        Ok(ImpedanceController::new(
            self.compiled.controller.clone(),
            model.clone(),
            s.ee.clone(),
        )?)
    }

    /// Whether the controller's chaser model is the plant's (no `controller.model`): the closed
    /// loop then computes H, its factor and c once per right-hand side, in the plant's workspace.
    pub fn shares_plant_model(&self) -> bool {
        self.compiled.scenario.controller.model.is_none()
    }

    /// The contact normal in the target's body frame, as a unit vector (`Scenario::normal_body`
    /// normalised).
    pub fn contact_normal_body(&self) -> nalgebra::Vector3<f64> {
        self.compiled.normal_body
    }

    /// What the push asks of the friction (`deorbit_control::ImpedanceDesign::friction_demand`):
    /// for a push at an angle to the normal or with friction on; `None` for the paper's
    /// aligned, frictionless push.
    pub fn friction_demand(&self) -> Option<deorbit_control::FrictionDemand> {
        let s = self.scenario();
        let cos = self.controller_config().push_cosine();
        if cos == 1.0 && s.contact.friction.is_none() {
            return None;
        }
        let k_t = s
            .contact
            .friction
            .map_or(s.contact.stiffness, |f| f.stiffness);
        Some(self.design().friction_demand(cos.acos(), k_t))
    }

    /// The face's tangent axes in the target's body frame, along which friction's vectors
    /// (stretch, slip velocity, force) are given: the contact attitude's y-axis made
    /// perpendicular to the normal, then `n x t1`.
    pub fn friction_axes(&self) -> [nalgebra::Vector3<f64>; 2] {
        self.compiled.friction_axes.0
    }

    /// How many of [`RunModel::friction_axes`] friction acts along: 1 for a planar chaser or
    /// task (the in-plane tangent; the chaser could not feel a force out of its plane), 2
    /// otherwise.
    pub fn friction_dims(&self) -> usize {
        self.compiled.friction_axes.1
    }

    /// The plant's state at t = 0.
    pub fn initial_state(&self) -> &PlantState {
        &self.compiled.init
    }

    /// The integrator's error scales: the constant ones (filled from the scenario's physical
    /// scales, zeros for a fixed step), and `Some((rtol, atol))` when they follow the state
    /// instead (filled at every attempt).
    pub(crate) fn error_scales(&self) -> (&[f64], Option<(f64, f64)>) {
        (&self.compiled.scale, self.compiled.adaptive_scale)
    }

    /// How many models this thread has compiled (for tests that a run validates once).
    #[doc(hidden)]
    pub fn compilations() -> usize {
        COMPILATIONS.with(Cell::get)
    }
}

/// Turns a design-derived accuracy into its error scales (and, if asked, the integrator's
/// absolute tolerance): [`ErrorScales::default_for`] at the scenario's initial configuration.
fn resolve_accuracy(scenario: &mut Scenario, design: &ImpedanceDesign) -> Result<(), SimError> {
    let Accuracy::Design {
        step_tolerance: tol,
        reference_rtol,
        derive_atol,
    } = scenario.accuracy
    else {
        return Ok(());
    };
    // A fixed-step method has no error to measure.
    if scenario.integrator.tolerances().is_none() {
        return Ok(());
    }
    let key = Setting::StepTolerance;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(SimError::invalid(
            key,
            format!("{tol} must be positive and finite"),
        ));
    }
    let chaser = (&scenario.chaser, &scenario.ee, scenario.q0.as_slice());
    let (es, atol_default) = ErrorScales::default_for(design, tol, reference_rtol, chaser);
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(es.length) && positive(es.velocity) && positive(atol_default)) {
        return Err(SimError::invalid(
            key,
            format!(
                "{tol} of e_ss = {:e} m gives error scales {:e} m, {:e} m/s: not positive and finite",
                design.e_ss, es.length, es.velocity
            ),
        ));
    }
    // Below this, a step's error is smaller than a double resolves in a position of metres:
    // the integrator cannot meet it (its error estimate is then rounding, or not finite).
    if es.length < MIN_LENGTH_SCALE {
        return Err(SimError::invalid(
            key,
            format!(
                "{tol} of e_ss = {:e} m (the design's F_d / (k_d + k_e)) gives an error scale of \
                 {:e} m, below the {MIN_LENGTH_SCALE:e} m a double resolves in positions of \
                 metres: raise it, or the design's F_d",
                design.e_ss, es.length
            ),
        ));
    }
    if let (true, IntegratorKind::Dopri5 { atol, .. } | IntegratorKind::Dop853 { atol, .. }) =
        (derive_atol, &mut scenario.integrator)
    {
        *atol = atol_default;
    }
    scenario.accuracy = Accuracy::Scales(es);
    Ok(())
}

/// The smallest length error scale a run accepts (m): ten ulps of a position of 4 m.
const MIN_LENGTH_SCALE: f64 = 1e-14;

/// [`RunModel::loop_changes`] of `s`.
fn loop_changes(s: &Scenario) -> Vec<Setting> {
    let c = &s.controller;
    let mut out = Vec::new();
    if let Some(own) = &c.model {
        let pairs = || own.bodies().iter().zip(s.chaser.bodies());
        if pairs().any(|(a, b)| a.inertia.mass != b.inertia.mass) {
            out.push(Setting::ControllerMassScale);
        }
        if pairs().any(|(a, b)| a.inertia.inertia != b.inertia.inertia) {
            out.push(Setting::ControllerInertiaScale);
        }
    }
    if c.target_mass_estimate.is_some_and(|m| m != s.target.mass) {
        out.push(Setting::TargetMassEstimate);
    }
    let limits = &c.law.limits;
    for (setting, limit) in [
        (Setting::JointTorqueLimit, limits.joint_torque),
        (Setting::BaseForceLimit, limits.base_force),
        (Setting::BaseTorqueLimit, limits.base_torque),
    ] {
        if limit.is_some() {
            out.push(setting);
        }
    }
    if c.period.is_some() {
        out.push(Setting::ControllerPeriod);
    }
    if c.delay_periods > 0 {
        out.push(Setting::DelayPeriods);
    }
    out
}

/// The planned approach moves no faster than a run accepts ([`MAX_SPEED`] along a position
/// coordinate, [`MAX_RATE`] along an angle, sampled at 256 points of `[0, T]` and at `T`): a
/// plan faster than that (an impact velocity, a design's `v_d`, a start far from the contact
/// or a duration near zero) would diverge at the first step, and is refused here by the
/// setting that sets it.
fn check_plan_speeds(plan: &ApproachPlan, impact_velocity: Option<f64>) -> Result<(), SimError> {
    if plan.impact_velocity.is_nan() || plan.impact_velocity.abs() > MAX_SPEED {
        return Err(match impact_velocity {
            Some(v) => SimError::invalid(
                Setting::ImpactVelocity,
                format!("{v:e} m/s is faster than {MAX_SPEED:e} m/s, the fastest a run accepts"),
            ),
            None => deorbit_control::ControlError::InvalidDesign {
                figure: deorbit_control::DesignFigure::Vd,
                value: plan.impact_velocity,
                reason: "the impact velocity it plans (eq. 55) is faster than 1e6 m/s, the \
                         fastest a run accepts",
            }
            .into(),
        });
    }
    let n = plan.components.len();
    let positions = if n == 3 { 2 } else { 3 };
    let (mut x, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut speed, mut rate) = (0.0_f64, 0.0_f64);
    for k in 0..=256 {
        plan.sample_into(plan.duration * k as f64 / 256.0, &mut x, &mut v, &mut a);
        let fastest = |r: &[f64]| {
            r.iter().fold(0.0_f64, |m, x| {
                if x.is_nan() {
                    f64::INFINITY
                } else {
                    m.max(x.abs())
                }
            })
        };
        speed = speed.max(fastest(&v[..positions]));
        rate = rate.max(fastest(&v[positions..]));
    }
    if speed <= MAX_SPEED && rate <= MAX_RATE {
        return Ok(());
    }
    Err(SimError::invalid(
        Setting::TrajectoryDuration,
        crate::message![
            format!(
                "{:e} s: the approach planned over it moves at up to {speed:.3e} m/s and \
                 {rate:.3e} rad/s, faster than a run accepts ({MAX_SPEED:e} m/s, {MAX_RATE:e} \
                 rad/s): lengthen it, or start nearer the contact (the chaser's initial pose, or \
                 the natural length in ",
                plan.duration
            ),
            Setting::Contact,
            ")"
        ],
    ))
}

/// What a run can be set up from: a compiled [`RunModel`] (shared) or a [`Scenario`] (compiled
/// on the way).
pub trait IntoRunModel {
    /// The compiled model.
    fn into_run_model(self) -> Result<RunModel, SimError>;
}

impl IntoRunModel for RunModel {
    fn into_run_model(self) -> Result<RunModel, SimError> {
        Ok(self)
    }
}

impl IntoRunModel for &RunModel {
    fn into_run_model(self) -> Result<RunModel, SimError> {
        Ok(self.clone())
    }
}

/// The face's tangent axes (body frame) and their number ([`RunModel::friction_axes`]).
pub(crate) fn friction_axes(
    s: &Scenario,
    n: &nalgebra::Vector3<f64>,
) -> ([nalgebra::Vector3<f64>; 2], usize) {
    let r0 = s.target_state.attitude.to_rotation_matrix();
    let y = r0.matrix().transpose() * s.contact_attitude.column(1);
    let t1 = (y - n * n.dot(&y)).normalize();
    let planar = s.space == deorbit_kinematics::TaskSpace::Planar
        || s.chaser.root() == deorbit_kinematics::RootJoint::Planar;
    ([t1, n.cross(&t1)], if planar { 1 } else { 2 })
}

impl IntoRunModel for Scenario {
    fn into_run_model(self) -> Result<RunModel, SimError> {
        RunModel::compile(self)
    }
}

impl IntoRunModel for &Scenario {
    fn into_run_model(self) -> Result<RunModel, SimError> {
        RunModel::compile(self.clone())
    }
}
