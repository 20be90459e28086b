//! The scenario parser and every check `deorbit check` runs (the TOML, the keys, the chaser's
//! URDF and initial pose, the design, the plan, the budgets, the controller's set-up), on
//! arbitrary text with the examples' directory as the base for relative paths: a scenario or a
//! typed error, never a panic, an abort or a hang. A scenario that builds starts a run.
#![no_main]

use std::path::Path;

use deorbit::scenario::ScenarioFile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(file) = ScenarioFile::parse(text, "fuzz.toml") else {
        return;
    };
    let Ok(scenario) = file.build(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../examples")
            .as_path(),
        "fuzz.toml",
    ) else {
        return;
    };
    // What `check` accepts, `simulate` sets up: the engine's own set-up must not refuse it.
    if let Err(e) = deorbit::sim::Simulation::new(&scenario) {
        panic!("check accepted the scenario but the run's set-up failed: {e}");
    }
});
