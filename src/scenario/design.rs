//! `[design]` and `[trajectory]`: the gain design inputs with the blends, and the approach.

use deorbit_control::{BlendDerivatives, DesignParams};
use deorbit_planner::PolynomialOrder;
use deorbit_sim::{BlendOptions, TrajectoryOptions};
use serde::{Deserialize, Serialize};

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
    /// The contact stiffness the design assumes (N/m); default `contact.k_e`, the true one. Set
    /// apart from it, the gains are designed for a wrist the contact does not have (a robust
    /// design's runs over an uncertain stiffness, `docs/robust.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_e: Option<f64>,
    /// `a` of eq. (45) (N); default 1e-6 of the steady contact force.
    #[serde(default)]
    pub a: Option<f64>,
    /// `a2` of eq. (44) (N), `a1 = 1/a2`; default 1e-6 of the steady contact force.
    #[serde(default)]
    pub a2: Option<f64>,
    /// `frozen` (default) or `force_rate`.
    #[serde(default)]
    pub blend_derivatives: Option<BlendDerivatives>,
}

/// The approach trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryFile {
    /// T (s).
    pub duration: f64,
    /// `quintic` (default) or `cubic`.
    #[serde(default)]
    pub order: Option<PolynomialOrder>,
    /// Impact velocity override (m/s); default v_d.
    #[serde(default)]
    pub impact_velocity: Option<f64>,
    /// End-effector attitude at contact (deg, world at t = 0); its x-axis is the contact normal.
    /// Absent: built from `target.normal` and `contact_roll_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "super::common::exact::option")]
    pub contact_rpy_deg: Option<[f64; 3]>,
    /// With the normal alone: the contact attitude's roll about the normal (deg, default 0) from
    /// the frame whose z-axis is the world z-axis made perpendicular to n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_roll_deg: Option<f64>,
    /// The push direction's angle from the contact normal (deg, default 0, at most 45 either
    /// way): the contact attitude turned by it about its own z-axis, so the push leans towards
    /// the attitude's y-axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub push_angle_deg: Option<f64>,
}

/// What the design table gives the controller.
pub(crate) struct BuiltDesign {
    pub design: DesignParams,
    pub blend: BlendOptions,
    pub derivatives: BlendDerivatives,
}

impl DesignFile {
    /// The design inputs (with the contact stiffness `k_e`) and the blends.
    pub(crate) fn build(&self, k_e: f64) -> BuiltDesign {
        let d = self;
        let design = DesignParams {
            zeta_f: d.zeta_f,
            omega_nf: d.omega_nf,
            k_d: d.k_d,
            k_e,
            f_d: d.f_d,
        };
        let blend = BlendOptions { a: d.a, a2: d.a2 };
        BuiltDesign {
            design,
            blend,
            derivatives: d.blend_derivatives.unwrap_or_default(),
        }
    }
}

impl TrajectoryFile {
    /// The approach options.
    pub(crate) fn options(&self) -> TrajectoryOptions {
        TrajectoryOptions {
            duration: self.duration,
            order: self.order.unwrap_or_default(),
            impact_velocity: self.impact_velocity,
        }
    }
}
