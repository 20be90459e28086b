//! # deorbit-kinematics
//!
//! The chaser's kinematic model and everything computed from its configuration and velocity
//! alone: the bottom layer of deorbit. It owns [`ChaserModel`] (built from URDF, from a
//! [`ChaserBuilder`], or from a [`SpacecraftBase`] carrying mounted arms), the root-joint kinds
//! (`fixed`, `planar`, `free`), forward kinematics, the end-effector Jacobian `J_v` and its bias
//! `J_dot_u`, the Euler form of the paper (`E(delta)`, `J_r`, `J_r_dot z_dot`, `J_s`, `J_q`) and
//! inverse kinematics.
//!
//! It depends on no other deorbit crate. It never integrates dynamics, never reads any file but
//! the URDF it is asked to, and nothing after [`KinematicsWorkspace::new`] allocates.
//!
//! Conventions (`docs/conventions.md`): SI units; one world frame; the base reference point is the base CoM
//! r_C0; `q = [r_C0, quat wxyz, joints]` (free), `[x, y, theta, joints]` (planar), `[joints]`
//! (fixed); `u = [r_C0_dot, omega_0 (world), q_dot]`; joints in depth-first order of the URDF tree
//! with children in document order; fixed joints merged into their parent body.
//!
//! | paper equation | where |
//! |---|---|
//! | (4)-(6) `z`, `E~(delta_0)` | [`euler`], [`task::euler_form_map`] |
//! | (8) `J_s`, `J_v` | [`task::base_jacobian`], [`KinematicsWorkspace::ee_jacobian`] |
//! | (11) `J_q` | [`task::actuator_map`] |
//! | (17)-(18) `J_r`, `J_r_dot z_dot` | [`task::euler_task`] |
//!
//! ```
//! use deorbit_kinematics::{RootJoint, catalog};
//! // A UR5 on a 500 kg bus, floating freely: 6 degrees of freedom of the bus and 6 of the arm.
//! let ur5 = catalog::ur5_on_base(RootJoint::Free).unwrap();
//! assert_eq!(ur5.nv(), 12);
//! assert_eq!(ur5.neutral_configuration().len(), ur5.nq());
//! ```

mod bounded;
pub mod catalog;
mod compose;
mod error;
pub mod euler;
mod ik;
mod kinematics;
mod model;
pub mod spatial;
pub mod task;
mod urdf;

pub use bounded::{URDF_LIMIT, read_bounded, read_text_bounded};
pub use compose::{SpacecraftBase, TABLE1_EE_LINK, planar_table1};
pub use error::KinematicsError;
pub use ik::{IkOptions, IkSolution, ee_pose_at, solve_ik};
pub use kinematics::{
    KinematicsWorkspace, base_pose, check_configuration, check_velocity, dexp_inv,
    integrate_configuration,
};
pub use model::{
    Body, BodyJoint, ChaserBuilder, ChaserModel, EndEffector, Frame, JointKind, JointSpec,
    LinkSpec, RootJoint, check_inertia, pose_from_xyz_rpy,
};
pub use spatial::{Force, Motion, RigidInertia, WorldInertia};
pub use task::{Form, TaskSpace, TaskState};
pub use urdf::{builder_from_urdf_file, builder_from_urdf_str};
