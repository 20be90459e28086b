//! Composition: a spacecraft base carrying one or more arms, and the paper's Table I chaser.

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::KinematicsError;
use crate::model::{ChaserBuilder, JointKind, JointSpec, LinkSpec};
use crate::spatial::RigidInertia;

/// A spacecraft bus: the base body of a chaser built from an arm URDF that has no spacecraft.
#[derive(Clone, Debug, PartialEq)]
pub struct SpacecraftBase {
    /// Name of the base link.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the base frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, base axes (kg m^2).
    pub inertia: Matrix3<f64>,
}

impl SpacecraftBase {
    /// A base named `spacecraft` with the given mass properties.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self {
            name: "spacecraft".to_string(),
            mass,
            com,
            inertia,
        }
    }

    /// The project's benchmark bus: 500 kg, inertia diag(187.5, 187.5, 187.5) kg m^2, CoM at
    /// its origin.
    pub fn benchmark() -> Self {
        Self::new(
            500.0,
            Vector3::zeros(),
            Matrix3::from_diagonal_element(187.5),
        )
    }

    /// A builder holding just this base.
    pub fn builder(&self) -> ChaserBuilder {
        ChaserBuilder::new(self.name.clone()).link(
            self.name.clone(),
            RigidInertia::new(self.mass, self.com, self.inertia),
        )
    }
}

impl ChaserBuilder {
    /// Mounts the arm described by `arm` on link `on` of this description: the arm's root link is
    /// fixed at pose `mount` in the frame of `on` by a joint named `<arm root>_mount`. Link and
    /// joint names must stay unique (build reports duplicates).
    pub fn mount_arm(
        self,
        on: &str,
        arm: ChaserBuilder,
        mount: Isometry3<f64>,
    ) -> Result<ChaserBuilder, KinematicsError> {
        let arm_root = arm_root_link(&arm)?;
        let mut out = self.joint(JointSpec {
            name: format!("{arm_root}_mount"),
            kind: JointKind::Fixed,
            parent: on.to_string(),
            child: arm_root.clone(),
            origin: mount,
            axis: Vector3::zeros(),
        });
        for l in arm.links() {
            out = out.link(l.name.clone(), l.inertia);
        }
        for j in arm.joints() {
            out = out.joint(j.clone());
        }
        Ok(out)
    }
}

fn arm_root_link(arm: &ChaserBuilder) -> Result<String, KinematicsError> {
    let roots: Vec<&LinkSpec> = arm
        .links()
        .iter()
        .filter(|l| !arm.joints().iter().any(|j| j.child == l.name))
        .collect();
    match roots.as_slice() {
        [] if arm.links().is_empty() => Err(KinematicsError::NoLinks),
        [] => Err(KinematicsError::Loop {
            link: arm.links()[0].name.clone(),
        }),
        [r] => Ok(r.name.clone()),
        many => Err(KinematicsError::MultipleRoots {
            roots: many.iter().map(|l| l.name.clone()).collect(),
        }),
    }
}

/// Name of the end-effector link of the Table I chaser.
pub const TABLE1_EE_LINK: &str = "end_effector";

/// The paper's Table I planar chaser (read as `docs/paper-notes.md` says): a 400 kg base
/// (I = 200 kg m^2) and three links of 50 kg turning about z. `l_i` is joint i to the CoM of link i,
/// `r_i` the CoM to joint i+1; `r0 = 1.0 m` puts joint 1 on the base's +x axis. Links 1-2 are 2.0 m
/// (I = 16.67 kg m^2), link 3 is 1.0 m (I = 4.17 kg m^2). Each link frame sits at its joint with x
/// along the link; the end-effector link [`TABLE1_EE_LINK`] is at the tip of link 3 with its
/// x-axis along the link (the contact normal at contact). The out-of-plane moments (not used by a
/// planar root) are those of a 0.1 m-radius rod and a cube-like base.
pub fn planar_table1() -> ChaserBuilder {
    let rod = |mass: f64, l: f64, izz: f64| {
        RigidInertia::new(
            mass,
            Vector3::new(l, 0.0, 0.0),
            Matrix3::from_diagonal(&Vector3::new(0.25, izz, izz)),
        )
    };
    let z = Vector3::z();
    ChaserBuilder::new("planar_table1")
        .link(
            "base",
            RigidInertia::new(
                400.0,
                Vector3::zeros(),
                Matrix3::from_diagonal_element(200.0),
            ),
        )
        .link("link1", rod(50.0, 1.0, 16.67))
        .link("link2", rod(50.0, 1.0, 16.67))
        .link("link3", rod(50.0, 0.5, 4.17))
        .link(TABLE1_EE_LINK, RigidInertia::ZERO)
        .revolute(
            "joint1",
            "base",
            "link1",
            Isometry3::translation(1.0, 0.0, 0.0),
            z,
        )
        .revolute(
            "joint2",
            "link1",
            "link2",
            Isometry3::translation(2.0, 0.0, 0.0),
            z,
        )
        .revolute(
            "joint3",
            "link2",
            "link3",
            Isometry3::translation(2.0, 0.0, 0.0),
            z,
        )
        .fixed(
            "ee_joint",
            "link3",
            TABLE1_EE_LINK,
            Isometry3::translation(1.0, 0.0, 0.0),
        )
}
