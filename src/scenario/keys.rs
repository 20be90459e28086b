//! The one table from the engine's settings ([`Setting`]) to the scenario file's key paths: the
//! engine's errors and warnings name a setting, and the scenario layer, the CLI and the Python
//! package render them with [`key`]. `docs/scenario.md` documents every key of the table (its
//! test reads [`Setting::ALL`]); the lower crates name their parameters by typed values, mapped
//! here too: the gain design's inputs and derived figures ([`design_key`]), the contact's and
//! the target body's parameters ([`contact_key`]) and the orbit's ([`orbit_key`]).

use std::borrow::Cow;

use deorbit_control::DesignFigure;
use deorbit_sim::{Message, Setting, SimError};

/// The key path of `setting` in a scenario file.
pub fn key(setting: Setting) -> Cow<'static, str> {
    use Setting::*;
    Cow::Borrowed(match setting {
        ChaserRoot => "chaser.root",
        Target => "target",
        TargetMass => "target.mass",
        TargetVelocity => "target.velocity",
        TargetAngularVelocity => "target.angular_velocity",
        TargetNormal => "target.normal",
        Contact => "contact",
        ContactStiffness => "contact.k_e",
        StaticFriction => "contact.mu_s",
        TangentialStiffness => "contact.k_t",
        TangentialDamping => "contact.c_t",
        TrajectoryDuration => "trajectory.duration",
        ImpactVelocity => "trajectory.impact_velocity",
        ContactAttitude => "trajectory.contact_rpy_deg",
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
        JointTorqueLimit => "controller.joint_torque_limit",
        BaseForceLimit => "controller.base_force_limit",
        BaseTorqueLimit => "controller.base_torque_limit",
        TargetMassEstimate => "controller.target_mass_estimate",
        ControllerMassScale => "controller.mass_scale",
        ControllerInertiaScale => "controller.inertia_scale",
        PostureBaseVelocityDamping => "controller.posture.base_velocity_damping",
        PostureBaseAngularDamping => "controller.posture.base_angular_damping",
        PostureJointStiffness => "controller.posture.joint_stiffness",
        PostureJointDamping => "controller.posture.joint_damping",
        PostureJointReference => "controller.posture.joint_reference",
        EntryAltitude => "orbit.entry_altitude",
        Duration => "simulation.duration",
        Dt => "simulation.dt",
        Rtol => "simulation.rtol",
        Atol => "simulation.atol",
        MaxStep => "simulation.max_step",
        IntegratorSetting(name) => return Cow::Owned(format!("simulation.{name}")),
        StepTolerance => "simulation.step_tolerance",
        MaxSteps => "simulation.max_steps",
        MaxTraceRows => "simulation.max_trace_rows",
        RecentreDistance => "simulation.recentre_distance",
        TraceInterval => "simulation.trace_interval",
    })
}

/// The key of a gain-design figure: the input's key, or `design` for a derived figure (m_d,
/// b_d, zeta_c, omega_nc, e_ss, v_d) that overflows or underflows.
pub(crate) fn design_key(figure: DesignFigure) -> &'static str {
    use DesignFigure::*;
    match figure {
        ZetaF => "design.zeta_f",
        OmegaNf => "design.omega_nf",
        Kd => "design.k_d",
        Ke => "contact.k_e",
        Fd => "design.f_d",
        Md | Bd | ZetaC | OmegaNc | Ess | Vd => "design",
    }
}

/// The key of a contact or target-body parameter.
pub(crate) fn contact_key(e: &deorbit_contact::ContactError) -> &'static str {
    use deorbit_contact::ContactParam::*;
    match e {
        deorbit_contact::ContactError::InvalidParameter { param, .. } => match param {
            TargetMass => "target.mass",
            AttitudeKp => "target.attitude_kp",
            AttitudeKd => "target.attitude_kd",
            TargetInertia => "target.inertia_diag",
            Stiffness => "contact.k_e",
            NaturalLength => "contact.l0",
            HuntCrossley => "contact.hunt_crossley",
            Face => "contact.face",
            StaticFriction => "contact.mu_s",
            KineticFriction => "contact.mu_k",
            TangentialStiffness => "contact.k_t",
            TangentialDamping => "contact.c_t",
        },
        _ => "target",
    }
}

/// The key of an orbit-layer error in the `[orbit]` table; `by_altitude`: the orbit's size is
/// given as `orbit.altitude` (else `orbit.semi_major_axis`).
pub(crate) fn orbit_key(e: &deorbit_orbit::OrbitError, by_altitude: bool) -> &'static str {
    use deorbit_orbit::OrbitParam::*;
    match e {
        deorbit_orbit::OrbitError::InvalidParameter { param, .. } => match param {
            Eccentricity => "orbit.eccentricity",
            Inclination => "orbit.inclination_deg",
            Raan => "orbit.raan_deg",
            ArgPerigee => "orbit.arg_perigee_deg",
            TrueAnomaly => "orbit.true_anomaly_deg",
            SemiMajorAxis if !by_altitude => "orbit.semi_major_axis",
            _ => "orbit.altitude",
        },
        _ => "orbit",
    }
}

/// A simulator error on one line, its settings named by their keys.
pub fn explain(e: &SimError) -> String {
    e.explain(&key)
}

/// A warning or message of the simulator, its settings named by their keys.
pub fn render(m: &Message) -> String {
    m.render(&key)
}
