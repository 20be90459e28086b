//! The TOML scenario schema: everything the simulator takes, in a file a user can write. Units are
//! SI except where the key says otherwise (`*_deg`). Unknown keys are errors naming the key and
//! line; URDF paths are relative to the scenario file.
//!
//! The paper's example is [`PAPER_PLANAR_TOML`] (`examples/paper_planar.toml`), the embedded
//! default of `deorbit simulate`.

use std::path::{Path, PathBuf};

use deorbit_contact::{AttitudeMode, ContactLaw, TargetBody, TargetState};
use deorbit_control::{ActuatorLimits, BlendDerivatives, BlendParams, DesignParams};
use deorbit_kinematics::{
    ChaserBuilder, ChaserModel, IkOptions, RigidInertia, RootJoint, SpacecraftBase, TaskSpace,
    builder_from_urdf_file, catalog, solve_ik,
};
use deorbit_planner::PolynomialOrder;
use deorbit_sim::{
    ControllerOptions, IntegratorKind, NoiseOptions, Scenario, TraceOptions, TrajectoryOptions,
};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The paper's planar example as a scenario file (`examples/paper_planar.toml`).
pub const PAPER_PLANAR_TOML: &str = include_str!("../examples/paper_planar.toml");

/// Errors loading a scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax, an unknown or missing key, or a wrong type.
    #[error("{path}: line {line}: {message}")]
    Toml {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// The parser's message (names the key).
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{path}: {key}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// A pose: translation and roll-pitch-yaw in degrees.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Translation (m).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (deg).
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl PoseFile {
    fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            rpy_deg(&self.rpy_deg),
        )
    }
}

fn rpy_deg(r: &[f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(r[0].to_radians(), r[1].to_radians(), r[2].to_radians())
}

/// A spacecraft base for an arm URDF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Mass (kg).
    pub mass: f64,
    /// CoM in the base frame (m).
    #[serde(default)]
    pub com: [f64; 3],
    /// Principal inertia about the CoM (kg m^2), or use `inertia`.
    #[serde(default)]
    pub inertia_diag: Option<[f64; 3]>,
    /// Full inertia tensor about the CoM (kg m^2), rows.
    #[serde(default)]
    pub inertia: Option<[[f64; 3]; 3]>,
}

/// An arm mounted on the base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmFile {
    /// Arm URDF (relative to the scenario file).
    pub urdf: PathBuf,
    /// Pose of the arm's root link in the base frame.
    #[serde(default)]
    pub mount: PoseFile,
}

/// The chaser's initial state: `q` directly, or an end-effector pose solved by IK.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Configuration q (overrides the IK keys).
    #[serde(default)]
    pub q: Option<Vec<f64>>,
    /// Velocity u (default zero).
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    /// End-effector position for IK (m).
    #[serde(default)]
    pub ee_position: Option<[f64; 3]>,
    /// End-effector attitude for IK (deg).
    #[serde(default)]
    pub ee_rpy_deg: Option<[f64; 3]>,
    /// Base CoM position, held during IK (m).
    #[serde(default)]
    pub base_position: [f64; 3],
    /// Base attitude, held during IK (deg).
    #[serde(default)]
    pub base_rpy_deg: [f64; 3],
    /// Initial guess of the joints for IK (selects the elbow branch).
    #[serde(default)]
    pub joints_guess: Option<Vec<f64>>,
}

/// The chaser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChaserFile {
    /// A built-in model: `planar_table1`, `ur5_on_base` or `kinova_on_base`.
    #[serde(default)]
    pub model: Option<String>,
    /// A chaser URDF (relative to the scenario file).
    #[serde(default)]
    pub urdf: Option<PathBuf>,
    /// A spacecraft base (with `arm`).
    #[serde(default)]
    pub base: Option<BaseFile>,
    /// An arm URDF mounted on `base`.
    #[serde(default)]
    pub arm: Option<ArmFile>,
    /// Root joint: fixed, planar or free.
    pub root: String,
    /// End-effector link.
    pub ee_link: String,
    /// Contact-frame offset from the end-effector link (its x-axis is n at contact).
    #[serde(default)]
    pub ee_offset: PoseFile,
    /// Initial state.
    pub initial: InitialFile,
}

