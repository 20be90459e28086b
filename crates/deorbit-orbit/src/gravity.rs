//! Gravity: point-mass, Encke's differential form, J2, and the gravity-gradient torque.

use nalgebra::{Matrix3, Vector3};

use crate::Earth;

/// Point-mass gravity `-mu r / |r|^3`.
#[inline]
pub fn point_gravity(mu: f64, r: &Vector3<f64>) -> Vector3<f64> {
    let rn2 = r.norm_squared();
    -r * (mu / (rn2 * rn2.sqrt()))
}

/// Encke's differential gravity `g(r_ref + rho) - g(r_ref)` of a point mass, in a form that
/// keeps its relative accuracy for any `rho`, small or large (Battin's `f(q)`): with
/// `q = rho . (2 r_ref + rho) / |r_ref|^2` (so `|r|^2 = |r_ref|^2 (1 + q)`),
/// `1 - (|r_ref| / |r|)^3 = q (3 + 3 q + q^2) / ((1 + q)^(3/2) (1 + (1 + q)^(3/2)))` and
/// `g(r) - g(r_ref) = mu / |r_ref|^3 (-rho + (1 - (|r_ref|/|r|)^3) r)`. No difference of two
/// nearly equal numbers is formed: at 1 m from the reference in low orbit the result keeps
/// about 15 digits where the plain difference of the two accelerations keeps 9.
#[inline]
pub fn differential_gravity(mu: f64, r_ref: &Vector3<f64>, rho: &Vector3<f64>) -> Vector3<f64> {
    let rr2 = r_ref.norm_squared();
    let q = rho.dot(&(r_ref * 2.0 + rho)) / rr2;
    let s = 1.0 + q;
    let s32 = s * s.sqrt();
    let f = q * (3.0 + q * (3.0 + q)) / (s32 * (1.0 + s32));
    (-rho + (r_ref + rho) * f) * (mu / (rr2 * rr2.sqrt()))
}

/// The J2 acceleration at `r` (ECI, z the pole):
/// `-3/2 J2 mu R^2 / r^5 (x (1 - 5 z^2/r^2), y (1 - 5 z^2/r^2), z (3 - 5 z^2/r^2))`.
#[inline]
pub fn j2_acceleration(earth: &Earth, r: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    let rn = r2.sqrt();
    let k = -1.5 * earth.j2 * earth.mu * earth.radius * earth.radius / (r2 * r2 * rn);
    let zz = 5.0 * r.z * r.z / r2;
    Vector3::new(r.x * (1.0 - zz), r.y * (1.0 - zz), r.z * (3.0 - zz)) * k
}

/// Gravity-gradient torque about a body's centre of mass at `r` (from Earth's centre) with
/// inertia `inertia` about its CoM, both in the same axes: `3 mu / |r|^5 (r x I r)`.
#[inline]
pub fn gravity_gradient_torque(mu: f64, r: &Vector3<f64>, inertia: &Matrix3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    r.cross(&(inertia * r)) * (3.0 * mu / (r2 * r2 * r2.sqrt()))
}
