//! Null-space posture control: what the chaser does with the degrees of freedom the task leaves.
//!
//! The paper's law `Q_act = J_v^T F_act` acts only through the task: a free-floating chaser has
//! `nv - m` more degrees of freedom than the `m`-dimensional task (6 of 12 for an arm on a free
//! bus), and their motion is left to itself. On a heavy bus that motion is not benign: the
//! end-effector is driven along its plan while the base lags behind, so the arm unfolds in
//! self-motion, its joint rates grow, and when it reaches a singularity of its own (the Kinova's
//! elbow straightening in `docs/scenario.md`'s example) the controller cancels the centripetal
//! acceleration of the end-effector with the whole chaser's inertia behind it: tens of newtons of
//! thrust against a designed push of a fraction of one. [`PostureControl::from_model`] gives the
//! default remedy: a joint PD on the initial posture, critically damped at a frequency the user
//! chooses (the scenario layer uses the design's `omega_nf`), scaled per joint by the joint-space
//! inertia of the controller's model, projected through the dynamically consistent null space so
//! the task-space impedance is unchanged.

use deorbit_dynamics::DynamicsWorkspace;
use deorbit_kinematics::ChaserModel;

use crate::ControlError;

/// Null-space posture control for long pushes: a generalized force `Q_0` (joint posture PD, base
/// following the target's velocity, base attitude-rate damping) projected through the dynamically
/// consistent null space of the task Jacobian, `Q_act += (I - J^T Lambda J H^-1) Q_0`, so the base
/// follows the target and the arm keeps its posture without changing the task-space impedance.
#[derive(Clone, Debug, PartialEq)]
pub struct PostureControl {
    /// Joint positions to hold (rad or m), one per joint; empty: the initial joints.
    pub joint_reference: Vec<f64>,
    /// Joint stiffness (N m/rad), one per joint.
    pub joint_stiffness: Vec<f64>,
    /// Joint damping (N m s/rad), one per joint.
    pub joint_damping: Vec<f64>,
    /// Damping of the base CoM velocity relative to the target's velocity (N s/m).
    pub base_velocity_damping: f64,
    /// Damping of the base angular velocity (N m s/rad).
    pub base_angular_damping: f64,
}

impl PostureControl {
    /// The same joint stiffness and damping on each of `joints` joints.
    pub fn uniform(
        joints: usize,
        joint_stiffness: f64,
        joint_damping: f64,
        base_velocity_damping: f64,
        base_angular_damping: f64,
    ) -> Self {
        Self {
            joint_reference: Vec::new(),
            joint_stiffness: vec![joint_stiffness; joints],
            joint_damping: vec![joint_damping; joints],
            base_velocity_damping,
            base_angular_damping,
        }
    }

    /// Joint gains from the model: joint `j` is a PD with natural frequency `frequency` (rad/s)
    /// and damping ratio `damping_ratio` on the joint-space inertia `H_jj` at `q`,
    /// `k_j = omega^2 H_jj`, `d_j = 2 zeta omega H_jj`; no base terms. With the joints held,
    /// the end-effector pose fixes the base pose of a 6-joint arm, so the base follows the
    /// end-effector (and the target in contact) without a base term.
    pub fn from_model(
        model: &ChaserModel,
        q: &[f64],
        frequency: f64,
        damping_ratio: f64,
    ) -> Result<Self, ControlError> {
        for (name, v) in [
            ("posture frequency", frequency),
            ("posture damping ratio", damping_ratio),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be positive and finite",
                });
            }
        }
        let mut dyn_ws = DynamicsWorkspace::new(model);
        dyn_ws.update(model, q, &vec![0.0; model.nv()])?;
        dyn_ws.compute_mass_matrix(model);
        let nb = model.root().base_dofs();
        let inertia: Vec<f64> = (0..model.num_joints())
            .map(|j| dyn_ws.h[(nb + j, nb + j)])
            .collect();
        let gain = |scale: f64| -> Result<Vec<f64>, ControlError> {
            inertia
                .iter()
                .map(|&h| {
                    let g = scale * h;
                    if g.is_finite() && g >= 0.0 {
                        Ok(g)
                    } else {
                        Err(ControlError::InvalidParameter {
                            name: "posture gain",
                            value: g,
                            reason: "must be finite and non-negative (overflow of omega^2 H_jj)",
                        })
                    }
                })
                .collect()
        };
        Ok(Self {
            joint_reference: Vec::new(),
            joint_stiffness: gain(frequency * frequency)?,
            joint_damping: gain(2.0 * damping_ratio * frequency)?,
            base_velocity_damping: 0.0,
            base_angular_damping: 0.0,
        })
    }

    /// Checks the gains' lengths against `joints` and their values (finite, non-negative).
    pub fn validate(&self, joints: usize) -> Result<(), ControlError> {
        for (what, v) in [
            ("posture joint stiffness", &self.joint_stiffness),
            ("posture joint damping", &self.joint_damping),
        ] {
            if v.len() != joints {
                return Err(ControlError::Dimension {
                    what,
                    expected: joints,
                    got: v.len(),
                });
            }
        }
        if !self.joint_reference.is_empty() && self.joint_reference.len() != joints {
            return Err(ControlError::Dimension {
                what: "posture joint reference",
                expected: joints,
                got: self.joint_reference.len(),
            });
        }
        let scalars = [
            ("posture base velocity damping", self.base_velocity_damping),
            ("posture base angular damping", self.base_angular_damping),
        ];
        let gains = self
            .joint_stiffness
            .iter()
            .map(|&v| ("posture joint stiffness", v))
            .chain(
                self.joint_damping
                    .iter()
                    .map(|&v| ("posture joint damping", v)),
            );
        for (name, value) in scalars.into_iter().chain(gains) {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and non-negative",
                });
            }
        }
        Ok(())
    }
}
