//! The settings of a [`Scenario`](crate::Scenario) the engine can find wrong, by name: its errors
//! point at a [`Setting`], never at a key of a file. A caller with its own names for them (the
//! scenario file's key paths, in the root package) renders an error with
//! [`SimError::explain`](crate::SimError::explain); `Display` names each by its place in
//! `Scenario`.

use std::borrow::Cow;
use std::fmt;

/// The settings: each variant's doc, name and place in `Scenario` once; `Setting`, its `ALL` and
/// `field` are made from the list.
macro_rules! settings {
    ($($(#[doc = $doc:expr])* $name:ident => $field:literal,)*) => {
        /// One setting of a [`Scenario`](crate::Scenario).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Setting {
            $($(#[doc = $doc])* $name,)*
            /// A setting of the caller's own integrator, by the name
            /// [`IntegratorMethod::settings`](crate::IntegratorMethod::settings) gives it.
            IntegratorSetting(&'static str),
        }

        impl Setting {
            /// Every setting (a custom integrator's by an empty name).
            pub const ALL: [Setting; [$(stringify!($name),)*].len() + 1] =
                [$(Setting::$name,)* Setting::IntegratorSetting("")];

            /// Where the setting is in a [`Scenario`](crate::Scenario) (what `Display` writes).
            pub fn field(self) -> Cow<'static, str> {
                match self {
                    $(Setting::$name => Cow::Borrowed(concat!("scenario.", $field)),)*
                    Setting::IntegratorSetting(name) => {
                        Cow::Owned(format!("scenario.integrator ({name})"))
                    }
                }
            }
        }
    };
}

settings! {
    /// The chaser's root joint.
    ChaserRoot => "chaser (root joint)",
    /// The target's parameters as a whole.
    Target => "target",
    /// The target's mass.
    TargetMass => "target.mass",
    /// The target's initial velocity.
    TargetVelocity => "target_state.velocity",
    /// The target's initial angular velocity.
    TargetAngularVelocity => "target_state.angular_velocity",
    /// The contact normal in the target's frame.
    TargetNormal => "normal_body",
    /// The contact model as a whole.
    Contact => "contact",
    /// The wrist's contact stiffness k_e.
    ContactStiffness => "contact.stiffness",
    /// The static friction coefficient mu_s.
    StaticFriction => "contact.friction (mu_s)",
    /// The friction's tangential stiffness k_t.
    TangentialStiffness => "contact.friction (stiffness)",
    /// The friction's tangential damping c_t.
    TangentialDamping => "contact.friction (damping)",
    /// The approach's duration.
    TrajectoryDuration => "trajectory.duration",
    /// The planned impact velocity.
    ImpactVelocity => "trajectory.impact_velocity",
    /// The end-effector's attitude at contact.
    ContactAttitude => "contact_attitude",
    /// The controller as a whole.
    Controller => "controller",
    /// The control period.
    ControllerPeriod => "controller.period",
    /// The measurement delay in control periods.
    DelayPeriods => "controller.delay_periods",
    /// The measurement noise as a whole.
    Noise => "controller.noise",
    /// The force measurement's noise.
    NoiseForce => "controller.noise.force",
    /// The position measurement's noise.
    NoisePosition => "controller.noise.position",
    /// The attitude measurement's noise.
    NoiseAttitude => "controller.noise.attitude",
    /// The velocity measurement's noise.
    NoiseVelocity => "controller.noise.velocity",
    /// The angular velocity measurement's noise.
    NoiseAngularVelocity => "controller.noise.angular_velocity",
    /// The force sensor's deadband.
    ForceDeadband => "controller.force_deadband",
    /// The joint torque limit.
    JointTorqueLimit => "controller.limits.joint_torque",
    /// The base force limit.
    BaseForceLimit => "controller.limits.base_force",
    /// The base torque limit.
    BaseTorqueLimit => "controller.limits.base_torque",
    /// The masses of the controller's own model of the chaser (a model error).
    ControllerMassScale => "controller.model (masses)",
    /// The rotational inertias of the controller's own model of the chaser (a model error).
    ControllerInertiaScale => "controller.model (inertias)",
    /// The controller's estimate of the target's mass.
    TargetMassEstimate => "controller.target_mass_estimate",
    /// The posture task's base velocity damping.
    PostureBaseVelocityDamping => "controller.posture.base_velocity_damping",
    /// The posture task's base angular damping.
    PostureBaseAngularDamping => "controller.posture.base_angular_damping",
    /// The posture task's joint stiffness.
    PostureJointStiffness => "controller.posture.joint_stiffness",
    /// The posture task's joint damping.
    PostureJointDamping => "controller.posture.joint_damping",
    /// The posture task's joint reference.
    PostureJointReference => "controller.posture.joint_reference",
    /// The altitude below which the target has entered the atmosphere.
    EntryAltitude => "orbit.entry_altitude",
    /// The run's duration.
    Duration => "duration",
    /// RK4's step.
    Dt => "integrator (dt)",
    /// Dormand-Prince's relative tolerance.
    Rtol => "integrator (rtol)",
    /// Dormand-Prince's absolute tolerance.
    Atol => "integrator (atol)",
    /// Dormand-Prince's largest step.
    MaxStep => "integrator (max_step)",
    /// The step tolerance the error scales derive from.
    StepTolerance => "accuracy (step_tolerance)",
    /// The step budget.
    MaxSteps => "limits.max_steps",
    /// The trace-row budget.
    MaxTraceRows => "limits.max_trace_rows",
    /// How far a drifting target may go before a run without an orbit moves its origin.
    RecentreDistance => "limits.recentre_distance",
    /// The trace's interval.
    TraceInterval => "trace.interval",
}

impl Setting {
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
    /// Appends `settings`, separated by commas.
    pub fn push_settings(&mut self, settings: &[Setting]) {
        for (i, &s) in settings.iter().enumerate() {
            if i > 0 {
                self.0.push(", ".into());
            }
            self.0.push(s.into());
        }
    }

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
