//! One test per bad-input class, matching the error variant. None may panic.

use deorbit_kinematics::{ChaserModel, KinematicsError, RootJoint};

fn link(name: &str, mass: &str, inertia: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/><inertia {inertia}/></inertial></link>"#
    )
}

const I1: &str = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#;

fn joint(name: &str, kind: &str, parent: &str, child: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!("<robot name=\"r\">{}</robot>", parts.join(""))
}

fn good_parts() -> Vec<String> {
    vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ]
}

fn parse(text: &str, root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    ChaserModel::from_urdf_str(text, root)
}

#[test]
fn good_model_builds() {
    let m = parse(&robot(&good_parts()), RootJoint::Free).unwrap();
    assert_eq!((m.nq(), m.nv()), (8, 7));
}

#[test]
fn malformed_and_truncated_xml() {
    let full = robot(&good_parts());
    let truncated = &full[..full.len() / 2];
    assert!(matches!(
        parse(truncated, RootJoint::Free),
        Err(KinematicsError::UrdfParse { .. })
    ));
    assert!(matches!(
        parse("<robot name=\"r\"><link name=", RootJoint::Free),
        Err(KinematicsError::UrdfParse { .. })
    ));
    assert!(matches!(
        parse("not xml at all", RootJoint::Free),
        Err(KinematicsError::UrdfParse { .. })
    ));
}

#[test]
fn no_links() {
    assert!(matches!(
        parse("<robot name=\"r\"></robot>", RootJoint::Fixed),
        Err(KinematicsError::NoLinks)
    ));
}

#[test]
fn joint_naming_a_missing_link() {
    let mut p = good_parts();
    p.push(joint("j2", "revolute", "a", "ghost", "0 0 1"));
    match parse(&robot(&p), RootJoint::Free) {
        Err(KinematicsError::MissingLink { joint, link }) => {
            assert_eq!((joint.as_str(), link.as_str()), ("j2", "ghost"))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn two_parents() {
    let mut p = good_parts();
    p.push(link("b", "1", I1));
    p.push(joint("j2", "revolute", "base", "b", "0 0 1"));
    p.push(joint("j3", "revolute", "a", "b", "0 0 1"));
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::MultipleParents { link, .. }) if link == "b")
    );
}

#[test]
fn loop_and_multiple_roots() {
    let mut p = good_parts();
    p.push(joint("back", "revolute", "a", "base", "0 0 1"));
    assert!(matches!(
        parse(&robot(&p), RootJoint::Free),
        Err(KinematicsError::Loop { .. })
    ));
    // A detached cycle: the root exists but links b, c are unreachable.
    let mut p = good_parts();
    p.push(link("b", "1", I1));
    p.push(link("c", "1", I1));
    p.push(joint("bc", "revolute", "b", "c", "0 0 1"));
    p.push(joint("cb", "revolute", "c", "b", "0 0 1"));
    assert!(matches!(
        parse(&robot(&p), RootJoint::Free),
        Err(KinematicsError::Loop { .. })
    ));
    let mut p = good_parts();
    p.push(link("island", "1", I1));
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::MultipleRoots { roots }) if roots.len() == 2)
    );
}

#[test]
fn duplicate_names() {
    let mut p = good_parts();
    p.push(link("a", "1", I1));
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::DuplicateLink { name }) if name == "a")
    );
    let mut p = good_parts();
    p.push(link("b", "1", I1));
    p.push(joint("j1", "revolute", "a", "b", "0 0 1"));
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::DuplicateJoint { name }) if name == "j1")
    );
}

#[test]
fn negative_mass() {
    let p = vec![
        link("base", "10", I1),
        link("a", "-1", I1),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::NegativeMass { link, mass }) if link == "a" && mass == -1.0)
    );
}

#[test]
fn inertia_not_positive_semidefinite() {
    let bad = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="-0.5""#;
    let p = vec![
        link("base", "10", I1),
        link("a", "1", bad),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::InertiaNotPositive { link, .. }) if link == "a")
    );
    // Off-diagonal terms too large: indefinite although the diagonal is positive.
    let bad = r#"ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1""#;
    let p = vec![
        link("base", "10", I1),
        link("a", "1", bad),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(matches!(
        parse(&robot(&p), RootJoint::Free),
        Err(KinematicsError::InertiaNotPositive { .. })
    ));
}

#[test]
fn inertia_breaks_triangle_inequality() {
    let bad = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3""#;
    let p = vec![
        link("base", "10", I1),
        link("a", "1", bad),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::InertiaTriangle { link, .. }) if link == "a")
    );
}