/// The target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetFile {
    /// Mass (kg).
    pub mass: f64,
    /// Principal inertia (kg m^2).
    pub inertia_diag: [f64; 3],
    /// CoM position (m).
    pub position: [f64; 3],
    /// Attitude (deg).
    #[serde(default)]
    pub rpy_deg: [f64; 3],
    /// CoM velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular velocity, world (rad/s).
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// `held` (ideal attitude control), `free`, or `pd` with `attitude_kp`, `attitude_kd`.
    #[serde(default = "held")]
    pub attitude: String,
    /// PD gain (N m/rad).
    #[serde(default)]
    pub attitude_kp: Option<f64>,
    /// PD gain (N m s/rad).
    #[serde(default)]
    pub attitude_kd: Option<f64>,
    /// Contact point relative to the CoM, body frame (m).
    #[serde(default)]
    pub contact_point: [f64; 3],
    /// Contact normal, body frame (the chaser pushes along it); or give the contact attitude
    /// (`trajectory.contact_rpy_deg`) alone, or both if they agree within 1e-4 rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
}

fn held() -> String {
    "held".into()
}

/// The wrist's contact law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Natural length l0 (m).
    pub l0: f64,
    /// Stiffness k_e (N/m).
    pub k_e: f64,
    /// Hunt-Crossley damping (N s/m^2).
    #[serde(default)]
    pub hunt_crossley: f64,
}

/// Gain design and blending.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// zeta_f.
    pub zeta_f: f64,
    /// omega_n,f (rad/s).
    pub omega_nf: f64,
    /// k_d (N/m).
    pub k_d: f64,
    /// F_d (N).
    pub f_d: f64,
    /// `a` of eq. (45) (N); default 1e-6 of the steady contact force.
    #[serde(default)]
    pub a: Option<f64>,
    /// `a2` of eq. (44) (N), `a1 = 1/a2`; default 1e-6 of the steady contact force.
    #[serde(default)]
    pub a2: Option<f64>,
    /// `frozen` (default) or `force_rate`.
    #[serde(default)]
    pub blend_derivatives: Option<String>,
}

/// The approach trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryFile {
    /// T (s).
    pub duration: f64,
    /// `quintic` (default) or `cubic`.
    #[serde(default)]
    pub order: Option<String>,
    /// Impact velocity override (m/s); default v_d.
    #[serde(default)]
    pub impact_velocity: Option<f64>,
    /// End-effector attitude at contact (deg, world at t = 0); its x-axis is the contact normal.
    /// Absent: built from `target.normal` and `contact_roll_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_rpy_deg: Option<[f64; 3]>,
    /// With the normal alone: the contact attitude's roll about the normal (deg, default 0) from
    /// the frame whose z-axis is the world z-axis made perpendicular to n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_roll_deg: Option<f64>,
}

/// Measurement noise.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseFile {
    /// Force noise (N).
    #[serde(default)]
    pub force: f64,
    /// Position noise (m).
    #[serde(default)]
    pub position: f64,
    /// Attitude noise (rad).
    #[serde(default)]
    pub attitude: f64,
    /// Velocity noise (m/s).
    #[serde(default)]
    pub velocity: f64,
    /// Angular-velocity noise (rad/s).
    #[serde(default)]
    pub angular_velocity: f64,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
}

/// The controller's options and beliefs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Control period (s); absent: continuous.
    #[serde(default)]
    pub period: Option<f64>,
    /// Measurement delay in periods.
    #[serde(default)]
    pub delay_periods: usize,
    /// Target-mass estimate (kg); default the true mass.
    #[serde(default)]
    pub target_mass_estimate: Option<f64>,
    /// Scale of the target's inertia in the controller's target model; default 1 (the true one).
    #[serde(default)]
    pub target_inertia_scale: Option<f64>,
    /// The controller's model of the target's attitude: `held` (no angular acceleration: the
    /// `x_d,c` feed-forward uses the mass alone) or `free` (eq. 2 with the inertia estimate);
    /// default the target's true behaviour.
    #[serde(default)]
    pub target_attitude_model: Option<String>,
    /// Scale of every body mass in the controller's model.
    #[serde(default)]
    pub mass_scale: Option<f64>,
    /// Scale of every body inertia in the controller's model.
    #[serde(default)]
    pub inertia_scale: Option<f64>,
    /// Joint torque limit (N m).
    #[serde(default)]
    pub joint_torque_limit: Option<f64>,
    /// Thruster force limit per axis (N).
    #[serde(default)]
    pub base_force_limit: Option<f64>,
    /// Reaction-wheel torque limit per axis (N m).
    #[serde(default)]
    pub base_torque_limit: Option<f64>,
    /// Measurement noise.
    #[serde(default)]
    pub noise: NoiseFile,
    /// Force deadband of the blends (N).
    #[serde(default)]
    pub force_deadband: Option<f64>,
    /// Null-space posture control for long pushes.
    #[serde(default)]
    pub posture: Option<PostureFile>,
}

