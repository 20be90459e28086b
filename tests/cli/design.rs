//! `deorbit design` against its contract (`docs/outputs.md`).

use serde_json::Value;

use crate::{assert_one_line_error, deorbit, deorbit_ok};

#[test]
fn paper_example_as_json() {
    let out = deorbit_ok(&[
        "design",
        "--zeta-f",
        "1",
        "--omega-nf",
        "0.6",
        "--k-d",
        "100",
        "--k-e",
        "1e4",
        "--f-d",
        "0.1",
        "--json",
    ]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let get = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}"));
    assert!((get("m_d") - 277.78).abs() < 0.01);
    assert!((get("b_d") - 333.33).abs() < 0.01);
    assert!((get("v_d") - 5.94e-6).abs() < 1e-8);
    assert!((get("e_ss") - 9.90e-6).abs() < 1e-8);
    assert!((get("undershoot") - 4.59e-6).abs() < 1e-8);
    assert!((get("v_max") / get("v_d") - 14.72).abs() < 0.01);
    assert_eq!(get("a_c_min"), get("e_ss"));
    assert_eq!(get("k_d"), 100.0);
    for k in ["zeta_c", "omega_nc"] {
        assert!(v[k].is_number());
    }
}

#[test]
fn table_is_the_default_and_overdamped_gives_nulls() {
    let out = deorbit(&["design"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("277.7778") && text.contains("14.72 v_d"),
        "{text}"
    );
    let out = deorbit(&["design", "--zeta-f", "40", "--json"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["undershoot"].is_null() && v["v_max"].is_null());
    assert!(v["zeta_c"].as_f64().unwrap() >= 1.0);
}

#[test]
fn bad_parameters_fail_with_one_line() {
    assert_one_line_error(&deorbit(&["design", "--k-e", "0"]), "invalid k_e");
    assert_one_line_error(&deorbit(&["design", "--zeta-f", "-1"]), "invalid zeta_f");
    assert_one_line_error(&deorbit(&["design", "--f-d", "nan"]), "invalid F_d");
}

#[test]
fn a_full_or_closed_standard_output_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_deorbit"))
        .args(["design", "--json"])
        .stdout(full)
        .output()
        .unwrap();
    assert_one_line_error(&out, "writing to standard output");
    // A reader that closes the pipe at once: no panic, and the run's files are written first.
    let dir = crate::scratch("closed_stdout");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_deorbit"))
        .args(["simulate", "--out", dir.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.join("summary.json").exists() && dir.join("traces.csv").exists());
}

#[test]
fn a_design_whose_figures_underflow_is_refused_at_once() {
    // (It used to hang: the envelope search could not grow its bracket from v_d = 0.)
    let out = deorbit(&["design", "--omega-nf", "1e-200"]);
    assert_one_line_error(&out, "m_d");
}
