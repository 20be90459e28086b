//! The dynamics layer's error type.

use deorbit_kinematics::KinematicsError;

/// Everything that can go wrong evaluating or integrating the chaser's dynamics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A kinematics error (bad state, Euler singularity, ...).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The inertia matrix H is not positive definite: its Cholesky factorization met a pivot that
    /// is zero, negative or negligible (e.g. a joint that moves only massless links).
    #[error(
        "inertia matrix H is not positive definite: pivot {pivot:.3e} at coordinate {index} ({coordinate})"
    )]
    NotPositiveDefinite {
        /// Velocity index of the smallest pivot.
        index: usize,
        /// Name of that coordinate (base coordinate or joint).
        coordinate: String,
        /// The pivot value (relative to the largest diagonal entry of H).
        pivot: f64,
    },
    /// The operational-space matrix `Lambda^-1 = J_v H^-1 J_v^T` is singular or ill-conditioned: a
    /// kinematic singularity of the end-effector.
    #[error("kinematic singularity: Lambda^-1 = J H^-1 J^T has condition estimate {condition:.3e}")]
    Singular {
        /// Condition estimate (squared ratio of the largest to the smallest Cholesky pivot).
        condition: f64,
    },
    /// An input vector has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Dimension {
        /// Which vector.
        what: String,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// The integration produced NaN or infinity.
    #[error("integration diverged at t = {time} s ({what})")]
    Diverged {
        /// Simulation time.
        time: f64,
        /// What became non-finite.
        what: String,
    },
}
