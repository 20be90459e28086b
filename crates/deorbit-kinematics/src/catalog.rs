//! Models shipped with deorbit, embedded at compile time from the workspace's `models/` folder:
//! the paper's Table I chaser and two real arms (UR5, Kinova Jaco 2, BSD-3, see
//! `models/example-robot-data/LICENSE`) mounted on the benchmark spacecraft bus.

use nalgebra::Isometry3;

use crate::KinematicsError;
use crate::compose::SpacecraftBase;
use crate::model::{ChaserModel, RootJoint};
use crate::urdf::builder_from_urdf_str;

/// `models/planar_table1.urdf`.
pub const PLANAR_TABLE1_URDF: &str = include_str!("../../../models/planar_table1.urdf");
/// `models/example-robot-data/ur5_robot.urdf`.
pub const UR5_URDF: &str = include_str!("../../../models/example-robot-data/ur5_robot.urdf");
/// `models/example-robot-data/kinova.urdf`.
pub const KINOVA_URDF: &str = include_str!("../../../models/example-robot-data/kinova.urdf");
/// End-effector link of the UR5.
pub const UR5_EE_LINK: &str = "tool0";
/// End-effector link of the Kinova arm.
pub const KINOVA_EE_LINK: &str = "j2s6s200_end_effector";

/// Where the benchmark chasers carry their arm: the arm's root link at (0.75, 0, 0) in the bus frame.
pub fn benchmark_mount() -> Isometry3<f64> {
    Isometry3::translation(0.75, 0.0, 0.0)
}

fn arm_on_base(urdf: &str, root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    let base = SpacecraftBase::benchmark();
    base.builder()
        .mount_arm(&base.name, builder_from_urdf_str(urdf)?, benchmark_mount())?
        .build(root)
}

/// The UR5 on the 500 kg benchmark bus (`ur5_on_base`; nv = 12 with a free root).
pub fn ur5_on_base(root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    arm_on_base(UR5_URDF, root)
}

/// The Kinova arm on the 500 kg benchmark bus (`kinova_on_base`).
pub fn kinova_on_base(root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    arm_on_base(KINOVA_URDF, root)
}

/// The Table I chaser from its embedded URDF.
pub fn planar_table1_model(root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    ChaserModel::from_urdf_str(PLANAR_TABLE1_URDF, root)
}
