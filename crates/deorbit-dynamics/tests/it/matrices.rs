//! H symmetric positive definite, RNEA vs CRBA, planar vs free, W and its inverse, error paths.

use deorbit_dynamics::{
    DynamicsError, DynamicsWorkspace, OperationalSpace, effective_mass, euler_form_mass_matrix,
};
use deorbit_kinematics::catalog::planar_table1_model;
use deorbit_kinematics::task::euler_form_map;
use deorbit_kinematics::{ChaserBuilder, RigidInertia, RootJoint, TABLE1_EE_LINK, TaskSpace};
use faer::Mat;
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::common::*;

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut x = 0.0f64;
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            x = x.max(m[(r, c)].abs());
        }
    }
    x
}

#[test]
fn h_is_symmetric_positive_definite_and_rnea_equals_h_udot_plus_c() {
    let mut rng = Rng::new(17);
    let mut worst = 0.0f64;
    for (label, model, _) in test_models() {
        let mut dy = DynamicsWorkspace::new(&model);
        let nv = model.nv();
        for trial in 0..20 {
            if trial % 2 == 1 {
                dy.gravity = Some(Vector3::new(0.3, -9.81, 1.0));
            } else {
                dy.gravity = None;
            }
            let q = random_q(&model, &mut rng);
            let u = random_u(&model, &mut rng, 1.0);
            let ud = random_u(&model, &mut rng, 1.0);
            dy.update(&model, &q, &u).unwrap();
            dy.compute_mass_matrix(&model);
            for r in 0..nv {
                for c in 0..nv {
                    assert_eq!(dy.h[(r, c)], dy.h[(c, r)], "{label}: H not symmetric");
                }
            }
            dy.factorize(&model)
                .unwrap_or_else(|e| panic!("{label}: {e}"));
            let eig =
                nalgebra::DMatrix::from_fn(nv, nv, |r, c| dy.h[(r, c)]).symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{label}: H has eigenvalue {}", eig.min());
            dy.compute_bias(&model);
            let mut q_rnea = vec![0.0; nv];
            dy.inverse_dynamics(&model, Some(&ud), &mut q_rnea);
            let scale = q_rnea
                .iter()
                .map(|v| v.abs())
                .fold(0.0, f64::max)
                .max(max_abs(&dy.h));
            for k in 0..nv {
                let hu: f64 = (0..nv).map(|j| dy.h[(k, j)] * ud[j]).sum::<f64>() + dy.c[k];
                let res = (hu - q_rnea[k]).abs() / scale;
                worst = worst.max(res);
                assert!(
                    res < 1e-10,
                    "{label}: RNEA[{k}] {} vs H u_dot + c {hu}",
                    q_rnea[k]
                );
            }
        }
    }
    println!("worst |RNEA - (H u_dot + c)| relative: {worst:.2e}");
}

#[test]
fn planar_root_and_free_root_restricted_to_the_plane_agree() {
    let planar = planar_table1_model(RootJoint::Planar).unwrap();
    let free = planar_table1_model(RootJoint::Free).unwrap();
    let mut rng = Rng::new(2);
    let (mut dp, mut df) = (
        DynamicsWorkspace::new(&planar),
        DynamicsWorkspace::new(&free),
    );
    let map = [0usize, 1, 5, 6, 7, 8];
    for _ in 0..20 {
        let qp = random_q(&planar, &mut rng);
        let up = random_u(&planar, &mut rng, 1.0);
        let quat = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), qp[2]);
        let mut qf = vec![qp[0], qp[1], 0.0, quat.w, quat.i, quat.j, quat.k];
        qf.extend_from_slice(&qp[3..]);
        let mut uf = vec![up[0], up[1], 0.0, 0.0, 0.0, up[2]];
        uf.extend_from_slice(&up[3..]);
        dp.update(&planar, &qp, &up).unwrap();
        df.update(&free, &qf, &uf).unwrap();
        dp.compute_mass_matrix(&planar);
        df.compute_mass_matrix(&free);
        dp.compute_bias(&planar);
        df.compute_bias(&free);
        let scale = max_abs(&dp.h);
        for (a, &fa) in map.iter().enumerate() {
            for (b, &fb) in map.iter().enumerate() {
                assert!(
                    (dp.h[(a, b)] - df.h[(fa, fb)]).abs() < 1e-12 * scale,
                    "H[{a},{b}]"
                );
            }
            assert!(
                (dp.c[a] - df.c[fa]).abs() < 1e-11 * scale,
                "c[{a}] {} vs {}",
                dp.c[a],
                df.c[fa]
            );
        }
    }
}

