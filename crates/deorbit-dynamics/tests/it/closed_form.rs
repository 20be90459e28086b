//! A planar two-body free-floating chain derived by hand (Lagrange), compared entry by entry.
//!
//! Base: mass m0, inertia I0, CoM at the base origin, q = (x, y, th0). Link: joint at (a, 0) in the
//! base frame, CoM at (l, 0) in the link frame, mass m1, inertia I1, angle q1. With phi = th0 + q1
//! the link CoM is p1 = (x + a cos th0 + l cos phi, y + a sin th0 + l sin phi), so
//! `T = m0 |v0|^2 / 2 + I0 th0_dot^2 / 2 + m1 |p1_dot|^2 / 2 + I1 phi_dot^2 / 2`,
//! `H = m0 diag(1,1,0,0) + I0 e3 e3^T + m1 J1^T J1 + I1 (e3 + e4)(e3 + e4)^T` with `J1 = dp1/dq`,
//! and (the rotational terms having constant coefficients) `c = m1 J1^T (J1_dot u)` with
//! `J1_dot u = -(a cos th0 th0_dot^2 + l cos phi phi_dot^2, a sin th0 th0_dot^2 + l sin phi phi_dot^2)`.

use deorbit_dynamics::DynamicsWorkspace;
use deorbit_kinematics::{ChaserBuilder, RigidInertia, RootJoint};
use nalgebra::{Isometry3, Matrix2x4, Matrix3, Matrix4, Vector2, Vector3, Vector4};

#[test]
fn two_body_planar_chain_matches_lagrange() {
    let (m0, i0, m1, i1, a, l) = (300.0, 150.0, 20.0, 3.0, 1.0, 0.6);
    let model = ChaserBuilder::new("two-body")
        .link(
            "base",
            RigidInertia::new(
                m0,
                Vector3::zeros(),
                Matrix3::from_diagonal(&Vector3::new(100.0, 100.0, i0)),
            ),
        )
        .link(
            "arm",
            RigidInertia::new(
                m1,
                Vector3::new(l, 0.0, 0.0),
                Matrix3::from_diagonal(&Vector3::new(0.1, i1, i1)),
            ),
        )
        .revolute(
            "shoulder",
            "base",
            "arm",
            Isometry3::translation(a, 0.0, 0.0),
            Vector3::z(),
        )
        .build(RootJoint::Planar)
        .unwrap();
    let mut dy = DynamicsWorkspace::new(&model);
    for (th0, q1, u) in [
        (0.3, -0.8, [0.1, -0.2, 0.3, 0.7]),
        (2.0, 1.2, [-0.4, 0.5, -0.9, 0.2]),
        (-1.1, 3.0, [0.0, 0.0, 1.5, -2.0]),
    ] {
        let q = [0.4, -0.3, th0, q1];
        dy.update(&model, &q, &u).unwrap();
        dy.compute_mass_matrix(&model);
        dy.compute_bias(&model);
        let phi = th0 + q1;
        let (s0, c0, sp, cp) = (th0.sin(), th0.cos(), phi.sin(), phi.cos());
        let j1 = Matrix2x4::new(
            1.0,
            0.0,
            -a * s0 - l * sp,
            -l * sp,
            0.0,
            1.0,
            a * c0 + l * cp,
            l * cp,
        );
        let mut h = j1.transpose() * j1 * m1;
        h[(0, 0)] += m0;
        h[(1, 1)] += m0;
        h[(2, 2)] += i0;
        let e34 = Vector4::new(0.0, 0.0, 1.0, 1.0);
        let h: Matrix4<f64> = h + e34 * e34.transpose() * i1;
        let (w0, wp) = (u[2], u[2] + u[3]);
        let bias = -Vector2::new(
            a * c0 * w0 * w0 + l * cp * wp * wp,
            a * s0 * w0 * w0 + l * sp * wp * wp,
        );
        let c = j1.transpose() * bias * m1;
        for r in 0..4 {
            for k in 0..4 {
                assert!(
                    (dy.h[(r, k)] - h[(r, k)]).abs() < 1e-12 * h.norm(),
                    "H[{r},{k}] {} vs {}",
                    dy.h[(r, k)],
                    h[(r, k)]
                );
            }
            assert!(
                (dy.c[r] - c[r]).abs() < 1e-12 * (1.0 + c.norm()),
                "c[{r}] {} vs {}",
                dy.c[r],
                c[r]
            );
        }
    }
}
