//! Forward kinematics, body velocities and the end-effector Jacobian `J_v` with its bias
//! `J_dot_u`, all in world coordinates; allocation-free after [`KinematicsWorkspace::new`].
//!
//! **Origin.** Body positions and the spatial quantities (motion subspaces, velocities,
//! accelerations) are expressed about [`KinematicsWorkspace::origin`]: the base CoM at the
//! update (a fixed point of the world frame that coincides with it at that instant), or the
//! world origin for a fixed root. Everything physical (H, c, J_v, end-effector velocities and
//! forces) is the same about any fixed point, but a spacecraft pushed far from the world origin
//! would otherwise carry its distance, squared, in every inertia about that origin and lose
//! digits to cancellation. End-effector and frame poses are returned in absolute world
//! coordinates.

use faer::MatMut;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};

use crate::KinematicsError;
use crate::model::{ChaserModel, EndEffector, RootJoint};
use crate::spatial::{Motion, skew};

/// Per-model buffers for kinematics: body poses, motion subspaces, velocities and velocity-product
/// accelerations. Sized once from the model; the `update_*` calls never allocate.
#[derive(Clone, Debug)]
pub struct KinematicsWorkspace {
    /// World rotation of each body frame.
    pub rot: Vec<Matrix3<f64>>,
    /// Position of each body frame origin relative to [`KinematicsWorkspace::origin`] (world
    /// axes).
    pub pos: Vec<Vector3<f64>>,
    /// The point positions and spatial quantities are taken about (module docs).
    pub origin: Vector3<f64>,
    /// World motion subspace (about [`KinematicsWorkspace::origin`]) of each velocity coordinate.
    pub subspace: Vec<Motion>,
    /// Spatial velocity of each body (valid after [`KinematicsWorkspace::update_velocity`]).
    pub vel: Vec<Motion>,
    /// Spatial acceleration of each body at zero `u_dot` (the velocity-product terms).
    pub bias_acc: Vec<Motion>,
    /// Per body, the velocity-product term of its own joint, `(V_i x S_i) q_dot_i` (base: its
    /// whole bias).
    pub joint_bias: Vec<Motion>,
    /// The base reference point r_C0 (base CoM, world).
    pub base_com: Vector3<f64>,
    /// Velocity of r_C0.
    pub base_com_vel: Vector3<f64>,
    /// Base angular velocity (world).
    pub base_omega: Vector3<f64>,
    joint_rot: Vec<Matrix3<f64>>,
    // R_place [k]x and R_place [k]x^2 per joint, for Rodrigues' formula in one product.
    joint_rot_k: Vec<Matrix3<f64>>,
    joint_rot_k2: Vec<Matrix3<f64>>,
    // The joint axis in the parent's frame, R_place k.
    joint_axis: Vec<Vector3<f64>>,
    joint_trans: Vec<Vector3<f64>>,
}

/// Checks the length and finiteness of a configuration, and that a free root's quaternion is not
/// zero.
pub fn check_configuration(model: &ChaserModel, q: &[f64]) -> Result<(), KinematicsError> {
    if q.len() != model.nq() {
        return Err(KinematicsError::Dimension {
            what: "configuration q".into(),
            expected: model.nq(),
            got: q.len(),
        });
    }
    if let Some(i) = q.iter().position(|v| !v.is_finite()) {
        return Err(KinematicsError::InvalidState {
            what: format!("q[{i}] is not finite"),
        });
    }
    if model.root() == RootJoint::Free {
        let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
        if n < 1e-9 {
            return Err(KinematicsError::InvalidState {
                what: "base quaternion q[3..7] is zero".into(),
            });
        }
    }
    Ok(())
}

/// Checks the length and finiteness of a velocity vector.
pub fn check_velocity(model: &ChaserModel, u: &[f64], what: &str) -> Result<(), KinematicsError> {
    if u.len() != model.nv() {
        return Err(KinematicsError::Dimension {
            what: what.into(),
            expected: model.nv(),
            got: u.len(),
        });
    }
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        return Err(KinematicsError::InvalidState {
            what: format!("{what}[{i}] is not finite"),
        });
    }
    Ok(())
}

