//! The settings of a [`Scenario`](crate::Scenario) the engine can find wrong, by name: its errors
//! point at a [`Setting`], never at a key of a file. A caller with its own names for them (the
//! scenario file's key paths, in the root package) renders an error with
//! [`SimError::explain`](crate::SimError::explain); `Display` names each by its place in
//! `Scenario`.

use std::borrow::Cow;
use std::fmt;

/// One setting of a [`Scenario`](crate::Scenario).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Setting {
    /// The chaser's root joint (`chaser`).
    ChaserRoot,
    /// The target's parameters as a whole (`target`).
    Target,
    /// The target's mass (`target.mass`).
    TargetMass,
    /// The target's initial velocity (`target_state.velocity`).
    TargetVelocity,
    /// The target's initial angular velocity (`target_state.angular_velocity`).
    TargetAngularVelocity,
    /// The contact normal in the target's frame (`normal_body`).
    TargetNormal,
    /// The contact model as a whole (`contact`).
    Contact,
    /// The wrist's contact stiffness k_e (`contact.stiffness`).
    ContactStiffness,
    /// The approach's duration (`trajectory.duration`).
    TrajectoryDuration,
    /// The planned impact velocity (`trajectory.impact_velocity`).
    ImpactVelocity,
    /// The end-effector's attitude at contact (`contact_attitude`).
    ContactAttitude,
    /// The controller as a whole (`controller`).
    Controller,
    /// The control period (`controller.period`).
    ControllerPeriod,
    /// The measurement delay in control periods (`controller.delay_periods`).
    DelayPeriods,
    /// The measurement noise as a whole (`controller.noise`).
    Noise,
    /// The force measurement's noise (`controller.noise.force`).
    NoiseForce,
    /// The position measurement's noise (`controller.noise.position`).
    NoisePosition,
    /// The attitude measurement's noise (`controller.noise.attitude`).
    NoiseAttitude,
    /// The velocity measurement's noise (`controller.noise.velocity`).
    NoiseVelocity,
    /// The angular velocity measurement's noise (`controller.noise.angular_velocity`).
    NoiseAngularVelocity,
    /// The force sensor's deadband (`controller.force_deadband`).
    ForceDeadband,
    /// The joint torque limit (`controller.limits.joint_torque`).
    JointTorqueLimit,
    /// The base force limit (`controller.limits.base_force`).
    BaseForceLimit,
    /// The base torque limit (`controller.limits.base_torque`).
    BaseTorqueLimit,
    /// The controller's estimate of the target's mass (`controller.target_mass_estimate`).
    TargetMassEstimate,
    /// The posture task's base velocity damping (`controller.posture.base_velocity_damping`).
    PostureBaseVelocityDamping,
    /// The posture task's base angular damping (`controller.posture.base_angular_damping`).
    PostureBaseAngularDamping,
    /// The posture task's joint stiffness (`controller.posture.joint_stiffness`).
    PostureJointStiffness,
    /// The posture task's joint damping (`controller.posture.joint_damping`).
    PostureJointDamping,
    /// The posture task's joint reference (`controller.posture.joint_reference`).
    PostureJointReference,
    /// The run's duration (`duration`).
    Duration,
    /// RK4's step (`integrator`, `Rk4 { dt }`).
    Dt,
    /// Dormand-Prince's relative tolerance (`integrator`, `Dopri5 { rtol }`).
    Rtol,
    /// Dormand-Prince's absolute tolerance (`integrator`, `Dopri5 { atol }`).
    Atol,
    /// Dormand-Prince's largest step (`integrator`, `Dopri5 { max_step }`).
    MaxStep,
    /// A setting of the caller's own integrator, by the name
    /// [`IntegratorMethod::settings`](crate::IntegratorMethod::settings) gives it.
    IntegratorSetting(&'static str),
    /// The step tolerance the error scales derive from (`accuracy`, `Design { step_tolerance }`).
    StepTolerance,
    /// The step budget (`limits.max_steps`).
    MaxSteps,
    /// The trace-row budget (`limits.max_trace_rows`).
    MaxTraceRows,
    /// The trace's interval (`trace.interval`).
    TraceInterval,
}

impl Setting {
    /// Every setting (a custom integrator's by an empty name).
    pub const ALL: [Setting; 40] = {
        use Setting::*;
        [
            ChaserRoot,
            Target,
            TargetMass,
            TargetVelocity,
            TargetAngularVelocity,
            TargetNormal,
            Contact,
            ContactStiffness,
            TrajectoryDuration,
            ImpactVelocity,
            ContactAttitude,
            Controller,
            ControllerPeriod,
            DelayPeriods,
            Noise,
            NoiseForce,
            NoisePosition,
            NoiseAttitude,
            NoiseVelocity,
            NoiseAngularVelocity,
            ForceDeadband,
            JointTorqueLimit,
            BaseForceLimit,
            BaseTorqueLimit,
            TargetMassEstimate,
            PostureBaseVelocityDamping,
            PostureBaseAngularDamping,
            PostureJointStiffness,
            PostureJointDamping,
            PostureJointReference,
            Duration,
            Dt,
            Rtol,
            Atol,
            MaxStep,
            IntegratorSetting(""),
            StepTolerance,
            MaxSteps,
            MaxTraceRows,
            TraceInterval,
        ]
    };

