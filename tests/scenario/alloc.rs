//! Stepping allocates nothing after set-up: sampled control with delay and noise, the
//! streaming CSV writer, and continuous control, each over thousands of steps.

use deorbit::output::TraceFile;
use deorbit::sim::{NoiseOptions, Simulation, Step};

use crate::counting_alloc::allocations;

fn steps_allocate(scenario: &deorbit::sim::Scenario, warm_up: usize, measured: usize) -> usize {
    let dir = std::env::temp_dir().join(format!("deorbit-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut file = TraceFile::create(&dir.join(format!("{}.csv", scenario.name))).unwrap();
    let count = {
        let mut sim = Simulation::new(scenario).unwrap();
        sim.set_trace_sink(0.001, Box::new(&mut file)).unwrap();
        for _ in 0..warm_up {
            assert!(matches!(sim.step().unwrap(), Step::Accepted(_)));
        }
        let n = allocations(|| {
            for _ in 0..measured {
                assert!(matches!(sim.step().unwrap(), Step::Accepted(_)));
            }
        });
        assert!(sim.trace_rows() > measured / 2, "rows {}", sim.trace_rows());
        n
    };
    drop(file);
    let _ = std::fs::remove_dir_all(&dir);
    count
}

#[test]
fn sampled_control_with_delay_noise_and_streamed_trace_does_not_allocate() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = deorbit::scenario::load(&root.join("examples/sampled_control.toml"))
        .unwrap()
        .into_scenario();
    assert!(s.controller.period.is_some() && s.controller.delay_periods > 0);
    s.controller.noise = NoiseOptions {
        force: 1e-9,
        position: 1e-9,
        attitude: 1e-9,
        velocity: 1e-9,
        angular_velocity: 1e-9,
        seed: 3,
    };
    assert_eq!(steps_allocate(&s, 200, 3000), 0);
}

#[test]
fn continuous_control_steps_do_not_allocate() {
    let s = deorbit::scenario::paper_planar().unwrap().into_scenario();
    // Through onset (about step 600 of 860) and the first contact periods.
    assert_eq!(steps_allocate(&s, 50, 700), 0);
}
