//! # deorbit-control
//!
//! The method's controller: gain design from a desired free-space response (eqs. 29-30, 46-50),
//! the contact-phase response and the contact-retention envelope (eqs. 51-57), and the impedance
//! control law (24) with the desired-trajectory blend (44), the desired-force blend (45) and the
//! actuator mapping (25). The same gains and law run in free space and in contact.
//!
//! It uses the kinematics, dynamics, contact and planner layers. It never reads the plant: the
//! controller holds its own [`deorbit_kinematics::ChaserModel`] and target model (mass, inertia,
//! attitude behaviour: a [`deorbit_contact::TargetBody`]) and sees only [`Measurement`]s, so a
//! simulator can feed it delayed, noisy or wrong ones. Nothing in
//! [`ImpedanceController::compute`] allocates.
//!
//! | paper equation | where |
//! |---|---|
//! | (29)-(30), (46), (49)-(50), (55) | [`ImpedanceDesign::new`] |
//! | (51)-(52) | [`ImpedanceDesign::contact_error`], [`ImpedanceDesign::amplitude`] |
//! | (56)-(57) | [`ImpedanceDesign::amplitude_min`], [`ImpedanceDesign::undershoot`] |
//! | envelope `(0, v_max]` | [`ImpedanceDesign::envelope_max`] |
//! | (24), (44), (45), (25) | [`ImpedanceController::compute`], [`BlendParams`] |
//! | the law sampled and held | [`HeldLoop`] (`docs/sampled-control.md`) |
//!
//! ```
//! use deorbit_control::{DesignParams, ImpedanceDesign};
//! // The paper's example: zeta_f = 1, omega_nf = 0.6 rad/s, k_d = 100 N/m, k_e = 10 kN/m, F_d = 0.1 N.
//! let d = ImpedanceDesign::new(DesignParams::default()).unwrap();
//! assert!((d.m_d - 277.78).abs() < 0.01); // eq. (29)
//! assert!((d.v_d - 5.9406e-6).abs() < 1e-10); // eq. (55)
//! // Impact velocities up to v_max = 14.72 v_d keep contact.
//! let ratio = d.envelope_max().unwrap() / d.v_d;
//! assert!((ratio - 14.72).abs() < 0.01);
//! ```

mod design;
mod law;
mod posture;
mod sampled;

pub use design::{DesignFigure, DesignParams, FRICTION_MARGIN, FrictionDemand, ImpedanceDesign};
pub use law::{
    ActuatorLimits, BLEND_FRACTION, BlendDerivatives, BlendParams, ControlOutput, ControllerConfig,
    ImpedanceController, LawSettings, MAX_PUSH_ANGLE_DEG, Measurement, push_cosine, saturate,
};
pub use posture::PostureControl;
pub use sampled::{HeldLoop, MAX_ASSESSED_DELAY};

use deorbit_dynamics::DynamicsError;
use deorbit_kinematics::KinematicsError;

/// Errors of the control layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A configuration parameter is out of range.
    #[error("invalid {name} = {value:?}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A gain design's input, or a figure derived from the inputs, is out of range.
    #[error("invalid {figure} = {value:?}: {reason}")]
    InvalidDesign {
        /// The input or derived figure.
        figure: DesignFigure,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// Inputs of mismatched size.
    #[error("{what} has {got} entries, expected {expected}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Given size.
        got: usize,
    },
    /// A dynamics failure (H not positive definite, kinematic singularity, bad state).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The controller's target model is not physical.
    #[error("target model: {0}")]
    Target(#[from] deorbit_contact::ContactError),
}

impl From<KinematicsError> for ControlError {
    fn from(e: KinematicsError) -> Self {
        ControlError::Dynamics(DynamicsError::Kinematics(e))
    }
}
