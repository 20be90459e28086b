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

/// `--push-angle-deg` adds what the push asks of the friction: `tan(theta)` in steady state for
/// `k_t = k_e`, that over `e_u / e_ss` at the first undershoot; its flags are checked before
/// anything is printed.
#[test]
fn a_push_angle_gives_the_friction_demand_and_bad_flags_are_one_line_errors() {
    let out = deorbit_ok(&["design", "--push-angle-deg", "10", "--json"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = &v["friction"];
    let tan = 10f64.to_radians().tan();
    let dip = v["undershoot"].as_f64().unwrap() / v["e_ss"].as_f64().unwrap();
    assert!((f["demand_steady"].as_f64().unwrap() - tan).abs() < 1e-12);
    assert!((f["demand_peak"].as_f64().unwrap() - tan / dip).abs() < 1e-12);
    assert!(deorbit_ok(&["design", "--json"]).stdout.len() < out.stdout.len());
    let table = deorbit_ok(&["design", "--push-angle-deg", "10", "--mu-s", "0.3"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("0.3801 at the first undershoot"), "{text}");
    assert!(
        text.contains("warning: mu_s = 0.3 is under 1.5 times"),
        "{text}"
    );
    for (bad, says) in [
        (vec!["--mu-s", "0.3"], "need --push-angle-deg"),
        (vec!["--push-angle-deg", "50"], "outside [-45, 45]"),
        (vec!["--push-angle-deg", "10", "--k-t", "0"], "--k-t 0"),
        (vec!["--push-angle-deg", "10", "--mu-s", "-1"], "--mu-s -1"),
    ] {
        let mut args = vec!["design"];
        args.extend(bad);
        let o = deorbit(&args);
        assert!(o.stdout.is_empty(), "nothing printed before the error");
        assert_one_line_error(&o, says);
    }
}

/// `check` says what the planned push asks of the friction against `contact.mu_s`, before any
/// run: the slippery example is warned about, the stuck one is not; an aligned, frictionless
/// scenario says nothing of friction.
#[test]
fn check_gives_the_friction_demand_against_mu_s() {
    let check = |file: &str| {
        let o = deorbit_ok(&["check", file]);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let slides = check("examples/ur5_friction_slides.toml");
    assert!(
        slides.contains("asks |f_t| / F_n = 0.1763 in steady state and 0.3801"),
        "{slides}"
    );
    assert!(slides.contains("touches down sliding"), "{slides}");
    assert!(
        slides.contains("warning: contact.mu_s = 0.1 is under 1.5 times"),
        "{slides}"
    );
    let stuck = check("examples/ur5_friction_stuck.toml");
    assert!(
        stuck.contains("contact.mu_s = 0.6: 1.578 times the peak"),
        "{stuck}"
    );
    assert!(!stuck.contains("warning"), "{stuck}");
    assert!(!check("examples/paper_planar.toml").contains("friction"));
}

/// `design --robust`: a small set over the paper's example writes its files all at once and
/// prints the two designs and their certificates; without `--out`, or with a set the library
/// refuses, it prints one line naming what is wrong and writes nothing.
#[test]
fn design_robust_writes_its_outputs_and_refuses_by_key() {
    let dir = crate::scratch("design_robust");
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper_planar.toml");
    let set = dir.join("set.toml");
    let body = format!(
        "scenario = {:?}\n[uncertain]\n\"contact.k_e\" = {{ scale = [0.8, 1.2] }}\n\
         impact_velocity = {{ ratio = [0.8, 1.2] }}\n[design]\nimpact_velocity = [1e-6, 2e-5]\n",
        scenario.display().to_string()
    );
    std::fs::write(&set, &body).unwrap();
    let out = dir.join("out");
    let o = deorbit_ok(&[
        "design",
        "--robust",
        set.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--samples",
        "2",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("robust design over 2 uncertain quantities"),
        "{text}"
    );
    assert!(text.contains("too few for a certificate"), "{text}");
    for f in [
        "robust.json",
        "margins.svg",
        "margins.png",
        "robust_scenario.toml",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("robust.json")).unwrap()).unwrap();
    assert_eq!(json["robust"]["runs"], 4 + 2);
    assert!(json["version"].as_str().unwrap().starts_with("deorbit "));
    // The robust scenario runs as it is.
    deorbit_ok(&["check", out.join("robust_scenario.toml").to_str().unwrap()]);
    let refused = |args: &[&str], says: &str| {
        let o = deorbit(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    };
    refused(
        &["design", "--robust", set.to_str().unwrap()],
        "--robust needs --out",
    );
    let o = out.to_str().unwrap();
    let set_path = set.to_str().unwrap();
    refused(
        &["design", "--robust", set_path, "--out", o, "--shard", "0/2"],
        "--shard 0/2: give K/N with 1 <= K <= N",
    );
    refused(
        &["design", "--robust", set_path, "--out", o, "--slurm"],
        "--slurm needs --shards N",
    );
    refused(
        &["design", "--robust", set_path, "--out", o, "--merge", o],
        "shard.json",
    );
    std::fs::write(&set, format!("{body}[requirements]\ncontact_by = 5.0\n")).unwrap();
    let none = dir.join("none");
    refused(
        &[
            "design",
            "--robust",
            set.to_str().unwrap(),
            "--out",
            none.to_str().unwrap(),
        ],
        "requirements.contact_by: 5 s",
    );
    assert!(!none.exists());
}
