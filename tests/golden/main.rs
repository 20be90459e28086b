//! The golden results: every example scenario and the embedded default give, bit for bit, the
//! summaries recorded in `tests/golden/summaries.json` (wall times left out). The default sweep's
//! golden figures (`tests/golden/sweep.json`) take a release build and are checked by
//! `cargo xtask golden`, which also rewrites both files (`--write`) when figures change on
//! purpose.

use std::path::Path;

use deorbit::output::summary_json;
use deorbit::sim::simulate;
use serde_json::Value;

fn summary_of(name: &str) -> Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scenario = if name == "default" {
        deorbit::scenario::paper_planar().unwrap().into_scenario()
    } else {
        deorbit::scenario::load(&root.join("examples").join(format!("{name}.toml")))
            .unwrap()
            .into_scenario()
    };
    scenario.trace.interval = None;
    let mut v = summary_json(&simulate(&scenario, |_| {}).unwrap().summary);
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn every_example_matches_its_golden_summary_bit_for_bit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let golden: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("tests/golden/summaries.json")).unwrap(),
    )
    .unwrap();
    let golden = golden.as_object().unwrap();
    // Every example file has a golden entry (a new example must be recorded).
    for e in std::fs::read_dir(root.join("examples")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            assert!(golden.contains_key(&stem), "no golden summary for {stem}");
        }
    }
    let mut failures = Vec::new();
    for (name, expected) in golden {
        let now = summary_of(name);
        for (k, v) in expected.as_object().unwrap() {
            if now.get(k) != Some(v) {
                failures.push(format!("{name}.{k}: golden {v}, now {:?}", now.get(k)));
            }
        }
        assert_eq!(
            now.as_object().unwrap().len(),
            expected.as_object().unwrap().len(),
            "{name}: the summary's keys changed"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
