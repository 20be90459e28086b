//! An oblique push (`trajectory.push_angle_deg`): the law asks `F_d / cos(theta)` along the push,
//! so along the normal the run is the paper's (the impedance is isotropic and the frictionless
//! contact force normal: the two directions do not couple), and along the face the pad settles
//! `F_d tan(theta) / k_d` from where it touched.

use deorbit::scenario::{ScenarioError, ScenarioFile};
use deorbit::sim::{Simulation, Summary};

fn planar(extra: &str) -> Result<deorbit::sim::Scenario, ScenarioError> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(root.join("paper_planar.toml"))
        .unwrap()
        .replace(
            "contact_rpy_deg = [0.0, 0.0, 0.0]",
            &format!("contact_rpy_deg = [0.0, 0.0, 0.0]\n{extra}"),
        );
    Ok(ScenarioFile::parse(&text, "s.toml")?
        .build(&root, "s.toml")?
        .into_scenario())
}

/// The run's summary and the pad's final place along the face (m, from the target's contact
/// point; the target is held and does not turn).
fn run(s: deorbit::sim::Scenario) -> (Summary, f64) {
    let mut sim = Simulation::new(s).unwrap();
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let c = *sim.contact();
    // n = +x: the face's tangent in the plane is +y, where the push leans.
    (sim.summary(), c.ee_position.y - c.target_point.y)
}

#[test]
fn an_oblique_push_is_the_papers_along_the_normal_and_settles_f_d_tan_over_k_d_along_the_face() {
    let (aligned, _) = run(planar("").unwrap());
    let theta = 10f64.to_radians();
    let (tilted, along) = run(planar("push_angle_deg = 10.0").unwrap());
    let d = &aligned.design;
    let e_ss = d.params.f_d / (d.params.k_d + d.params.k_e);
    // Both runs against the closed forms (eqs. 57 and 46-47), to the accuracy the sweep's
    // reference check holds every case to (1e-4 e_ss); the runs take different steps, so they
    // agree with each other only to the integrator's tolerance (about 1e-5 e_ss).
    let (e_u57, _) = d.undershoot().unwrap();
    for (what, closed, a, b) in [
        (
            "first undershoot",
            e_u57,
            aligned.first_undershoot.unwrap().0,
            tilted.first_undershoot.unwrap().0,
        ),
        (
            "steady-state error",
            e_ss,
            aligned.steady_state_error.unwrap(),
            tilted.steady_state_error.unwrap(),
        ),
    ] {
        println!(
            "{what}: closed form {closed:e}, aligned {a:e}, tilted {b:e}: tilted off by {:.2e} \
             e_ss, aligned by {:.2e}",
            (b - closed) / e_ss,
            (a - closed) / e_ss
        );
        assert!(
            (b - closed).abs() < 1e-4 * e_ss,
            "{what}: {b:e} against {closed:e}"
        );
    }
    let (va, vb) = (
        aligned.impact_velocity.unwrap(),
        tilted.impact_velocity.unwrap(),
    );
    println!("impact velocity: aligned {va:e}, tilted {vb:e} m/s");
    assert!((va / vb - 1.0).abs() < 1e-6, "{va:e} against {vb:e}");
    assert!(!tilted.contact_lost);
    assert_eq!(
        tilted.planned_impact_velocity.to_bits(),
        aligned.planned_impact_velocity.to_bits(),
        "the planned impact velocity is the normal one"
    );
    // The touch point is l0 tan(theta) along -t from the contact point (the plan ends on the
    // push line); the law's stiffness then holds the tangential demand F_d tan(theta).
    let l0 = 0.1;
    let settle = d.params.f_d * theta.tan() / d.params.k_d;
    let offset = along + l0 * theta.tan();
    println!("settled {offset:e} m along the face, F_d tan / k_d = {settle:e}");
    assert!(
        (offset / settle - 1.0).abs() < 1e-3,
        "{offset:e} against {settle:e}"
    );
}

#[test]
fn a_push_angle_beyond_45_degrees_or_not_finite_names_its_key() {
    for bad in ["46.0", "-45.5", "nan"] {
        match planar(&format!("push_angle_deg = {bad}")) {
            Err(ScenarioError::Invalid { key, message, .. }) => {
                println!("{key}: {message}");
                assert_eq!(key, "trajectory.push_angle_deg");
            }
            other => panic!(
                "{bad}: expected an invalid key, got {:?}",
                other.map(|_| ())
            ),
        }
    }
    assert!(planar("push_angle_deg = -45.0").is_ok());
}
