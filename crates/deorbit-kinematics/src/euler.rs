//! The Euler angles of the paper's `z` and `x` (eqs. 4-6, 17): the one place the sequence is fixed.
//!
//! **Sequence.** `delta = (roll, pitch, yaw)` with `R(delta) = Rz(yaw) Ry(pitch) Rx(roll)`: the
//! URDF `rpy` convention (and nalgebra's `Rotation3::from_euler_angles`). The world angular velocity
//! of a frame with attitude `R(delta)` is `omega = E(delta) delta_dot` with
//!
//! ```text
//! E(delta) = [ cy cp  -sy  0 ]
//!            [ sy cp   cy  0 ]      det E = cos(pitch)
//!            [  -sp    0   1 ]
//! ```
//!
//! singular at `pitch = +-pi/2`; [`euler_rate_inverse`] returns
//! [`KinematicsError::EulerSingularity`] within [`EULER_SINGULARITY_COS`] of it. A planar attitude
//! `theta` about world z is `delta = (0, 0, theta)` and `E` is the identity on it.
//!
//! Attitudes may be measured relative to a reference rotation `R_ref` (the contact frame):
//! `R = R_ref R(delta)`, so `omega = R_ref E(delta) delta_dot`.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::KinematicsError;

/// `|cos(pitch)|` below which the Euler-rate map counts as singular.
pub const EULER_SINGULARITY_COS: f64 = 1e-6;

/// Euler angles `(roll, pitch, yaw)` of a rotation (sequence in the module docs).
pub fn euler_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    let (roll, pitch, yaw) = r.euler_angles();
    Vector3::new(roll, pitch, yaw)
}

/// The rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rotation_from_euler(delta: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_euler_angles(delta.x, delta.y, delta.z)
}

/// `E(delta)`: `omega = E(delta) delta_dot` (eqs. 5-6).
pub fn euler_rate_matrix(delta: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = delta.y.sin_cos();
    let (sy, cy) = delta.z.sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// `d/dt E(delta)` along `delta_dot`.
pub fn euler_rate_matrix_dot(delta: &Vector3<f64>, delta_dot: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = delta.y.sin_cos();
    let (sy, cy) = delta.z.sin_cos();
    let (pd, yd) = (delta_dot.y, delta_dot.z);
    Matrix3::new(
        -sy * yd * cp - cy * sp * pd,
        -cy * yd,
        0.0,
        cy * yd * cp - sy * sp * pd,
        -sy * yd,
        0.0,
        -cp * pd,
        0.0,
        0.0,
    )
}

/// `delta_dot = E(delta)^-1 omega`, or the singularity error.
pub fn euler_rate_inverse(
    delta: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Result<Vector3<f64>, KinematicsError> {
    let cp = delta.y.cos();
    if cp.abs() < EULER_SINGULARITY_COS || !cp.is_finite() {
        return Err(KinematicsError::EulerSingularity { pitch: delta.y });
    }
    let (sp, _) = delta.y.sin_cos();
    let (sy, cy) = delta.z.sin_cos();
    // Closed-form inverse of E(delta).
    let roll_rate = (cy * omega.x + sy * omega.y) / cp;
    let pitch_rate = -sy * omega.x + cy * omega.y;
    let yaw_rate = omega.z + sp * roll_rate;
    Ok(Vector3::new(roll_rate, pitch_rate, yaw_rate))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_matrix_matches_finite_difference_of_rotation() {
        let delta = Vector3::new(0.3, -0.7, 1.1);
        let rate = Vector3::new(0.2, -0.5, 0.9);
        let h = 1e-6;
        let rp = rotation_from_euler(&(delta + rate * h));
        let rm = rotation_from_euler(&(delta - rate * h));
        let omega_fd = crate::spatial::rotation_log(&(rp * rm.inverse())) / (2.0 * h);
        let omega = euler_rate_matrix(&delta) * rate;
        assert!((omega - omega_fd).norm() < 1e-9, "{omega} vs {omega_fd}");
        let back = euler_rate_inverse(&delta, &omega).unwrap();
        assert!((back - rate).norm() < 1e-14);
        let ed = euler_rate_matrix_dot(&delta, &rate);
        let ed_fd = (euler_rate_matrix(&(delta + rate * h))
            - euler_rate_matrix(&(delta - rate * h)))
            / (2.0 * h);
        assert!((ed - ed_fd).norm() < 1e-9);
    }

    #[test]
    fn singular_pitch_is_an_error() {
        let delta = Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!(matches!(
            euler_rate_inverse(&delta, &Vector3::x()),
            Err(KinematicsError::EulerSingularity { .. })
        ));
    }

    #[test]
    fn round_trip_angles() {
        let delta = Vector3::new(-0.4, 0.2, 2.5);
        let back = euler_from_rotation(&rotation_from_euler(&delta));
        assert!((back - delta).norm() < 1e-14);
    }
}
