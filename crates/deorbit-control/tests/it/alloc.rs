//! The control step never touches the heap.

use deorbit_control::{
    ActuatorLimits, BlendDerivatives, BlendParams, ControllerConfig, DesignParams,
    ImpedanceController, ImpedanceDesign, LawSettings, Measurement, PostureControl,
};
use deorbit_kinematics::catalog::planar_table1_model;
use deorbit_kinematics::{RootJoint, TABLE1_EE_LINK, TaskSpace};
use deorbit_planner::{ApproachPlan, PolynomialOrder};
use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::counting_alloc::allocations;

#[test]
fn the_control_step_does_not_allocate() {
    let model = planar_table1_model(RootJoint::Planar).unwrap();
    let ee = model
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    let design = ImpedanceDesign::new(DesignParams::default()).unwrap();
    let config = ControllerConfig {
        design,
        blend: BlendParams::for_design(&design),
        law: LawSettings {
            derivatives: BlendDerivatives::WithForceRate,
            limits: ActuatorLimits {
                joint_torque: Some(1.0),
                ..ActuatorLimits::default()
            },
            force_deadband: 1e-6,
            posture: Some(PostureControl {
                joint_reference: vec![0.5, -1.0, 1.0],
                joint_stiffness: vec![10.0; 3],
                joint_damping: vec![10.0; 3],
                base_velocity_damping: 10.0,
                base_angular_damping: 10.0,
            }),
            pad_moment: true,
        },
        target: deorbit_contact::TargetBody::new(100.0, Matrix3::identity() * 50.0).unwrap(),
        target_reference: nalgebra::UnitQuaternion::identity(),
        natural_length: 0.1,
        contact_frame: Matrix3::identity(),
        contact_frame_body: Matrix3::identity(),
        normal_body: Vector3::x(),
        plan: ApproachPlan::new(
            PolynomialOrder::Quintic,
            10.0,
            &[-1.0, 0.2, 0.5],
            &[0.0; 3],
            design.v_d,
        )
        .unwrap(),
        space: TaskSpace::Planar,
        orbit: None,
    };
    let mut ctl = ImpedanceController::new(config, model, ee).unwrap();
    let q = [-2.0, 0.05, 0.1, 0.5, -1.0, 1.0];
    let u = [0.01, 0.0, 0.0, 0.02, -0.01, 0.0];
    let m = Measurement {
        t: 12.0,
        q: &q,
        u: &u,
        ee_pose: None,
        ee_twist: None,
        f_ext: Vector3::new(0.1, 0.0, 0.0),
        f_ext_rate: Vector3::new(1e-3, 0.0, 0.0),
        target: deorbit_contact::TargetState {
            velocity: Vector3::new(1e-3, 0.0, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, 2e-3),
            ..deorbit_contact::TargetState::at_rest(Vector3::new(2.5, 2.5, 0.0))
        },
    };
    ctl.compute(&m).unwrap();
    let n = allocations(|| {
        for _ in 0..5 {
            let _ = ctl.compute(&m).unwrap();
        }
    });
    assert_eq!(n, 0, "heap allocations in ImpedanceController::compute");
}