#[test]
fn w_inverse_matches_explicit_w_and_w_is_jr_hinv_jvt() {
    let mut rng = Rng::new(23);
    for (label, model, ee) in test_models() {
        if label == "table1/fixed" {
            continue; // 3 joints cannot span a 6-D task: singular by construction (tested below).
        }
        let space = if label.ends_with("planar") {
            TaskSpace::Planar
        } else {
            TaskSpace::Spatial
        };
        let m = space.dim();
        let mut dy = DynamicsWorkspace::new(&model);
        let mut os = OperationalSpace::new(&model, space);
        let mut checked = 0;
        while checked < 5 {
            let q = random_q(&model, &mut rng);
            let u = random_u(&model, &mut rng, 1.0);
            dy.update(&model, &q, &u).unwrap();
            dy.compute_mass_matrix(&model);
            dy.factorize(&model).unwrap();
            let (_, r) = dy.kin.ee_position_rotation(&ee);
            let reference = r * Matrix3::from(
                UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3).to_rotation_matrix(),
            );
            if os.compute(&model, &mut dy, &ee, &reference).is_err() {
                continue; // a random posture may be singular
            }
            checked += 1;
            // Explicit W = J_r H^-1 J_v^T from dense matrices.
            let nv = model.nv();
            let h = nalgebra::DMatrix::from_fn(nv, nv, |r, c| dy.h[(r, c)]);
            let rows = space.twist_rows();
            let jv = nalgebra::DMatrix::from_fn(m, nv, |r, c| os.jv[(rows[r], c)]);
            let jr = nalgebra::DMatrix::from_fn(m, nv, |r, c| os.jr[(r, c)]);
            let w = &jr * h.clone().try_inverse().unwrap() * jv.transpose();
            let w_os = os.w_matrix();
            for r in 0..m {
                for c in 0..m {
                    assert!(
                        (w[(r, c)] - w_os[(r, c)]).abs() < 1e-9 * w.norm(),
                        "{label}: W[{r},{c}]"
                    );
                }
            }
            let y = Vector6::new(0.3, -1.0, 2.0, 0.5, -0.7, 1.1);
            let mut x = y;
            os.apply_w_inverse(&mut x);
            let wx = &w * nalgebra::DVector::from_fn(m, |r, _| x[r]);
            for r in 0..m {
                assert!(
                    (wx[r] - y[r]).abs() < 1e-8 * (1.0 + y.norm()),
                    "{label}: W W^-1 y != y"
                );
            }
        }
    }
}

/// The effective mass along n is what a force along n at the end-effector point accelerates
/// that point by, from rest: `n . a = f / m_eff` (forward dynamics, independent of the solve).
/// On a free root it is below the total mass, and it never exceeds the mass a fixed root gives.
#[test]
fn effective_mass_is_the_force_over_the_acceleration_it_gives() {
    let mut rng = Rng::new(29);
    for (label, model, ee) in test_models() {
        let mut dy = DynamicsWorkspace::new(&model);
        let total: f64 = model.bodies().iter().map(|b| b.inertia.mass).sum();
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let u = vec![0.0; model.nv()];
            let n = Vector3::new(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0.0).normalize();
            dy.update(&model, &q, &u).unwrap();
            dy.compute_mass_matrix(&model);
            if dy.factorize(&model).is_err() {
                continue;
            }
            let m = effective_mass(&model, &mut dy, &ee, &n);
            let f = 3.7;
            let mut tau = vec![0.0; model.nv()];
            dy.add_ee_wrench(&model, &ee, &(n * f), &Vector3::zeros(), &mut tau);
            let mut udot = vec![0.0; model.nv()];
            dy.forward_dynamics(&model, &tau, &mut udot).unwrap();
            let mut jv = Mat::<f64>::zeros(6, model.nv());
            dy.kin.ee_jacobian(&model, &ee, jv.as_mut());
            let a: f64 = (0..model.nv())
                .map(|c| (n.x * jv[(0, c)] + n.y * jv[(1, c)] + n.z * jv[(2, c)]) * udot[c])
                .sum();
            assert!(
                (a - f / m).abs() < 1e-10 * (f / m).abs(),
                "{label}: n . a = {a}, f / m_eff = {}",
                f / m
            );
            if label.ends_with("planar") || label.ends_with("free") {
                assert!(
                    m > 0.0 && m <= total * (1.0 + 1e-12),
                    "{label}: {m} kg of {total}"
                );
            }
        }
    }
}

/// The mass a force feels at a point ahead of the end-effector's (a pad): the same as the
/// effective mass of an end-effector frame moved there (its placement shifted by the offset in
/// the body's axes), an independent computation through the kinematics.
#[test]
fn effective_mass_at_an_offset_is_that_of_the_end_effector_moved_there() {
    let mut rng = Rng::new(31);
    for (label, model, ee) in test_models() {
        let mut dy = DynamicsWorkspace::new(&model);
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let u = vec![0.0; model.nv()];
            dy.update(&model, &q, &u).unwrap();
            dy.compute_mass_matrix(&model);
            if dy.factorize(&model).is_err() {
                continue;
            }
            let n = Vector3::new(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0.0).normalize();
            let body_offset = Vector3::new(0.1, rng.uniform(-0.05, 0.05), 0.0);
            let (_, rotation) = dy.kin.ee_position_rotation(&ee);
            let offset = rotation * body_offset;
            let at = deorbit_dynamics::effective_mass_at(&model, &mut dy, &ee, &n, &offset);
            let mut moved = ee.clone();
            moved.placement.translation.vector += moved.placement.rotation * body_offset;
            let there = effective_mass(&model, &mut dy, &moved, &n);
            assert!(
                (at / there - 1.0).abs() < 1e-10,
                "{label}: {at} kg at the offset, {there} kg with the end-effector there"
            );
            let zero =
                deorbit_dynamics::effective_mass_at(&model, &mut dy, &ee, &n, &Vector3::zeros());
            assert_eq!(zero, effective_mass(&model, &mut dy, &ee, &n));
        }
    }
}

