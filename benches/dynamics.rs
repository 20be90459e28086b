//! Criterion benchmarks of the per-step dynamics kernels, ids `<kernel>/<model>`.
//!
//! Every kernel starts from a configuration and velocity (so each includes the forward-kinematics
//! pass it needs) and runs through the allocation-free workspace API:
//! - `crba`: forward kinematics (positions) + world inertias + H;
//! - `rnea`: kinematics + world inertias + c at a random u;
//! - `forward_dynamics`: kinematics + H + Cholesky + c + the solve for u_dot;
//! - `jacobians`: kinematics + J_v and J_dot_u of the end-effector;
//! - `control_quantities`: H, its Cholesky, c, J_v, J_dot_u, W and its factorization together.

#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use deorbit::dynamics::{DynamicsWorkspace, OperationalSpace};
use deorbit::kinematics::catalog::{
    KINOVA_EE_LINK, UR5_EE_LINK, kinova_on_base, planar_table1_model, ur5_on_base,
};
use deorbit::kinematics::{ChaserModel, EndEffector, RootJoint, TABLE1_EE_LINK, TaskSpace};
use faer::Mat;
use nalgebra::{Isometry3, Matrix3};
use std::hint::black_box;

fn models() -> Vec<(&'static str, ChaserModel, EndEffector, Vec<f64>)> {
    let planar = planar_table1_model(RootJoint::Planar).unwrap();
    let ur5 = ur5_on_base(RootJoint::Free).unwrap();
    let kinova = kinova_on_base(RootJoint::Free).unwrap();
    let mk = |m: &ChaserModel, link: &str| m.end_effector(link, Isometry3::identity()).unwrap();
    let q_of = |m: &ChaserModel, joints: &[f64]| {
        let mut q = m.neutral_configuration();
        let nb = m.root().base_coords();
        if m.root() == RootJoint::Free {
            q[..3].copy_from_slice(&[0.1, -0.2, 0.3]);
            let quat = nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
            q[3..7].copy_from_slice(&[quat.w, quat.i, quat.j, quat.k]);
        }
        q[nb..].copy_from_slice(joints);
        q
    };
    vec![
        (
            "planar_table1",
            planar.clone(),
            mk(&planar, TABLE1_EE_LINK),
            q_of(&planar, &[0.4, -1.2, 0.8]),
        ),
        (
            "ur5_on_base",
            ur5.clone(),
            mk(&ur5, UR5_EE_LINK),
            q_of(&ur5, &[0.3, -1.0, 1.2, -0.8, 1.1, 0.4]),
        ),
        (
            "kinova_on_base",
            kinova.clone(),
            mk(&kinova, KINOVA_EE_LINK),
            q_of(&kinova, &[0.3, 2.9, 1.2, -0.8, 1.1, 0.4]),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    for (name, model, ee, q) in models() {
        let nv = model.nv();
        let u: Vec<f64> = (0..nv).map(|k| 0.1 * ((k as f64) * 1.7).sin()).collect();
        let tau: Vec<f64> = (0..nv).map(|k| ((k as f64) * 0.9).cos()).collect();
        let space = TaskSpace::for_model(&model);
        let mut dy = DynamicsWorkspace::new(&model);
        let mut os = OperationalSpace::new(&model, space);
        let mut out = vec![0.0; nv];
        let mut jv = Mat::<f64>::zeros(6, nv);
        dy.update(&model, &q, &u).unwrap();
        let reference = Matrix3::from(dy.kin.ee_position_rotation(&ee).1);

        c.bench_function(&format!("crba/{name}"), |b| {
            b.iter(|| {
                dy.update_configuration(&model, black_box(&q));
                dy.compute_mass_matrix(&model);
                black_box(dy.h[(0, 0)])
            })
        });
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| {
                dy.update_unchecked(&model, black_box(&q), black_box(&u));
                dy.compute_bias(&model);
                black_box(dy.c[0])
            })
        });
        c.bench_function(&format!("forward_dynamics/{name}"), |b| {
            b.iter(|| {
                dy.update_unchecked(&model, black_box(&q), black_box(&u));
                dy.forward_dynamics(&model, &tau, &mut out).unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("jacobians/{name}"), |b| {
            b.iter(|| {
                dy.kin.update_configuration(&model, black_box(&q));
                dy.kin.update_velocity(&model, black_box(&u));
                dy.kin.ee_jacobian(&model, &ee, jv.as_mut());
                black_box(dy.kin.ee_bias_acceleration(&ee))
            })
        });
        c.bench_function(&format!("control_quantities/{name}"), |b| {
            b.iter(|| {
                dy.update_unchecked(&model, black_box(&q), black_box(&u));
                dy.compute_mass_matrix(&model);
                dy.factorize(&model).unwrap();
                dy.compute_bias(&model);
                os.compute(&model, &mut dy, &ee, &reference).unwrap();
                black_box(os.condition)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
