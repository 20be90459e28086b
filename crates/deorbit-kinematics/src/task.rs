//! The paper's Euler form: the task coordinates `x = [r_E; delta_E]` with their Jacobian `J_r`
//! (eq. 17) and bias `J_r_dot z_dot` (eq. 18), and the generalized-coordinate maps `E~` (eq. 6),
//! `J_s` (eq. 8) and `J_q` (eq. 11).
//!
//! The end-effector attitude `delta_E` is measured relative to a reference rotation `R_ref` (the
//! contact frame's orientation at contact, `docs/conventions.md`): `R_E = R_ref R(delta_E)`. With
//! `T_E = diag(I, R_ref E(delta_E))`, `J_r = T_E^-1 J_v` and
//! `J_r_dot z_dot = T_E^-1 (J_dot_u - [0; R_ref E_dot delta_E_dot])`. In the planar task space
//! `x = (x, y, theta - theta_ref)` and `J_r` is `J_v` restricted to rows (x, y, omega_z).

use faer::{Mat, MatMut, MatRef};
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

use crate::KinematicsError;
use crate::euler::{
    euler_from_rotation, euler_rate_inverse, euler_rate_matrix, euler_rate_matrix_dot,
};
use crate::kinematics::base_pose;
use crate::model::{ChaserModel, RootJoint};

/// Which task coordinates the impedance acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskSpace {
    /// `(x, y, theta)`: 3 coordinates, for chasers moving in the x-y plane.
    Planar,
    /// `(r_E, delta_E)`: 6 coordinates.
    Spatial,
}

impl TaskSpace {
    /// The natural task space of a model: planar for a planar root, spatial otherwise.
    pub fn for_model(model: &ChaserModel) -> Self {
        if model.root() == RootJoint::Planar {
            TaskSpace::Planar
        } else {
            TaskSpace::Spatial
        }
    }

    /// Number of task coordinates (3 or 6).
    pub fn dim(self) -> usize {
        match self {
            TaskSpace::Planar => 3,
            TaskSpace::Spatial => 6,
        }
    }

    /// The rows of `J_v` / twists that this task space uses.
    pub fn twist_rows(self) -> &'static [usize] {
        match self {
            TaskSpace::Planar => &[0, 1, 5],
            TaskSpace::Spatial => &[0, 1, 2, 3, 4, 5],
        }
    }
}

/// Task coordinates of the end-effector in the Euler form, with rates and the bias of eq. (18).
/// Only the first `dim` entries are used.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskState {
    /// `x = [r_E; delta_E]` (planar: `x, y, theta`).
    pub x: Vector6<f64>,
    /// `x_dot = J_r z_dot`.
    pub x_dot: Vector6<f64>,
    /// `J_r_dot z_dot` of eq. (18).
    pub bias: Vector6<f64>,
}

