//! What a run simulates: chaser, target, contact, design, trajectory, controller options and
//! integrator settings, and the paper's planar example as the default.

use deorbit_contact::{ContactLaw, TargetBody, TargetState};
use deorbit_control::{BlendParams, DesignParams, LawSettings};
use deorbit_kinematics::{
    ChaserModel, EndEffector, IkOptions, RootJoint, TABLE1_EE_LINK, TaskSpace, planar_table1,
    solve_ik,
};
use deorbit_planner::PolynomialOrder;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::{IntegratorKind, SimError};

/// Measurement noise (white, seeded), standard deviations; `[controller.noise]` in a scenario
/// file, each key 0 when absent.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct NoiseOptions {
    /// On each component of the measured contact force (N).
    pub force: f64,
    /// On each component of the measured end-effector position (m).
    pub position: f64,
    /// On each component of the measured end-effector attitude, as a small rotation (rad).
    pub attitude: f64,
    /// On each component of the measured end-effector linear velocity (m/s).
    pub velocity: f64,
    /// On each component of the measured end-effector angular velocity (rad/s).
    pub angular_velocity: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl NoiseOptions {
    /// Whether any noise is on.
    pub fn any(&self) -> bool {
        self.force > 0.0
            || self.position > 0.0
            || self.attitude > 0.0
            || self.velocity > 0.0
            || self.angular_velocity > 0.0
    }
}

/// How the controller is run and what it believes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOptions {
    /// Control period (s); `None`: the law is evaluated at every right-hand-side evaluation.
    pub period: Option<f64>,
    /// Measurement delay in control periods (needs a period).
    pub delay_periods: usize,
    /// Measurement noise (sampled at each control period; needs a period).
    pub noise: NoiseOptions,
    /// The controller's own chaser model; `None`: the plant's.
    pub model: Option<ChaserModel>,
    /// The controller's target-mass estimate; `None`: the true mass.
    pub target_mass_estimate: Option<f64>,
    /// The controller's target-inertia estimate (body axes, about the CoM); `None`: the true one.
    pub target_inertia_estimate: Option<Matrix3<f64>>,
    /// What the controller assumes of the target's attitude behaviour; `None`: the true one.
    /// `Some(AttitudeMode::Held)` drops the angular-acceleration term from the `x_d,c`
    /// feed-forward (the target's mass alone), for comparison.
    pub target_attitude_estimate: Option<deorbit_contact::AttitudeMode>,
    /// Blend parameters (44)-(45); each one not given is `BlendParams::for_design`'s.
    pub blend: BlendOptions,
    /// The law's deadband, blend derivatives, actuator limits and null-space posture, handed to
    /// it as they are (a posture's empty joint reference means the initial joints).
    pub law: LawSettings,
}

/// The blend parameters `a`, `a2` of (44)-(45) a scenario sets; the others are the design's
/// (`BlendParams::for_design`), filled in when the scenario is compiled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlendOptions {
    /// `a` (N), or the design's.
    pub a: Option<f64>,
    /// `a2` (N), or the design's.
    pub a2: Option<f64>,
}

impl From<BlendParams> for BlendOptions {
    fn from(b: BlendParams) -> Self {
        Self {
            a: Some(b.a),
            a2: Some(b.a2),
        }
    }
}

impl BlendOptions {
    /// The blend parameters for `design`: the ones given, the design's defaults for the others.
    pub fn resolve(&self, design: &deorbit_control::ImpedanceDesign) -> BlendParams {
        let defaults = BlendParams::for_design(design);
        BlendParams {
            a: self.a.unwrap_or(defaults.a),
            a2: self.a2.unwrap_or(defaults.a2),
        }
    }
}

/// How the adaptive integrator measures its error (`simulation.step_tolerance`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Accuracy {
    /// Tolerances relative to the state's own magnitudes (module `scales`), with the
    /// integrator's rtol and atol.
    StateRelative,
    /// Constant physical scales ([`ErrorScales`]): `atol + rtol * scale`.
    Scales(ErrorScales),
    /// Scales from the design, derived when the scenario is compiled
    /// ([`ErrorScales::default_for`]): each step's error is about `step_tolerance` of e_ss at
    /// the relative tolerance `reference_rtol` (and scales with the integrator's rtol); with
    /// `derive_atol` the integrator's absolute tolerance becomes 1e-3 of that error.
    Design {
        /// Error per step as a fraction of e_ss.
        step_tolerance: f64,
        /// The relative tolerance the step tolerance is defined at.
        reference_rtol: f64,
        /// Whether the absolute tolerance is derived too.
        derive_atol: bool,
    },
}

