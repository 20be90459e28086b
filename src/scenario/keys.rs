//! The one table from the engine's settings ([`Setting`]) to the scenario file's key paths: the
//! engine's errors and warnings name a setting, and the scenario layer, the CLI and the Python
//! package render them with [`key`]. `docs/scenario.md` documents every key of the table (its
//! test reads [`Setting::ALL`]); the design's inputs and derived figures are named by the gain
//! design ([`design_key`]), the target body's and the orbit's by theirs ([`target_key`],
//! [`orbit_key`]).

use std::borrow::Cow;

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
        PostureBaseVelocityDamping => "controller.posture.base_velocity_damping",
        PostureBaseAngularDamping => "controller.posture.base_angular_damping",
        PostureJointStiffness => "controller.posture.joint_stiffness",
        PostureJointDamping => "controller.posture.joint_damping",
        PostureJointReference => "controller.posture.joint_reference",
        Duration => "simulation.duration",
        Dt => "simulation.dt",
        Rtol => "simulation.rtol",
        Atol => "simulation.atol",
        MaxStep => "simulation.max_step",
        IntegratorSetting(name) => return Cow::Owned(format!("simulation.{name}")),
        StepTolerance => "simulation.step_tolerance",
        MaxSteps => "simulation.max_steps",
        MaxTraceRows => "simulation.max_trace_rows",
        TraceInterval => "simulation.trace_interval",
    })
}

/// The key of a gain-design error by the name the design gives it: the input's key, or `design`
/// for a derived figure (m_d, b_d, zeta_c, omega_nc, e_ss, v_d) that overflows or underflows.
pub(crate) fn design_key(name: &str) -> Option<&'static str> {
    Some(match name {
        "zeta_f" => "design.zeta_f",
        "omega_nf" => "design.omega_nf",
        "k_d" => "design.k_d",
        "k_e" => "contact.k_e",
        "f_d" => "design.f_d",
        "m_d" | "b_d" | "zeta_c" | "omega_nc" | "e_ss" | "v_d" => "design",
        _ => return None,
    })
}

/// The key of a target-body error.
pub(crate) fn target_key(e: &deorbit_contact::ContactError) -> &'static str {
    match e {
        deorbit_contact::ContactError::InvalidParameter { name, .. } => match *name {
            "target mass" => "target.mass",
            "target attitude kp" => "target.attitude_kp",
            "target attitude kd" => "target.attitude_kd",
            n if n.starts_with("target inertia") => "target.inertia_diag",
            _ => "target",
        },
        _ => "target",
    }
}

/// The key of an orbit-layer error.
pub(crate) fn orbit_key(e: &deorbit_orbit::OrbitError) -> &'static str {
    match e {
        deorbit_orbit::OrbitError::InvalidParameter { name, .. } => match *name {
            "eccentricity" => "orbit.eccentricity",
            "inclination" => "orbit.inclination_deg",
            "raan" => "orbit.raan_deg",
            "arg_perigee" => "orbit.arg_perigee_deg",
            "true_anomaly" => "orbit.true_anomaly_deg",
            _ => "orbit.altitude",
        },
        deorbit_orbit::OrbitError::NotBound(_) => "orbit",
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