/// Computes the task state and writes `J_r` (`dim x nv`) from the end-effector pose
/// (`position`, `rotation`), its twist, `J_v` and `J_dot_u`, relative to `reference`.
/// Allocation-free.
pub fn euler_task(
    space: TaskSpace,
    position: &Vector3<f64>,
    rotation: &Matrix3<f64>,
    reference: &Matrix3<f64>,
    twist: &Vector6<f64>,
    jv: MatRef<'_, f64>,
    jdot_u: &Vector6<f64>,
    mut jr: MatMut<'_, f64>,
) -> Result<TaskState, KinematicsError> {
    let nv = jv.ncols();
    assert_eq!(
        (jr.nrows(), jr.ncols()),
        (space.dim(), nv),
        "J_r buffer shape"
    );
    let mut st = TaskState::default();
    match space {
        TaskSpace::Planar => {
            let rel = reference.transpose() * rotation;
            let theta = rel[(1, 0)].atan2(rel[(0, 0)]);
            st.x = Vector6::new(position.x, position.y, theta, 0.0, 0.0, 0.0);
            for (r, &src) in space.twist_rows().iter().enumerate() {
                st.x_dot[r] = twist[src];
                st.bias[r] = jdot_u[src];
                for c in 0..nv {
                    jr[(r, c)] = jv[(src, c)];
                }
            }
        }
        TaskSpace::Spatial => {
            let rel = Rotation3::from_matrix_unchecked(reference.transpose() * rotation);
            let delta = euler_from_rotation(&rel);
            let omega = Vector3::new(twist[3], twist[4], twist[5]);
            let omega_ref = reference.transpose() * omega;
            let delta_dot = euler_rate_inverse(&delta, &omega_ref)?;
            let e = euler_rate_matrix(&delta);
            let e_inv = e
                .try_inverse()
                .ok_or(KinematicsError::EulerSingularity { pitch: delta.y })?;
            let map = e_inv * reference.transpose();
            let alpha = Vector3::new(jdot_u[3], jdot_u[4], jdot_u[5]);
            let ang_bias = e_inv
                * (reference.transpose() * alpha
                    - euler_rate_matrix_dot(&delta, &delta_dot) * delta_dot);
            st.x = Vector6::new(
                position.x, position.y, position.z, delta.x, delta.y, delta.z,
            );
            st.x_dot = Vector6::new(
                twist[0],
                twist[1],
                twist[2],
                delta_dot.x,
                delta_dot.y,
                delta_dot.z,
            );
            st.bias = Vector6::new(
                jdot_u[0], jdot_u[1], jdot_u[2], ang_bias.x, ang_bias.y, ang_bias.z,
            );
            for c in 0..nv {
                for r in 0..3 {
                    jr[(r, c)] = jv[(r, c)];
                }
                let col = Vector3::new(jv[(3, c)], jv[(4, c)], jv[(5, c)]);
                let m = map * col;
                for r in 0..3 {
                    jr[(3 + r, c)] = m[r];
                }
            }
        }
    }
    Ok(st)
}

/// Euler angles of the base `delta_0` from `q` (free root; planar: `(0, 0, theta_0)`; fixed: zero).
pub fn base_euler(model: &ChaserModel, q: &[f64]) -> Vector3<f64> {
    let (quat, _) = base_pose(model, q);
    euler_from_rotation(&quat.to_rotation_matrix())
}

/// `E~(delta_0)` of eq. (6) as an `nv x nv` matrix with `u = E~ z_dot`: identity except the base
/// attitude block `E(delta_0)` of a free root. A singular `E` is reported.
pub fn euler_form_map(model: &ChaserModel, q: &[f64]) -> Result<Mat<f64>, KinematicsError> {
    let nv = model.nv();
    let mut m = Mat::<f64>::identity(nv, nv);
    if model.root() == RootJoint::Free {
        let delta = base_euler(model, q);
        if delta.y.cos().abs() < crate::euler::EULER_SINGULARITY_COS {
            return Err(KinematicsError::EulerSingularity { pitch: delta.y });
        }
        let e = euler_rate_matrix(&delta);
        for r in 0..3 {
            for c in 0..3 {
                m[(3 + r, 3 + c)] = e[(r, c)];
            }
        }
    }
    Ok(m)
}

/// Which generalized coordinates a map refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Velocities `u` (base angular velocity in world axes): the H-tilde form used in code.
    Velocity,
    /// The paper's Euler-rate form `z_dot` (eq. 4).
    Euler,
}

/// `J_s` of eq. (8): maps the generalized displacement (all of `z`, `docs/paper-notes.md`) to the base's
/// `[delta r_C0; a delta theta_0]`; `base_dofs x nv`. In the velocity form it is `[I 0]`.
pub fn base_jacobian(
    model: &ChaserModel,
    q: &[f64],
    form: Form,
) -> Result<Mat<f64>, KinematicsError> {
    let nb = model.root().base_dofs();
    let nv = model.nv();
    let mut js = Mat::<f64>::zeros(nb, nv);
    for k in 0..nb {
        js[(k, k)] = 1.0;
    }
    Ok(match form {
        Form::Velocity => js,
        Form::Euler => &js * euler_form_map(model, q)?,
    })
}

/// `J_q` of eq. (11): `Q_act = J_q [F_s; n_s; tau]`. Identity in the velocity form, `E~^T` in the
/// Euler form.
pub fn actuator_map(
    model: &ChaserModel,
    q: &[f64],
    form: Form,
) -> Result<Mat<f64>, KinematicsError> {
    Ok(match form {
        Form::Velocity => Mat::identity(model.nv(), model.nv()),
        Form::Euler => euler_form_map(model, q)?.transpose().to_owned(),
    })
}
