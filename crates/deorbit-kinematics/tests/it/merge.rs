//! Merging fixed joints preserves total mass, CoM and inertia about the CoM; the Table I builder and
//! URDF agree.

use std::collections::HashMap;

use deorbit_kinematics::catalog::{KINOVA_URDF, UR5_URDF, benchmark_mount};
use deorbit_kinematics::{
    ChaserBuilder, KinematicsWorkspace, RigidInertia, RootJoint, SpacecraftBase,
    builder_from_urdf_str, planar_table1,
};
use nalgebra::{Isometry3, Vector3};

/// System mass properties of the unmerged description at zero joint positions with the root link
/// frame at `root_pose`.
fn unmerged(builder: &ChaserBuilder, root_pose: Isometry3<f64>) -> RigidInertia {
    let mut pose: HashMap<String, Isometry3<f64>> = HashMap::new();
    let roots: Vec<_> = builder
        .links()
        .iter()
        .filter(|l| !builder.joints().iter().any(|j| j.child == l.name))
        .collect();
    assert_eq!(roots.len(), 1);
    pose.insert(roots[0].name.clone(), root_pose);
    let mut changed = true;
    while changed {
        changed = false;
        for j in builder.joints() {
            if let (Some(p), false) = (pose.get(&j.parent).copied(), pose.contains_key(&j.child)) {
                pose.insert(j.child.clone(), p * j.origin);
                changed = true;
            }
        }
    }
    builder.links().iter().fold(RigidInertia::ZERO, |acc, l| {
        let p = pose[&l.name];
        acc.combined(
            &l.inertia
                .transformed(&p.rotation.to_rotation_matrix(), &p.translation.vector),
        )
    })
}

fn merged(model: &deorbit_kinematics::ChaserModel) -> RigidInertia {
    let mut ws = KinematicsWorkspace::new(model);
    ws.update_configuration(model, &model.neutral_configuration());
    model
        .bodies()
        .iter()
        .enumerate()
        .fold(RigidInertia::ZERO, |acc, (i, b)| {
            let rot = nalgebra::Rotation3::from_matrix_unchecked(ws.rot[i]);
            acc.combined(&b.inertia.transformed(&rot, &ws.pos[i]))
        })
}

#[test]
fn merging_preserves_mass_com_and_inertia() {
    for urdf in [UR5_URDF, KINOVA_URDF] {
        let base = SpacecraftBase::benchmark();
        let builder = base
            .builder()
            .mount_arm(
                &base.name,
                builder_from_urdf_str(urdf).unwrap(),
                benchmark_mount(),
            )
            .unwrap();
        let links = builder.links().len();
        let model = builder.clone().build(RootJoint::Free).unwrap();
        assert!(model.bodies().len() < links, "fixed joints were merged");
        let m = merged(&model);
        // The model puts r_C0 (the merged base's CoM) at the origin at the neutral configuration.
        let u = unmerged(
            &builder,
            Isometry3::translation(
                -model.base_com().x,
                -model.base_com().y,
                -model.base_com().z,
            ),
        );
        assert!((m.mass - u.mass).abs() < 1e-12 * u.mass);
        assert!((m.com - u.com).norm() < 1e-12, "{} vs {}", m.com, u.com);
        assert!((m.inertia - u.inertia).norm() < 1e-10 * u.inertia.norm());
        assert!((model.total_mass() - u.mass).abs() < 1e-12 * u.mass);
    }
}

#[test]
fn merged_body_matches_hand_computation() {
    // Two unit point-like masses rigidly joined 2 m apart along a rotated direction: the merged
    // body has mass 2, CoM midway and inertia m d^2 / 2 about the perpendicular axes.
    let point = RigidInertia::new(1.0, Vector3::zeros(), nalgebra::Matrix3::zeros());
    let offset = Isometry3::new(Vector3::new(0.0, 2.0, 0.0), Vector3::new(0.0, 0.0, 0.7));
    let model = ChaserBuilder::new("dumbbell")
        .link("a", point)
        .link("b", point)
        .fixed("weld", "a", "b", offset)
        .build(RootJoint::Free)
        .unwrap();
    let b = &model.bodies()[0];
    assert_eq!(model.bodies().len(), 1);
    assert!((b.inertia.mass - 2.0).abs() < 1e-15);
    assert!((b.inertia.com - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    let expected = nalgebra::Matrix3::from_diagonal(&Vector3::new(2.0, 0.0, 2.0));
    assert!(
        (b.inertia.inertia - expected).norm() < 1e-14,
        "{}",
        b.inertia.inertia
    );
    // Every link stays addressable as a frame.
    assert_eq!(model.frame("b").unwrap().body, 0);
}

#[test]
fn table1_builder_equals_its_urdf() {
    for root in [RootJoint::Planar, RootJoint::Free, RootJoint::Fixed] {
        let a = planar_table1().build(root).unwrap();
        let b = deorbit_kinematics::catalog::planar_table1_model(root).unwrap();
        assert_eq!(a.bodies().len(), b.bodies().len());
        for (x, y) in a.bodies().iter().zip(b.bodies()) {
            assert_eq!(x.name, y.name);
            assert!((x.inertia.mass - y.inertia.mass).abs() < 1e-15);
            assert!((x.inertia.com - y.inertia.com).norm() < 1e-15);
            assert!((x.inertia.inertia - y.inertia.inertia).norm() < 1e-12);
        }
        assert_eq!(a.joint_names(), b.joint_names());
        assert!((a.total_mass() - 550.0).abs() < 1e-12);
    }
}

#[test]
fn ur5_joint_order_and_counts() {
    let m = deorbit_kinematics::catalog::ur5_on_base(RootJoint::Free).unwrap();
    assert_eq!((m.nq(), m.nv()), (13, 12));
    assert_eq!(
        m.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    let k = deorbit_kinematics::catalog::kinova_on_base(RootJoint::Free).unwrap();
    assert_eq!(k.nv(), 12);
}
