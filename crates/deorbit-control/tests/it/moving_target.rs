//! The desired trajectory for a drifting, rotating target: `x_d_dot` and `x_d_ddot` as the law
//! uses them are the time derivatives of `x_d` along the target's actual motion (finite
//! differences), in free space (a free, tumbling target: the angular acceleration comes from the
//! inertia estimate's gyroscopic term) and in contact (a target spinning at a held rate and
//! accelerated by the contact force).

use deorbit_contact::{AttitudeMode, TargetBody, TargetState};
use deorbit_control::{
    BlendParams, ControllerConfig, DesignParams, ImpedanceController, ImpedanceDesign, LawSettings,
    Measurement,
};
use deorbit_kinematics::catalog::{UR5_EE_LINK, planar_table1_model, ur5_on_base};
use deorbit_kinematics::{ChaserModel, EndEffector, RootJoint, TABLE1_EE_LINK, TaskSpace};
use deorbit_planner::{ApproachPlan, PolynomialOrder};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3, Vector6};

struct Case {
    model: ChaserModel,
    ee: EndEffector,
    space: TaskSpace,
    q: Vec<f64>,
    target: TargetBody,
    state: TargetState,
    frame_body: Matrix3<f64>,
}

fn controller(case: &Case) -> ImpedanceController {
    let design = ImpedanceDesign::new(DesignParams::default()).unwrap();
    let dim = case.space.dim();
    let start: Vec<f64> = (0..dim).map(|k| 0.3 - 0.1 * k as f64).collect();
    let start_v: Vec<f64> = (0..dim).map(|k| 0.01 * k as f64).collect();
    let plan =
        ApproachPlan::new(PolynomialOrder::Quintic, 20.0, &start, &start_v, design.v_d).unwrap();
    let frame = case.state.attitude.to_rotation_matrix().matrix() * case.frame_body;
    let config = ControllerConfig {
        design,
        blend: BlendParams::for_design(&design),
        law: LawSettings::default(),
        target: case.target.clone(),
        target_reference: UnitQuaternion::identity(),
        natural_length: 0.1,
        contact_frame: frame,
        contact_frame_body: case.frame_body,
        normal_body: case.frame_body.column(0).into_owned(),
        plan,
        space: case.space,
        orbit: None,
    };
    ImpedanceController::new(config, case.model.clone(), case.ee.clone()).unwrap()
}

/// `(x_d, x_d_dot, x_d_ddot)` at time `t` with the target in state `s` and contact force `f`.
fn desired(
    ctl: &mut ImpedanceController,
    case: &Case,
    t: f64,
    s: TargetState,
    f: Vector3<f64>,
) -> [Vector6<f64>; 3] {
    let u = vec![0.0; case.model.nv()];
    let m = Measurement {
        t,
        q: &case.q,
        u: &u,
        ee_pose: None,
        ee_twist: None,
        f_ext: f,
        f_ext_rate: Vector3::zeros(),
        target: s,
    };
    let o = ctl.compute(&m).unwrap();
    [o.desired, o.desired_rate, o.desired_acceleration]
}

/// Worst relative mismatch between the law's rates and central differences of its values, with
/// the target moved by `motion(dt)` from `state`.
fn worst_mismatch(case: &Case, f: Vector3<f64>, motion: impl Fn(f64) -> TargetState) -> f64 {
    let mut ctl = controller(case);
    let (t0, h) = (7.0, 1e-3);
    let m = desired(&mut ctl, case, t0 + h, motion(h), f);
    let p = desired(&mut ctl, case, t0 + 2.0 * h, motion(2.0 * h), f);
    let a = desired(&mut ctl, case, t0, motion(0.0), f);
    let mut worst = 0.0f64;
    for d in 0..2 {
        let fd = (p[d] - a[d]) / (2.0 * h);
        let scale = m[d + 1].norm().max(1e-12);
        worst = worst.max((fd - m[d + 1]).norm() / scale);
    }
    worst
}

fn free_target(mode: AttitudeMode) -> TargetBody {
    let mut t = TargetBody::new(
        100.0,
        Matrix3::from_diagonal(&Vector3::new(40.0, 55.0, 70.0)),
    )
    .unwrap();
    t.attitude_mode = mode;
    t.contact_point = Vector3::new(-0.5, 0.15, 0.1);
    t
}

fn spatial_case(target: TargetBody, omega: Vector3<f64>) -> Case {
    let model = ur5_on_base(RootJoint::Free).unwrap();
    let tool = Isometry3::from_parts(
        Vector3::zeros().into(),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
    );
    let ee = model.end_effector(UR5_EE_LINK, tool).unwrap();
    let mut q = model.neutral_configuration();
    q[7..].copy_from_slice(&[0.3, -1.0, 1.2, -0.8, 1.1, 0.4]);
    let pose = deorbit_kinematics::ee_pose_at(&model, &ee, &q).unwrap();
    let attitude = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.4);
    // The body contact frame puts {n} near the tool's attitude, away from Euler singularities.
    let frame_body = attitude.to_rotation_matrix().matrix().transpose()
        * pose.rotation.to_rotation_matrix().matrix();
    Case {
        model,
        ee,
        space: TaskSpace::Spatial,
        q,
        target,
        state: TargetState {
            position: Vector3::new(1.8, 0.3, 0.1),
            attitude,
            velocity: Vector3::new(2e-3, -1e-3, 5e-4),
            angular_velocity: omega,
        },
        frame_body,
    }
}

#[test]
fn free_space_reference_follows_a_tumbling_target() {
    // Torque-free tumbling about a non-principal axis: alpha = -I^-1 (omega x I omega) != 0.
    let omega = Vector3::new(0.03, -0.05, 0.04);
    let case = spatial_case(free_target(AttitudeMode::Free), omega);
    let reference = UnitQuaternion::identity();
    let worst = worst_mismatch(&case, Vector3::zeros(), |dt| {
        case.target.coast(&case.state, dt, &reference)
    });
    println!("3-D free space, tumbling target: worst relative rate mismatch {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");

    let model = planar_table1_model(RootJoint::Planar).unwrap();
    let ee = model
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    let planar = Case {
        model,
        ee,
        space: TaskSpace::Planar,
        q: vec![-2.0, 0.05, 0.1, 0.5, -1.0, 1.0],
        target: free_target(AttitudeMode::Free),
        state: TargetState {
            velocity: Vector3::new(1e-3, 2e-3, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, 0.05),
            ..TargetState::at_rest(Vector3::new(2.5, 2.5, 0.0))
        },
        frame_body: Matrix3::identity(),
    };
    let worst = worst_mismatch(&planar, Vector3::zeros(), |dt| {
        planar.target.coast(&planar.state, dt, &reference)
    });
    println!("planar free space, rotating target: worst relative rate mismatch {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");
}

#[test]
fn contact_reference_follows_a_pushed_spinning_target() {
    // Held attitude: the spin rate stays constant, the CoM accelerates at F / m.
    let omega = Vector3::new(0.02, 0.03, -0.04);
    let case = spatial_case(free_target(AttitudeMode::Held), omega);
    let n = case.state.attitude * (case.frame_body * Vector3::x());
    let f = n * 0.1;
    let a = f / case.target.mass;
    let worst = worst_mismatch(&case, f, |dt| TargetState {
        position: case.state.position + case.state.velocity * dt + a * (0.5 * dt * dt),
        attitude: UnitQuaternion::from_scaled_axis(omega * dt) * case.state.attitude,
        velocity: case.state.velocity + a * dt,
        angular_velocity: omega,
    });
    println!("3-D contact, spinning pushed target: worst relative rate mismatch {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");
}
