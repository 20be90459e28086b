//! The null-space posture term: on by default for chasers with spare degrees of freedom, with
//! gains from the model; off where a scenario keeps the paper's law.

use std::path::Path;

use deorbit::dynamics::DynamicsWorkspace;
use deorbit::scenario::ScenarioFile;
use deorbit::sim::{TraceOptions, simulate};

const HEAVY: &str = "examples/kinova300_heavy_oblique.toml";

fn peak_base_force(s: &deorbit::sim::Scenario) -> (f64, deorbit::sim::Summary) {
    let mut s = s.clone();
    s.trace = TraceOptions::default();
    let r = simulate(&s, |_| {}).unwrap().summary;
    (r.peak_base_force.iter().copied().fold(0.0, f64::max), r)
}

#[test]
fn the_default_posture_term_removes_the_heavy_kinova_thrust_spike() {
    let with = deorbit::scenario::load(Path::new(HEAVY))
        .unwrap()
        .into_scenario();
    let mut without = with.clone();
    without.controller.law.posture = None;
    let (f_with, r_with) = peak_base_force(&with);
    let (f_without, r_without) = peak_base_force(&without);
    let f_d = r_with.design.params.f_d;
    println!(
        "peak base force (largest axis): {f_with:.3} N with the default posture term, {f_without:.2} N with the paper's law; push {f_d} N"
    );
    assert!(f_without > 20.0 * f_d, "{f_without}");
    assert!(f_with < 2.0 * f_d, "{f_with}");
    // The null-space term leaves the task-space impedance alone: the contact phase is the same.
    let e_ss = r_with.design.e_ss;
    for (a, b) in [
        (r_with.first_undershoot, r_without.first_undershoot),
        (
            r_with.steady_state_error.map(|v| (v, 0.0)),
            r_without.steady_state_error.map(|v| (v, 0.0)),
        ),
    ] {
        let (a, b) = (a.unwrap().0, b.unwrap().0);
        assert!((a - b).abs() < 1e-3 * e_ss, "{a:e} vs {b:e}");
    }
    assert!(r_with.contact_made && !r_with.contact_lost);
}

#[test]
fn default_gains_are_omega_nf_squared_times_the_joint_inertia() {
    let s = deorbit::scenario::load(Path::new(HEAVY))
        .unwrap()
        .into_scenario();
    let p = s.controller.law.posture.as_ref().expect("on by default");
    let mut dy = DynamicsWorkspace::new(&s.chaser);
    dy.update(&s.chaser, &s.q0, &vec![0.0; s.chaser.nv()])
        .unwrap();
    dy.compute_mass_matrix(&s.chaser);
    let w = s.design.omega_nf;
    for j in 0..s.chaser.num_joints() {
        let h = dy.h[(6 + j, 6 + j)];
        assert!(h > 0.0);
        assert!((p.joint_stiffness[j] - w * w * h).abs() <= 1e-12 * w * w * h);
        assert!((p.joint_damping[j] - 2.0 * w * h).abs() <= 1e-12 * w * h);
    }
    assert_eq!(
        (p.base_velocity_damping, p.base_angular_damping),
        (0.0, 0.0)
    );
    // The paper's example keeps the law as written, and says so in its file.
    assert!(
        deorbit::scenario::paper_planar()
            .unwrap()
            .into_scenario()
            .controller
            .law
            .posture
            .is_none()
    );
}

fn build(text: &str) -> Result<deorbit::sim::Scenario, String> {
    ScenarioFile::parse(text, "t.toml")
        .and_then(|f| f.build(Path::new("examples"), "t.toml"))
        .map(deorbit::sim::RunModel::into_scenario)
        .map_err(|e| e.to_string())
}

#[test]
fn posture_keys_are_checked_by_name() {
    let base = std::fs::read_to_string(HEAVY).unwrap();
    for (table, key) in [
        ("frequency = 0.0", "controller.posture.frequency"),
        ("damping_ratio = nan", "controller.posture.damping_ratio"),
        (
            "joint_stiffness = -1.0",
            "controller.posture.joint_stiffness",
        ),
        (
            "base_angular_damping = inf",
            "controller.posture.base_angular_damping",
        ),
        (
            "joint_reference = [0.0, 1.0]",
            "controller.posture.joint_reference",
        ),
    ] {
        let text = base.replace(
            "[simulation]",
            &format!("[controller.posture]\n{table}\n\n[simulation]"),
        );
        let err = build(&text).expect_err(table);
        assert!(err.contains(key), "{table}: {err}");
    }
    let off = base.replace(
        "[simulation]",
        "[controller.posture]\nenabled = false\n\n[simulation]",
    );
    assert!(build(&off).unwrap().controller.law.posture.is_none());
}
