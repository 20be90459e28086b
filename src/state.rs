//! The state file of `deorbit inspect --state` (`docs/outputs.md`): a chaser state in JSON,
//! `{"q", "u", "tau"?, "base_wrench"?}`, and the kinematics and dynamics evaluated there.

use deorbit_dynamics::{DynamicsError, DynamicsWorkspace};
use deorbit_kinematics::{ChaserModel, EndEffector};
use faer::Mat;
use serde::Deserialize;
use serde_json::{Value, json};

/// Why a state file cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// Not JSON, or not the state file's shape.
    #[error("{path}: not a valid state file: {message}")]
    Format {
        /// The file.
        path: String,
        /// The parser's message (line and column).
        message: String,
    },
    /// An entry list of the wrong length.
    #[error("{path}: {key} has {got} entries, {expected}")]
    Dimension {
        /// The file.
        path: String,
        /// The key.
        key: &'static str,
        /// Entries given.
        got: usize,
        /// What the model takes.
        expected: String,
    },
    /// A NaN or infinite entry.
    #[error("{path}: {key}[{index}] is not finite")]
    NonFinite {
        /// The file.
        path: String,
        /// The key.
        key: &'static str,
        /// Its index.
        index: usize,
    },
    /// The dynamics cannot be evaluated there (a non-unit quaternion, H not positive definite).
    #[error("{path}: {cause}")]
    Dynamics {
        /// The file.
        path: String,
        /// What failed.
        cause: DynamicsError,
    },
    /// The state is so large that a computed figure is not finite.
    #[error("{path}: {what} is not finite at this state (values too large)")]
    Overflow {
        /// The file.
        path: String,
        /// The figure.
        what: &'static str,
    },
}

/// A chaser state: configuration, velocity and, optionally, the generalized force.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateFile {
    /// Configuration (`nq` entries).
    pub q: Vec<f64>,
    /// Velocity (`nv` entries).
    pub u: Vec<f64>,
    /// Joint torques (one per joint); default zero.
    #[serde(default)]
    pub tau: Option<Vec<f64>>,
    /// Base wrench (as many entries as the root's degrees of freedom); default zero.
    #[serde(default)]
    pub base_wrench: Option<Vec<f64>>,
}

impl StateFile {
    /// Parses a state file's text; `path` names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<Self, StateError> {
        serde_json::from_str(text).map_err(|e| StateError::Format {
            path: path.to_string(),
            message: e.to_string(),
        })
    }

    /// The generalized force `[base wrench; tau]` for `model`, checked for length and finiteness.
    pub fn generalized_force(
        &self,
        model: &ChaserModel,
        path: &str,
    ) -> Result<Vec<f64>, StateError> {
        let nv = model.nv();
        let nb = model.root().base_dofs();
        let mut force = vec![0.0; nv];
        let parts = [
            (
                "tau",
                self.tau.as_deref(),
                nb..nv,
                format!("the model has {} joints", nv - nb),
            ),
            (
                "base_wrench",
                self.base_wrench.as_deref(),
                0..nb,
                format!("a {} root takes {nb}", model.root().name()),
            ),
        ];
        for (key, given, range, expected) in parts {
            let Some(v) = given else { continue };
            if v.len() != range.len() {
                return Err(StateError::Dimension {
                    path: path.to_string(),
                    key,
                    got: v.len(),
                    expected,
                });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(StateError::NonFinite {
                    path: path.to_string(),
                    key,
                    index,
                });
            }
            force[range].copy_from_slice(v);
        }
        Ok(force)
    }

    /// The kinematics and dynamics at this state as `deorbit inspect --state` prints them: H, c,
    /// J_v, J_dot u, the end-effector pose, the centre of mass, momentum, kinetic energy and the
    /// forward dynamics' u_dot. Every figure is finite, or this is an error.
    pub fn evaluate(
        &self,
        model: &ChaserModel,
        ee: &EndEffector,
        path: &str,
    ) -> Result<Value, StateError> {
        let force = self.generalized_force(model, path)?;
        let dynamics = |cause| StateError::Dynamics {
            path: path.to_string(),
            cause,
        };
        let nv = model.nv();
        let mut dy = DynamicsWorkspace::new(model);
        dy.update(model, &self.q, &self.u).map_err(dynamics)?;
        let mut jv = Mat::<f64>::zeros(6, nv);
        dy.kin.ee_jacobian(model, ee, jv.as_mut());
        let jdot_u = dy.kin.ee_bias_acceleration(ee);
        let pose = dy.kin.ee_pose(ee);
        let momentum = dy.momentum(model);
        let mut u_dot = vec![0.0; nv];
        dy.forward_dynamics(model, &force, &mut u_dot)
            .map_err(dynamics)?;
        let q = pose.rotation;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let mat_finite =
            |m: &Mat<f64>| (0..m.ncols()).all(|c| (0..m.nrows()).all(|r| m[(r, c)].is_finite()));
        let figures = [
            ("H", mat_finite(&dy.h)),
            ("c", finite(&dy.c)),
            ("J_v", mat_finite(&jv)),
            ("J_dot_u", finite(jdot_u.as_slice())),
            ("ee_position", finite(pose.translation.vector.as_slice())),
            ("com", finite(momentum.com.as_slice())),
            ("linear_momentum", finite(momentum.linear.as_slice())),
            ("angular_momentum", finite(momentum.angular.as_slice())),
            ("kinetic_energy", momentum.kinetic_energy.is_finite()),
            ("u_dot", finite(&u_dot)),
        ];
        if let Some((what, _)) = figures.iter().find(|(_, ok)| !ok) {
            return Err(StateError::Overflow {
                path: path.to_string(),
                what,
            });
        }
        Ok(json!({
            "schema_version": 1,
            "nq": model.nq(),
            "nv": nv,
            "H": matrix(&dy.h),
            "c": dy.c,
            "J_v": matrix(&jv),
            "J_dot_u": jdot_u.as_slice(),
            "ee_position": pose.translation.vector.as_slice(),
            "ee_quaternion_wxyz": [q.w, q.i, q.j, q.k],
            "com": momentum.com.as_slice(),
            "linear_momentum": momentum.linear.as_slice(),
            "angular_momentum": momentum.angular.as_slice(),
            "kinetic_energy": momentum.kinetic_energy,
            "u_dot": u_dot,
        }))
    }
}

fn matrix(m: &Mat<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|r| Value::Array((0..m.ncols()).map(|c| json!(m[(r, c)])).collect()))
            .collect(),
    )
}
