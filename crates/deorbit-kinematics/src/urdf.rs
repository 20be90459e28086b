//! URDF conversion: the only module that touches `urdf-rs`. Its error type never leaves this file.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::model::{ChaserBuilder, JointKind, JointSpec, LinkSpec, pose_from_xyz_rpy};
use crate::spatial::RigidInertia;
use crate::{ChaserModel, KinematicsError, RootJoint};

/// Parses URDF text into a link/joint description. Geometry, `<transmission>`, `<gazebo>` and
/// `<mimic>` are ignored (`docs/conventions.md`); every movable joint is an independent degree of freedom.
pub fn builder_from_urdf_str(text: &str) -> Result<ChaserBuilder, KinematicsError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::UrdfParse {
        message: e.to_string(),
    })?;
    let mut links = Vec::with_capacity(robot.links.len());
    for l in &robot.links {
        let o = &l.inertial.origin;
        let i = &l.inertial.inertia;
        if !o.xyz.iter().chain(o.rpy.iter()).all(|v| v.is_finite()) {
            return Err(KinematicsError::NonFinite {
                element: format!("link '{}' inertial origin", l.name),
            });
        }
        let tensor = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let frame = pose_from_xyz_rpy(*o.xyz, *o.rpy);
        let inertia = RigidInertia::new(l.inertial.mass.value, Vector3::zeros(), tensor)
            .transformed(
                &frame.rotation.to_rotation_matrix(),
                &frame.translation.vector,
            );
        // A NaN in the tensor survives the rotation as NaN; validation reports it by link.
        let inertia = if tensor.iter().all(|v| v.is_finite()) {
            inertia
        } else {
            RigidInertia::new(l.inertial.mass.value, Vector3::zeros(), tensor)
        };
        links.push(LinkSpec {
            name: l.name.clone(),
            inertia,
        });
    }
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(KinematicsError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        if !j
            .origin
            .xyz
            .iter()
            .chain(j.origin.rpy.iter())
            .all(|v| v.is_finite())
        {
            return Err(KinematicsError::NonFinite {
                element: format!("joint '{}' origin", j.name),
            });
        }
        joints.push(JointSpec {
            name: j.name.clone(),
            kind,
            parent: j.parent.link.clone(),
            child: j.child.link.clone(),
            origin: pose_from_xyz_rpy(*j.origin.xyz, *j.origin.rpy),
            axis: Vector3::from(*j.axis.xyz),
        });
    }
    Ok(ChaserBuilder::from_parts(robot.name.clone(), links, joints))
}

/// Reads a URDF file into a link/joint description.
pub fn builder_from_urdf_file(path: impl AsRef<Path>) -> Result<ChaserBuilder, KinematicsError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    builder_from_urdf_str(&text)
}

impl ChaserModel {
    /// A model from URDF text with the given root joint.
    pub fn from_urdf_str(text: &str, root: RootJoint) -> Result<ChaserModel, KinematicsError> {
        builder_from_urdf_str(text)?.build(root)
    }

    /// A model from a URDF file with the given root joint.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        root: RootJoint,
    ) -> Result<ChaserModel, KinematicsError> {
        builder_from_urdf_file(path)?.build(root)
    }
}
