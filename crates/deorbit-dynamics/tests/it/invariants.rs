//! Free-floating invariants under RK4 (dt = 1 ms, 100 s): momentum with internal torques, energy
//! with zero input; power balance; the generalized Jacobian.

use deorbit_dynamics::DynamicsWorkspace;
use deorbit_kinematics::catalog::{UR5_EE_LINK, planar_table1_model, ur5_on_base};
use deorbit_kinematics::{ChaserModel, RootJoint, TABLE1_EE_LINK};
use faer::Mat;
use nalgebra::Isometry3;

use crate::common::*;
use crate::rk4::Rk4;

fn chasers() -> Vec<(&'static str, ChaserModel)> {
    vec![
        ("table1/free", planar_table1_model(RootJoint::Free).unwrap()),
        (
            "table1/planar",
            planar_table1_model(RootJoint::Planar).unwrap(),
        ),
        ("ur5/free", ur5_on_base(RootJoint::Free).unwrap()),
    ]
}

#[test]
fn momentum_is_conserved_under_smooth_joint_torques() {
    let mut rng = Rng::new(41);
    for (label, model) in chasers() {
        let nb = model.root().base_dofs();
        let n = model.num_joints();
        let mut q = random_q(&model, &mut rng);
        let mut u = random_u(&model, &mut rng, 0.05);
        let mut dy = DynamicsWorkspace::new(&model);
        let mut rk = Rk4::new(&model);
        dy.update(&model, &q, &u).unwrap();
        dy.compute_mass_matrix(&model);
        // Torque amplitudes sized to each joint's inertia (accelerations up to 0.1 rad/s^2 at 0.3-1.5 rad/s, joint rates of a few 0.1 rad/s as a space arm moves), so
        // the light wrist links of a real arm are not spun up to thousands of rad/s.
        let amp: Vec<f64> = (0..n)
            .map(|j| dy.h[(nb + j, nb + j)] * rng.uniform(-0.1, 0.1))
            .collect();
        let freq: Vec<f64> = (0..n).map(|_| rng.uniform(0.3, 1.5)).collect();
        let phase: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, 6.0)).collect();
        let m0 = dy.momentum(&model);
        let (mut scale, mut drift_p, mut drift_l) = (m0.scale, 0.0f64, 0.0f64);
        let dt = 1e-3;
        for k in 0..100_000 {
            let t = k as f64 * dt;
            rk.step(&model, &mut dy, t, dt, &mut q, &mut u, |t, _, _, _, f| {
                for j in 0..n {
                    f[nb + j] = amp[j] * (freq[j] * t + phase[j]).sin();
                }
            })
            .unwrap();
            if k % 100 == 99 {
                dy.update(&model, &q, &u).unwrap();
                let m = dy.momentum(&model);
                scale = scale.max(m.scale);
                drift_p = drift_p.max((m.linear - m0.linear).norm());
                drift_l = drift_l.max((m.angular - m0.angular).norm());
            }
        }
        let quat_norm = if model.root() == RootJoint::Free {
            (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt()
        } else {
            1.0
        };
        println!(
            "{label}: momentum scale {scale:.3e}, linear drift {:.2e}, angular drift {:.2e} (relative), |quat| - 1 = {:.1e}",
            drift_p / scale,
            drift_l / scale,
            quat_norm - 1.0
        );
        assert!(
            drift_p < 1e-9 * scale,
            "{label}: linear momentum drift {drift_p:e} of scale {scale:e}"
        );
        assert!(
            drift_l < 1e-9 * scale,
            "{label}: angular momentum drift {drift_l:e} of scale {scale:e}"
        );
        assert!((quat_norm - 1.0).abs() < 1e-14);
    }
}