/// Null-space posture control (`[controller.posture]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureFile {
    /// Joint positions to hold (rad); default the initial joints.
    #[serde(default)]
    pub joint_reference: Option<Vec<f64>>,
    /// Joint stiffness (N m/rad).
    pub joint_stiffness: f64,
    /// Joint damping (N m s/rad).
    pub joint_damping: f64,
    /// Base CoM velocity damping toward the target's velocity (N s/m).
    pub base_velocity_damping: f64,
    /// Base angular-velocity damping (N m s/rad).
    pub base_angular_damping: f64,
}

/// Integration and output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationFile {
    /// End time (s).
    pub duration: f64,
    /// `dopri5` (default) or `rk4`.
    #[serde(default)]
    pub integrator: Option<String>,
    /// Relative tolerance (dopri5).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (dopri5).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Largest step (dopri5) (s).
    #[serde(default)]
    pub max_step: Option<f64>,
    /// Step (rk4) (s).
    #[serde(default)]
    pub dt: Option<f64>,
    /// Trace interval (s); 0 disables the trace.
    #[serde(default)]
    pub trace_interval: Option<f64>,
    /// Step budget (accepted steps); default: ten times the fewest steps the run can take, at
    /// least 1e6, at most 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<usize>,
    /// Trace-row budget; default 1e7.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_trace_rows: Option<usize>,
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name.
    pub name: String,
    /// Chaser.
    pub chaser: ChaserFile,
    /// Target.
    pub target: TargetFile,
    /// Contact.
    pub contact: ContactFile,
    /// Design.
    pub design: DesignFile,
    /// Trajectory.
    pub trajectory: TrajectoryFile,
    /// Controller.
    #[serde(default)]
    pub controller: ControllerFile,
    /// Simulation.
    pub simulation: SimulationFile,
}

