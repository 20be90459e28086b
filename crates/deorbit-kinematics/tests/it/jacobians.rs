//! J_v, J_dot_u and J_r_dot z_dot against finite differences; planar root vs free root.

use deorbit_kinematics::catalog::planar_table1_model;
use deorbit_kinematics::task::{TaskSpace, euler_task};
use deorbit_kinematics::{KinematicsWorkspace, RootJoint, TABLE1_EE_LINK};
use faer::Mat;
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::common::*;

#[test]
fn jacobian_matches_finite_differences_of_forward_kinematics() {
    let mut rng = Rng::new(7);
    let mut worst = 0.0f64;
    for (label, model, ee) in test_models() {
        let mut ws = KinematicsWorkspace::new(&model);
        let mut j = Mat::<f64>::zeros(6, model.nv());
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            ws.update_configuration(&model, &q);
            ws.ee_jacobian(&model, &ee, j.as_mut());
            for c in 0..model.nv() {
                let mut e = vec![0.0; model.nv()];
                e[c] = 1.0;
                let fd = pose_rate_fd(&model, &ee, &q, &e, 1e-6);
                for r in 0..6 {
                    let res = (j[(r, c)] - fd[r]).abs();
                    worst = worst.max(res);
                    assert!(
                        res < 1e-7,
                        "{label}: J_v[{r},{c}] = {} vs fd {}",
                        j[(r, c)],
                        fd[r]
                    );
                }
            }
            // The twist computed from body velocities equals J_v u.
            let u = random_u(&model, &mut rng, 1.0);
            ws.update_velocity(&model, &u);
            let tw = ws.ee_twist(&ee);
            for r in 0..6 {
                let ju: f64 = (0..model.nv()).map(|c| j[(r, c)] * u[c]).sum();
                assert!(
                    (ju - tw[r]).abs() < 1e-12 * (1.0 + ju.abs()),
                    "{label}: twist row {r}"
                );
            }
        }
    }
    println!("worst J_v finite-difference residual: {worst:.2e}");
}

fn jv_u(
    ws: &mut KinematicsWorkspace,
    model: &deorbit_kinematics::ChaserModel,
    ee: &deorbit_kinematics::EndEffector,
    q: &[f64],
    u: &[f64],
) -> Vector6<f64> {
    ws.update_configuration(model, q);
    ws.update_velocity(model, u);
    ws.ee_twist(ee)
}

#[test]
fn bias_acceleration_matches_finite_differences_along_the_motion() {
    let mut rng = Rng::new(11);
    let mut worst = 0.0f64;
    for (label, model, ee) in test_models() {
        let mut ws = KinematicsWorkspace::new(&model);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let u = random_u(&model, &mut rng, 1.0);
            let h = 1e-5;
            // With u constant, q(t) = q (+) t u and the twist's rate is J_dot_u.
            let fd = (jv_u(&mut ws, &model, &ee, &step(&model, &q, &u, h), &u)
                - jv_u(&mut ws, &model, &ee, &step(&model, &q, &u, -h), &u))
                / (2.0 * h);
            ws.update_configuration(&model, &q);
            ws.update_velocity(&model, &u);
            let b = ws.ee_bias_acceleration(&ee);
            let res = (b - fd).norm() / (1.0 + b.norm());
            worst = worst.max(res);
            assert!(res < 1e-7, "{label}: J_dot_u {b} vs fd {fd}");
        }
    }
    println!("worst J_dot_u finite-difference residual: {worst:.2e}");
}

fn task_x_dot(
    model: &deorbit_kinematics::ChaserModel,
    ee: &deorbit_kinematics::EndEffector,
    space: TaskSpace,
    reference: &Matrix3<f64>,
    q: &[f64],
    u: &[f64],
) -> (Vector6<f64>, Vector6<f64>, Mat<f64>) {
    let mut ws = KinematicsWorkspace::new(model);
    ws.update_configuration(model, q);
    ws.update_velocity(model, u);
    let mut jv = Mat::<f64>::zeros(6, model.nv());
    ws.ee_jacobian(model, ee, jv.as_mut());
    let mut jr = Mat::<f64>::zeros(space.dim(), model.nv());
    let (p, r) = ws.ee_position_rotation(ee);
    let st = euler_task(
        space,
        &p,
        &r,
        reference,
        &ws.ee_twist(ee),
        jv.as_ref(),
        &ws.ee_bias_acceleration(ee),
        jr.as_mut(),
    )
    .unwrap();
    (st.x_dot, st.bias, jr)
}

