//! The URDF loader on arbitrary text, under each root joint: a model or a typed error, never a
//! panic, an abort or a stack overflow; a model that loads has finite, positive inertia.
#![no_main]

use deorbit::kinematics::{ChaserModel, RootJoint};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for root in [RootJoint::Fixed, RootJoint::Planar, RootJoint::Free] {
        if let Ok(model) = ChaserModel::from_urdf_str(text, root) {
            let mass = model.total_mass();
            assert!(mass.is_finite() && mass > 0.0, "total mass {mass}");
            for link in model.link_names() {
                let _ = model.end_effector(link, nalgebra::Isometry3::identity());
            }
        }
    }
});
