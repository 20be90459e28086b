//! Scenario files: the embedded default equals the programmatic paper example, and a TOML round
//! trip simulates bit-identically.

mod accuracy;
mod alloc;
mod compiled;
mod contact_geometry;
mod docs;
mod face;
mod friction;
mod oblique;
mod orbit;
mod posture;
mod robust;
mod visuals;
// The counting allocator is the one test-only use of unsafe code (a `GlobalAlloc`).
#[allow(unsafe_code)]
#[path = "../../crates/deorbit-dynamics/tests/support/counting_alloc.rs"]
mod counting_alloc;

use deorbit::scenario::{PAPER_PLANAR_TOML, ScenarioFile, paper_planar};

/// No actuation at all: the chaser floats, and only the contact acts on it.
pub(crate) struct Limp;

impl deorbit::sim::Controller for Limp {
    fn compute(
        &mut self,
        _m: &deorbit::control::Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<deorbit::sim::ControlReport, deorbit::sim::SimError> {
        q_act.fill(0.0);
        Ok(deorbit::sim::ControlReport::default())
    }
}
use deorbit::sim::{Scenario, TraceOptions, simulate};

#[test]
fn embedded_default_equals_the_programmatic_paper_example() {
    // As written (the accuracy still to be derived from the design) and as compiled.
    let file = ScenarioFile::parse(PAPER_PLANAR_TOML, "paper").unwrap();
    let programmatic = Scenario::paper_planar().unwrap();
    assert_eq!(
        file.scenario(std::path::Path::new("."), "paper").unwrap(),
        programmatic
    );
    let from_toml = paper_planar().unwrap().into_scenario();
    let compiled = deorbit::sim::RunModel::compile(programmatic).unwrap();
    assert_eq!(&from_toml, compiled.scenario());
}

#[test]
fn round_trip_through_toml_is_bit_identical() {
    let file = ScenarioFile::parse(PAPER_PLANAR_TOML, "paper").unwrap();
    let text = file.to_toml();
    let back = ScenarioFile::parse(&text, "round trip").unwrap();
    assert_eq!(file, back);
    let mut a = file
        .build(std::path::Path::new("."), "a")
        .unwrap()
        .into_scenario();
    let mut b = back
        .build(std::path::Path::new("."), "b")
        .unwrap()
        .into_scenario();
    for s in [&mut a, &mut b] {
        s.duration = 101.5;
        s.trace = TraceOptions {
            interval: Some(0.05),
            ..TraceOptions::default()
        };
    }
    let (ra, rb) = (simulate(&a, |_| {}).unwrap(), simulate(&b, |_| {}).unwrap());
    assert!(ra.trace.data.len() > 100);
    assert!(
        ra.trace
            .data
            .iter()
            .zip(&rb.trace.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
}

#[test]
fn every_example_file_builds() {
    for entry in std::fs::read_dir("examples").unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            deorbit::scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

#[test]
fn spatial_examples_keep_contact_and_match_the_theory() {
    for f in [
        "examples/ur5_spatial.toml",
        "examples/kinova_spatial.toml",
        "examples/arm7_spatial.toml",
        "examples/moving_target.toml",
    ] {
        spatial_case(f);
    }
}

fn spatial_case(file: &str) {
    let mut s = deorbit::scenario::load(std::path::Path::new(file))
        .unwrap()
        .into_scenario();
    s.trace = TraceOptions::default();
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    assert!(r.contact_made && !r.contact_lost, "{file}");
    assert!(
        (r.impact_velocity.unwrap() - d.v_d).abs() < 1e-3 * d.v_d,
        "{file}"
    );
    let undershoot = (r.first_undershoot.unwrap().0 - d.undershoot().unwrap().0).abs() / d.e_ss;
    let steady = (r.steady_state_error.unwrap() - d.e_ss).abs() / d.e_ss;
    println!(
        "{file}: undershoot off (57) by {undershoot:.1e} e_ss, steady state off (46) by {steady:.1e} e_ss"
    );
    assert!(undershoot < 1e-3, "{file}: {undershoot:e}");
    assert!(steady < 1e-3, "{file}: {steady:e}");
    assert!(r.max_w_condition < 1e4, "{}", r.max_w_condition);
    // Contact forces are internal to chaser + target: the total momentum changes only by the
    // actuators' external impulse.
    assert!(
        r.momentum_bookkeeping_error < 1e-6,
        "{}",
        r.momentum_bookkeeping_error
    );
}

#[test]
fn ten_minute_spatial_push_keeps_w_well_conditioned_with_the_null_space_posture() {
    let run = |posture: bool| {
        let mut s =
            deorbit::scenario::load(std::path::Path::new("examples/ur5_sustained_push.toml"))
                .unwrap()
                .into_scenario();
        s.trace = TraceOptions::default();
        if !posture {
            s.controller.law.posture = None;
        }
        simulate(&s, |_| {}).unwrap().summary
    };
    let with = run(true);
    let without = run(false);
    println!(
        "10-minute UR5 push: worst W condition {:.1} with the posture term, {:.1} without",
        with.max_w_condition, without.max_w_condition
    );
    assert!(with.contact_made && !with.contact_lost);
    assert!((with.steady_state_error.unwrap() - with.design.e_ss).abs() < 0.01 * with.design.e_ss);
    assert!(with.max_w_condition < 1e3 && with.max_w_condition < 0.5 * without.max_w_condition);
}

#[test]
fn a_tumbling_target_needs_its_angular_acceleration_in_the_feed_forward() {
    // examples/moving_target.toml (free target drifting and tumbling, off-centre push) against
    // the same run with a controller that models the target's attitude as held, i.e. feeds
    // forward F_ext / m_t alone.
    let run = |mass_only: bool| {
        let mut s = deorbit::scenario::load(std::path::Path::new("examples/moving_target.toml"))
            .unwrap()
            .into_scenario();
        s.trace = TraceOptions::default();
        if mass_only {
            s.controller.target_attitude_estimate = Some(deorbit::contact::AttitudeMode::Held);
        }
        simulate(&s, |_| {}).unwrap().summary
    };
    let (full, mass_only) = (run(false), run(true));
    let dev = |r: &deorbit::sim::Summary| {
        (r.steady_state_error.unwrap() - r.design.e_ss).abs() / r.design.e_ss
    };
    println!(
        "tumbling target: steady state off (46) by {:.1e} e_ss with the inertia model, {:.1e} with the mass alone; attitude disturbance {:.2e} rad",
        dev(&full),
        dev(&mass_only),
        full.target_attitude_disturbance
    );
    assert!(full.contact_made && !full.contact_lost);
    assert!(dev(&full) < 1e-3);
    assert!(dev(&mass_only) > 10.0 * dev(&full));
    // The push is off-centre and nothing holds the target's attitude.
    assert!(full.target_attitude_disturbance > 1e-3);
}

#[test]
fn set_changes_one_key_checks_the_file_and_keeps_it_on_an_error() {
    let mut file = ScenarioFile::parse(PAPER_PLANAR_TOML, "paper").unwrap();
    file.set("design.k_d", Some(toml::Value::Float(200.0)))
        .unwrap();
    assert_eq!(file.design.k_d, 200.0);
    assert_eq!(file.get("design.k_d"), Some(toml::Value::Float(200.0)));
    file.set("controller.period", Some(toml::Value::Float(0.01)))
        .unwrap();
    assert_eq!(file.controller.period, Some(0.01));
    file.set("controller.period", None).unwrap();
    assert_eq!(file.controller.period, None);
    let before = file.clone();
    for (key, value) in [
        ("design.k_dd", toml::Value::Float(1.0)),
        ("design.k_d", toml::Value::String("x".into())),
        ("design.k_d.x", toml::Value::Float(1.0)),
        ("", toml::Value::Float(1.0)),
    ] {
        let err = file.set(key, Some(value)).unwrap_err().to_string();
        assert!(err.contains("k_d") || key.is_empty(), "{key}: {err}");
        assert_eq!(file, before, "{key}");
    }
}
