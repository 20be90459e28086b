//! # deorbit-contact
//!
//! The target satellite as a rigid body (eqs. 1-2) and the contact between it and the chaser's
//! compliant wrist: the contact frame {n} (eq. 33) and the unilateral spring of natural length
//! `l0` and stiffness `k_e` (eqs. 38-39, 42), optionally with Hunt-Crossley damping.
//!
//! It holds the target's physics: its body and free motion, the contact with it and the orbit's
//! gravity on it ([`target_gravity`], in the orbiting frame [`deorbit_orbit::OrbitFrame`]). It
//! depends only on `deorbit-orbit`; contact is described by points, normals and velocities in
//! world coordinates. It gives the forces and rates the closed loop's integrator uses, and the
//! contact error whose sign changes that integrator locates; the one motion it integrates itself
//! is the target's contact-free one ([`TargetBody::coast`], its own RK4 sub-steps), the
//! reference the engine measures the contact's attitude disturbance against and the tests check
//! the controller's target model with.
//!
//! Sign convention: `F_ext` is the force the end-effector exerts **on the target**, along `+n`
//! while in contact; the chaser feels `-F_ext` (eq. 3, `Q_ext = J_v^T F_ext`).
//!
//! ```
//! use deorbit_contact::ContactLaw;
//! // The paper's wrist: a 10 kN/m spring of 0.1 m; compressed 9.9 um it pushes 0.099 N, and it
//! // never pulls.
//! let wrist = ContactLaw::spring(1e4, 0.1).unwrap();
//! assert!((wrist.force(9.9e-6, 0.0) - 0.099).abs() < 1e-12);
//! assert_eq!(wrist.force(-1e-3, 0.0), 0.0);
//! ```

mod friction;
mod gravity;

pub use friction::{Friction, FrictionForce, FrictionMode};
pub use gravity::target_gravity;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A parameter of the contact or of the target body, by name: what a [`ContactError`] names,
/// and what a caller maps to its own names (the scenario file's keys) by matching the variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContactParam {
    /// The wrist's contact stiffness `k_e`.
    Stiffness,
    /// The wrist spring's natural length `l0`.
    NaturalLength,
    /// The Hunt-Crossley damping coefficient.
    HuntCrossley,
    /// The target's mass.
    TargetMass,
    /// The target's inertia (its smallest principal moment).
    TargetInertia,
    /// The proportional gain of the target's attitude controller.
    AttitudeKp,
    /// The derivative gain of the target's attitude controller.
    AttitudeKd,
    /// The contact face's edges.
    Face,
    /// The static friction coefficient `mu_s`.
    StaticFriction,
    /// The kinetic friction coefficient `mu_k`.
    KineticFriction,
    /// The tangential stiffness `k_t`.
    TangentialStiffness,
    /// The tangential damping `c_t`.
    TangentialDamping,
}

impl std::fmt::Display for ContactParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Stiffness => "contact stiffness k_e",
            Self::NaturalLength => "natural length l0",
            Self::HuntCrossley => "Hunt-Crossley damping",
            Self::TargetMass => "target mass",
            Self::TargetInertia => "target inertia (smallest principal moment)",
            Self::AttitudeKp => "target attitude kp",
            Self::AttitudeKd => "target attitude kd",
            Self::Face => "contact face",
            Self::StaticFriction => "static friction coefficient mu_s",
            Self::KineticFriction => "kinetic friction coefficient mu_k",
            Self::TangentialStiffness => "tangential stiffness k_t",
            Self::TangentialDamping => "tangential damping c_t",
        })
    }
}

/// Errors of the contact layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A parameter is out of its physical range.
    #[error("invalid {param} = {value:?}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: ContactParam,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
}

/// The heaviest target a run accepts (kg).
pub const MAX_TARGET_MASS: f64 = 1e12;

fn positive(param: ContactParam, value: f64) -> Result<(), ContactError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ContactError::InvalidParameter {
            param,
            value,
            reason: "must be positive and finite",
        })
    }
}

