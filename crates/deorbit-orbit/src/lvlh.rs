//! The local orbital frame (LVLH, crate docs): `x` radial out, `z` orbit normal, `y` along-track.

use nalgebra::{Matrix3, Vector3};

/// The rotation from LVLH at `(r, v)` to the frame `r` and `v` are given in: its columns are the
/// LVLH axes.
pub fn lvlh_rotation(r: &Vector3<f64>, v: &Vector3<f64>) -> Matrix3<f64> {
    let x = r.normalize();
    let z = r.cross(v).normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

/// The LVLH frame's angular velocity, `r x v / |r|^2` (its in-plane rotation; the turn of the
/// orbit plane under an out-of-plane force is not included).
pub fn lvlh_angular_velocity(r: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    r.cross(v) / r.norm_squared()
}

/// The rate of [`lvlh_angular_velocity`] for an acceleration `a` of the point (`r x a / |r|^2 -
/// 2 (r . v) (r x v) / |r|^4`; zero for a circular orbit under central gravity alone).
pub fn lvlh_angular_acceleration(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    a: &Vector3<f64>,
) -> Vector3<f64> {
    let r2 = r.norm_squared();
    r.cross(a) / r2 - r.cross(v) * (2.0 * r.dot(v) / (r2 * r2))
}
