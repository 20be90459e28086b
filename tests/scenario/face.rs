//! A finite contact face (`contact.face`): a pad that leaves it loses contact with its own
//! reason, at the time the relative motion says; the face's keys are checked by name.

use deorbit::contact::Face;
use deorbit::scenario::{ScenarioError, ScenarioFile};
use deorbit::sim::{PlanarCase, Simulation};

use crate::Limp;

/// The target slides under a limp pad that starts 1e-7 m into a face 0.4 mm wide (along y):
/// frictionless, the pad keeps its tangential velocity (zero, but for the normal force's
/// coupling through the arm's inverse inertia, at most about 1e-6 m/s over the run against the
/// target's 1e-2 m/s: 1e-4 of the time, the test's bound; measured 1.5e-6), so it leaves the face's -y edge when the target has moved half the
/// width, at t = 2e-4 / 1e-2 = 0.02 s; the contact along n would last until about 0.07 s
/// (a quarter period of the wrist on the arm's effective mass).
#[test]
fn a_pad_slides_off_a_finite_face_when_the_target_has_moved_half_its_width() {
    let case = PlanarCase {
        gap: Some(-1e-7),
        ..PlanarCase::paper()
    };
    let mut s = case.scenario().unwrap();
    s.duration = 0.05;
    s.target_state.velocity = nalgebra::Vector3::new(0.0, 1e-2, 0.0);
    s.target.face = Some(Face {
        axes: [1, 2],
        center: [0.0, 0.0],
        half: [2e-4, 0.05],
    });
    let mut sim = Simulation::with_controller(s.clone(), Box::new(Limp)).unwrap();
    assert!(sim.in_contact(), "the pad starts on the face, compressed");
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let summary = sim.summary();
    assert_eq!(summary.loss_times.len(), 1, "{:?}", summary.loss_reasons);
    let t = summary.loss_times[0];
    println!("{} ({t:e})", summary.loss_reasons[0]);
    assert!((t - 0.02).abs() < 1e-4 * 0.02, "slid off at {t}");
    assert!(
        summary.loss_reasons[0].starts_with("slid off the face at edge -y"),
        "{}",
        summary.loss_reasons[0]
    );
    // On an infinite face the same pad stays in contact over the run.
    s.target.face = None;
    let mut sim = Simulation::with_controller(s, Box::new(Limp)).unwrap();
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    assert!(sim.summary().loss_times.is_empty());
}

fn planar_text() -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("examples/paper_planar.toml")).unwrap()
}

fn build(text: &str) -> Result<deorbit::sim::Scenario, ScenarioError> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    Ok(ScenarioFile::parse(text, "s.toml")?
        .build(&root, "s.toml")?
        .into_scenario())
}

fn with_face(face: &str, target_extra: &str) -> String {
    planar_text()
        .replace("l0 = 0.1 ", &format!("face = {face}\nl0 = 0.1 "))
        .replace("mass = 100.0", &format!("mass = 100.0\n{target_extra}"))
}

fn message_of(r: Result<deorbit::sim::Scenario, ScenarioError>) -> (String, String) {
    match r {
        Err(ScenarioError::Invalid { key, message, .. }) => (key, message),
        Err(other) => panic!("expected an invalid key, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn a_box_face_takes_its_edges_from_the_target_size_and_a_rectangle_its_sides() {
    let s = build(&with_face("\"box\"", "size = [1.0, 2.0, 3.0]")).unwrap();
    let f = s.target.face.unwrap();
    // n = +x: the face spans y and z, half the box's sides, centred on the box's axis.
    assert_eq!((f.axes, f.center, f.half), ([1, 2], [0.0, 0.0], [1.0, 1.5]));
    let s = build(&with_face(
        "[0.2, 0.4]",
        "contact_point = [-0.5, 0.05, 0.0]",
    ))
    .unwrap();
    let f = s.target.face.unwrap();
    assert_eq!((f.center, f.half), ([0.05, 0.0], [0.1, 0.2]));
    // Without the key the face is infinite, as the paper's.
    assert!(build(&planar_text()).unwrap().target.face.is_none());
}

#[test]
fn a_face_that_cannot_be_built_names_contact_face() {
    for (face, extra, says) in [
        ("\"box\"", "", "give target.size"),
        ("\"disc\"", "", "unknown face \"disc\""),
        ("[0.2, -1.0]", "", "both sides must be positive"),
        ("[0.2, 0.2]", "", ""),
        (
            "\"box\"",
            "size = [1.0, 0.1, 0.1]\ncontact_point = [0.0, 0.2, 0.0]",
            "is not inside the face",
        ),
    ] {
        let text = with_face(face, extra);
        if says.is_empty() {
            assert!(build(&text).is_ok(), "{face}");
            continue;
        }
        let (key, message) = message_of(build(&text));
        assert_eq!(key, "contact.face", "{message}");
        assert!(message.contains(says), "{face}: {message}");
    }
    // The normal must lie along a body axis.
    let text =
        with_face("[0.2, 0.2]", "").replace("normal = [1.0, 0.0, 0.0]", "normal = [1.0, 0.1, 0.0]");
    let (key, message) = message_of(build(
        &text.replace("contact_rpy_deg = [0.0, 0.0, 0.0]", ""),
    ));
    assert_eq!(key, "contact.face", "{message}");
    assert!(message.contains("along a body axis"), "{message}");
}