    /// The setting of an integrator by the name its
    /// [`IntegratorMethod::settings`](crate::IntegratorMethod::settings) gives: the built-in
    /// methods' names as their own settings, any other as [`Setting::IntegratorSetting`].
    pub fn of_integrator(name: &'static str) -> Setting {
        match name {
            "dt" => Setting::Dt,
            "rtol" => Setting::Rtol,
            "atol" => Setting::Atol,
            "max_step" => Setting::MaxStep,
            other => Setting::IntegratorSetting(other),
        }
    }

    /// Where the setting is in a [`Scenario`](crate::Scenario) (what `Display` writes).
    pub fn field(self) -> Cow<'static, str> {
        use Setting::*;
        Cow::Borrowed(match self {
            ChaserRoot => "chaser (root joint)",
            Target => "target",
            TargetMass => "target.mass",
            TargetVelocity => "target_state.velocity",
            TargetAngularVelocity => "target_state.angular_velocity",
            TargetNormal => "normal_body",
            Contact => "contact",
            ContactStiffness => "contact.stiffness",
            TrajectoryDuration => "trajectory.duration",
            ImpactVelocity => "trajectory.impact_velocity",
            ContactAttitude => "contact_attitude",
            Controller => "controller",
            ControllerPeriod => "controller.period",
            DelayPeriods => "controller.delay_periods",
            Noise => "controller.noise",
            NoiseForce => "controller.noise.force",
            NoisePosition => "controller.noise.position",
            NoiseAttitude => "controller.noise.attitude",
            NoiseVelocity => "controller.noise.velocity",
            NoiseAngularVelocity => "controller.noise.angular_velocity",
            ForceDeadband => "controller.force_deadband",
            JointTorqueLimit => "controller.limits.joint_torque",
            BaseForceLimit => "controller.limits.base_force",
            BaseTorqueLimit => "controller.limits.base_torque",
            TargetMassEstimate => "controller.target_mass_estimate",
            PostureBaseVelocityDamping => "controller.posture.base_velocity_damping",
            PostureBaseAngularDamping => "controller.posture.base_angular_damping",
            PostureJointStiffness => "controller.posture.joint_stiffness",
            PostureJointDamping => "controller.posture.joint_damping",
            PostureJointReference => "controller.posture.joint_reference",
            Duration => "duration",
            Dt => "integrator (dt)",
            Rtol => "integrator (rtol)",
            Atol => "integrator (atol)",
            MaxStep => "integrator (max_step)",
            IntegratorSetting(name) => return Cow::Owned(format!("integrator ({name})")),
            StepTolerance => "accuracy (step_tolerance)",
            MaxSteps => "limits.max_steps",
            MaxTraceRows => "limits.max_trace_rows",
            TraceInterval => "trace.interval",
        })
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.field())
    }
}

/// A piece of a [`Message`]: text, or a setting the reader's names render.
#[derive(Clone, Debug, PartialEq)]
pub enum Piece {
    /// Text as it is.
    Text(Cow<'static, str>),
    /// A setting, by the name the renderer gives it.
    Setting(Setting),
}

impl From<&'static str> for Piece {
    fn from(s: &'static str) -> Piece {
        Piece::Text(Cow::Borrowed(s))
    }
}

impl From<String> for Piece {
    fn from(s: String) -> Piece {
        Piece::Text(Cow::Owned(s))
    }
}

impl From<Setting> for Piece {
    fn from(s: Setting) -> Piece {
        Piece::Setting(s)
    }
}

/// What is wrong, in words that may name settings: rendered with the caller's names for them
/// ([`Message::render`]), or with their places in `Scenario` (`Display`). Written with
/// [`message!`](crate::message).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Message(pub Vec<Piece>);

impl Message {
    /// The text, each setting named by `name`.
    pub fn render(&self, name: &dyn Fn(Setting) -> Cow<'static, str>) -> String {
        let mut out = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => out.push_str(t),
                Piece::Setting(s) => out.push_str(&name(*s)),
            }
        }
        out
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&|s| s.field()))
    }
}

impl From<String> for Message {
    fn from(s: String) -> Message {
        Message(vec![s.into()])
    }
}

impl From<&'static str> for Message {
    fn from(s: &'static str) -> Message {
        Message(vec![s.into()])
    }
}

/// A [`Message`] from pieces: text (`&'static str` or `String`) and [`Setting`]s, in order.
#[macro_export]
macro_rules! message {
    ($($piece:expr),+ $(,)?) => {
        $crate::Message(vec![$($crate::Piece::from($piece)),+])
    };
}
