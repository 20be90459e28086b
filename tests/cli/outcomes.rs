//! Issue 27, class 5: outcomes in orbit that make physical sense. A target that falls below the
//! entry altitude ends the run there; one whose perigee is below it "enters within this orbit";
//! one that starts below it, and inputs whose figures could not be finite, are refused by key.

use super::{assert_one_line_error, deorbit, deorbit_ok, scratch};

const LEO: &str = include_str!("../../examples/leo_deorbit.toml");

/// The LEO example on a 90 x 300 km orbit (no J2, so that two-body motion is the reference),
/// starting at true anomaly `nu` degrees, pushing with `f_d` N for `duration` s.
fn eccentric(dir: &std::path::Path, name: &str, nu: f64, f_d: f64, duration: f64) -> String {
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models/");
    let text = LEO
        .replace("\"../models/", &format!("\"{models}"))
        .replace(
            "altitude = 800e3",
            "altitude = 195e3\neccentricity = 0.015974\n#",
        )
        .replace(
            "true_anomaly_deg = 0.0",
            &format!("true_anomaly_deg = {nu:?}"),
        )
        .replace("j2 = true", "j2 = false")
        .replace("f_d = 2.02", &format!("f_d = {f_d:?}"))
        .replace("duration = 6750.0", &format!("duration = {duration:?}"));
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn orbit_of(out: &std::path::Path) -> serde_json::Value {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["orbit"].clone()
}

/// Two-body time from true anomaly -60 deg down to 100 km on this orbit (a = R + 195 km,
/// e = 0.015974, WGS84 R and mu): the crossing is at nu = -25.6006 deg, 495.092 s later
/// (Kepler's equation, computed independently of the engine).
const KEPLER_ENTRY_TIME: f64 = 495.092;

#[test]
fn a_target_that_falls_below_the_entry_altitude_ends_the_run_there() {
    let dir = scratch("outcome_entry");
    // A 2 mN push changes the orbit by 9 mm/s: the fall is two-body motion.
    let p = eccentric(&dir, "entry.toml", -60.0, 0.002, 1000.0);
    let out = dir.join("out");
    let run = deorbit_ok(&["simulate", &p, "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(
        text.contains("the target entered the atmosphere at t = 495."),
        "{text}"
    );
    let o = orbit_of(&out);
    let t = o["entered_at"].as_f64().unwrap();
    // Detected at the end of the step that crosses it (steps of a fraction of a second here).
    assert!((t - KEPLER_ENTRY_TIME).abs() < 0.5, "entered at {t} s");
    assert_eq!(o["entry_altitude"].as_f64(), Some(100e3));
    assert_eq!(o["enters_within_this_orbit"], true);
}

#[test]
fn a_perigee_below_the_entry_altitude_enters_within_this_orbit_without_stopping_the_push() {
    let dir = scratch("outcome_within");
    let p = eccentric(&dir, "within.toml", 180.0, 0.002, 100.0);
    let out = dir.join("out");
    let run = deorbit_ok(&["simulate", &p, "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(text.contains("enters within this orbit"), "{text}");
    assert!(!text.contains("within the 5-year"), "{text}");
    let o = orbit_of(&out);
    assert_eq!(o["entered_at"], serde_json::Value::Null);
    assert_eq!(o["enters_within_this_orbit"], true);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["end_time"].as_f64(), Some(100.0));
}

#[test]
fn a_target_below_the_entry_altitude_and_unphysical_figures_are_refused_by_key() {
    let dir = scratch("outcome_refused");
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models/");
    let leo = LEO.replace("\"../models/", &format!("\"{models}"));
    for (from, to, key) in [
        (
            "altitude = 800e3",
            "altitude = 1.0\n#",
            "orbit.entry_altitude: 100.000 km: the target starts below it, at 0.001 km",
        ),
        (
            "thruster_isp = 220.0",
            "thruster_isp = 1e-300",
            "orbit.thruster_isp: 1e-300 s is outside [10, 100000] s",
        ),
        (
            "target_drag_area = 1.0",
            "target_drag_area = 1e-30",
            "orbit.target_drag_area: 1e-30 m^2 is outside",
        ),
        (
            "target_drag_coefficient = 2.2",
            "target_drag_coefficient = 1e9",
            "orbit.target_drag_coefficient",
        ),
    ] {
        let p = dir.join("s.toml");
        std::fs::write(&p, leo.replace(from, to)).unwrap();
        assert_one_line_error(&deorbit(&["check", p.to_str().unwrap()]), key);
    }
}

#[test]
fn a_steady_state_force_far_from_the_design_is_a_warning_naming_its_cause() {
    let dir = scratch("outcome_steady_force");
    let p = dir.join("s.toml");
    // The controller believes the target ten times heavier than it is.
    let text = deorbit::scenario::PAPER_PLANAR_TOML.replace(
        "[controller.posture]",
        "[controller]\ntarget_mass_estimate = 1000.0\n\n[controller.posture]",
    );
    std::fs::write(&p, text).unwrap();
    let s = super::simulate_summary(&p, &dir.join("out"));
    let f = s["steady_state_force"].as_f64().unwrap();
    assert!((0.25..0.35).contains(&(f / 9.90099e-2)), "{f}");
    let w = s["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(w.contains("from the designed 9.9010e-2 N"), "{w}");
    assert!(w.ends_with("controller.target_mass_estimate"), "{w}");
}

/// The mission sizer says what stopped it: on the LEO example a one-day push would take the
/// perigee below the ground, so it stops where the perigee reaches the entry altitude (about
/// 5.1 h in), says so, and writes `stopped_by = "entry"`; a horizon too short says that instead.
#[test]
fn the_mission_sizer_says_what_stopped_it() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/leo_deorbit.toml");
    let text = deorbit_ok(&["mission", p, "--duration", "86400"]).stdout;
    let text = String::from_utf8_lossy(&text);
    assert!(
        text.contains("ENTERS BEFORE THE GOAL: the perigee fell to the entry altitude (100.0 km, orbit.entry_altitude)"),
        "{text}"
    );
    assert!(!text.contains("GOAL NOT REACHED"), "{text}");
    let json = deorbit_ok(&["mission", p, "--duration", "86400", "--json"]).stdout;
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["stopped_by"], "entry");
    assert_eq!(v["reached"], false);
    let perigee = v["final"]["perigee_altitude"].as_f64().unwrap();
    assert!((perigee - 100e3).abs() < 100.0, "{perigee}");
    let push = v["push_time"].as_f64().unwrap();
    assert!(push > 4.0 * 3600.0 && push < 6.0 * 3600.0, "{push}");
    let short = deorbit_ok(&["mission", p, "--duration", "86400", "--max-days", "0.1"]).stdout;
    let short = String::from_utf8_lossy(&short);
    assert!(
        short.contains("GOAL NOT REACHED within 0.1 days (--max-days)"),
        "{short}"
    );
    let goal = deorbit_ok(&["mission", p, "--json"]).stdout;
    let goal: serde_json::Value = serde_json::from_slice(&goal).unwrap();
    assert_eq!(goal["stopped_by"], "goal");
}
