//! With the exact model, the law (24) through the dynamics produces exactly the end-effector
//! acceleration the impedance (23) prescribes, planar and 3-D.

use deorbit_control::{
    BlendDerivatives, BlendParams, ControllerConfig, DesignParams, ImpedanceController,
    ImpedanceDesign, LawSettings, Measurement,
};
use deorbit_dynamics::{DynamicsWorkspace, OperationalSpace};
use deorbit_kinematics::catalog::{UR5_EE_LINK, planar_table1_model, ur5_on_base};
use deorbit_kinematics::{ChaserModel, EndEffector, RootJoint, TABLE1_EE_LINK, TaskSpace};
use deorbit_planner::{ApproachPlan, PolynomialOrder};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3, Vector6};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The impedance controller under test, its plan from a random start.
fn controller(
    model: &ChaserModel,
    ee: &EndEffector,
    space: TaskSpace,
    contact_frame: Matrix3<f64>,
    posture_joints: Option<&[f64]>,
    derivatives: BlendDerivatives,
    rng: &mut Lcg,
) -> ImpedanceController {
    let design = ImpedanceDesign::new(DesignParams::default()).unwrap();
    let dim = space.dim();
    let start: Vec<f64> = (0..dim).map(|_| rng.next()).collect();
    let plan = ApproachPlan::new(
        PolynomialOrder::Quintic,
        100.0,
        &start,
        &vec![0.0; dim],
        design.v_d,
    )
    .unwrap();
    let config = ControllerConfig {
        design,
        blend: BlendParams::for_design(&design),
        law: LawSettings {
            derivatives,
            posture: posture_joints.map(|joints| deorbit_control::PostureControl {
                joint_reference: joints.iter().map(|j| j + 0.3).collect(),
                joint_stiffness: vec![50.0; joints.len()],
                joint_damping: vec![20.0; joints.len()],
                base_velocity_damping: 100.0,
                base_angular_damping: 30.0,
            }),
            ..LawSettings::default()
        },
        target: deorbit_contact::TargetBody::new(100.0, Matrix3::identity() * 50.0).unwrap(),
        target_reference: nalgebra::UnitQuaternion::identity(),
        natural_length: 0.1,
        contact_frame,
        contact_frame_body: contact_frame,
        normal_body: contact_frame.column(0).into_owned(),
        plan,
        space,
        orbit: None,
    };
    ImpedanceController::new(config, model.clone(), ee.clone()).unwrap()
}

/// A random state near the joint angles `joints` (and a random base attitude for a free base).
fn random_state(model: &ChaserModel, joints: &[f64], rng: &mut Lcg) -> (Vec<f64>, Vec<f64>) {
    let mut q = model.neutral_configuration();
    let nb = model.root().base_coords();
    for (k, v) in q[nb..].iter_mut().enumerate() {
        *v = joints[k] + 0.2 * rng.next();
    }
    if model.root() == RootJoint::Free {
        let quat =
            UnitQuaternion::from_euler_angles(0.3 * rng.next(), 0.3 * rng.next(), rng.next());
        q[3..7].copy_from_slice(&[quat.w, quat.i, quat.j, quat.k]);
    }
    let u: Vec<f64> = (0..model.nv()).map(|_| 0.1 * rng.next()).collect();
    (q, u)
}

/// Free space on even trials, in contact (a force along n plus a little tangential) on odd.
fn trial_force(trial: usize, space: TaskSpace, n: &Matrix3<f64>, rng: &mut Lcg) -> Vector3<f64> {
    let f_ext = if trial.is_multiple_of(2) {
        Vector3::zeros()
    } else {
        n.column(0) * (0.1 + 0.05 * rng.next())
            + Vector3::new(0.01 * rng.next(), 0.01 * rng.next(), 0.0)
    };
    if space == TaskSpace::Planar {
        Vector3::new(f_ext.x, f_ext.y, 0.0)
    } else {
        f_ext
    }
}

/// The task acceleration of the plant with the exact model under the command `q_act` and the
/// contact force `f_ext`: `H u_dot + c = Q_act - J_v^T [F_ext; 0]`, then `J_r u_dot + bias`.
fn task_acceleration(
    (model, ee, contact_frame): (&ChaserModel, &EndEffector, &Matrix3<f64>),
    (q, u): (&[f64], &[f64]),
    f_ext: &Vector3<f64>,
    q_act: &[f64],
    (dy, os): (&mut DynamicsWorkspace, &mut OperationalSpace),
) -> Vector6<f64> {
    let nv = model.nv();
    dy.update(model, q, u).unwrap();
    let mut q_total = q_act.to_vec();
    let mut q_ext = vec![0.0; nv];
    dy.add_ee_wrench(model, ee, f_ext, &Vector3::zeros(), &mut q_ext);
    for k in 0..nv {
        q_total[k] -= q_ext[k];
    }
    let mut u_dot = vec![0.0; nv];
    dy.forward_dynamics(model, &q_total, &mut u_dot).unwrap();
    os.compute(model, dy, ee, contact_frame).unwrap();
    let mut x_ddot = Vector6::zeros();
    for r in 0..os.space.dim() {
        x_ddot[r] = (0..nv).map(|c| os.jr[(r, c)] * u_dot[c]).sum::<f64>() + os.task.bias[r];
    }
    x_ddot
}

