//! The orbit's gravity on the target: used by the plant (on its true target) and by the
//! controller (on its model of it, from its own orbit knowledge).

use deorbit_orbit::{OrbitFrame, lvlh_angular_acceleration, point_gravity};

use crate::{AttitudeMode, TargetAcceleration, TargetBody, TargetState};
use nalgebra::{Matrix3, Vector3};

/// The orbit's gravity on the target, added to its accelerations `acc` (and, for a target
/// holding its attitude, to the torque its controller applies); its force and moment about the
/// world origin. A target held in LVLH turns with the frame at its own position
/// (`lvlh_angular_acceleration` for its total acceleration), its controller
/// applying whatever torque that takes.
pub fn target_gravity(
    frame: &OrbitFrame,
    r_ref: &(Vector3<f64>, Vector3<f64>),
    body: &TargetBody,
    s: &TargetState,
    acc: &mut TargetAcceleration,
) -> [Vector3<f64>; 2] {
    let p = s.position;
    let a_g = frame.acceleration(&r_ref.0, &p);
    let rot = s.attitude.to_rotation_matrix();
    let i_w = rot.matrix() * body.inertia * rot.matrix().transpose();
    let tau = frame.torque(&r_ref.0, &p, &i_w);
    acc.linear += a_g;
    let w = s.angular_velocity;
    match body.attitude_mode {
        AttitudeMode::Free | AttitudeMode::Pd { .. } => {
            acc.angular += i_w.try_inverse().unwrap_or_else(Matrix3::zeros) * tau;
        }
        AttitudeMode::Held => acc.control_torque -= tau,
        AttitudeMode::Lvlh => {
            let r = frame.world_to_eci;
            let (ra, va) = frame.absolute(r_ref, &p, &s.velocity);
            let a_abs = point_gravity(frame.earth.mu, &r_ref.0) + r * acc.linear;
            let alpha = r.transpose() * lvlh_angular_acceleration(&ra, &va, &a_abs);
            acc.angular = alpha;
            // The torque the controller needs: I alpha + w x I w, less what acts already.
            acc.control_torque += i_w * alpha + w.cross(&(i_w * w)) - tau;
        }
    }
    let m = body.mass;
    [a_g * m, p.cross(&(a_g * m)) + tau]
}