/// The contact frame {n} of eq. (33): rotation `R_n` whose x-axis is the contact normal `n`.
pub fn contact_frame(normal: &Vector3<f64>, hint: &Vector3<f64>) -> Matrix3<f64> {
    let n = normal.normalize();
    let mut y = hint - n * hint.dot(&n);
    if y.norm() < 1e-9 {
        // Hint parallel to n: pick any perpendicular.
        let alt = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        y = alt - n * alt.dot(&n);
    }
    let y = y.normalize();
    let z = n.cross(&y);
    Matrix3::from_columns(&[n, y, z])
}

/// The wrist's contact law along `n` (eqs. 38-39, 42).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Stiffness `k_e` (N/m), > 0.
    pub stiffness: f64,
    /// Natural length `l0` of the spring (m), >= 0.
    pub natural_length: f64,
    /// Hunt-Crossley damping coefficient `c_h` (N s/m^2): `F = k_e e + c_h e e_dot`, 0 for the
    /// paper's pure spring.
    pub hunt_crossley: f64,
    /// Friction between the pad and the face; `None`: frictionless (the paper's).
    pub friction: Option<Friction>,
}

impl ContactLaw {
    /// The paper's spring with stiffness `k_e` and natural length `l0`.
    pub fn spring(stiffness: f64, natural_length: f64) -> Result<Self, ContactError> {
        let law = Self {
            stiffness,
            natural_length,
            hunt_crossley: 0.0,
            friction: None,
        };
        law.validate()?;
        Ok(law)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ContactError> {
        positive(ContactParam::Stiffness, self.stiffness)?;
        if !(self.natural_length.is_finite() && self.natural_length >= 0.0) {
            return Err(ContactError::InvalidParameter {
                param: ContactParam::NaturalLength,
                value: self.natural_length,
                reason: "must be finite and non-negative",
            });
        }
        if !(self.hunt_crossley.is_finite() && self.hunt_crossley >= 0.0) {
            return Err(ContactError::InvalidParameter {
                param: ContactParam::HuntCrossley,
                value: self.hunt_crossley,
                reason: "must be finite and non-negative",
            });
        }
        if let Some(f) = &self.friction {
            f.validate()?;
        }
        Ok(())
    }

    /// Contact error (compression) of eq. (42): `e = n . (r_E - r_t) + l0`, with `r_E` the
    /// end-effector contact point and `r_t` the target's contact point. Contact while `e > 0`.
    #[inline]
    pub fn error(
        &self,
        normal: &Vector3<f64>,
        ee_point: &Vector3<f64>,
        target_point: &Vector3<f64>,
    ) -> f64 {
        normal.dot(&(ee_point - target_point)) + self.natural_length
    }

    /// Magnitude of the normal force for compression `e` and its rate: `k_e e (+ c_h e e_dot)` for
    /// `e > 0`, never negative (the wrist pushes, never pulls), zero otherwise.
    #[inline]
    pub fn force(&self, error: f64, error_rate: f64) -> f64 {
        if error > 0.0 {
            (self.stiffness * error + self.hunt_crossley * error * error_rate).max(0.0)
        } else {
            0.0
        }
    }

    /// Time derivative of [`ContactLaw::force`] (for the pure spring, `k_e e_dot` in contact).
    #[inline]
    pub fn force_rate(&self, error: f64, error_rate: f64, error_accel: f64) -> f64 {
        if error > 0.0 && self.force(error, error_rate) > 0.0 {
            self.stiffness * error_rate
                + self.hunt_crossley * (error_rate * error_rate + error * error_accel)
        } else {
            0.0
        }
    }
}

/// How the target's attitude evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AttitudeMode {
    /// The target's own attitude controller holds it ideally (the paper's partially cooperative
    /// target): the angular velocity keeps its value and contact torques are rejected.
    Held,
    /// A PD attitude controller on the target: torque `-kp * log(R R_0^T) - kd * omega`.
    Pd {
        /// Proportional gain (N m/rad).
        kp: f64,
        /// Derivative gain (N m s/rad).
        kd: f64,
    },
    /// Free tumbling under eq. (2).
    Free,
    /// Held fixed in the local orbital frame (LVLH) by its own attitude controller, as real
    /// satellites are: torques are rejected like [`AttitudeMode::Held`], and the angular
    /// velocity follows the frame's. This crate knows no orbit: its angular acceleration here is
    /// zero and the caller adds the frame's (`deorbit_orbit::lvlh_angular_acceleration`).
    Lvlh,
}