#[test]
fn singular_posture_is_a_typed_error_with_the_condition() {
    // Table I arm on a fixed base with a 6-D task: rank 3.
    let model = planar_table1_model(RootJoint::Fixed).unwrap();
    let ee = model
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    let mut dy = DynamicsWorkspace::new(&model);
    let q = vec![0.3, 0.4, 0.5];
    dy.update(&model, &q, &[0.0; 3]).unwrap();
    dy.compute_mass_matrix(&model);
    dy.factorize(&model).unwrap();
    let mut os = OperationalSpace::new(&model, TaskSpace::Spatial);
    let r = Matrix3::from(dy.kin.ee_position_rotation(&ee).1);
    assert!(
        matches!(os.compute(&model, &mut dy, &ee, &r), Err(DynamicsError::Singular { condition }) if condition > 1e12)
    );
    // Planar task with the arm stretched straight (elbow at 0): a true kinematic singularity.
    let mut os = OperationalSpace::new(&model, TaskSpace::Planar);
    dy.update(&model, &[0.2, 0.0, 0.0], &[0.0; 3]).unwrap();
    dy.compute_mass_matrix(&model);
    dy.factorize(&model).unwrap();
    assert!(matches!(
        os.compute(&model, &mut dy, &ee, &r),
        Err(DynamicsError::Singular { .. })
    ));
}

#[test]
fn zero_mass_subtree_is_a_typed_error_naming_the_coordinate() {
    let body = RigidInertia::new(10.0, Vector3::zeros(), Matrix3::identity());
    let model = ChaserBuilder::new("ghost")
        .link("base", body)
        .link("arm", body)
        .link("ghost", RigidInertia::ZERO)
        .revolute(
            "shoulder",
            "base",
            "arm",
            Isometry3::translation(1.0, 0.0, 0.0),
            Vector3::z(),
        )
        .revolute(
            "ghost_joint",
            "arm",
            "ghost",
            Isometry3::translation(1.0, 0.0, 0.0),
            Vector3::z(),
        )
        .build(RootJoint::Free)
        .unwrap();
    let mut dy = DynamicsWorkspace::new(&model);
    let q = model.neutral_configuration();
    dy.update(&model, &q, &vec![0.0; model.nv()]).unwrap();
    dy.compute_mass_matrix(&model);
    match dy.factorize(&model) {
        Err(DynamicsError::NotPositiveDefinite {
            index,
            coordinate,
            pivot,
        }) => {
            assert_eq!(index, 7);
            assert!(coordinate.contains("ghost_joint"), "{coordinate}");
            assert!(pivot <= 1e-13);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let model = planar_table1_model(RootJoint::Free).unwrap();
    let mut dy = DynamicsWorkspace::new(&model);
    assert!(matches!(
        dy.update(&model, &[0.0; 3], &[0.0; 9]),
        Err(DynamicsError::Kinematics(_))
    ));
    let q = model.neutral_configuration();
    let mut u = vec![0.0; 9];
    u[2] = f64::INFINITY;
    assert!(matches!(
        dy.update(&model, &q, &u),
        Err(DynamicsError::Kinematics(_))
    ));
    dy.update(&model, &q, &[0.0; 9]).unwrap();
    let mut out = vec![0.0; 9];
    assert!(matches!(
        dy.forward_dynamics(&model, &[0.0; 4], &mut out),
        Err(DynamicsError::Dimension {
            expected: 9,
            got: 4,
            ..
        })
    ));
}

#[test]
fn euler_form_inertia_preserves_kinetic_energy() {
    let mut rng = Rng::new(31);
    for (label, model, _) in test_models() {
        let mut dy = DynamicsWorkspace::new(&model);
        let q = random_q(&model, &mut rng);
        let zdot = random_u(&model, &mut rng, 1.0);
        let e = euler_form_map(&model, &q).unwrap();
        let nv = model.nv();
        let u: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| e[(r, c)] * zdot[c]).sum())
            .collect();
        dy.update(&model, &q, &u).unwrap();
        dy.compute_mass_matrix(&model);
        let he = euler_form_mass_matrix(&model, &dy, &q).unwrap();
        let te: f64 = 0.5
            * (0..nv)
                .map(|r| (0..nv).map(|c| zdot[r] * he[(r, c)] * zdot[c]).sum::<f64>())
                .sum::<f64>();
        let t = dy.momentum(&model).kinetic_energy;
        assert!((te - t).abs() < 1e-11 * t, "{label}: {te} vs {t}");
    }
}