/// The approach trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryOptions {
    /// Approach duration T (s).
    pub duration: f64,
    /// Polynomial order.
    pub order: PolynomialOrder,
    /// Impact velocity along n; `None`: the design's `v_d` (eq. 55).
    pub impact_velocity: Option<f64>,
}

/// Trace recording.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceOptions {
    /// Time between trace rows (s); `None`: no trace.
    pub interval: Option<f64>,
    /// Whether rows carry the configuration (`q_1 ... q_nq`, the target's attitude and, in
    /// orbit, the LVLH attitude) that a replay is rebuilt from ([`TraceSchema::of`](crate::TraceSchema::of)).
    pub configuration: bool,
}

/// A complete simulation scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name, for reports.
    pub name: String,
    /// The plant's chaser model.
    pub chaser: ChaserModel,
    /// The end-effector (contact) frame; its x-axis is n at contact.
    pub ee: EndEffector,
    /// Initial chaser configuration.
    pub q0: Vec<f64>,
    /// Initial chaser velocity.
    pub u0: Vec<f64>,
    /// Task space of the impedance.
    pub space: TaskSpace,
    /// The target.
    pub target: TargetBody,
    /// Its initial state.
    pub target_state: TargetState,
    /// Contact normal in the target's body frame (the end-effector pushes along it).
    pub normal_body: Vector3<f64>,
    /// The wrist's contact law.
    pub contact: ContactLaw,
    /// Gain design inputs.
    pub design: DesignParams,
    /// Approach trajectory.
    pub trajectory: TrajectoryOptions,
    /// The end-effector attitude at contact, as a frame fixed to the target, given at the
    /// target's initial attitude (world at t = 0); its x-axis is the push direction, the contact
    /// normal there or at most [`crate::MAX_PUSH_ANGLE_DEG`] from it (an oblique push). It turns
    /// with the target.
    pub contact_attitude: Matrix3<f64>,
    /// Controller options.
    pub controller: ControllerOptions,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// End time (s).
    pub duration: f64,
    /// Trace recording.
    pub trace: TraceOptions,
    /// Steady-state window; `None`: the default (whole periods from onset + 5/(zeta_c omega_nc)
    /// to the end of the run).
    pub steady_state: Option<SteadyStateOptions>,
    /// Run limits (defaults: run to the end).
    pub limits: RunLimits,
    /// How the adaptive integrator measures its error.
    pub accuracy: Accuracy,
    /// The orbit (`None`: an inertial void without gravity, as in the paper).
    pub orbit: Option<OrbitOptions>,
}

/// A scenario in orbit: the plant's frame and gravity, the controller's knowledge of them, and
/// the figures of the outcome (module `deorbit_dynamics::orbit` for the frame).
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitOptions {
    /// The target's orbit at t = 0, as given.
    pub elements: deorbit_orbit::Elements,
    /// The plant's orbiting frame and gravity model.
    pub frame: deorbit_dynamics::OrbitFrame,
    /// The controller's (`None`: it models no gravity).
    pub controller_frame: Option<deorbit_dynamics::OrbitFrame>,
    /// Chaser thruster specific impulse (s), for the propellant.
    pub isp: f64,
    /// The target's `C_D A / m` (m^2/kg), for its lifetime.
    pub ballistic: f64,
    /// The world origin moves onto the target when it is farther than this (m).
    pub recentre_distance: f64,
    /// The run ends when the target falls below this altitude above the Earth's equatorial
    /// radius (m): it has entered the atmosphere.
    pub entry_altitude: f64,
}

