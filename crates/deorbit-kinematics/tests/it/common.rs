//! Shared helpers: the test models, seeded random states, finite differences.

use deorbit_kinematics::catalog::{
    KINOVA_EE_LINK, UR5_EE_LINK, kinova_on_base, planar_table1_model, ur5_on_base,
};
use deorbit_kinematics::spatial::rotation_log;
use deorbit_kinematics::{
    ChaserModel, EndEffector, KinematicsWorkspace, RootJoint, TABLE1_EE_LINK,
    integrate_configuration,
};
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3, Vector6};

/// A small deterministic generator (SplitMix64) so tests need no RNG crate.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The test chasers: (label, model, end-effector).
pub fn test_models() -> Vec<(String, ChaserModel, EndEffector)> {
    let mut out = Vec::new();
    for root in [RootJoint::Planar, RootJoint::Free, RootJoint::Fixed] {
        let m = planar_table1_model(root).unwrap();
        let ee = m
            .end_effector(TABLE1_EE_LINK, Isometry3::identity())
            .unwrap();
        out.push((format!("table1/{}", root.name()), m, ee));
    }
    // A tool offset that turns tool z (the UR5 approach axis) into the contact x-axis.
    let tool = Isometry3::from_parts(
        Vector3::new(0.0, 0.0, 0.05).into(),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
    );
    for root in [RootJoint::Free, RootJoint::Fixed] {
        let m = ur5_on_base(root).unwrap();
        let ee = m.end_effector(UR5_EE_LINK, tool).unwrap();
        out.push((format!("ur5/{}", root.name()), m, ee));
        let m = kinova_on_base(root).unwrap();
        let ee = m
            .end_effector(KINOVA_EE_LINK, Isometry3::identity())
            .unwrap();
        out.push((format!("kinova/{}", root.name()), m, ee));
    }
    out
}

/// A random configuration: base within a metre of the origin, random attitude, joints in (-pi, pi).
pub fn random_q(model: &ChaserModel, rng: &mut Rng) -> Vec<f64> {
    let mut q = model.neutral_configuration();
    let nb = model.root().base_coords();
    match model.root() {
        RootJoint::Free => {
            for k in 0..3 {
                q[k] = rng.uniform(-1.0, 1.0);
            }
            let quat = UnitQuaternion::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.4, 1.4),
                rng.uniform(-3.0, 3.0),
            );
            q[3] = quat.w;
            q[4] = quat.i;
            q[5] = quat.j;
            q[6] = quat.k;
        }
        RootJoint::Planar => {
            q[0] = rng.uniform(-1.0, 1.0);
            q[1] = rng.uniform(-1.0, 1.0);
            q[2] = rng.uniform(-3.0, 3.0);
        }
        RootJoint::Fixed => {}
    }
    for v in &mut q[nb..] {
        *v = rng.uniform(-3.0, 3.0);
    }
    q
}

/// A random velocity with entries in (-scale, scale).
pub fn random_u(model: &ChaserModel, rng: &mut Rng, scale: f64) -> Vec<f64> {
    (0..model.nv())
        .map(|_| rng.uniform(-scale, scale))
        .collect()
}

/// `q (+) v * h`.
pub fn step(model: &ChaserModel, q: &[f64], v: &[f64], h: f64) -> Vec<f64> {
    let vh: Vec<f64> = v.iter().map(|x| x * h).collect();
    let mut out = vec![0.0; q.len()];
    integrate_configuration(model, q, &vh, &mut out);
    out
}

/// End-effector pose at q.
pub fn pose(model: &ChaserModel, ee: &EndEffector, q: &[f64]) -> Isometry3<f64> {
    let mut ws = KinematicsWorkspace::new(model);
    ws.update_configuration(model, q);
    ws.ee_pose(ee)
}

/// Central difference of the end-effector pose along `v`: `[r_dot; omega]`.
pub fn pose_rate_fd(
    model: &ChaserModel,
    ee: &EndEffector,
    q: &[f64],
    v: &[f64],
    h: f64,
) -> Vector6<f64> {
    let p = pose(model, ee, &step(model, q, v, h));
    let m = pose(model, ee, &step(model, q, v, -h));
    let dr = (p.translation.vector - m.translation.vector) / (2.0 * h);
    let rp = p.rotation.to_rotation_matrix();
    let rm: Rotation3<f64> = m.rotation.to_rotation_matrix();
    let w = rotation_log(&(rp * rm.inverse())) / (2.0 * h);
    Vector6::new(dr.x, dr.y, dr.z, w.x, w.y, w.z)
}