/// World attitude of the base and its reference point r_C0 from `q`.
pub fn base_pose(model: &ChaserModel, q: &[f64]) -> (UnitQuaternion<f64>, Vector3<f64>) {
    match model.root() {
        RootJoint::Free => {
            let quat =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[4], q[5], q[6]));
            (quat, Vector3::new(q[0], q[1], q[2]))
        }
        RootJoint::Planar => (
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[2]),
            Vector3::new(q[0], q[1], 0.0),
        ),
        RootJoint::Fixed => (UnitQuaternion::identity(), model.base_com()),
    }
}

impl KinematicsWorkspace {
    /// Buffers for `model`.
    pub fn new(model: &ChaserModel) -> Self {
        let nb = model.bodies().len();
        let mut joint_rot = Vec::with_capacity(nb);
        let mut joint_trans = Vec::with_capacity(nb);
        let mut joint_rot_k = Vec::with_capacity(nb);
        let mut joint_rot_k2 = Vec::with_capacity(nb);
        let mut joint_axis = Vec::with_capacity(nb);
        for b in model.bodies() {
            match &b.joint {
                Some(j) => {
                    let r = *j.placement.rotation.to_rotation_matrix().matrix();
                    let k = skew(&j.axis);
                    joint_rot.push(r);
                    joint_rot_k.push(r * k);
                    joint_rot_k2.push(r * k * k);
                    joint_axis.push(r * j.axis);
                    joint_trans.push(j.placement.translation.vector);
                }
                None => {
                    joint_rot.push(Matrix3::identity());
                    joint_rot_k.push(Matrix3::zeros());
                    joint_rot_k2.push(Matrix3::zeros());
                    joint_axis.push(Vector3::zeros());
                    joint_trans.push(Vector3::zeros());
                }
            }
        }
        Self {
            rot: vec![Matrix3::identity(); nb],
            pos: vec![Vector3::zeros(); nb],
            origin: Vector3::zeros(),
            subspace: vec![Motion::ZERO; model.nv()],
            vel: vec![Motion::ZERO; nb],
            bias_acc: vec![Motion::ZERO; nb],
            joint_bias: vec![Motion::ZERO; nb],
            base_com: Vector3::zeros(),
            base_com_vel: Vector3::zeros(),
            base_omega: Vector3::zeros(),
            joint_rot,
            joint_rot_k,
            joint_rot_k2,
            joint_axis,
            joint_trans,
        }
    }

