//! The state file of `deorbit inspect --state` on arbitrary text, evaluated on a planar and a
//! free-floating chaser: the figures (all finite) or a typed error, never a panic or an abort.
#![no_main]

use std::sync::OnceLock;

use deorbit::kinematics::{ChaserModel, EndEffector, RootJoint};
use deorbit::state::StateFile;
use libfuzzer_sys::fuzz_target;

fn chasers() -> &'static [(ChaserModel, EndEffector)] {
    static CHASERS: OnceLock<Vec<(ChaserModel, EndEffector)>> = OnceLock::new();
    CHASERS.get_or_init(|| {
        [
            ("planar_table1", RootJoint::Planar, "end_effector"),
            ("ur5_on_base", RootJoint::Free, "tool0"),
        ]
        .into_iter()
        .map(|(name, root, ee)| {
            let model = deorbit::scenario::builtin_model(name, root).expect("built-in model");
            let ee = model
                .end_effector(ee, nalgebra::Isometry3::identity())
                .expect("end-effector link");
            (model, ee)
        })
        .collect()
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(state) = StateFile::parse(text, "state.json") else {
        return;
    };
    for (model, ee) in chasers() {
        if let Ok(out) = state.evaluate(model, ee, "state.json") {
            let printed = out.to_string();
            assert!(
                !printed.contains("null"),
                "a figure is not finite: {printed}"
            );
        }
    }
});
