//! # deorbit-dynamics
//!
//! The chaser's equations of motion, eq. (3) in the H-tilde form of `docs/conventions.md`:
//! `H(q) u_dot + c(q, u) = Q`, for fixed, planar and free roots. It owns the world-frame
//! composite-rigid-body algorithm (H), recursive Newton-Euler (c and inverse dynamics), the faer
//! Cholesky factor of H and the solves built on it (forward dynamics, eq. 16; the operational-space
//! matrix W of eq. 20 and `W^-1` through the factor of `Lambda^-1`), momentum, CoM and kinetic
//! energy, and the generalized Jacobian.
//!
//! It depends only on `deorbit-kinematics` and `deorbit-orbit` (the gravity of the orbiting
//! frame, [`OrbitFrame`]). It never reads files, knows nothing of contact or
//! control, and nothing after `DynamicsWorkspace::new` / `OperationalSpace::new` allocates.
//!
//! | paper equation | where |
//! |---|---|
//! | (3) `H u_dot + c = Q` | [`DynamicsWorkspace::compute_mass_matrix`], [`DynamicsWorkspace::inverse_dynamics`] |
//! | (5)-(6) `H = E~^T H~ E~` | [`euler_form_mass_matrix`] |
//! | (15)-(16) forward dynamics | [`DynamicsWorkspace::forward_dynamics`] |
//! | (19)-(20) W | [`OperationalSpace`] |
//!
//! ```
//! use deorbit_dynamics::DynamicsWorkspace;
//! use deorbit_kinematics::{RootJoint, catalog};
//! // The paper's Table I chaser, free-floating in the plane, at rest: with no force on it, it
//! // stays at rest.
//! let model = catalog::planar_table1_model(RootJoint::Planar).unwrap();
//! let mut ws = DynamicsWorkspace::new(&model);
//! let (q, u) = (model.neutral_configuration(), vec![0.0; model.nv()]);
//! ws.update(&model, &q, &u).unwrap();
//! let mut u_dot = vec![1.0; model.nv()];
//! ws.forward_dynamics(&model, &vec![0.0; model.nv()], &mut u_dot).unwrap();
//! assert!(u_dot.iter().all(|a| a.abs() < 1e-12));
//! ```

mod error;
mod momentum;
mod opspace;
mod orbit;
mod rigid;

pub use deorbit_orbit::OrbitFrame;
pub use error::DynamicsError;
pub use momentum::MomentumState;
pub use opspace::{OperationalSpace, SINGULARITY_CONDITION, effective_mass, effective_mass_at};
pub use rigid::{DynamicsWorkspace, H_PIVOT_TOLERANCE, coordinate_name};

use deorbit_kinematics::ChaserModel;
use deorbit_kinematics::task::euler_form_map;
use faer::Mat;

/// The paper's Euler-form inertia matrix `H = E~^T H~ E~` (eqs. 5-6) from the H-tilde of `dynamics`
/// (after [`DynamicsWorkspace::compute_mass_matrix`]) at configuration `q`. Allocates.
pub fn euler_form_mass_matrix(
    model: &ChaserModel,
    dynamics: &DynamicsWorkspace,
    q: &[f64],
) -> Result<Mat<f64>, DynamicsError> {
    let e = euler_form_map(model, q)?;
    Ok(e.transpose() * &dynamics.h * &e)
}
