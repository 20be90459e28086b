//! The scenario's default accuracy follows the design: a design a hundred thousand times smaller
//! than the paper's keeps contact and matches eq. (57), as it does when integrated accurately.

use deorbit::scenario::{PAPER_PLANAR_TOML, ScenarioFile};
use deorbit::sim::{TraceOptions, simulate};

fn paper_with(edit: &str, value: &str) -> deorbit::sim::Scenario {
    let text = PAPER_PLANAR_TOML.replace(edit, value);
    let mut s = ScenarioFile::parse(&text, "t.toml")
        .unwrap()
        .build(std::path::Path::new("."), "t.toml")
        .unwrap()
        .into_scenario();
    s.trace = TraceOptions::default();
    s
}

#[test]
fn a_micro_newton_design_keeps_contact_with_the_default_tolerances() {
    let s = paper_with("f_d = 0.1 ", "f_d = 1e-6 ");
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    let off = (r.first_undershoot.unwrap().0 - d.undershoot().unwrap().0).abs() / d.e_ss;
    let steady = (r.steady_state_error.unwrap() - d.e_ss).abs() / d.e_ss;
    println!(
        "f_d = 1e-6 N: e_ss {:.4e} m, first undershoot off eq. (57) by {off:.2e} e_ss, steady state off eq. (46) by {steady:.2e} e_ss, {} steps",
        d.e_ss, r.steps
    );
    assert!(r.contact_made && !r.contact_lost);
    assert!(off < 1e-3 && steady < 1e-3, "{off:e} {steady:e}");
}

#[test]
fn step_tolerance_is_checked_by_key() {
    for (value, key) in [
        ("step_tolerance = 0.0", "simulation.step_tolerance"),
        ("step_tolerance = -1e-4", "simulation.step_tolerance"),
    ] {
        let text = PAPER_PLANAR_TOML.replace("[simulation]\n", &format!("[simulation]\n{value}\n"));
        let err = ScenarioFile::parse(&text, "t.toml")
            .unwrap()
            .build(std::path::Path::new("."), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{value}: {err}");
    }
}

#[test]
fn dormand_prince_8_matches_the_theory_closer_than_5_at_the_same_tolerances() {
    let five = paper_with("integrator = \"dopri5\"", "integrator = \"dopri5\"");
    let eight = paper_with("integrator = \"dopri5\"", "integrator = \"dop853\"");
    assert!(matches!(
        eight.integrator,
        deorbit::sim::IntegratorKind::Dop853 { .. }
    ));
    let (a, b) = (
        simulate(&five, |_| {}).unwrap().summary,
        simulate(&eight, |_| {}).unwrap().summary,
    );
    let d = a.design;
    let off = |r: &deorbit::sim::Summary| {
        (r.first_undershoot.unwrap().0 - d.undershoot().unwrap().0).abs() / d.e_ss
    };
    println!(
        "first undershoot off eq. (57): dopri5 {:.2e} e_ss in {} evaluations, dop853 {:.2e} e_ss in {}; free-space tracking error {:.2e} and {:.2e} m",
        off(&a),
        a.rhs_evaluations,
        off(&b),
        b.rhs_evaluations,
        a.max_free_space_tracking_error,
        b.max_free_space_tracking_error
    );
    // Measured: 2.7e-5 and 6.9e-6 e_ss (5,360 and 5,902 evaluations); 2.3e-10 and 1.6e-13 m.
    assert!(b.contact_made && !b.contact_lost);
    assert!(off(&b) < 0.5 * off(&a), "{:e} {:e}", off(&a), off(&b));
    assert!(b.max_free_space_tracking_error < 1e-2 * a.max_free_space_tracking_error);
    assert!(b.momentum_bookkeeping_error < 1e-11);
}
