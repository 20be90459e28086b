//! `[controller]`: how the controller runs (sampling, delay, noise) and what it believes (its
//! chaser and target models, limits, blends, the null-space posture).

use deorbit_contact::{AttitudeMode, TargetBody};
use deorbit_control::{ActuatorLimits, LawSettings, PostureControl};
use deorbit_kinematics::{ChaserModel, RigidInertia, TaskSpace};
use deorbit_sim::{ControllerOptions, NoiseOptions};
use serde::{Deserialize, Serialize};

use super::common::{Keys, ScenarioError};
use super::design::BuiltDesign;

/// `controller.target_attitude_model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetAttitudeModelFile {
    /// No angular acceleration in the feed-forward (the target's mass alone).
    Held,
    /// Eq. (2) with the inertia estimate.
    Free,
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
    pub target_attitude_model: Option<TargetAttitudeModelFile>,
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
    pub noise: NoiseOptions,
    /// Force deadband of the blends (N).
    #[serde(default)]
    pub force_deadband: Option<f64>,
    /// Null-space posture control for long pushes.
    #[serde(default)]
    pub posture: Option<PostureFile>,
}

/// Null-space posture control (`[controller.posture]`). Absent, it is on for every chaser with
/// more degrees of freedom than the task (every free-floating one), with gains from the model;
/// `enabled = false` keeps the paper's law `Q_act = J_v^T F_act`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureFile {
    /// On (default) or off (the paper's law).
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Joint positions to hold (rad); default the initial joints.
    #[serde(default)]
    pub joint_reference: Option<Vec<f64>>,
    /// Natural frequency of the model-derived joint gains (rad/s); default `design.omega_nf`.
    #[serde(default)]
    pub frequency: Option<f64>,
    /// Damping ratio of the model-derived joint gains; default 1.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Joint stiffness (N m/rad), the same on every joint; default `frequency^2 H_jj` per joint
    /// (`H_jj`: the joint-space inertia of the controller's model at the initial configuration).
    #[serde(default)]
    pub joint_stiffness: Option<f64>,
    /// Joint damping (N m s/rad), the same on every joint; default
    /// `2 damping_ratio frequency H_jj` per joint.
    #[serde(default)]
    pub joint_damping: Option<f64>,
    /// Base CoM velocity damping toward the target's velocity (N s/m); default 0.
    #[serde(default)]
    pub base_velocity_damping: Option<f64>,
    /// Base angular-velocity damping (N m s/rad); default 0.
    #[serde(default)]
    pub base_angular_damping: Option<f64>,
}

fn enabled_by_default() -> bool {
    true
}

impl Default for PostureFile {
    fn default() -> Self {
        Self {
            enabled: true,
            joint_reference: None,
            frequency: None,
            damping_ratio: None,
            joint_stiffness: None,
            joint_damping: None,
            base_velocity_damping: None,
            base_angular_damping: None,
        }
    }
}

impl PostureFile {
    /// The posture term for the controller's `model` at the initial configuration `q0`, or
    /// `None` (off, or absent on a chaser without spare degrees of freedom).
    fn build(
        explicit: Option<&Self>,
        model: &ChaserModel,
        q0: &[f64],
        space: TaskSpace,
        design: &BuiltDesign,
        k: &Keys,
    ) -> Result<Option<PostureControl>, ScenarioError> {
        let p = match explicit {
            Some(p) if !p.enabled => return Ok(None),
            Some(p) => p.clone(),
            None if model.nv() <= space.dim() => return Ok(None),
            None => Self::default(),
        };
        let frequency = p.frequency.unwrap_or(design.design.omega_nf);
        let ratio = p.damping_ratio.unwrap_or(1.0);
        for (key, v) in [
            ("controller.posture.frequency", frequency),
            ("controller.posture.damping_ratio", ratio),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(k.invalid(key, format!("{v} must be positive and finite")));
            }
        }
        let mut out = PostureControl::from_model(model, q0, frequency, ratio)
            .map_err(|e| k.invalid("controller.posture.frequency", e.to_string()))?;
        let nj = model.num_joints();
        if let Some(v) = p.joint_stiffness {
            out.joint_stiffness = vec![v; nj];
        }
        if let Some(v) = p.joint_damping {
            out.joint_damping = vec![v; nj];
        }
        out.base_velocity_damping = p.base_velocity_damping.unwrap_or(0.0);
        out.base_angular_damping = p.base_angular_damping.unwrap_or(0.0);
        out.joint_reference = p.joint_reference.unwrap_or_default();
        Ok(Some(out))
    }
}

impl ControllerFile {
    /// The controller options for the plant `model` and `target`.
    pub(crate) fn build(
        &self,
        model: &ChaserModel,
        (q0, space): (&[f64], TaskSpace),
        target: &TargetBody,
        design: &BuiltDesign,
        k: &Keys,
    ) -> Result<ControllerOptions, ScenarioError> {
        let cf = self;
        let ctl_model = if cf.mass_scale.is_some() || cf.inertia_scale.is_some() {
            let (ms, is) = (
                cf.mass_scale.unwrap_or(1.0),
                cf.inertia_scale.unwrap_or(1.0),
            );
            Some(
                model
                    .with_inertias(|_, b| RigidInertia::new(b.mass * ms, b.com, b.inertia * is))
                    .map_err(|e| k.invalid("controller.mass_scale", e.to_string()))?,
            )
        } else {
            None
        };
        let posture = PostureFile::build(
            cf.posture.as_ref(),
            ctl_model.as_ref().unwrap_or(model),
            q0,
            space,
            design,
            k,
        )?;
        let controller = ControllerOptions {
            period: cf.period,
            delay_periods: cf.delay_periods,
            noise: cf.noise,
            model: ctl_model,
            target_mass_estimate: cf.target_mass_estimate,
            target_inertia_estimate: match cf.target_inertia_scale {
                None => None,
                Some(scale) if scale.is_finite() && scale > 0.0 => Some(target.inertia * scale),
                Some(scale) => {
                    return Err(k.invalid(
                        "controller.target_inertia_scale",
                        format!("{scale} must be positive and finite"),
                    ));
                }
            },
            target_attitude_estimate: cf.target_attitude_model.map(|m| match m {
                TargetAttitudeModelFile::Held => AttitudeMode::Held,
                TargetAttitudeModelFile::Free => AttitudeMode::Free,
            }),
            blend: design.blend,
            law: LawSettings {
                derivatives: design.derivatives,
                limits: ActuatorLimits {
                    joint_torque: cf.joint_torque_limit,
                    base_force: cf.base_force_limit,
                    base_torque: cf.base_torque_limit,
                },
                force_deadband: cf.force_deadband.unwrap_or(0.0),
                posture,
                pad_moment: false,
            },
        };
        Ok(controller)
    }
}
