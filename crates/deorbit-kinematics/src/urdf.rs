//! URDF conversion: the only module that touches `urdf-rs`. Its error type never leaves this file.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::model::{ChaserBuilder, JointKind, JointSpec, LinkSpec, pose_from_xyz_rpy};
use crate::spatial::RigidInertia;
use crate::{ChaserModel, KinematicsError, RootJoint};

/// The deepest element nesting a URDF may have.
pub const MAX_URDF_DEPTH: usize = 64;

/// The deepest nesting of XML elements in `text` (a scan of tags: `<a>` opens, `</a>` closes,
/// `<a/>`, `<?...?>`, `<!...>` and comments do neither). Malformed text is left to the parser.
fn element_depth(text: &str) -> usize {
    let b = text.as_bytes();
    let (mut depth, mut max, mut i) = (0usize, 0usize, 0usize);
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        if rest.starts_with("<!--") {
            i += rest.find("-->").map_or(b.len(), |k| k + 3);
            continue;
        }
        let end = rest.find('>').map_or(b.len() - i, |k| k + 1);
        let tag = &rest[..end];
        if tag.starts_with("</") {
            depth = depth.saturating_sub(1);
        } else if !(tag.starts_with("<?") || tag.starts_with("<!") || tag.ends_with("/>")) {
            depth += 1;
            max = max.max(depth);
        }
        i += end;
    }
    max
}

/// Parses URDF text into a link/joint description. Geometry, `<transmission>`, `<gazebo>` and
/// `<mimic>` are ignored (`docs/conventions.md`); every movable joint is an independent degree of freedom.
pub fn builder_from_urdf_str(text: &str) -> Result<ChaserBuilder, KinematicsError> {
    // The XML parser recurses per nested element: a hostile file nested thousands deep would
    // overflow the stack. Real URDFs nest a handful of levels.
    let depth = element_depth(text);
    if depth > MAX_URDF_DEPTH {
        return Err(KinematicsError::UrdfParse {
            message: format!(
                "elements nested {depth} deep (more than {MAX_URDF_DEPTH}); a URDF nests a few levels"
            ),
        });
    }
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
    let text = crate::read_text_bounded(path, crate::URDF_LIMIT, "a URDF").map_err(|e| {
        KinematicsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_depth_counts_nesting() {
        assert_eq!(element_depth("<robot><link name=\"a\"/></robot>"), 1);
        assert_eq!(
            element_depth("<?xml version=\"1.0\"?><!-- <x><y> --><a><b><c></c></b></a>"),
            3
        );
    }

    #[test]
    fn a_urdf_nested_thousands_deep_is_refused_without_overflowing_the_stack() {
        let n = 20_000;
        let text = format!(
            "<robot name=\"r\">{}{}</robot>",
            "<link>".repeat(n),
            "</link>".repeat(n)
        );
        match builder_from_urdf_str(&text) {
            Err(KinematicsError::UrdfParse { message }) => {
                assert!(message.contains("nested"), "{message}")
            }
            other => panic!("expected a parse error, got {:?}", other.map(|_| ())),
        }
    }
}
