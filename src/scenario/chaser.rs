//! `[chaser]`: the model (built-in, URDF, or a spacecraft base with a mounted arm), its
//! end-effector frame and its initial state.

use std::path::{Path, PathBuf};

use deorbit_kinematics::{
    ChaserBuilder, ChaserModel, EndEffector, IkOptions, RootJoint, SpacecraftBase, TaskSpace,
    builder_from_urdf_file, solve_ik,
};
use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use super::common::{Keys, ScenarioError, builtin_model, rpy_deg};

/// `chaser.root`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootFile {
    /// Fixed base.
    Fixed,
    /// Planar base.
    Planar,
    /// Free-floating base.
    Free,
}

impl From<RootFile> for RootJoint {
    fn from(r: RootFile) -> Self {
        match r {
            RootFile::Fixed => RootJoint::Fixed,
            RootFile::Planar => RootJoint::Planar,
            RootFile::Free => RootJoint::Free,
        }
    }
}

/// A pose: translation and roll-pitch-yaw in degrees.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Translation (m).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (deg).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub rpy_deg: [f64; 3],
}

impl PoseFile {
    pub(crate) fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            rpy_deg(&self.rpy_deg),
        )
    }
}

/// A spacecraft base for an arm URDF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Mass (kg).
    pub mass: f64,
    /// CoM in the base frame (m).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub com: [f64; 3],
    /// Principal inertia about the CoM (kg m^2), or use `inertia`.
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::option")]
    pub inertia_diag: Option<[f64; 3]>,
    /// Full inertia tensor about the CoM (kg m^2), rows.
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::matrix")]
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
    #[serde(deserialize_with = "super::common::exact::option")]
    pub ee_position: Option<[f64; 3]>,
    /// End-effector attitude for IK (deg).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::option")]
    pub ee_rpy_deg: Option<[f64; 3]>,
    /// Base CoM position, held during IK (m).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub base_position: [f64; 3],
    /// Base attitude, held during IK (deg).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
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
    pub root: RootFile,
    /// End-effector link.
    pub ee_link: String,
    /// Contact-frame offset from the end-effector link (its x-axis is n at contact).
    #[serde(default)]
    pub ee_offset: PoseFile,
    /// Initial state.
    pub initial: InitialFile,
    /// Folders a 3-D view looks for the URDFs' meshes in (relative to the scenario file), before
    /// the URDF's own folder and those above it (`docs/replay.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_path: Option<Vec<PathBuf>>,
}

/// The chaser a scenario builds.
pub(crate) struct BuiltChaser {
    pub model: ChaserModel,
    pub ee: EndEffector,
    pub space: TaskSpace,
    pub q0: Vec<f64>,
    pub u0: Vec<f64>,
}

impl ChaserFile {
    /// The model, end-effector, task space and initial state; paths relative to `base_dir`.
    pub(crate) fn build(&self, base_dir: &Path, k: &Keys) -> Result<BuiltChaser, ScenarioError> {
        let root: RootJoint = self.root.into();
        let model = self.model(base_dir, root, k)?;
        let ee = model
            .end_effector(&self.ee_link, self.ee_offset.isometry())
            .map_err(|e| k.invalid("chaser.ee_link", e.to_string()))?;
        let space = TaskSpace::for_model(&model);
        let q0 = self.initial_configuration(&model, &ee, space, k)?;
        deorbit_kinematics::check_configuration(&model, &q0)
            .map_err(|e| k.invalid("chaser.initial.q", e.to_string()))?;
        let u0 = self
            .initial
            .u
            .clone()
            .unwrap_or_else(|| vec![0.0; model.nv()]);
        deorbit_kinematics::check_velocity(&model, &u0, "u")
            .map_err(|e| k.invalid("chaser.initial.u", e.to_string()))?;
        Ok(BuiltChaser {
            model,
            ee,
            space,
            q0,
            u0,
        })
    }

    fn model(
        &self,
        base_dir: &Path,
        root: RootJoint,
        k: &Keys,
    ) -> Result<ChaserModel, ScenarioError> {
        let c = self;
        Ok(match (&c.model, &c.urdf, &c.base, &c.arm) {
            (Some(name), None, None, None) => {
                builtin_model(name, root).map_err(|m| k.invalid("chaser.model", m))?
            }
            (None, Some(urdf), None, None) => {
                let p = base_dir.join(urdf);
                ChaserModel::from_urdf_file(&p, root)
                    .map_err(|e| k.invalid("chaser.urdf", e.to_string()))?
            }
            (None, None, Some(b), Some(arm)) => {
                let inertia = match (b.inertia_diag, b.inertia) {
                    (Some(d), None) => Matrix3::from_diagonal(&Vector3::from(d)),
                    (None, Some(m)) => Matrix3::from_fn(|r, k| m[r][k]),
                    _ => {
                        return Err(k.invalid(
                            "chaser.base",
                            "give exactly one of inertia_diag, inertia".into(),
                        ));
                    }
                };
                if !(b.mass.is_finite() && b.mass > 0.0) {
                    return Err(k.invalid(
                        "chaser.base.mass",
                        format!(
                            "{} kg: a spacecraft base needs a positive, finite mass",
                            b.mass
                        ),
                    ));
                }
                let inertia_key = if b.inertia.is_some() {
                    "chaser.base.inertia"
                } else {
                    "chaser.base.inertia_diag"
                };
                deorbit_kinematics::check_inertia(
                    "spacecraft base",
                    &deorbit_kinematics::RigidInertia::new(b.mass, Vector3::from(b.com), inertia),
                )
                .map_err(|e| k.invalid(inertia_key, e.to_string()))?;
                let base = SpacecraftBase::new(b.mass, Vector3::from(b.com), inertia);
                let arm_builder = builder_from_urdf_file(base_dir.join(&arm.urdf))
                    .map_err(|e| k.invalid("chaser.arm.urdf", e.to_string()))?;
                let builder: ChaserBuilder = base
                    .builder()
                    .mount_arm(&base.name, arm_builder, arm.mount.isometry())
                    .map_err(|e| k.invalid("chaser.arm", e.to_string()))?;
                builder
                    .build(root)
                    .map_err(|e| k.invalid("chaser", e.to_string()))?
            }
            _ => {
                return Err(k.invalid(
                    "chaser",
                    "give exactly one of: model, urdf, or base + arm".into(),
                ));
            }
        })
    }

    fn initial_configuration(
        &self,
        model: &ChaserModel,
        ee: &EndEffector,
        space: TaskSpace,
        k: &Keys,
    ) -> Result<Vec<f64>, ScenarioError> {
        let init = &self.initial;
        let root = model.root();
        Ok(match (&init.q, &init.ee_position) {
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
                        return Err(k.invalid(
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
                solve_ik(model, ee, &target, &q, &opts)
                    .map_err(|e| k.invalid("chaser.initial", e.to_string()))?
                    .q
            }
            (None, None) => {
                return Err(k.invalid(
                    "chaser.initial",
                    "give q, or ee_position (and ee_rpy_deg) for inverse kinematics".into(),
                ));
            }
        })
    }
}
