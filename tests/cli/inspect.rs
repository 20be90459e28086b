//! `deorbit inspect` against its contract (`docs/outputs.md`).

use serde_json::Value;

use crate::{assert_one_line_error, deorbit, deorbit_ok, scratch};

const TABLE1: &str = "models/planar_table1.urdf";

#[test]
fn summary_has_the_contract_fields() {
    let out = deorbit_ok(&INSPECT_TABLE1);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["schema_version"], 1);
    assert_eq!(v["root"], "planar");
    assert_eq!(
        v["joints"],
        serde_json::json!(["joint1", "joint2", "joint3"])
    );
    assert_eq!(v["links"].as_array().unwrap().len(), 5);
    assert_eq!(v["total_mass"], 550.0);
    assert_eq!((v["nq"].as_u64(), v["nv"].as_u64()), (Some(6), Some(6)));
}

#[test]
fn state_fields_are_consistent() {
    let dir = scratch("inspect_state");
    let state = dir.join("state.json");
    std::fs::write(
        &state,
        r#"{"q": [-2.0, 0.05, 0.0, 1.2, -1.0, 0.5], "u": [0.01, 0.0, 0.02, 0.1, 0.0, 0.0], "tau": [1.0, 0.0, 0.0], "base_wrench": [0.0, 2.0, 0.0]}"#,
    )
    .unwrap();
    let out = deorbit_ok(&inspect_state(&state));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "nq",
        "nv",
        "H",
        "c",
        "J_v",
        "J_dot_u",
        "ee_position",
        "ee_quaternion_wxyz",
        "com",
        "linear_momentum",
        "angular_momentum",
        "kinetic_energy",
        "u_dot",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    let h: Vec<Vec<f64>> = serde_json::from_value(v["H"].clone()).unwrap();
    let c: Vec<f64> = serde_json::from_value(v["c"].clone()).unwrap();
    let ud: Vec<f64> = serde_json::from_value(v["u_dot"].clone()).unwrap();
    let u = [0.01, 0.0, 0.02, 0.1, 0.0, 0.0];
    let q_force = [0.0, 2.0, 0.0, 1.0, 0.0, 0.0];
    // H u_dot + c = Q and T = u^T H u / 2, from the printed numbers alone.
    for r in 0..6 {
        let lhs: f64 = (0..6).map(|k| h[r][k] * ud[k]).sum::<f64>() + c[r];
        assert!((lhs - q_force[r]).abs() < 1e-9, "row {r}: {lhs}");
    }
    let t: f64 = 0.5
        * (0..6)
            .map(|r| (0..6).map(|k| u[r] * h[r][k] * u[k]).sum::<f64>())
            .sum::<f64>();
    assert!((t - v["kinetic_energy"].as_f64().unwrap()).abs() < 1e-12);
    assert_eq!(v["J_v"].as_array().unwrap().len(), 6);
    let quat: Vec<f64> = serde_json::from_value(v["ee_quaternion_wxyz"].clone()).unwrap();
    assert!((quat.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn error_paths_print_one_line_and_fail() {
    assert_one_line_error(
        &deorbit(&["inspect", "--urdf", "missing.urdf", "--root", "free"]),
        "cannot read URDF file",
    );
    assert_one_line_error(
        &deorbit(&[
            "inspect",
            "--urdf",
            "models/example-robot-data/ur5_robot.urdf",
            "--root",
            "planar",
        ]),
        "does not move in the x-y plane",
    );
    assert_one_line_error(
        &deorbit(&[
            "inspect", "--urdf", TABLE1, "--root", "free", "--ee", "nope",
        ]),
        "no link named 'nope'",
    );
    let dir = scratch("inspect_errors");
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name=\"x\"><link name=").unwrap();
    assert_one_line_error(
        &deorbit(&["inspect", "--urdf", bad.to_str().unwrap(), "--root", "free"]),
        "could not be parsed",
    );
}

/// `inspect` of the Table I chaser on its planar root.
const INSPECT_TABLE1: [&str; 7] = [
    "inspect",
    "--urdf",
    TABLE1,
    "--root",
    "planar",
    "--ee",
    "end_effector",
];

/// The same at the state file `state`.
fn inspect_state(state: &std::path::Path) -> Vec<&str> {
    let mut args = INSPECT_TABLE1.to_vec();
    args.extend(["--state", state.to_str().unwrap()]);
    args
}

#[test]
fn bad_state_files_print_one_line_and_fail() {
    let dir = scratch("inspect_state_errors");
    let state = dir.join("state.json");
    for (text, expected) in [
        (
            r#"{"q": [0.0], "u": [0.0]}"#,
            "configuration q has 1 entries",
        ),
        (
            r#"{"q": [0,0,0,0,0,0], "u": [0,0,0,0,0,0], "extra": 1}"#,
            "unknown field",
        ),
        (
            r#"{"q": [0,0,0,0,0,0], "u": [0,0,0,0,0,0], "tau": [1]}"#,
            "tau has 1 entries",
        ),
    ] {
        std::fs::write(&state, text).unwrap();
        assert_one_line_error(&deorbit(&inspect_state(&state)), expected);
    }
}

#[test]
fn built_in_and_scenario_chasers_can_be_inspected() {
    // A built-in model agrees with the same chaser loaded from its URDF.
    let builtin: Value = serde_json::from_slice(
        &deorbit_ok(&["inspect", "--model", "planar_table1", "--root", "planar"]).stdout,
    )
    .unwrap();
    let urdf: Value = serde_json::from_slice(
        &deorbit_ok(&["inspect", "--urdf", TABLE1, "--root", "planar"]).stdout,
    )
    .unwrap();
    assert_eq!(builtin["total_mass"], urdf["total_mass"]);
    assert_eq!(builtin["nv"], urdf["nv"]);
    // A scenario's composed chaser (a UR5 mounted on a spacecraft base): 12 velocities, and its
    // end-effector frame (with the tool offset) at a state.
    let v: Value = serde_json::from_slice(
        &deorbit_ok(&["inspect", "--scenario", "examples/ur5_spatial.toml"]).stdout,
    )
    .unwrap();
    assert_eq!(
        (v["root"].as_str(), v["nv"].as_u64()),
        (Some("free"), Some(12))
    );
    let dir = scratch("inspect_scenario");
    let state = dir.join("state.json");
    let q = "[0,0,0,1,0,0,0,0,-1.5,1.5,0,0,0]";
    std::fs::write(
        &state,
        format!(r#"{{"q": {q}, "u": [0,0,0,0,0,0,0,0,0,0,0,0]}}"#),
    )
    .unwrap();
    let s: Value = serde_json::from_slice(
        &deorbit_ok(&[
            "inspect",
            "--scenario",
            "examples/ur5_spatial.toml",
            "--state",
            state.to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    assert_eq!(
        s["J_v"].as_array().unwrap()[0].as_array().unwrap().len(),
        12
    );
    // Errors name the flag.
    assert_one_line_error(
        &deorbit(&["inspect", "--model", "nope", "--root", "free"]),
        "--model: unknown built-in model 'nope'",
    );
    assert_one_line_error(&deorbit(&["inspect", "--model", "ur5_on_base"]), "--root");
}
