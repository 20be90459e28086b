//! One compiled run: a scenario file is validated and its derived quantities computed once, in
//! `RunModel::compile`, and every run of it shares that model.

use std::path::Path;

use deorbit::sim::{RunModel, Simulation, Step, simulate};

fn assert_send_sync<T: Send + Sync>() {}

#[test]
fn a_run_of_a_file_compiles_it_once() {
    assert_send_sync::<RunModel>();
    let before = RunModel::compilations();
    let mut s = deorbit::scenario::load(Path::new("examples/sampled_control.toml"))
        .unwrap()
        .into_scenario();
    s.duration = 2.0;
    s.trace.interval = Some(0.5);
    let model = deorbit::scenario::compile(s, "short.toml").unwrap();
    assert_eq!(
        RunModel::compilations() - before,
        2,
        "load, then the edited copy"
    );
    // `deorbit simulate`'s path: the stepping engine on the model, its trace attached.
    let mut sim = Simulation::new(&model).unwrap();
    while let Step::Accepted(_) = sim.step().unwrap() {}
    let stepped = sim.summary();
    // The whole-run function and a second engine share the same model.
    let whole = simulate(&model, |_| {}).unwrap();
    assert_eq!(
        RunModel::compilations() - before,
        2,
        "no run compiles again"
    );
    assert_eq!(stepped.steps, whole.summary.steps);
    assert_eq!(stepped.impact_velocity, whole.summary.impact_velocity);
    assert_eq!(whole.trace.data.len(), 5 * whole.trace.columns.len());
    // A scenario handed to the engine directly is compiled once per run.
    let scenario = model.scenario().clone();
    simulate(&scenario, |_| {}).unwrap();
    assert_eq!(RunModel::compilations() - before, 3);
}

#[test]
fn the_model_holds_what_plan_check_and_the_summary_read() {
    let model = deorbit::scenario::paper_planar().unwrap();
    let d = model.design();
    assert_eq!(model.planned_impact_velocity(), d.v_d);
    assert_eq!(model.plan().impact_velocity, d.v_d);
    assert_eq!(model.plan().duration, model.scenario().trajectory.duration);
    assert_eq!(model.controller_config().design, *d);
    assert_eq!(
        model.schema().names(),
        model.scenario().trace_schema().names()
    );
    let r = simulate(&model, |_| {}).unwrap().summary;
    assert_eq!(r.design, *d);
    assert_eq!(r.planned_impact_velocity, d.v_d);
    // The budgets: the default step budget is ten times the fewest steps, at least 1e6.
    assert_eq!(
        model.budget().max_steps,
        deorbit::sim::DEFAULT_MAX_STEPS_FLOOR
    );
}

/// The key a build of the paper's example with `from` replaced by `to` names in its error.
fn key_of(from: &str, to: &str) -> String {
    use deorbit::scenario::{PAPER_PLANAR_TOML, ScenarioError, ScenarioFile};
    let text = PAPER_PLANAR_TOML.replace(from, to);
    assert_ne!(text, PAPER_PLANAR_TOML, "{from} is not in the example");
    match ScenarioFile::parse(&text, "t.toml")
        .unwrap()
        .build(Path::new("."), "t.toml")
    {
        Err(ScenarioError::Invalid { key, message, .. }) => {
            println!("{key}: {message}");
            key
        }
        other => panic!("{to}: expected a key, got {other:?}"),
    }
}

/// Each edit of the paper's example (from, to) and the key its error must name.
fn assert_keys(cases: &[(&str, &str, &str)]) {
    for (from, to, key) in cases {
        assert_eq!(key_of(from, to), *key, "{to}");
    }
}

#[test]
fn the_designs_errors_name_their_keys() {
    assert_keys(&[
        ("k_d = 100.0", "k_d = -1.0", "design.k_d"),
        ("zeta_f = 1.0", "zeta_f = 0.0", "design.zeta_f"),
        // Every input by its key, F_d too (the design writes it `F_d`, the file `f_d`).
        ("f_d = 0.1 ", "f_d = -1.0 ", "design.f_d"),
        ("omega_nf = 0.6", "omega_nf = -0.6", "design.omega_nf"),
        // Inputs each fine, a derived figure out of range (m_d = k_d / omega_nf^2 overflows):
        // the table.
        ("omega_nf = 0.6", "omega_nf = 1e-200", "design"),
    ]);
}

#[test]
fn the_contacts_and_the_targets_errors_name_their_keys() {
    let inertia = "inertia_diag = [50.0, 50.0, 50.0]";
    assert_keys(&[
        ("k_e = 10000.0", "k_e = 0.0", "contact.k_e"),
        ("l0 = 0.1 ", "l0 = -0.1 ", "contact.l0"),
        (
            "l0 = 0.1 ",
            "l0 = 0.1\nhunt_crossley = -1.0 ",
            "contact.hunt_crossley",
        ),
        ("mass = 100.0", "mass = 0.0", "target.mass"),
        (
            inertia,
            "inertia_diag = [50.0, -1.0, 50.0]",
            "target.inertia_diag",
        ),
    ]);
}
