//! `[controller]`: how the controller runs (sampling, delay, noise) and what it believes (its
//! chaser and target models, limits, blends, the null-space posture).

use deorbit_contact::{AttitudeMode, TargetBody};
use deorbit_control::ActuatorLimits;
use deorbit_kinematics::{ChaserModel, RigidInertia};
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

impl ControllerFile {
    /// The controller options for the plant `model` and `target`.
    pub(crate) fn build(
        &self,
        model: &ChaserModel,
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
            limits: ActuatorLimits {
                joint_torque: cf.joint_torque_limit,
                base_force: cf.base_force_limit,
                base_torque: cf.base_torque_limit,
            },
            blend: design.blend,
            derivatives: design.derivatives,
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
        Ok(controller)
    }
}