/// The target satellite: a rigid body, eqs. (1)-(2).
#[derive(Clone, Debug, PartialEq)]
pub struct TargetBody {
    /// Mass `m_t` (kg).
    pub mass: f64,
    /// Inertia about the CoM, body axes (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Attitude behaviour.
    pub attitude_mode: AttitudeMode,
    /// Contact point on the target surface, body frame, relative to the CoM (m).
    pub contact_point: Vector3<f64>,
    /// The contact face's edges; `None`: the face is an infinite plane (the paper's).
    pub face: Option<Face>,
}

/// An edge of a [`Face`]: the body axis it bounds (0 = x, 1 = y, 2 = z) and its side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaceEdge {
    /// The body axis along which the face ends at this edge.
    pub axis: usize,
    /// The edge at the axis' positive end.
    pub positive: bool,
}

impl std::fmt::Display for FaceEdge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sign = if self.positive { '+' } else { '-' };
        write!(f, "{sign}{}", ['x', 'y', 'z'][self.axis.min(2)])
    }
}

/// A finite contact face: a rectangle in the target's body frame, its edges along two body axes
/// (the face's normal is the third). A point is on the face while its coordinates along both
/// axes are within the half extents of the centre's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// The body axes the face spans (0 = x, 1 = y, 2 = z; distinct, neither the normal's).
    pub axes: [usize; 2],
    /// The centre's coordinates along `axes` (body frame, from the CoM, m).
    pub center: [f64; 2],
    /// Half the face's extent along each axis (m), positive.
    pub half: [f64; 2],
}

impl Face {
    /// How far inside the face the body-frame point `p` lies, measured to the nearest edge
    /// (m; negative outside), and that edge.
    pub fn margin(&self, p: &Vector3<f64>) -> (f64, FaceEdge) {
        let mut best = (
            f64::INFINITY,
            FaceEdge {
                axis: 0,
                positive: true,
            },
        );
        for k in 0..2 {
            let d = p[self.axes[k]] - self.center[k];
            let m = self.half[k] - d.abs();
            if m < best.0 || m.is_nan() {
                best = (
                    m,
                    FaceEdge {
                        axis: self.axes[k],
                        positive: d >= 0.0,
                    },
                );
            }
        }
        best
    }

    /// The rate of [`Face::margin`] to its nearest edge `edge`, for the body-frame velocity
    /// `v` of the point relative to the face.
    pub fn margin_rate(edge: FaceEdge, v: &Vector3<f64>) -> f64 {
        if edge.positive {
            -v[edge.axis]
        } else {
            v[edge.axis]
        }
    }
}

/// State of the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetState {
    /// CoM position (world).
    pub position: Vector3<f64>,
    /// Attitude.
    pub attitude: UnitQuaternion<f64>,
    /// CoM velocity (world).
    pub velocity: Vector3<f64>,
    /// Angular velocity (world).
    pub angular_velocity: Vector3<f64>,
}