#[test]
fn zero_axis_on_movable_joint_but_not_on_fixed() {
    let p = vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "revolute", "base", "a", "0 0 0"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::ZeroAxis { joint }) if joint == "j1")
    );
    let p = vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "prismatic", "base", "a", "nan 0 1"),
    ];
    assert!(matches!(
        parse(&robot(&p), RootJoint::Free),
        Err(KinematicsError::ZeroAxis { .. })
    ));
    let p = vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "fixed", "base", "a", "0 0 0"),
    ];
    let m = parse(&robot(&p), RootJoint::Free).unwrap();
    assert_eq!(m.nv(), 6);
}

#[test]
fn non_finite_values() {
    let p = vec![
        link("base", "10", I1),
        link("a", "nan", I1),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::NonFinite { element }) if element.contains("'a'"))
    );
    let bad = r#"ixx="inf" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#;
    let p = vec![
        link("base", "10", I1),
        link("a", "1", bad),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(matches!(
        parse(&robot(&p), RootJoint::Free),
        Err(KinematicsError::NonFinite { .. })
    ));
    let text = robot(&good_parts()).replace(
        r#"<origin xyz="1 0 0" rpy="0 0 0"/><axis"#,
        r#"<origin xyz="1 NaN 0" rpy="0 0 0"/><axis"#,
    );
    assert!(
        matches!(parse(&text, RootJoint::Free), Err(KinematicsError::NonFinite { element }) if element.contains("j1"))
    );
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar", "spherical"] {
        let p = vec![
            link("base", "10", I1),
            link("a", "1", I1),
            joint("j1", kind, "base", "a", "0 0 1"),
        ];
        assert!(
            matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::UnsupportedJoint { joint, kind: k }) if joint == "j1" && k == kind),
            "{kind}"
        );
    }
}

#[test]
fn planar_root_with_a_joint_out_of_the_plane() {
    let p = vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "revolute", "base", "a", "0 1 0"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Planar), Err(KinematicsError::NonPlanarJoint { joint }) if joint == "j1")
    );
    let p = vec![
        link("base", "10", I1),
        link("a", "1", I1),
        joint("j1", "prismatic", "base", "a", "0 0 1"),
    ];
    assert!(matches!(
        parse(&robot(&p), RootJoint::Planar),
        Err(KinematicsError::NonPlanarJoint { .. })
    ));
    // The real UR5 is not planar.
    let err = deorbit_kinematics::catalog::ur5_on_base(RootJoint::Planar).unwrap_err();
    assert!(matches!(err, KinematicsError::NonPlanarJoint { .. }));
}

#[test]
fn free_root_with_massless_base() {
    let p = vec![
        link("base", "0", I1),
        link("a", "1", I1),
        joint("j1", "revolute", "base", "a", "0 0 1"),
    ];
    assert!(
        matches!(parse(&robot(&p), RootJoint::Free), Err(KinematicsError::MasslessBase { link, .. }) if link == "base")
    );
    assert!(parse(&robot(&p), RootJoint::Fixed).is_ok());
}

#[test]
fn unknown_end_effector_link() {
    let m = parse(&robot(&good_parts()), RootJoint::Free).unwrap();
    assert!(
        matches!(m.end_effector("nope", nalgebra::Isometry3::identity()), Err(KinematicsError::UnknownFrame { name }) if name == "nope")
    );
}

#[test]
fn missing_file_is_an_io_error() {
    assert!(matches!(
        ChaserModel::from_urdf_file("/nonexistent/robot.urdf", RootJoint::Free),
        Err(KinematicsError::Io { .. })
    ));
}

#[test]
fn bad_state_vectors_are_errors() {
    let m = parse(&robot(&good_parts()), RootJoint::Free).unwrap();
    assert!(matches!(
        deorbit_kinematics::check_configuration(&m, &[0.0; 3]),
        Err(KinematicsError::Dimension {
            expected: 8,
            got: 3,
            ..
        })
    ));
    let mut q = m.neutral_configuration();
    q[3] = 0.0;
    assert!(matches!(
        deorbit_kinematics::check_configuration(&m, &q),
        Err(KinematicsError::InvalidState { .. })
    ));
    let mut q = m.neutral_configuration();
    q[7] = f64::NAN;
    assert!(matches!(
        deorbit_kinematics::check_configuration(&m, &q),
        Err(KinematicsError::InvalidState { .. })
    ));
}
