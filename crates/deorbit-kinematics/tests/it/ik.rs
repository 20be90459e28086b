//! Inverse kinematics reaches random reachable poses; unreachable poses are typed errors.

use deorbit_kinematics::{IkOptions, KinematicsError, RootJoint, TaskSpace, solve_ik};
use nalgebra::Isometry3;

use crate::common::*;

#[test]
fn ik_reaches_random_reachable_poses() {
    let mut rng = Rng::new(21);
    let mut worst = (0.0f64, 0.0f64);
    for (label, model, ee) in test_models() {
        let space = if model.root() == RootJoint::Planar {
            TaskSpace::Planar
        } else {
            TaskSpace::Spatial
        };
        // A fixed-root planar arm has 3 joints for a 6-D pose: only test what it can reach.
        if label == "table1/fixed" {
            continue;
        }
        for move_base in [false, true] {
            for _ in 0..5 {
                // Goals away from kinematic singularities (sigma_min of the task Jacobian > 0.05),
                // where IK is well posed; near-singular goals converge only linearly.
                let q_goal = loop {
                    let q = random_q(&model, &mut rng);
                    if sigma_min(&model, &ee, &q, move_base) > 0.05 {
                        break q;
                    }
                };
                let target = pose(&model, &ee, &q_goal);
                // Start near the goal (a different posture but the same branch).
                let nb = model.root().base_coords();
                let mut q0 = q_goal.clone();
                for v in &mut q0[nb..] {
                    *v += rng.uniform(-0.3, 0.3);
                }
                let opts = IkOptions {
                    move_base,
                    space,
                    ..IkOptions::default()
                };
                let sol = solve_ik(&model, &ee, &target, &q0, &opts).unwrap_or_else(|e| {
                    panic!(
                        "{label} move_base={move_base} sigma_min={}: {e}",
                        sigma_min(&model, &ee, &q_goal, move_base)
                    )
                });
                let reached = pose(&model, &ee, &sol.q);
                let dp = match space {
                    TaskSpace::Planar => (reached.translation.vector - target.translation.vector)
                        .xy()
                        .norm(),
                    TaskSpace::Spatial => {
                        (reached.translation.vector - target.translation.vector).norm()
                    }
                };
                let dr = reached.rotation.angle_to(&target.rotation);
                worst = (worst.0.max(dp), worst.1.max(dr));
                assert!(
                    dp < 1e-10 && dr < 1e-10,
                    "{label}: residual {dp:e} m {dr:e} rad"
                );
            }
        }
    }
    println!("worst IK residual: {:.2e} m, {:.2e} rad", worst.0, worst.1);
}

#[test]
fn unreachable_pose_is_an_error_with_the_residual() {
    let (_, model, ee) = test_models()
        .into_iter()
        .find(|(l, _, _)| l == "table1/planar")
        .unwrap();
    let target = Isometry3::translation(50.0, 0.0, 0.0);
    let opts = IkOptions {
        space: TaskSpace::Planar,
        max_iterations: 200,
        ..IkOptions::default()
    };
    match solve_ik(&model, &ee, &target, &model.neutral_configuration(), &opts) {
        Err(KinematicsError::Unreachable {
            position_residual, ..
        }) => assert!(position_residual > 40.0),
        other => panic!("{other:?}"),
    }
}

/// Smallest singular value of the task Jacobian (joint columns, or all with the base free).
fn sigma_min(
    model: &deorbit_kinematics::ChaserModel,
    ee: &deorbit_kinematics::EndEffector,
    q: &[f64],
    move_base: bool,
) -> f64 {
    let mut ws = deorbit_kinematics::KinematicsWorkspace::new(model);
    ws.update_configuration(model, q);
    let mut j = faer::Mat::<f64>::zeros(6, model.nv());
    ws.ee_jacobian(model, ee, j.as_mut());
    let first = if move_base {
        0
    } else {
        model.root().base_dofs()
    };
    let rows: &[usize] = if model.root() == RootJoint::Planar {
        &[0, 1, 5]
    } else {
        &[0, 1, 2, 3, 4, 5]
    };
    let m = nalgebra::DMatrix::from_fn(rows.len(), model.nv() - first, |r, c| {
        j[(rows[r], c + first)]
    });
    m.singular_values().min()
}