/// Default integration error per step as a fraction of e_ss for scenarios
/// (`simulation.step_tolerance`; [`ErrorScales::default_for`]). Measured on the paper example
/// with a drifting, turning free target: at 1.5e-4 (the sweeps' [`crate::DEFAULT_STEP_TOLERANCE`])
/// its impact velocity is 1.0% off v_d and the weight-rate blend variant's step size collapses at
/// t = 109.6 s; at 5e-5 they are 1.5e-5 off and run, in fewer steps than the state-relative
/// scaling takes (626 against 669; 12,818 against 20,069).
pub const SCENARIO_STEP_TOLERANCE: f64 = 5e-5;

/// Absolute error scales for Dormand-Prince, from the problem's own sizes: every component's
/// tolerance is `atol + rtol * scale`, with `length` for translations, `length / reach` for
/// angles, `velocity` for translational rates and `velocity / reach` for angular rates (a joint
/// error of `d theta` moves the end-effector by about `reach * d theta`). With `length` and
/// `velocity` proportional to the contact error's own scales (e_ss, e_ss zeta_c omega_nc) the
/// accuracy relative to e_ss is the same for every design, however large or small its forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorScales {
    /// Length scale (m).
    pub length: f64,
    /// Velocity scale (m/s).
    pub velocity: f64,
    /// Reach of the chaser: lever from its joints to the end-effector (m).
    pub reach: f64,
}

impl ErrorScales {
    /// Scales for `design` such that each step's error is about `step_tolerance` of `e_ss` at
    /// relative tolerance `rtol`: `length = step_tolerance e_ss / rtol`, `velocity = length
    /// zeta_c omega_nc` (the contact error's decay rate), angles through `reach`.
    pub fn for_design(
        design: &deorbit_control::ImpedanceDesign,
        step_tolerance: f64,
        rtol: f64,
        reach: f64,
    ) -> Self {
        let length = step_tolerance / rtol * design.e_ss;
        Self {
            length,
            velocity: length * design.zeta_c * design.omega_nc,
            reach,
        }
    }

    /// The default accuracy of a run: [`ErrorScales::for_design`] with the chaser's reach at
    /// `q0`, and an absolute tolerance of 1e-3 of each step's error (so it never dominates,
    /// however small e_ss). Returns the scales and that `atol`.
    pub fn default_for(
        design: &deorbit_control::ImpedanceDesign,
        step_tolerance: f64,
        rtol: f64,
        (model, ee, q0): (
            &deorbit_kinematics::ChaserModel,
            &deorbit_kinematics::EndEffector,
            &[f64],
        ),
    ) -> (Self, f64) {
        let es = Self::for_design(design, step_tolerance, rtol, Self::reach_of(model, ee, q0));
        (es, 1e-3 * step_tolerance * design.e_ss)
    }

    /// The chaser's reach at `q`: the largest distance from a body's origin to the end-effector
    /// (the longest lever a joint error acts through), at least 0.1 m.
    pub fn reach_of(
        model: &deorbit_kinematics::ChaserModel,
        ee: &deorbit_kinematics::EndEffector,
        q: &[f64],
    ) -> f64 {
        let mut ws = deorbit_kinematics::KinematicsWorkspace::new(model);
        ws.update_configuration(model, q);
        let p = ws.ee_point(ee);
        ws.pos
            .iter()
            .map(|b| (p - b).norm())
            .filter(|d| d.is_finite())
            .fold(0.1, f64::max)
    }
}

/// Limits that end a run early (for campaigns, where the outcome is known at the first loss and a
/// chattering contact would otherwise cost millions of steps), and how far a drifting run may go
/// before its origin follows the target.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunLimits {
    /// End the run at the first contact loss.
    pub stop_at_first_loss: bool,
    /// Largest number of accepted steps (`None`: the default budget, `RunBudget`); beyond it
    /// the run stops with `SimError::StepBudget`.
    pub max_steps: Option<usize>,
    /// Largest number of trace rows (`None`: `DEFAULT_MAX_TRACE_ROWS`); a run that would record
    /// more is refused at set-up.
    pub max_trace_rows: Option<usize>,
    /// Without an orbit: how far the target may drift from the world origin before the origin
    /// moves onto it (m; `None`: [`crate::DRIFT_RECENTRE_DISTANCE`]).
    pub recentre_distance: Option<f64>,
}

