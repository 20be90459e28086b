//! The step routines never touch the heap.

use deorbit_dynamics::{DynamicsWorkspace, OperationalSpace};
use deorbit_kinematics::TaskSpace;
use nalgebra::{Matrix3, Vector6};

use crate::common::*;
use crate::counting_alloc::allocations;
use crate::rk4::Rk4;

#[test]
fn no_heap_allocation_in_a_step() {
    // The counter sees allocations (so a zero below means something).
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
    let mut rng = Rng::new(3);
    for (label, model, ee) in test_models() {
        let q = random_q(&model, &mut rng);
        let u = random_u(&model, &mut rng, 0.5);
        let tau = random_u(&model, &mut rng, 1.0);
        let space = if label.ends_with("planar") {
            TaskSpace::Planar
        } else {
            TaskSpace::Spatial
        };
        let mut dy = DynamicsWorkspace::new(&model);
        let mut os = OperationalSpace::new(&model, space);
        let mut rk = Rk4::new(&model);
        let mut u_dot = vec![0.0; model.nv()];
        let mut out = vec![0.0; model.nv()];
        let (mut qs, mut us) = (q.clone(), u.clone());
        dy.update(&model, &q, &u).unwrap();
        let reference = Matrix3::from(dy.kin.ee_position_rotation(&ee).1);
        let n = allocations(|| {
            for _ in 0..3 {
                dy.update(&model, &q, &u).unwrap();
                dy.compute_mass_matrix(&model);
                dy.inverse_dynamics(&model, Some(&tau), &mut out);
                dy.forward_dynamics(&model, &tau, &mut u_dot).unwrap();
                let _ = os.compute(&model, &mut dy, &ee, &reference);
                let mut y = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
                os.apply_w_inverse(&mut y);
                let _ = dy.momentum(&model);
                rk.step(
                    &model,
                    &mut dy,
                    0.0,
                    1e-3,
                    &mut qs,
                    &mut us,
                    |_, _, _, _, f| f.copy_from_slice(&tau),
                )
                .unwrap();
            }
        });
        assert_eq!(n, 0, "{label}: {n} heap allocations in the step routines");
    }
}