impl ScenarioFile {
    /// Parses TOML text; `path` names the file in messages.
    pub fn parse(text: &str, path: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| {
            let start = e.span().map(|s| s.start.min(text.len())).unwrap_or(0);
            let mut line = text[..start].matches('\n').count() + 1;
            let message = e.message().replace('\n', " ").trim().to_string();
            // serde reports an unknown key at its table; point at the key's own line.
            if let Some(key) = message
                .strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
            {
                for (offset, l) in (line..).zip(text[start..].lines()) {
                    let l = l.trim_start();
                    if l.strip_prefix(key)
                        .is_some_and(|rest| rest.trim_start().starts_with('='))
                    {
                        line = offset;
                        break;
                    }
                }
            }
            ScenarioError::Toml {
                path: path.to_string(),
                line,
                message,
            }
        })
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario file serialises")
    }

    /// Builds the simulator's scenario; relative paths resolve against `base_dir`.
    pub fn build(&self, base_dir: &Path, path: &str) -> Result<Scenario, ScenarioError> {
        let invalid = |key: &str, message: String| ScenarioError::Invalid {
            path: path.to_string(),
            key: key.to_string(),
            message,
        };
        let c = &self.chaser;
        let root: RootJoint = c.root.parse().map_err(|m| invalid("chaser.root", m))?;
        let model = match (&c.model, &c.urdf, &c.base, &c.arm) {
            (Some(name), None, None, None) => {
                builtin_model(name, root).map_err(|m| invalid("chaser.model", m))?
            }
            (None, Some(urdf), None, None) => {
                let p = base_dir.join(urdf);
                ChaserModel::from_urdf_file(&p, root)
                    .map_err(|e| invalid("chaser.urdf", e.to_string()))?
            }
            (None, None, Some(b), Some(arm)) => {
                let inertia = match (b.inertia_diag, b.inertia) {
                    (Some(d), None) => Matrix3::from_diagonal(&Vector3::from(d)),
                    (None, Some(m)) => Matrix3::from_fn(|r, k| m[r][k]),
                    _ => {
                        return Err(invalid(
                            "chaser.base",
                            "give exactly one of inertia_diag, inertia".into(),
                        ));
                    }
                };
                let base = SpacecraftBase::new(b.mass, Vector3::from(b.com), inertia);
                let arm_builder = builder_from_urdf_file(base_dir.join(&arm.urdf))
                    .map_err(|e| invalid("chaser.arm.urdf", e.to_string()))?;
                let builder: ChaserBuilder = base
                    .builder()
                    .mount_arm(&base.name, arm_builder, arm.mount.isometry())
                    .map_err(|e| invalid("chaser.arm", e.to_string()))?;
                builder
                    .build(root)
                    .map_err(|e| invalid("chaser", e.to_string()))?
            }
            _ => {
                return Err(invalid(
                    "chaser",
                    "give exactly one of: model, urdf, or base + arm".into(),
                ));
            }
        };
        let ee = model
            .end_effector(&c.ee_link, c.ee_offset.isometry())
            .map_err(|e| invalid("chaser.ee_link", e.to_string()))?;
        let space = TaskSpace::for_model(&model);
        let init = &c.initial;
        let q0 = match (&init.q, &init.ee_position) {
            (Some(q), _) => q.clone(),
            (None, Some(p)) => {
                let mut q = model.neutral_configuration();
                let bp = init.base_position;
                let bq = rpy_deg(&init.base_rpy_deg);
                match root {
                    RootJoint::Free => {
                        q[..3].copy_from_slice(&bp);
                        q[3..7].copy_from_slice(&[bq.w, bq.i, bq.j, bq.k]);
                    }
                    RootJoint::Planar => {
                        q[0] = bp[0];
                        q[1] = bp[1];
                        q[2] = init.base_rpy_deg[2].to_radians();
                    }
                    RootJoint::Fixed => {}
                }
                let nb = root.base_coords();
                if let Some(g) = &init.joints_guess {
                    if g.len() != model.num_joints() {
                        return Err(invalid(
                            "chaser.initial.joints_guess",
                            format!(
                                "{} entries, the model has {} joints",
                                g.len(),
                                model.num_joints()
                            ),
                        ));
                    }
                    q[nb..].copy_from_slice(g);
                }
                let target = Isometry3::from_parts(
                    Translation3::new(p[0], p[1], p[2]),
                    rpy_deg(&init.ee_rpy_deg.unwrap_or([0.0; 3])),
                );
                let opts = IkOptions {
                    space,
                    ..IkOptions::default()
                };
                solve_ik(&model, &ee, &target, &q, &opts)
                    .map_err(|e| invalid("chaser.initial", e.to_string()))?
                    .q
            }
            (None, None) => {
                return Err(invalid(
                    "chaser.initial",
                    "give q, or ee_position (and ee_rpy_deg) for inverse kinematics".into(),
                ));
            }
        };
        deorbit_kinematics::check_configuration(&model, &q0)
            .map_err(|e| invalid("chaser.initial.q", e.to_string()))?;
        let u0 = init.u.clone().unwrap_or_else(|| vec![0.0; model.nv()]);
        deorbit_kinematics::check_velocity(&model, &u0, "u")
            .map_err(|e| invalid("chaser.initial.u", e.to_string()))?;

        let t = &self.target;
        let mut target = TargetBody::new(
            t.mass,
            Matrix3::from_diagonal(&Vector3::from(t.inertia_diag)),
        )
        .map_err(|e| invalid("target", e.to_string()))?;
        target.contact_point = Vector3::from(t.contact_point);
        target.attitude_mode = match t.attitude.as_str() {
            "held" => AttitudeMode::Held,
            "free" => AttitudeMode::Free,
            "pd" => AttitudeMode::Pd {
                kp: t.attitude_kp.ok_or_else(|| {
                    invalid(
                        "target.attitude_kp",
                        "required with attitude = \"pd\"".into(),
                    )
                })?,
                kd: t.attitude_kd.ok_or_else(|| {
                    invalid(
                        "target.attitude_kd",
                        "required with attitude = \"pd\"".into(),
                    )
                })?,
            },
            other => {
                return Err(invalid(
                    "target.attitude",
                    format!("'{other}' is not held, free or pd"),
                ));
            }
        };
        target
            .validate()
            .map_err(|e| invalid("target", e.to_string()))?;
        let target_state = TargetState {
            position: Vector3::from(t.position),
            attitude: rpy_deg(&t.rpy_deg),
            velocity: Vector3::from(t.velocity),
            angular_velocity: Vector3::from(t.angular_velocity),
        };
        let contact = ContactLaw {
            stiffness: self.contact.k_e,
            natural_length: self.contact.l0,
            hunt_crossley: self.contact.hunt_crossley,
        };
        contact
            .validate()
            .map_err(|e| invalid("contact", e.to_string()))?;
        let d = &self.design;
        let design = DesignParams {
            zeta_f: d.zeta_f,
            omega_nf: d.omega_nf,
            k_d: d.k_d,
            k_e: self.contact.k_e,
            f_d: d.f_d,
        };
        deorbit_control::ImpedanceDesign::new(design)
            .map_err(|e| invalid("design", e.to_string()))?;
        let defaults = BlendParams::for_design(
            &deorbit_control::ImpedanceDesign::new(design)
                .map_err(|e| invalid("design", e.to_string()))?,
        );
        let blend = (d.a.is_some() || d.a2.is_some()).then(|| BlendParams {
            a: d.a.unwrap_or(defaults.a),
            a2: d.a2.unwrap_or(defaults.a2),
        });
        let derivatives = match d.blend_derivatives.as_deref() {
            None | Some("frozen") => BlendDerivatives::Frozen,
            Some("force_rate") => BlendDerivatives::WithForceRate,
            Some(o) => {
                return Err(invalid(
                    "design.blend_derivatives",
                    format!("'{o}' is not frozen or force_rate"),
                ));
            }
        };
        let tr = &self.trajectory;
        let order = match tr.order.as_deref() {
            None | Some("quintic") => PolynomialOrder::Quintic,
            Some("cubic") => PolynomialOrder::Cubic,
            Some(o) => {
                return Err(invalid(
                    "trajectory.order",
                    format!("'{o}' is not quintic or cubic"),
                ));
            }
        };
        let (normal, contact_attitude) = contact_geometry(t.normal, tr, &target_state.attitude)
            .map_err(|(k, m)| invalid(k, m))?;
        let cf = &self.controller;
        let ctl_model = if cf.mass_scale.is_some() || cf.inertia_scale.is_some() {
            let (ms, is) = (
                cf.mass_scale.unwrap_or(1.0),
                cf.inertia_scale.unwrap_or(1.0),
            );
            Some(
                model
                    .with_inertias(|_, b| RigidInertia::new(b.mass * ms, b.com, b.inertia * is))
                    .map_err(|e| invalid("controller.mass_scale", e.to_string()))?,
            )
        } else {
            None
        };
        let n = &cf.noise;
        let controller = ControllerOptions {
            period: cf.period,
            delay_periods: cf.delay_periods,
            noise: NoiseOptions {
                force: n.force,
                position: n.position,
                attitude: n.attitude,
                velocity: n.velocity,
                angular_velocity: n.angular_velocity,
                seed: n.seed,
            },
            model: ctl_model,
            target_mass_estimate: cf.target_mass_estimate,
            target_inertia_estimate: match cf.target_inertia_scale {
                None => None,
                Some(k) if k.is_finite() && k > 0.0 => Some(target.inertia * k),
                Some(k) => {
                    return Err(invalid(
                        "controller.target_inertia_scale",
                        format!("{k} must be positive and finite"),
                    ));
                }
            },
            target_attitude_estimate: match cf.target_attitude_model.as_deref() {
                None => None,
                Some("held") => Some(AttitudeMode::Held),
                Some("free") => Some(AttitudeMode::Free),
                Some(o) => {
                    return Err(invalid(
                        "controller.target_attitude_model",
                        format!("'{o}' is not held or free"),
                    ));
                }
            },
            limits: ActuatorLimits {
                joint_torque: cf.joint_torque_limit,
                base_force: cf.base_force_limit,
                base_torque: cf.base_torque_limit,
            },
            blend,
            derivatives,
            force_deadband: cf.force_deadband.unwrap_or(0.0),
            posture: cf
                .posture
                .as_ref()
                .map(|p| deorbit_control::PostureControl {
                    joint_reference: p.joint_reference.clone().unwrap_or_default(),
                    joint_stiffness: p.joint_stiffness,
                    joint_damping: p.joint_damping,
                    base_velocity_damping: p.base_velocity_damping,
                    base_angular_damping: p.base_angular_damping,
                }),
        };
        let s = &self.simulation;
        let integrator = match s.integrator.as_deref() {
            None | Some("dopri5") => {
                let IntegratorKind::Dopri5 {
                    rtol,
                    atol,
                    max_step,
                } = IntegratorKind::default()
                else {
                    unreachable!()
                };
                IntegratorKind::Dopri5 {
                    rtol: s.rtol.unwrap_or(rtol),
                    atol: s.atol.unwrap_or(atol),
                    max_step: s.max_step.unwrap_or(max_step),
                }
            }
            Some("rk4") => IntegratorKind::Rk4 {
                dt: s.dt.ok_or_else(|| {
                    invalid("simulation.dt", "required with integrator = \"rk4\"".into())
                })?,
            },
            Some(o) => {
                return Err(invalid(
                    "simulation.integrator",
                    format!("'{o}' is not dopri5 or rk4"),
                ));
            }
        };
        let trace = TraceOptions {
            interval: match s.trace_interval {
                Some(0.0) => None,
                Some(x) => Some(x),
                None => Some(0.01),
            },
        };
        let scenario = Scenario {
            name: self.name.clone(),
            chaser: model,
            ee,
            q0,
            u0,
            space,
            target,
            target_state,
            normal_body: normal,
            contact,
            design,
            trajectory: TrajectoryOptions {
                duration: tr.duration,
                order,
                impact_velocity: tr.impact_velocity,
            },
            contact_attitude,
            controller,
            integrator,
            duration: s.duration,
            trace,
            steady_state: None,
            limits: deorbit_sim::RunLimits {
                max_steps: s.max_steps,
                max_trace_rows: s.max_trace_rows,
                ..deorbit_sim::RunLimits::default()
            },
            error_scales: None,
        };
        // Everything the simulator checks before it steps, each error under its key.
        let sim_error = |e: deorbit_sim::SimError| match e {
            deorbit_sim::SimError::Invalid { key, message } => invalid(&key, message),
            e @ deorbit_sim::SimError::TooLarge { what: "steps", .. } => {
                invalid("simulation.max_steps", e.to_string())
            }
            e @ deorbit_sim::SimError::TooLarge { .. } => {
                invalid("simulation.max_trace_rows", e.to_string())
            }
            other => invalid("scenario", other.to_string()),
        };
        deorbit_sim::validate(&scenario).map_err(sim_error)?;
        deorbit_sim::RunBudget::of(&scenario).map_err(sim_error)?;
        deorbit_sim::controller_for(&scenario).map_err(sim_error)?;
        Ok(scenario)
    }
}