/// A steady-state window for short runs (sweeps): settle for `min(5 / (zeta_c omega_nc),
/// max_settle_periods * P)` after onset, then average over `periods` whole contact periods P. The
/// mean of a lightly damped oscillation over whole periods is within about `zeta_c` of its
/// amplitude of the steady value, so capping the settling keeps the mean accurate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyStateOptions {
    /// Largest settling time, in contact periods.
    pub max_settle_periods: f64,
    /// Whole periods averaged.
    pub periods: usize,
}

/// The joint angles of the paper's example by inverse kinematics: end-effector at (0.1, 0.1) m at
/// 60 deg with the base CoM at (-2.0, 0.05) m, orientation 0. Of the two elbow branches this is
/// the one with joint 2 positive (elbow turned counter-clockwise), which keeps joint 2 away from
/// zero, the arm's singularity, over the whole approach.
pub fn paper_initial_configuration(
    model: &ChaserModel,
    ee: &EndEffector,
) -> Result<Vec<f64>, SimError> {
    let target = Isometry3::from_parts(
        Translation3::new(0.1, 0.1, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 60f64.to_radians()),
    );
    let q0 = [-2.0, 0.05, 0.0, -0.3, 2.4, 0.0];
    let opts = IkOptions {
        space: TaskSpace::Planar,
        ..IkOptions::default()
    };
    Ok(solve_ik(model, ee, &target, &q0, &opts)?.q)
}

impl Scenario {
    /// The trace columns of this scenario's runs: its joints, the orbit columns in orbit, the
    /// friction columns with friction, the configuration columns when `trace.configuration`
    /// asks for them.
    pub fn trace_schema(&self) -> crate::TraceSchema {
        let orbit = self.orbit.is_some();
        let mut schema = crate::TraceSchema::of(self.chaser.num_joints(), orbit);
        if self.contact.friction.is_some() {
            schema = schema.with_friction();
        }
        if self.trace.configuration {
            schema.with_configuration(self.chaser.nq(), orbit)
        } else {
            schema
        }
    }

    /// The paper's planar example (section V): the Table I chaser, target 100 kg / 50 kg m^2 at
    /// rest at (2.5, 2.5) m, l0 = 0.1 m, k_e = 10 kN/m, k_d = 100 N/m, F_d = 0.1 N, zeta_f = 1,
    /// omega_nf = 0.6 rad/s, end-effector from (0.1, 0.1) m at 60 deg to the contact pose at 0 deg
    /// (n = +x) in T = 100 s, run to 130 s with continuous control and Dormand-Prince 5(4).
    pub fn paper_planar() -> Result<Self, SimError> {
        let chaser = planar_table1().build(RootJoint::Planar)?;
        let ee = chaser.end_effector(TABLE1_EE_LINK, Isometry3::identity())?;
        let q0 = paper_initial_configuration(&chaser, &ee)?;
        let nv = chaser.nv();
        let target = TargetBody::new(
            100.0,
            Matrix3::from_diagonal(&Vector3::new(50.0, 50.0, 50.0)),
        )?;
        let IntegratorKind::Dopri5 { rtol, .. } = IntegratorKind::default() else {
            unreachable!("the default integrator is adaptive")
        };
        Ok(Self {
            name: "paper_planar".into(),
            chaser,
            ee,
            q0,
            u0: vec![0.0; nv],
            space: TaskSpace::Planar,
            target,
            target_state: TargetState::at_rest(Vector3::new(2.5, 2.5, 0.0)),
            normal_body: Vector3::x(),
            contact: ContactLaw::spring(1e4, 0.1)?,
            design: DesignParams::default(),
            trajectory: TrajectoryOptions {
                duration: 100.0,
                order: PolynomialOrder::Quintic,
                impact_velocity: None,
            },
            contact_attitude: Matrix3::identity(),
            controller: ControllerOptions::default(),
            integrator: IntegratorKind::default(),
            duration: 130.0,
            trace: TraceOptions {
                interval: Some(0.01),
                ..TraceOptions::default()
            },
            steady_state: None,
            limits: RunLimits::default(),
            accuracy: Accuracy::Design {
                step_tolerance: SCENARIO_STEP_TOLERANCE,
                reference_rtol: rtol,
                derive_atol: true,
            },
            orbit: None,
        })
    }
}