impl TargetState {
    /// At rest at `position` with identity attitude.
    pub fn at_rest(position: Vector3<f64>) -> Self {
        Self {
            position,
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

/// Accelerations of the target under a contact force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetAcceleration {
    /// CoM acceleration `F_ext / m_t`, eq. (1).
    pub linear: Vector3<f64>,
    /// Angular acceleration from eq. (2) (zero when held).
    pub angular: Vector3<f64>,
    /// Torque the target's attitude controller applied (world).
    pub control_torque: Vector3<f64>,
}

impl TargetBody {
    /// A target with the given mass properties, attitude held, contact point at its CoM.
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Result<Self, ContactError> {
        positive(ContactParam::TargetMass, mass)?;
        let t = Self {
            mass,
            inertia,
            attitude_mode: AttitudeMode::Held,
            contact_point: Vector3::zeros(),
            face: None,
        };
        t.validate()?;
        Ok(t)
    }

    /// Checks mass and inertia.
    pub fn validate(&self) -> Result<(), ContactError> {
        positive(ContactParam::TargetMass, self.mass)?;
        if self.mass > MAX_TARGET_MASS {
            return Err(ContactError::InvalidParameter {
                param: ContactParam::TargetMass,
                value: self.mass,
                reason: "must be at most 1e12 kg (a rock about 1 km across; heavier, the run's \
                         momentum and its bookkeeping lose their digits)",
            });
        }
        let eig = nalgebra::SymmetricEigen::new(self.inertia).eigenvalues;
        if eig.iter().any(|v| !v.is_finite() || *v <= 0.0) {
            return Err(ContactError::InvalidParameter {
                param: ContactParam::TargetInertia,
                value: eig.min(),
                reason: "must be positive definite",
            });
        }
        if let Some(f) = &self.face {
            let axes_ok = f.axes[0] < 3 && f.axes[1] < 3 && f.axes[0] != f.axes[1];
            let half_ok = f.half.iter().all(|h| h.is_finite() && *h > 0.0);
            if !(axes_ok && half_ok && f.center.iter().all(|c| c.is_finite())) {
                return Err(ContactError::InvalidParameter {
                    param: ContactParam::Face,
                    value: f.half[0].min(f.half[1]),
                    reason: "must span two distinct body axes with positive, finite half \
                             extents and a finite centre",
                });
            }
        }
        if let AttitudeMode::Pd { kp, kd } = self.attitude_mode {
            positive(ContactParam::AttitudeKp, kp)?;
            positive(ContactParam::AttitudeKd, kd)?;
        }
        Ok(())
    }

    /// World position of the contact point.
    pub fn contact_point_world(&self, s: &TargetState) -> Vector3<f64> {
        s.position + s.attitude * self.contact_point
    }

    /// Where the world point `p` moving at world velocity `v` lies on the contact face: its
    /// margin inside the face (m; negative off it), the margin's rate and the nearest edge.
    /// `None` when the face is infinite.
    pub fn face_margin(
        &self,
        s: &TargetState,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Option<(f64, f64, FaceEdge)> {
        let face = self.face.as_ref()?;
        let arm = p - s.position;
        let inv = s.attitude.inverse();
        let (pb, vb) = (
            inv * arm,
            inv * (v - s.velocity - s.angular_velocity.cross(&arm)),
        );
        let (m, edge) = face.margin(&pb);
        Some((m, Face::margin_rate(edge, &vb), edge))
    }

    /// World velocity of the contact point.
    pub fn contact_point_velocity(&self, s: &TargetState) -> Vector3<f64> {
        s.velocity + s.angular_velocity.cross(&(s.attitude * self.contact_point))
    }

    /// Eqs. (1)-(2) for a force `force` applied at the contact point, with `reference` the
    /// attitude a PD controller holds.
    pub fn acceleration(
        &self,
        s: &TargetState,
        force: &Vector3<f64>,
        reference: &UnitQuaternion<f64>,
    ) -> TargetAcceleration {
        self.acceleration_at(s, force, &self.contact_point_world(s), reference)
    }

    /// Eqs. (1)-(2) for a force applied at the world point `point` (for a frictionless face the
    /// force acts where the end-effector's line of action meets it, so the contact pair exerts
    /// no net moment).
    pub fn acceleration_at(
        &self,
        s: &TargetState,
        force: &Vector3<f64>,
        point: &Vector3<f64>,
        reference: &UnitQuaternion<f64>,
    ) -> TargetAcceleration {
        let linear = force / self.mass;
        let arm = point - s.position;
        let contact_torque = arm.cross(force);
        let w = s.angular_velocity;
        let (angular, control_torque) = match self.attitude_mode {
            AttitudeMode::Held | AttitudeMode::Lvlh => (Vector3::zeros(), -contact_torque),
            AttitudeMode::Free | AttitudeMode::Pd { .. } => {
                let r = s.attitude.to_rotation_matrix();
                let i_w = r.matrix() * self.inertia * r.matrix().transpose();
                let control = match self.attitude_mode {
                    AttitudeMode::Pd { kp, kd } => {
                        let err = (s.attitude * reference.inverse()).scaled_axis();
                        -err * kp - w * kd
                    }
                    _ => Vector3::zeros(),
                };
                let total = contact_torque + control;
                let alpha = i_w.try_inverse().unwrap_or_else(Matrix3::zeros)
                    * (total - w.cross(&(i_w * w)));
                (alpha, control)
            }
        };
        TargetAcceleration {
            linear,
            angular,
            control_torque,
        }
    }

    /// Acceleration of the contact point for body accelerations `acc`.
    pub fn contact_point_acceleration(
        &self,
        s: &TargetState,
        acc: &TargetAcceleration,
    ) -> Vector3<f64> {
        let arm = s.attitude * self.contact_point;
        acc.linear
            + acc.angular.cross(&arm)
            + s.angular_velocity.cross(&s.angular_velocity.cross(&arm))
    }

    /// The state the target reaches after `dt` with no contact force: its own attitude behaviour
    /// alone (held: constant angular velocity; PD: its controller; free: torque-free Euler
    /// motion), by RK4 sub-steps of at most 0.05 s. Used to separate the contact's effect on the
    /// attitude from the target's own tumbling.
    pub fn coast(&self, s: &TargetState, dt: f64, reference: &UnitQuaternion<f64>) -> TargetState {
        if !(dt.is_finite() && dt > 0.0) {
            return *s;
        }
        if matches!(self.attitude_mode, AttitudeMode::Held | AttitudeMode::Lvlh) {
            // A constant angular velocity: exact.
            return TargetState {
                position: s.position + s.velocity * dt,
                attitude: UnitQuaternion::from_scaled_axis(s.angular_velocity * dt) * s.attitude,
                ..*s
            };
        }
        let n = (dt / 0.05).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        // Runge-Kutta-Munthe-Kaas RK4 on the attitude: R = exp(theta) R_k with
        // theta_dot = dexp^-1(theta) omega, truncated after the theta^2 term as order 4 needs.
        let alpha = |st: &TargetState| self.acceleration(st, &Vector3::zeros(), reference).angular;
        let dexp_inv = |th: &Vector3<f64>, w: &Vector3<f64>| {
            w - th.cross(w) * 0.5 + th.cross(&th.cross(w)) / 12.0
        };
        let mut st = *s;
        for _ in 0..n {
            let at = |th: Vector3<f64>, w: Vector3<f64>| TargetState {
                attitude: UnitQuaternion::from_scaled_axis(th) * st.attitude,
                angular_velocity: w,
                ..st
            };
            let w1 = st.angular_velocity;
            let (k1, a1) = (w1, alpha(&st));
            let th2 = k1 * (0.5 * h);
            let w2 = w1 + a1 * (0.5 * h);
            let (k2, a2) = (dexp_inv(&th2, &w2), alpha(&at(th2, w2)));
            let th3 = k2 * (0.5 * h);
            let w3 = w1 + a2 * (0.5 * h);
            let (k3, a3) = (dexp_inv(&th3, &w3), alpha(&at(th3, w3)));
            let th4 = k3 * h;
            let w4 = w1 + a3 * h;
            let (k4, a4) = (dexp_inv(&th4, &w4), alpha(&at(th4, w4)));
            st.position += st.velocity * h;
            st.attitude =
                UnitQuaternion::from_scaled_axis((k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0))
                    * st.attitude;
            st.angular_velocity += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        }
        st
    }

    /// Linear and angular momentum of the target (angular about the world origin).
    pub fn momentum(&self, s: &TargetState) -> (Vector3<f64>, Vector3<f64>) {
        let p = s.velocity * self.mass;
        let r = s.attitude.to_rotation_matrix();
        let i_w = r.matrix() * self.inertia * r.matrix().transpose();
        (p, s.position.cross(&p) + i_w * s.angular_velocity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_pushes_never_pulls() {
        let law = ContactLaw::spring(1e4, 0.1).unwrap();
        let n = Vector3::x();
        let t = Vector3::new(2.5, 2.5, 0.0);
        assert!(law.error(&n, &Vector3::new(2.4, 2.5, 0.0), &t).abs() < 1e-15);
        let e = law.error(&n, &Vector3::new(2.40001, 2.5, 0.0), &t);
        assert!((e - 1e-5).abs() < 1e-12);
        assert!((law.force(e, 0.0) - 0.1).abs() < 1e-8);
        assert_eq!(law.force(-1e-3, 5.0), 0.0);
        let damped = ContactLaw {
            hunt_crossley: 1e6,
            ..law
        };
        assert_eq!(damped.force(1e-5, -1e3), 0.0, "Hunt-Crossley never pulls");
        assert!(damped.force(1e-5, 1.0) > law.force(1e-5, 1.0));
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(matches!(
            ContactLaw::spring(0.0, 0.1),
            Err(ContactError::InvalidParameter { .. })
        ));
        assert!(matches!(
            ContactLaw::spring(1.0, -0.1),
            Err(ContactError::InvalidParameter { .. })
        ));
        assert!(matches!(
            ContactLaw::spring(f64::NAN, 0.1),
            Err(ContactError::InvalidParameter { .. })
        ));
        assert!(TargetBody::new(-1.0, Matrix3::identity()).is_err());
        assert!(TargetBody::new(1.0, Matrix3::zeros()).is_err());
    }

    #[test]
    fn contact_frame_has_n_as_x_axis() {
        let n = Vector3::new(1.0, 2.0, -0.5).normalize();
        let r = contact_frame(&n, &Vector3::z());
        assert!((r.column(0) - n).norm() < 1e-15);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn free_target_obeys_euler_equation() {
        let mut t = TargetBody::new(
            100.0,
            Matrix3::from_diagonal(&Vector3::new(50.0, 60.0, 70.0)),
        )
        .unwrap();
        t.attitude_mode = AttitudeMode::Free;
        t.contact_point = Vector3::new(-1.0, 0.2, 0.0);
        let s = TargetState {
            angular_velocity: Vector3::new(0.1, -0.2, 0.05),
            ..TargetState::at_rest(Vector3::zeros())
        };
        let f = Vector3::new(2.0, 0.0, 0.0);
        let a = t.acceleration(&s, &f, &UnitQuaternion::identity());
        let w = s.angular_velocity;
        let lhs = t.inertia * a.angular + w.cross(&(t.inertia * w));
        assert!((lhs - t.contact_point.cross(&f)).norm() < 1e-14);
        assert!((a.linear - f / 100.0).norm() < 1e-16);
    }

    #[test]
    fn coasting_conserves_momentum_and_energy() {
        let mut t = TargetBody::new(
            100.0,
            Matrix3::from_diagonal(&Vector3::new(40.0, 55.0, 70.0)),
        )
        .unwrap();
        t.attitude_mode = AttitudeMode::Free;
        let s0 = TargetState {
            velocity: Vector3::new(1e-3, -2e-3, 5e-4),
            angular_velocity: Vector3::new(0.02, -0.03, 0.05),
            ..TargetState::at_rest(Vector3::new(1.0, 2.0, 3.0))
        };
        let energy = |s: &TargetState| {
            let r = s.attitude.to_rotation_matrix();
            let i_w = r.matrix() * t.inertia * r.matrix().transpose();
            0.5 * s.angular_velocity.dot(&(i_w * s.angular_velocity))
        };
        let reference = UnitQuaternion::identity();
        let mut s = s0;
        for _ in 0..100 {
            s = t.coast(&s, 1.0, &reference);
        }
        let (p0, l0) = t.momentum(&s0);
        let (p1, l1) = t.momentum(&s);
        assert!((p1 - p0).norm() < 1e-15);
        assert!(
            (l1 - l0).norm() / l0.norm() < 1e-11,
            "{:e}",
            (l1 - l0).norm() / l0.norm()
        );
        assert!(
            (energy(&s) / energy(&s0) - 1.0).abs() < 1e-11,
            "{:e}",
            energy(&s) / energy(&s0) - 1.0
        );
        assert!((s.position - s0.position - s0.velocity * 100.0).norm() < 1e-12);
        // Held: a constant angular velocity, R(t) = exp(w t) R0.
        t.attitude_mode = AttitudeMode::Held;
        let s = t.coast(&s0, 30.0, &reference);
        let exact = UnitQuaternion::from_scaled_axis(s0.angular_velocity * 30.0);
        assert!(s.attitude.angle_to(&exact) < 1e-13);
    }
}