/// The built-in chasers, by name.
pub const BUILTIN_MODELS: [&str; 3] = ["planar_table1", "ur5_on_base", "kinova_on_base"];

/// The built-in chaser `name` with root joint `root` (an unknown name lists the known ones).
pub fn builtin_model(name: &str, root: RootJoint) -> Result<ChaserModel, String> {
    match name {
        "planar_table1" => catalog::planar_table1_model(root),
        "ur5_on_base" => catalog::ur5_on_base(root),
        "kinova_on_base" => catalog::kinova_on_base(root),
        other => {
            return Err(format!(
                "unknown built-in model '{other}' (one of {})",
                BUILTIN_MODELS.join(", ")
            ));
        }
    }
    .map_err(|e| e.to_string())
}

/// A value error: the key and what is wrong.
type KeyError = (&'static str, String);

/// Largest angle between a given contact normal and the x-axis of a given contact attitude.
pub const CONTACT_AXIS_TOLERANCE_RAD: f64 = 1e-4;

/// The contact normal (target body frame) and the contact attitude (world, t = 0), from the
/// normal alone (the frame whose z-axis is the world z made perpendicular to n, turned by
/// `contact_roll_deg` about n), the attitude alone, or both when they agree within
/// [`CONTACT_AXIS_TOLERANCE_RAD`]; then the attitude is turned so that its x-axis is the
/// normal (its y-axis made perpendicular to n, Gram-Schmidt; only when they differ by more than
/// round-off, 1e-12 rad). Errors name the key.
fn contact_geometry(
    normal: Option<[f64; 3]>,
    tr: &TrajectoryFile,
    target_attitude: &UnitQuaternion<f64>,
) -> Result<(Vector3<f64>, Matrix3<f64>), KeyError> {
    let normal = match normal {
        Some(n) => {
            let v = Vector3::from(n);
            if v.iter().any(|x| !x.is_finite()) || v.norm() <= 1e-9 {
                return Err(("target.normal", "must be a non-zero finite vector".into()));
            }
            Some(v)
        }
        None => None,
    };
    if let Some(r) = tr.contact_rpy_deg
        && r.iter().any(|x| !x.is_finite())
    {
        return Err(("trajectory.contact_rpy_deg", format!("{r:?} is not finite")));
    }
    match (normal, tr.contact_rpy_deg, tr.contact_roll_deg) {
        (None, None, _) => Err((
            "target.normal",
            "give the contact normal, or the contact attitude (trajectory.contact_rpy_deg)".into(),
        )),
        (_, Some(_), Some(_)) => Err((
            "trajectory.contact_roll_deg",
            "give either the contact attitude or the roll about the normal, not both".into(),
        )),
        (Some(n), None, roll) => {
            let roll = roll.unwrap_or(0.0);
            if !roll.is_finite() {
                return Err((
                    "trajectory.contact_roll_deg",
                    format!("{roll} is not finite"),
                ));
            }
            let nw = target_attitude * n.normalize();
            let mut y = Vector3::z().cross(&nw);
            if y.norm() < 1e-9 {
                // n along world z: the world x-axis made perpendicular to n gives y.
                y = nw.cross(&Vector3::x());
            }
            let y = y.normalize();
            let frame = Matrix3::from_columns(&[nw, y, nw.cross(&y)]);
            let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), roll.to_radians());
            Ok((n, frame * turn.matrix()))
        }
        (None, Some(r), None) => {
            let att = *rpy_deg(&r).to_rotation_matrix().matrix();
            let n = target_attitude.inverse() * Vector3::from(att.column(0));
            Ok((n, att))
        }
        (Some(n), Some(r), None) => {
            let att = *rpy_deg(&r).to_rotation_matrix().matrix();
            let nw = target_attitude * n.normalize();
            let x = Vector3::from(att.column(0));
            let angle = x.dot(&nw).clamp(-1.0, 1.0).acos();
            if angle > CONTACT_AXIS_TOLERANCE_RAD {
                return Err((
                    "trajectory.contact_rpy_deg",
                    format!(
                        "the attitude's x-axis {:?} is {angle:.3e} rad from the contact normal \
                         {:?} (target.normal, in the world); they must agree within \
                         {CONTACT_AXIS_TOLERANCE_RAD:e} rad, or give only one",
                        x.as_slice(),
                        nw.as_slice()
                    ),
                ));
            }
            let att = if angle > 1e-12 {
                // Gram-Schmidt from the normal: x = n, y the attitude's y made perpendicular.
                let y0 = Vector3::from(att.column(1));
                let y = (y0 - nw * nw.dot(&y0)).normalize();
                Matrix3::from_columns(&[nw, y, nw.cross(&y)])
            } else {
                att
            };
            Ok((n, att))
        }
    }
}

/// Loads and builds a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        path: name.clone(),
        message: e.to_string(),
    })?;
    let file = ScenarioFile::parse(&text, &name)?;
    file.build(path.parent().unwrap_or(Path::new(".")), &name)
}

/// The embedded paper example.
pub fn paper_planar() -> Result<Scenario, ScenarioError> {
    ScenarioFile::parse(PAPER_PLANAR_TOML, "examples/paper_planar.toml")?
        .build(Path::new("."), "examples/paper_planar.toml")
}