#[test]
fn kinetic_energy_is_conserved_with_zero_input() {
    let mut rng = Rng::new(43);
    for (label, model) in chasers() {
        let mut q = random_q(&model, &mut rng);
        let mut u = random_u(&model, &mut rng, 0.2);
        let mut dy = DynamicsWorkspace::new(&model);
        let mut rk = Rk4::new(&model);
        dy.update(&model, &q, &u).unwrap();
        let t0 = dy.momentum(&model).kinetic_energy;
        let mut drift = 0.0f64;
        for k in 0..100_000 {
            rk.step(
                &model,
                &mut dy,
                k as f64 * 1e-3,
                1e-3,
                &mut q,
                &mut u,
                |_, _, _, _, _| {},
            )
            .unwrap();
            if k % 100 == 99 {
                dy.update(&model, &q, &u).unwrap();
                drift = drift.max((dy.momentum(&model).kinetic_energy - t0).abs() / t0);
            }
        }
        println!("{label}: relative kinetic-energy drift {drift:.2e} over 100 s");
        assert!(drift < 1e-9, "{label}: energy drift {drift:e}");
    }
}

#[test]
fn power_balance_holds_at_random_states() {
    // dT/dt = u^T H u_dot + u^T H_dot u / 2 with u_dot from forward dynamics must equal u^T Q.
    // H_dot along the motion is a 5-point central difference of H(q (+) t u) (no integrator).
    let mut rng = Rng::new(47);
    let mut worst = 0.0f64;
    for (label, model, _) in test_models() {
        let mut dy = DynamicsWorkspace::new(&model);
        let nv = model.nv();
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let u = random_u(&model, &mut rng, 1.0);
            let force = random_u(&model, &mut rng, 5.0);
            let uhu = |dy: &mut DynamicsWorkspace, h: f64| -> f64 {
                dy.update(&model, &step(&model, &q, &u, h), &u).unwrap();
                dy.compute_mass_matrix(&model);
                (0..nv)
                    .map(|r| (0..nv).map(|c| u[r] * dy.h[(r, c)] * u[c]).sum::<f64>())
                    .sum()
            };
            let h = 1e-3;
            let uhdu = (-uhu(&mut dy, 2.0 * h) + 8.0 * uhu(&mut dy, h) - 8.0 * uhu(&mut dy, -h)
                + uhu(&mut dy, -2.0 * h))
                / (12.0 * h);
            let mut u_dot = vec![0.0; nv];
            dy.update(&model, &q, &u).unwrap();
            dy.forward_dynamics(&model, &force, &mut u_dot).unwrap();
            let hud: f64 = (0..nv)
                .map(|r| (0..nv).map(|c| u[r] * dy.h[(r, c)] * u_dot[c]).sum::<f64>())
                .sum();
            let d = hud + 0.5 * uhdu;
            let power: f64 = (0..nv).map(|k| u[k] * force[k]).sum();
            let scale: f64 = (0..nv).map(|k| (u[k] * force[k]).abs()).sum::<f64>() + uhdu.abs();
            let res = (d - power).abs() / scale;
            worst = worst.max(res);
            assert!(res < 1e-10, "{label}: dT/dt {d} vs u^T Q {power}");
        }
    }
    println!("worst power-balance residual: {worst:.2e}");
}