    /// Forward kinematics at `q`: body poses and motion subspaces. `q` must pass
    /// [`check_configuration`] (the quaternion is normalised here).
    pub fn update_configuration(&mut self, model: &ChaserModel, q: &[f64]) {
        debug_assert_eq!(q.len(), model.nq());
        let (quat, com) = base_pose(model, q);
        let r0 = *quat.to_rotation_matrix().matrix();
        self.origin = match model.root() {
            RootJoint::Fixed => Vector3::zeros(),
            RootJoint::Free | RootJoint::Planar => com,
        };
        let com_rel = com - self.origin;
        self.rot[0] = r0;
        self.pos[0] = com_rel - r0 * model.base_com();
        self.base_com = com;
        match model.root() {
            RootJoint::Free => {
                for k in 0..3 {
                    let e = Vector3::ith(k, 1.0);
                    self.subspace[k] = Motion::prismatic(e);
                    self.subspace[3 + k] = Motion::revolute(e, com_rel);
                }
            }
            RootJoint::Planar => {
                self.subspace[0] = Motion::prismatic(Vector3::x());
                self.subspace[1] = Motion::prismatic(Vector3::y());
                self.subspace[2] = Motion::revolute(Vector3::z(), com_rel);
            }
            RootJoint::Fixed => {}
        }
        let nbq = model.root().base_coords();
        let nbv = model.root().base_dofs();
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            let j = b.joint.as_ref().expect("non-base body has a joint");
            let p = b.parent.expect("non-base body has a parent");
            let qi = q[nbq + i - 1];
            let rp = self.rot[p];
            let mut origin = self.pos[p] + rp * self.joint_trans[i];
            if j.prismatic {
                let r_place = rp * self.joint_rot[i];
                let axis_w = r_place * j.axis;
                origin += axis_w * qi;
                self.rot[i] = r_place;
                self.subspace[nbv + i - 1] = Motion::prismatic(axis_w);
            } else {
                // Rodrigues: R_place Rot(k, q) = R_place + sin q R_place [k] + (1 - cos q) R_place [k]^2.
                let (s, c) = qi.sin_cos();
                let local =
                    self.joint_rot[i] + self.joint_rot_k[i] * s + self.joint_rot_k2[i] * (1.0 - c);
                self.rot[i] = rp * local;
                let axis_w = rp * self.joint_axis[i];
                self.subspace[nbv + i - 1] = Motion::revolute(axis_w, origin);
            }
            self.pos[i] = origin;
        }
    }

    /// Body velocities and velocity-product accelerations at `u` (after
    /// [`KinematicsWorkspace::update_configuration`]).
    pub fn update_velocity(&mut self, model: &ChaserModel, u: &[f64]) {
        debug_assert_eq!(u.len(), model.nv());
        let nbv = model.root().base_dofs();
        let (v_c, omega) = match model.root() {
            RootJoint::Free => (
                Vector3::new(u[0], u[1], u[2]),
                Vector3::new(u[3], u[4], u[5]),
            ),
            RootJoint::Planar => (Vector3::new(u[0], u[1], 0.0), Vector3::new(0.0, 0.0, u[2])),
            RootJoint::Fixed => (Vector3::zeros(), Vector3::zeros()),
        };
        self.base_com_vel = v_c;
        self.base_omega = omega;
        // V_0 = [omega; v_C - omega x r_C]; its rate at zero u_dot is [0; -omega x v_C].
        self.vel[0] = Motion::new(omega, v_c - omega.cross(&(self.base_com - self.origin)));
        self.bias_acc[0] = Motion::new(Vector3::zeros(), -omega.cross(&v_c));
        self.joint_bias[0] = self.bias_acc[0];
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            let p = b.parent.expect("non-base body has a parent");
            let s = self.subspace[nbv + i - 1];
            let qd = u[nbv + i - 1];
            let v = self.vel[p].add_scaled(&s, qd);
            self.vel[i] = v;
            let jb = v.cross_motion(&s).scale(qd);
            self.joint_bias[i] = jb;
            self.bias_acc[i] = self.bias_acc[p] + jb;
        }
    }

    /// World pose of a body-fixed frame (`body`, `placement`).
    pub fn frame_pose(&self, body: usize, placement: &Isometry3<f64>) -> Isometry3<f64> {
        let r = self.rot[body];
        let t = self.origin + self.pos[body] + r * placement.translation.vector;
        let rot =
            Rotation3::from_matrix_unchecked(r * placement.rotation.to_rotation_matrix().matrix());
        Isometry3::from_parts(
            Translation3::from(t),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// World position and rotation matrix of the end-effector frame.
    #[inline]
    pub fn ee_position_rotation(&self, ee: &EndEffector) -> (Vector3<f64>, Matrix3<f64>) {
        let r = self.rot[ee.body];
        (
            self.origin + self.ee_point(ee),
            r * ee.placement.rotation.to_rotation_matrix().matrix(),
        )
    }

    /// The end-effector origin relative to [`KinematicsWorkspace::origin`].
    #[inline]
    pub fn ee_point(&self, ee: &EndEffector) -> Vector3<f64> {
        self.pos[ee.body] + self.rot[ee.body] * ee.placement.translation.vector
    }

    /// World pose of the end-effector frame.
    pub fn ee_pose(&self, ee: &EndEffector) -> Isometry3<f64> {
        self.frame_pose(ee.body, &ee.placement)
    }

    /// End-effector twist `[r_E_dot; omega_E] = J_v u` (after the velocity update).
    pub fn ee_twist(&self, ee: &EndEffector) -> Vector6<f64> {
        let p = self.ee_point(ee);
        let v = &self.vel[ee.body];
        let lin = v.point_velocity(&p);
        Vector6::new(lin.x, lin.y, lin.z, v.angular.x, v.angular.y, v.angular.z)
    }

    /// The acceleration bias `J_dot_u`: `[r_E_ddot; omega_E_dot] = J_v u_dot + J_dot_u`.
    pub fn ee_bias_acceleration(&self, ee: &EndEffector) -> Vector6<f64> {
        let p = self.ee_point(ee);
        let v = &self.vel[ee.body];
        let a = &self.bias_acc[ee.body];
        let lin = a.point_velocity(&p) + v.angular.cross(&v.point_velocity(&p));
        Vector6::new(lin.x, lin.y, lin.z, a.angular.x, a.angular.y, a.angular.z)
    }

    /// End-effector acceleration `[r_E_ddot; omega_E_dot] = J_v u_dot + J_dot_u` (after the
    /// velocity update), without forming `J_v`.
    pub fn ee_acceleration(
        &self,
        model: &ChaserModel,
        ee: &EndEffector,
        u_dot: &[f64],
    ) -> Vector6<f64> {
        let p = self.ee_point(ee);
        let mut acc = self.ee_bias_acceleration(ee);
        let mut k = model.body_last_dof(ee.body);
        while let Some(d) = k {
            let s = &self.subspace[d];
            let lin = s.point_velocity(&p) * u_dot[d];
            let ang = s.angular * u_dot[d];
            acc += Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
            k = model.dof_parent()[d];
        }
        acc
    }

    /// Writes `J_v` (6 x nv, linear rows first, world) of the end-effector into `out`.
    pub fn ee_jacobian(&self, model: &ChaserModel, ee: &EndEffector, mut out: MatMut<'_, f64>) {
        assert_eq!(
            (out.nrows(), out.ncols()),
            (6, model.nv()),
            "J_v buffer shape"
        );
        out.fill(0.0);
        let p = self.ee_point(ee);
        let mut k = model.body_last_dof(ee.body);
        while let Some(d) = k {
            let s = &self.subspace[d];
            let lin = s.point_velocity(&p);
            for r in 0..3 {
                out[(r, d)] = lin[r];
                out[(r + 3, d)] = s.angular[r];
            }
            k = model.dof_parent()[d];
        }
    }
}

/// `q (+) v`: moves a configuration along a velocity vector for unit time. The base position and
/// joints add; a free base's attitude moves on the manifold, `quat <- exp(omega) quat` with `omega`
/// in world axes, so the quaternion stays unit.
pub fn integrate_configuration(model: &ChaserModel, q: &[f64], v: &[f64], out: &mut [f64]) {
    debug_assert_eq!(q.len(), model.nq());
    debug_assert_eq!(v.len(), model.nv());
    match model.root() {
        RootJoint::Free => {
            for k in 0..3 {
                out[k] = q[k] + v[k];
            }
            let quat =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[4], q[5], q[6]));
            let w = Vector3::new(v[3], v[4], v[5]);
            let new = UnitQuaternion::from_scaled_axis(w) * quat;
            out[3] = new.w;
            out[4] = new.i;
            out[5] = new.j;
            out[6] = new.k;
            for k in 7..q.len() {
                out[k] = q[k] + v[k - 1];
            }
        }
        RootJoint::Planar | RootJoint::Fixed => {
            for k in 0..q.len() {
                out[k] = q[k] + v[k];
            }
        }
    }
}

/// The inverse of the left Jacobian of SO(3): `theta_dot = dexp_inv(theta) omega` for
/// `R = exp(theta) R_0` with world angular velocity `omega`. Used by the Lie-group RK4.
pub fn dexp_inv(theta: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    let t2 = theta.norm_squared();
    let tw = theta.cross(omega);
    let ttw = theta.cross(&tw);
    let coef = if t2 < 1e-8 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    omega - tw * 0.5 + ttw * coef
}