#[test]
fn euler_bias_matches_finite_differences_and_differs_from_j_dot_u_in_3d() {
    let mut rng = Rng::new(13);
    let mut worst = 0.0f64;
    let mut largest_gap = 0.0f64;
    for (label, model, ee) in test_models() {
        let space = if label.ends_with("planar") {
            TaskSpace::Planar
        } else {
            TaskSpace::Spatial
        };
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let u = random_u(&model, &mut rng, 1.0);
            // Reference = the current EE attitude turned a little, so delta_E is small but not zero.
            let p0 = pose(&model, &ee, &q);
            let turn = if space == TaskSpace::Planar {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2)
            } else {
                UnitQuaternion::from_euler_angles(0.2, -0.3, 0.1)
            };
            let reference = *(p0.rotation * turn).to_rotation_matrix().matrix();
            let h = 1e-5;
            let (_, bias, jr) = task_x_dot(&model, &ee, space, &reference, &q, &u);
            let (xp, _, _) =
                task_x_dot(&model, &ee, space, &reference, &step(&model, &q, &u, h), &u);
            let (xm, _, _) = task_x_dot(
                &model,
                &ee,
                space,
                &reference,
                &step(&model, &q, &u, -h),
                &u,
            );
            let fd = (xp - xm) / (2.0 * h);
            let res = (bias - fd).norm() / (1.0 + bias.norm());
            worst = worst.max(res);
            assert!(res < 1e-7, "{label}: J_r_dot z_dot {bias} vs fd {fd}");
            // x_dot = J_r u.
            let (xd, _, _) = task_x_dot(&model, &ee, space, &reference, &q, &u);
            for r in 0..space.dim() {
                let s: f64 = (0..model.nv()).map(|c| jr[(r, c)] * u[c]).sum();
                assert!((s - xd[r]).abs() < 1e-11 * (1.0 + s.abs()));
            }
            if space == TaskSpace::Spatial {
                let mut ws = KinematicsWorkspace::new(&model);
                ws.update_configuration(&model, &q);
                ws.update_velocity(&model, &u);
                let jd = ws.ee_bias_acceleration(&ee);
                largest_gap =
                    largest_gap.max((jd.fixed_rows::<3>(3) - bias.fixed_rows::<3>(3)).norm());
            }
        }
    }
    assert!(
        largest_gap > 1e-3,
        "the Euler bias should differ from J_dot_u in 3-D"
    );
    println!(
        "worst J_r_dot z_dot residual: {worst:.2e}; largest |J_r_dot z_dot - J_dot_u| (angular) {largest_gap:.2e}"
    );
}

#[test]
fn planar_root_agrees_with_free_root_restricted_to_the_plane() {
    let planar = planar_table1_model(RootJoint::Planar).unwrap();
    let free = planar_table1_model(RootJoint::Free).unwrap();
    let ee_p = planar
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    let ee_f = free
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let qp = random_q(&planar, &mut rng);
        let up = random_u(&planar, &mut rng, 1.0);
        let quat = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), qp[2]);
        let mut qf = vec![qp[0], qp[1], 0.0, quat.w, quat.i, quat.j, quat.k];
        qf.extend_from_slice(&qp[3..]);
        let mut uf = vec![up[0], up[1], 0.0, 0.0, 0.0, up[2]];
        uf.extend_from_slice(&up[3..]);
        let mut wp = KinematicsWorkspace::new(&planar);
        let mut wf = KinematicsWorkspace::new(&free);
        wp.update_configuration(&planar, &qp);
        wp.update_velocity(&planar, &up);
        wf.update_configuration(&free, &qf);
        wf.update_velocity(&free, &uf);
        let (pp, pf) = (wp.ee_pose(&ee_p), wf.ee_pose(&ee_f));
        assert!((pp.translation.vector - pf.translation.vector).norm() < 1e-13);
        assert!(pp.rotation.angle_to(&pf.rotation) < 1e-12);
        let mut jp = Mat::<f64>::zeros(6, planar.nv());
        let mut jf = Mat::<f64>::zeros(6, free.nv());
        wp.ee_jacobian(&planar, &ee_p, jp.as_mut());
        wf.ee_jacobian(&free, &ee_f, jf.as_mut());
        let cols = [0usize, 1, 5, 6, 7, 8];
        for r in 0..6 {
            for (cp, &cf) in cols.iter().enumerate() {
                assert!((jp[(r, cp)] - jf[(r, cf)]).abs() < 1e-13, "J_v[{r}]");
            }
        }
        assert!((wp.ee_bias_acceleration(&ee_p) - wf.ee_bias_acceleration(&ee_f)).norm() < 1e-12);
    }
}

#[test]
fn euler_form_maps_are_consistent() {
    use deorbit_kinematics::task::{Form, actuator_map, base_jacobian, euler_form_map};
    let mut rng = Rng::new(61);
    for (label, model, _) in test_models() {
        let q = random_q(&model, &mut rng);
        let zdot = random_u(&model, &mut rng, 1.0);
        let nv = model.nv();
        let e = euler_form_map(&model, &q).unwrap();
        let u: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| e[(r, c)] * zdot[c]).sum())
            .collect();
        // J_s z_dot (Euler form) = J_s u (velocity form) = the base's [r_C0_dot; omega_0].
        let js_e = base_jacobian(&model, &q, Form::Euler).unwrap();
        let js_u = base_jacobian(&model, &q, Form::Velocity).unwrap();
        for r in 0..model.root().base_dofs() {
            let a: f64 = (0..nv).map(|c| js_e[(r, c)] * zdot[c]).sum();
            let b: f64 = (0..nv).map(|c| js_u[(r, c)] * u[c]).sum();
            assert!((a - b).abs() < 1e-12 && (b - u[r]).abs() < 1e-15, "{label}");
        }
        // J_q maps actuator efforts to generalized forces with the same power in both forms.
        let act = random_u(&model, &mut rng, 1.0);
        let jq_e = actuator_map(&model, &q, Form::Euler).unwrap();
        let jq_u = actuator_map(&model, &q, Form::Velocity).unwrap();
        let qe: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| jq_e[(r, c)] * act[c]).sum())
            .collect();
        let qu: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| jq_u[(r, c)] * act[c]).sum())
            .collect();
        let pe: f64 = (0..nv).map(|k| qe[k] * zdot[k]).sum();
        let pu: f64 = (0..nv).map(|k| qu[k] * u[k]).sum();
        assert!(
            (pe - pu).abs() < 1e-12 * (1.0 + pu.abs()),
            "{label}: power {pe} vs {pu}"
        );
    }
}