/// The closed loop of the law and the exact plant reproduces the impedance (eq. 24's target
/// dynamics) in free space and in contact: the largest relative residual over ten random trials.
fn check(
    model: ChaserModel,
    ee: EndEffector,
    space: TaskSpace,
    contact_frame: Matrix3<f64>,
    joints: &[f64],
    derivatives: BlendDerivatives,
    posture: bool,
) -> f64 {
    let mut rng = Lcg(99);
    let posture = posture.then_some(joints);
    let mut ctl = controller(
        &model,
        &ee,
        space,
        contact_frame,
        posture,
        derivatives,
        &mut rng,
    );
    let mut dy = DynamicsWorkspace::new(&model);
    let mut os = OperationalSpace::new(&model, space);
    let dim = space.dim();
    let mut worst = 0.0f64;
    for trial in 0..10 {
        let (q, u) = random_state(&model, joints, &mut rng);
        let f_ext = trial_force(trial, space, &contact_frame, &mut rng);
        let m = Measurement {
            t: 50.0 + 60.0 * rng.next(),
            q: &q,
            u: &u,
            ee_pose: None,
            ee_twist: None,
            f_ext,
            f_ext_rate: Vector3::new(rng.next(), rng.next(), 0.0) * 1e-3,
            target: deorbit_contact::TargetState {
                velocity: Vector3::new(rng.next(), rng.next(), 0.0) * 1e-3,
                ..deorbit_contact::TargetState::at_rest(
                    Vector3::new(2.5, 2.5, 0.0) + Vector3::new(rng.next(), rng.next(), 0.0) * 0.1,
                )
            },
        };
        let out = ctl.compute(&m).unwrap().clone();
        let x_ddot = task_acceleration(
            (&model, &ee, &contact_frame),
            (&q, &u),
            &f_ext,
            &out.generalized_force,
            (&mut dy, &mut os),
        );
        let d = &ctl.config.design;
        let n = contact_frame.column(0);
        let mut f_des = Vector6::zeros();
        let mut f_task = Vector6::zeros();
        let rows = if space == TaskSpace::Planar { 2 } else { 3 };
        for k in 0..rows {
            f_des[k] = n[k] * out.f_des;
            f_task[k] = f_ext[k];
        }
        let expected = out.desired_acceleration
            + (f_des - f_task - out.error_rate * d.b_d - out.error * d.params.k_d) / d.m_d;
        for r in 0..dim {
            let res = (x_ddot[r] - expected[r]).abs() / (expected.norm() + 1e-300);
            worst = worst.max(res);
            assert!(
                res < 1e-10,
                "{space:?} trial {trial} row {r}: {} vs {}",
                x_ddot[r],
                expected[r]
            );
        }
    }
    worst
}

#[test]
fn law_reproduces_the_impedance_planar() {
    let model = planar_table1_model(RootJoint::Planar).unwrap();
    let ee = model
        .end_effector(TABLE1_EE_LINK, Isometry3::identity())
        .unwrap();
    for (d, posture) in [
        (BlendDerivatives::Frozen, false),
        (BlendDerivatives::WithForceRate, false),
        (BlendDerivatives::Frozen, true),
    ] {
        let worst = check(
            model.clone(),
            ee.clone(),
            TaskSpace::Planar,
            Matrix3::identity(),
            &[0.5, -1.0, 1.0],
            d,
            posture,
        );
        println!(
            "planar ({d:?}, null-space posture {posture}): worst relative residual {worst:.2e}"
        );
    }
}

#[test]
fn law_reproduces_the_impedance_in_3d() {
    let model = ur5_on_base(RootJoint::Free).unwrap();
    let tool = Isometry3::from_parts(
        Vector3::zeros().into(),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
    );
    let ee = model.end_effector(UR5_EE_LINK, tool).unwrap();
    // Contact frame = the tool's attitude at the nominal posture, so delta_E is small.
    let joints = [0.3, -1.0, 1.2, -0.8, 1.1, 0.4];
    let mut q = model.neutral_configuration();
    q[7..].copy_from_slice(&joints);
    let frame = Matrix3::from(
        deorbit_kinematics::ee_pose_at(&model, &ee, &q)
            .unwrap()
            .rotation
            .to_rotation_matrix(),
    );
    for posture in [false, true] {
        let worst = check(
            model.clone(),
            ee.clone(),
            TaskSpace::Spatial,
            frame,
            &joints,
            BlendDerivatives::Frozen,
            posture,
        );
        println!("3-D (null-space posture {posture}): worst relative residual {worst:.2e}");
    }
}