#[test]
fn generalized_jacobian_reproduces_zero_momentum_motion() {
    let mut rng = Rng::new(53);
    let cases: Vec<(ChaserModel, &str)> = vec![
        (
            planar_table1_model(RootJoint::Free).unwrap(),
            TABLE1_EE_LINK,
        ),
        (
            planar_table1_model(RootJoint::Planar).unwrap(),
            TABLE1_EE_LINK,
        ),
        (ur5_on_base(RootJoint::Free).unwrap(), UR5_EE_LINK),
    ];
    for (model, link) in cases {
        let ee = model.end_effector(link, Isometry3::identity()).unwrap();
        let nb = model.root().base_dofs();
        let n = model.num_joints();
        let mut dy = DynamicsWorkspace::new(&model);
        let q = random_q(&model, &mut rng);
        let qd = random_u(&model, &mut rng, 1.0)[..n].to_vec();
        dy.update(&model, &q, &vec![0.0; model.nv()]).unwrap();
        dy.compute_mass_matrix(&model);
        let gj = dy.generalized_jacobian(&model, &ee);
        // Base velocity that zeroes the momentum: H_bb u_b = -H_bm q_dot.
        let hbb = nalgebra::DMatrix::from_fn(nb, nb, |r, c| dy.h[(r, c)]);
        let hbm = nalgebra::DMatrix::from_fn(nb, n, |r, c| dy.h[(r, nb + c)]);
        let ub = -hbb
            .lu()
            .solve(&(hbm * nalgebra::DVector::from_column_slice(&qd)))
            .unwrap();
        let mut u = ub.as_slice().to_vec();
        u.extend_from_slice(&qd);
        dy.update(&model, &q, &u).unwrap();
        let m = dy.momentum(&model);
        assert!(
            m.linear.norm() < 1e-9 && m.angular.norm() < 1e-9,
            "momentum not zero"
        );
        let twist = dy.kin.ee_twist(&ee);
        let mut pred = Mat::<f64>::zeros(6, 1);
        for r in 0..6 {
            pred[(r, 0)] = (0..n).map(|c| gj[(r, c)] * qd[c]).sum();
        }
        for r in 0..6 {
            assert!(
                (pred[(r, 0)] - twist[r]).abs() < 1e-12 * (1.0 + twist.norm()),
                "row {r}: {} vs {}",
                pred[(r, 0)],
                twist[r]
            );
        }
    }
}

#[test]
fn dynamics_do_not_depend_on_where_in_space_the_chaser_is() {
    // The same state 200 km from the world origin (a chaser after a long push): H, c, J_v and
    // the end-effector twist are translation invariant, and the kinematics about the base CoM
    // keep them so to round-off (about the world origin, the inertias carry m |r|^2 ~ 4e12 and
    // their cancellation costs about ten digits).
    let mut rng = Rng::new(7);
    for (label, model) in chasers() {
        let ee = match label {
            "ur5/free" => model
                .end_effector(UR5_EE_LINK, Isometry3::identity())
                .unwrap(),
            _ => model
                .end_effector(TABLE1_EE_LINK, Isometry3::identity())
                .unwrap(),
        };
        let q = random_q(&model, &mut rng);
        let u = random_u(&model, &mut rng, 0.3);
        let mut far = q.clone();
        let shift = [1.5e5, -1.2e5, 4e4];
        let nt = if model.root() == RootJoint::Free {
            3
        } else {
            2
        };
        for k in 0..nt {
            far[k] += shift[k];
        }
        let eval = |q: &[f64]| {
            let mut dy = DynamicsWorkspace::new(&model);
            dy.update(&model, q, &u).unwrap();
            dy.compute_mass_matrix(&model);
            dy.compute_bias(&model);
            let mut jv = Mat::<f64>::zeros(6, model.nv());
            dy.kin.ee_jacobian(&model, &ee, jv.as_mut());
            (
                dy.h.clone(),
                dy.c.clone(),
                jv,
                dy.kin.ee_twist(&ee),
                dy.kin.ee_position_rotation(&ee).0,
            )
        };
        let (h0, c0, j0, t0, p0) = eval(&q);
        let (h1, c1, j1, t1, p1) = eval(&far);
        let rel = |a: f64, s: f64| a / s.max(1e-300);
        let dh = rel((&h1 - &h0).norm_l2(), h0.norm_l2());
        let dc = rel(
            c0.iter()
                .zip(&c1)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt(),
            c0.iter().map(|a| a * a).sum::<f64>().sqrt(),
        );
        let dj = rel((&j1 - &j0).norm_l2(), j0.norm_l2());
        let dt = rel((t1 - t0).norm(), t0.norm());
        let moved = p1 - p0;
        println!("{label}: 200 km away, H {dh:.1e}, c {dc:.1e}, J_v {dj:.1e}, twist {dt:.1e}");
        assert!(
            dh < 1e-13 && dc < 1e-12 && dj < 1e-13 && dt < 1e-13,
            "{label}"
        );
        for k in 0..nt {
            assert!((moved[k] - shift[k]).abs() < 1e-9, "{label}");
        }
    }
}
