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

#[test]
fn the_designs_errors_name_their_keys() {
    use deorbit::scenario::{PAPER_PLANAR_TOML, ScenarioError, ScenarioFile};
    let key_of = |from: &str, to: &str| {
        let text = PAPER_PLANAR_TOML.replace(from, to);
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
    };
    assert_eq!(key_of("k_d = 100.0", "k_d = -1.0"), "design.k_d");
    assert_eq!(key_of("zeta_f = 1.0", "zeta_f = 0.0"), "design.zeta_f");
    // Inputs each fine, a derived figure out of range (m_d = k_d / omega_nf^2 overflows): the
    // table.
    assert_eq!(key_of("omega_nf = 0.6", "omega_nf = 1e-200"), "design");
}
