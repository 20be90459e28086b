//! The orbiting frame's gravity on a chaser: its generalized forces are minus the gradient of
//! the differential potential (finite differences), each body's mass and inertia included.

use deorbit_dynamics::{DynamicsWorkspace, OrbitFrame};
use deorbit_kinematics::RootJoint;
use deorbit_kinematics::catalog::ur5_on_base;
use deorbit_orbit::{Earth, Elements};
use nalgebra::{Matrix3, Vector3};

use crate::common::{Rng, random_q, step};

/// The differential potential (J/kg) `-(mu/|r_ref + rho| - mu/|r_ref|) + rho . g(r_ref)` in a
/// form without cancellation of the O(rho) terms beyond what remains (module docs of
/// `deorbit_orbit::differential_gravity`).
fn phi(mu: f64, r_ref: &Vector3<f64>, rho: &Vector3<f64>) -> f64 {
    let rr = r_ref.norm();
    let q = rho.dot(&(r_ref * 2.0 + rho)) / (rr * rr);
    let s = (1.0 + q).sqrt();
    // 1/|r| - 1/|r_ref| = -(1/rr) q / (s (1 + s))
    let inv_diff = -q / (s * (1.0 + s)) / rr;
    -mu * inv_diff - mu * rho.dot(r_ref) / rr.powi(3)
}

#[test]
fn orbit_gravity_is_minus_the_gradient_of_the_potential() {
    let model = ur5_on_base(RootJoint::Free).unwrap();
    let earth = Earth::WGS84;
    let orbit = Elements {
        a: earth.radius + 800e3,
        e: 0.01,
        i: 0.9,
        raan: 0.3,
        argp: 0.2,
        nu: 1.0,
    };
    // The target 2 m ahead: the chaser near the origin feels gradients of ~1e-6 m/s^2.
    let frame = OrbitFrame::new(
        earth,
        &orbit,
        &Vector3::new(2.0, 0.5, 0.0),
        &Vector3::zeros(),
        false,
        true,
    )
    .unwrap();
    let (r_ref, _) = frame.reference_at(123.0);
    let mut dy = DynamicsWorkspace::new(&model);
    let potential = |dy: &mut DynamicsWorkspace, q: &[f64]| -> f64 {
        dy.update_configuration(&model, q);
        let o = dy.kin.origin;
        let mut v = 0.0;
        for wi in &dy.inertia {
            let c = wi.h / wi.mass;
            let p = frame.world_to_eci * (o + c);
            v += wi.mass * phi(earth.mu, &r_ref, &p);
            // MacCullagh's term: -(mu / 2 R^3)(tr I - 3 Rhat^T I Rhat).
            let i_c = wi.inertia_o
                - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * wi.mass;
            let i_eci = frame.world_to_eci * i_c * frame.world_to_eci.transpose();
            let r = r_ref + p;
            let rh = r.normalize();
            v -= earth.mu / (2.0 * r.norm().powi(3)) * (i_c.trace() - 3.0 * rh.dot(&(i_eci * rh)));
        }
        v
    };
    let mut rng = Rng::new(17);
    for _ in 0..3 {
        let q = random_q(&model, &mut rng);
        let nv = model.nv();
        let mut qg = vec![0.0; nv];
        dy.update_configuration(&model, &q);
        let (force, _) = dy.add_orbit_gravity(&model, &frame, &r_ref, &mut qg);
        assert!(
            force.norm() > 1e-4,
            "the chaser sits in a gradient: {force:?}"
        );
        let eps = 1e-3;
        for k in 0..nv {
            let mut d = vec![0.0; nv];
            d[k] = eps;
            let qp = step(&model, &q, &d, 1.0);
            d[k] = -eps;
            let qm = step(&model, &q, &d, 1.0);
            let fd = -(potential(&mut dy, &qp) - potential(&mut dy, &qm)) / (2.0 * eps);
            let scale = qg.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (fd - qg[k]).abs() < 1e-5 * scale,
                "coordinate {k}: {} vs finite difference {fd} (scale {scale:.3e})",
                qg[k]
            );
        }
    }
}
