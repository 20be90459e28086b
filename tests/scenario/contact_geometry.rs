//! The contact direction is given once: the normal alone, the attitude alone, or both agreeing
//! within 1e-4 rad (then the attitude's x-axis is made exactly the normal).

use std::path::Path;

use deorbit::scenario::{ScenarioError, ScenarioFile};
use nalgebra::Vector3;

fn ur5_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("examples/ur5_spatial.toml")).unwrap()
}

fn build(text: &str) -> Result<deorbit::sim::Scenario, ScenarioError> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    Ok(ScenarioFile::parse(text, "s.toml")?
        .build(&root, "s.toml")?
        .into_scenario())
}

fn key_of(r: Result<deorbit::sim::Scenario, ScenarioError>) -> String {
    match r {
        Err(ScenarioError::Invalid { key, message, .. }) => {
            println!("{key}: {message}");
            key
        }
        Err(other) => panic!("expected an invalid key, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

fn x_axis_error(s: &deorbit::sim::Scenario) -> f64 {
    let n = (s.target_state.attitude * s.normal_body).normalize();
    (Vector3::from(s.contact_attitude.column(0)) - n).norm()
}

#[test]
fn a_normal_to_five_digits_is_accepted_and_the_attitude_follows_it() {
    let text = ur5_text().replace(
        "normal = [0.951251, 0.254887, -0.173648]",
        "normal = [0.95125, 0.25489, -0.17365]",
    );
    let s = build(&text).unwrap();
    assert!(x_axis_error(&s) < 1e-15, "{}", x_axis_error(&s));
    // The attitude stays orthonormal.
    let r = s.contact_attitude;
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-15);
    // The example itself (normal to six digits, 1.5e-7 rad off its attitude) likewise.
    assert!(x_axis_error(&build(&ur5_text()).unwrap()) < 1e-15);
}

#[test]
fn the_normal_alone_or_the_attitude_alone_is_enough() {
    let with_both = build(&ur5_text()).unwrap();
    let normal_only =
        build(&ur5_text().replace("contact_rpy_deg = [0.0, 10.0, 15.0]", "")).unwrap();
    assert!(x_axis_error(&normal_only) < 1e-15);
    // The frame from the normal alone keeps its z-axis in the plane of n and world z.
    let z = Vector3::from(normal_only.contact_attitude.column(2));
    assert!(
        z.dot(&Vector3::z()) > 0.9
            && z.dot(&Vector3::z().cross(&normal_only.normal_body)).abs() < 1e-12
    );
    let attitude_only =
        build(&ur5_text().replace("normal = [0.951251, 0.254887, -0.173648]", "")).unwrap();
    assert!(x_axis_error(&attitude_only) < 1e-15);
    assert!((attitude_only.normal_body - with_both.normal_body.normalize()).norm() < 2e-7);
    // A roll about the normal turns the frame about it.
    let rolled = build(&ur5_text().replace(
        "contact_rpy_deg = [0.0, 10.0, 15.0]",
        "contact_roll_deg = 90.0",
    ))
    .unwrap();
    let (a, b) = (normal_only.contact_attitude, rolled.contact_attitude);
    // Turned by +90 deg about x: the new y-axis is the old z-axis.
    assert!((Vector3::from(a.column(2)) - Vector3::from(b.column(1))).norm() < 1e-12);
}

#[test]
fn a_missing_or_contradictory_contact_direction_names_its_key() {
    let neither = ur5_text()
        .replace("normal = [0.951251, 0.254887, -0.173648]", "")
        .replace("contact_rpy_deg = [0.0, 10.0, 15.0]", "");
    assert_eq!(key_of(build(&neither)), "target.normal");
    let apart = ur5_text().replace(
        "contact_rpy_deg = [0.0, 10.0, 15.0]",
        "contact_rpy_deg = [0.0, 10.0, 15.02]",
    );
    assert_eq!(key_of(build(&apart)), "trajectory.contact_rpy_deg");
    let both_forms = ur5_text().replace(
        "contact_rpy_deg = [0.0, 10.0, 15.0]",
        "contact_rpy_deg = [0.0, 10.0, 15.0]\ncontact_roll_deg = 3.0",
    );
    assert_eq!(key_of(build(&both_forms)), "trajectory.contact_roll_deg");
    let zero = ur5_text().replace(
        "normal = [0.951251, 0.254887, -0.173648]",
        "normal = [0.0, 0.0, 0.0]",
    );
    assert_eq!(key_of(build(&zero)), "target.normal");
}

#[test]
fn simulator_checks_name_their_keys_in_the_file() {
    let text = ur5_text().replace("[controller]", "[controller]\nperiod = -1.0");
    let text = if text.contains("period = -1.0") {
        text
    } else {
        format!("{text}\n[controller]\nperiod = -1.0\n")
    };
    let e = build(&text).err().unwrap().to_string();
    assert!(e.starts_with("s.toml: controller.period: -1"), "{e}");
}
