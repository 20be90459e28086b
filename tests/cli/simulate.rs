//! `deorbit simulate`, `check`-style scenario errors, and the TOML round trip.

use serde_json::Value;

use crate::{assert_one_line_error, deorbit, deorbit_ok, scratch};

#[test]
fn default_run_writes_the_contract_outputs() {
    let dir = scratch("simulate_default");
    let out = deorbit_ok(&["simulate", "--out", dir.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("contact kept"), "{text}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "schema_version",
        "m_d",
        "b_d",
        "zeta_c",
        "omega_nc",
        "v_d",
        "e_ss",
        "v_max",
        "contact_onset_time",
        "impact_velocity",
        "first_undershoot",
        "contact_lost",
        "contact_losses",
        "steady_state_error",
        "steady_state_force",
        "peak_joint_torques",
        "peak_base_force",
        "peak_base_torque",
        "target_final_velocity",
        "wall_time_s",
        "contact_made",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(v["schema_version"], 3);
    assert_eq!(v["warnings"], serde_json::json!([]));
    assert_eq!(v["trace_schema_version"], 1);
    assert_eq!(v["contact_lost"], false);
    assert_eq!(v["peak_joint_torques"].as_array().unwrap().len(), 3);
    assert_eq!(v["peak_base_force"].as_array().unwrap().len(), 3);
    let csv = std::fs::read_to_string(dir.join("traces.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,contact_error,contact_error_rate,f_ext,f_des,ee_velocity_n,target_velocity_n,in_contact,tau_1,tau_2,tau_3,base_force_x,base_force_y,base_force_z,base_torque_x,base_torque_y,base_torque_z"), "{header}");
    for f in [
        "fig4a_contact.png",
        "fig4a_contact.svg",
        "fig4b_joint_torques.png",
        "fig4c_base_wrench.svg",
        "approach.png",
        "actuation.png",
    ] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 1000, "{f}");
    }
    // No temporary files left behind.
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp"))
    );
}

#[test]
fn a_refused_scenario_writes_nothing_and_names_the_key_and_line() {
    let dir = scratch("simulate_bad");
    let scen = dir.join("bad.toml");
    let text = std::fs::read_to_string("examples/paper_planar.toml")
        .unwrap()
        .replace("k_d = 100.0", "k_d = 100.0\nkd_typo = 3");
    std::fs::write(&scen, text).unwrap();
    let out_dir = dir.join("out");
    let out = deorbit(&[
        "simulate",
        scen.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_one_line_error(&out, "kd_typo");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 33"), "{err}");
    assert!(!out_dir.exists(), "a refused scenario must write nothing");
    // A missing required key says which.
    let text = std::fs::read_to_string("examples/paper_planar.toml")
        .unwrap()
        .replace("mass = 100.0\n", "");
    std::fs::write(&scen, text).unwrap();
    assert_one_line_error(
        &deorbit(&[
            "simulate",
            scen.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]),
        "missing field `mass`",
    );
    // A bad value names the key.
    let text = std::fs::read_to_string("examples/paper_planar.toml")
        .unwrap()
        .replace("k_e = 10000.0", "k_e = -1.0");
    std::fs::write(&scen, text).unwrap();
    assert_one_line_error(
        &deorbit(&[
            "simulate",
            scen.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]),
        "contact.k_e",
    );
    assert_one_line_error(
        &deorbit(&["simulate", "no/such/file.toml"]),
        "no/such/file.toml",
    );
    assert!(!out_dir.exists());
}

#[test]
fn a_tumbling_target_runs_from_its_example_file() {
    let dir = scratch("simulate_moving_target");
    deorbit_ok(&[
        "simulate",
        "examples/moving_target.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["contact_made"], true);
    assert_eq!(v["contact_lost"], false);
    assert_eq!(v["peak_joint_torques"].as_array().unwrap().len(), 6);
    // Free target pushed off-centre: it turns away from its own tumbling.
    assert!(v["target_attitude_disturbance"].as_f64().unwrap() > 1e-3);
    // A bad target model is refused, naming the key.
    let scen = dir.join("bad_model.toml");
    let text = std::fs::read_to_string("examples/moving_target.toml")
        .unwrap()
        .replace(
            "[simulation]",
            "[controller]\ntarget_attitude_model = \"wobbly\"\n\n[simulation]",
        )
        .replace(
            "../models/",
            &format!("{}/models/", env!("CARGO_MANIFEST_DIR")),
        );
    std::fs::write(&scen, text).unwrap();
    assert_one_line_error(
        &deorbit(&["check", scen.to_str().unwrap()]),
        "target_attitude_model",
    );
}

#[test]
fn an_impact_outside_the_envelope_is_a_warning_in_the_summary_and_the_output() {
    // The paper's example planned to meet the target at 1.2 v_max (v_max = 8.7436e-5 m/s).
    let dir = scratch("warning_run");
    let text = deorbit::scenario::PAPER_PLANAR_TOML.replace(
        "duration = 100.0                 # T (s)",
        "impact_velocity = 1.05e-4\nduration = 100.0                 # T (s)",
    );
    let scenario = dir.join("fast.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("out");
    let run = super::deorbit_ok(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("warning: the planned impact velocity 1.0500e-4 m/s is outside the contact-retention envelope (0, 8.7436e-5] m/s"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_eq!(v["contact_lost"], true);
    let check = super::deorbit_ok(&["check", scenario.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&check.stdout)
            .contains("warning: trajectory.impact_velocity = 1.0500e-4 m/s is outside")
    );
}

/// A short run of the paper's example (to 101 s), with or without a trace, as a scenario file.
/// A disk that fills while the trace is written (a file-size limit: `write` fails with EFBIG,
/// SIGXFSZ ignored): the trace writer's thread reports it, the run stops with one line naming
/// traces.csv, and nothing of the run is left in the folder.
#[test]
fn a_trace_write_that_fails_mid_run_stops_the_run_and_leaves_nothing() {
    let dir = scratch("trace_efbig");
    let out = dir.join("out");
    let scenario = short_paper(&dir, true);
    let script = format!(
        "trap '' XFSZ; ulimit -f 64; exec '{}' simulate '{scenario}' --out '{}'",
        env!("CARGO_BIN_EXE_deorbit"),
        out.display()
    );
    let fail = std::process::Command::new("bash")
        .args(["-c", &script])
        .output()
        .expect("run bash");
    super::assert_one_line_error(&fail, "traces.csv");
    assert!(!out.exists() || names(&out).is_empty(), "{:?}", names(&out));
    let left: Vec<String> = names(&dir)
        .into_iter()
        .filter(|n| n != "traced.toml")
        .collect();
    assert!(left.iter().all(|n| n == "out"), "left behind: {left:?}");
}

fn short_paper(dir: &std::path::Path, trace: bool) -> String {
    let mut text =
        deorbit::scenario::PAPER_PLANAR_TOML.replace("duration = 130.0", "duration = 101.0");
    if !trace {
        text = text.replace("trace_interval = 0.01", "trace_interval = 0.0");
    }
    let p = dir.join(if trace {
        "traced.toml"
    } else {
        "untraced.toml"
    });
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_second_run_replaces_what_the_first_wrote_and_nothing_else() {
    let dir = scratch("rundir_replace");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    super::deorbit_ok(&["simulate", &short_paper(&dir, true), "--out", o]);
    assert!(out.join("traces.csv").exists() && out.join("fig4a_contact.png").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // Without a trace the second run writes only summary.json: the first run's trace and plots
    // go (the manifest lists them), the user's file stays.
    super::deorbit_ok(&["simulate", &short_paper(&dir, false), "--out", o]);
    assert_eq!(
        names(&out),
        [
            "manifest.json",
            "notes.txt",
            "scenario.toml",
            "summary.json"
        ]
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        m["files"],
        serde_json::json!(["scenario.toml", "summary.json"])
    );
}

#[test]
fn a_failed_write_leaves_the_folder_as_it_was_and_no_temporary_files() {
    let dir = scratch("rundir_failure");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    super::deorbit_ok(&["simulate", &short_paper(&dir, false), "--out", o]);
    let before = std::fs::read(out.join("summary.json")).unwrap();
    // A folder where the run's trace would go: the run fails before anything moves.
    std::fs::create_dir(out.join("traces.csv")).unwrap();
    let fail = super::deorbit(&["simulate", &short_paper(&dir, true), "--out", o]);
    super::assert_one_line_error(&fail, "traces.csv");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    assert_eq!(
        names(&out),
        [
            "manifest.json",
            "scenario.toml",
            "summary.json",
            "traces.csv"
        ]
    );
}

#[test]
fn the_resolved_scenario_beside_the_outputs_reruns_the_same_run() {
    let dir = scratch("rundir_copy");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let root = env!("CARGO_MANIFEST_DIR");
    let example = format!("{root}/examples/ur5_spatial.toml");
    let text = std::fs::read_to_string(&example)
        .unwrap()
        .replace("duration = 45.0", "duration = 2.0")
        .replace("\"../models", &format!("\"{root}/examples/../models"));
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, &text).unwrap();
    super::deorbit_ok(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    let copy = a.join("scenario.toml");
    let copied = std::fs::read_to_string(&copy).unwrap();
    assert!(copied.contains(&format!("{root}/models")), "{copied}");
    // Run from the copy, in another folder: the same summary.
    super::deorbit_ok(&[
        "simulate",
        copy.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    let strip = |p: std::path::PathBuf| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    assert_eq!(strip(a.join("summary.json")), strip(b.join("summary.json")));
}

#[test]
fn a_locked_folder_or_a_file_as_out_is_refused_before_the_run() {
    let dir = scratch("rundir_lock");
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    let lock = std::fs::File::open(&out).unwrap();
    lock.lock().unwrap();
    let busy = super::deorbit(&["simulate", "--out", out.to_str().unwrap()]);
    super::assert_one_line_error(&busy, "another deorbit run is writing to this folder");
    drop(lock);
    assert_eq!(names(&out), Vec::<String>::new());
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let not_dir = super::deorbit(&["simulate", "--out", file.to_str().unwrap()]);
    super::assert_one_line_error(&not_dir, "is not a folder");
}

/// Without the `replay` feature, asking for a replay says how to get one, before the run.
#[cfg(not(feature = "replay"))]
#[test]
fn a_replay_without_the_feature_says_how_to_build_it() {
    let dir = scratch("no_replay_feature");
    let out = dir.join("out");
    let o = deorbit(&["simulate", "--out", out.to_str().unwrap(), "--replay"]);
    assert_one_line_error(&o, "--features replay");
    assert!(!out.join("summary.json").exists());
    let o = deorbit(&["replay", out.to_str().unwrap()]);
    assert_one_line_error(&o, "--features replay");
    // The default run writes no replay and does not mention it.
    let o = deorbit_ok(&["simulate", "--out", out.to_str().unwrap()]);
    assert!(!out.join("replay.rrd").exists());
    assert!(!String::from_utf8_lossy(&o.stdout).contains("replay.rrd"));
}

#[test]
fn a_users_own_scenario_in_the_output_folder_is_never_replaced() {
    let dir = scratch("rundir_foreign");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The user keeps their commented scenario in the folder and runs it into the same folder.
    let mine = out.join("scenario.toml");
    let text = format!(
        "# my notes\n{}",
        std::fs::read_to_string(short_paper(&dir, false)).unwrap()
    );
    std::fs::write(&mine, &text).unwrap();
    let o = out.to_str().unwrap();
    let fail = super::deorbit(&["simulate", mine.to_str().unwrap(), "--out", o]);
    super::assert_one_line_error(&fail, "scenario.toml: was not written by deorbit");
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), text);
    assert_eq!(names(&out), ["scenario.toml"]);
    // Into another folder it runs; the copy there is deorbit's, and a rerun into it replaces it.
    let other = dir.join("runs");
    let r = other.to_str().unwrap();
    super::deorbit_ok(&["simulate", mine.to_str().unwrap(), "--out", r]);
    let copy = other.join("scenario.toml");
    super::deorbit_ok(&["simulate", copy.to_str().unwrap(), "--out", r]);
}

/// Issue 27, class 4: a model-error study whose closed loop is unstable is not blamed on the
/// integrator; a ten times smaller step diverges at the same moment, as the message says.
#[test]
fn a_closed_loop_divergence_names_the_settings_that_change_the_loop() {
    let dir = scratch("closed_loop_divergence");
    let paper = deorbit::scenario::PAPER_PLANAR_TOML.replace(
        "[controller.posture]",
        "[controller]\nmass_scale = 2.0\n\n[controller.posture]",
    );
    let mut times = Vec::new();
    for (name, text) in [
        ("default.toml", paper.clone()),
        (
            "small_step.toml",
            paper.replace(
                "integrator = \"dopri5\"",
                "integrator = \"dopri5\"\nmax_step = 0.001",
            ),
        ),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let out = dir.join(name.replace(".toml", ""));
        let fail = super::deorbit(&[
            "simulate",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        super::assert_one_line_error(
            &fail,
            "the closed loop is likely unstable rather than the integration",
        );
        let err = String::from_utf8_lossy(&fail.stderr).to_string();
        assert!(
            err.trim_end()
                .ends_with("designed loop: controller.mass_scale"),
            "{err}"
        );
        assert!(!err.contains("reduce simulation.dt"), "{err}");
        let t: f64 = err
            .split("at t = ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        times.push(t);
    }
    assert!((times[0] - times[1]).abs() < 1e-3, "{times:?}");
}

/// Issue 27, class 6: `plot` and `plan` write as `simulate` does: under the folder's lock,
/// staged, moved in beside the run's files and listed in its manifest.
#[test]
fn plot_and_plan_honour_the_lock_and_add_to_the_runs_manifest() {
    let dir = scratch("rundir_plot_plan");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    super::deorbit_ok(&["simulate", &short_paper(&dir, true), "--out", o]);
    let traces = out.join("traces.csv");
    let t = traces.to_str().unwrap();
    let lock = std::fs::File::open(&out).unwrap();
    lock.lock().unwrap();
    for args in [vec!["plot", t], vec!["plan", "--out", o]] {
        let busy = super::deorbit(&args);
        super::assert_one_line_error(&busy, "another deorbit run is writing to this folder");
    }
    drop(lock);
    let before = names(&out);
    std::fs::remove_file(out.join("fig4a_contact.png")).unwrap();
    super::deorbit_ok(&["plot", t]);
    super::deorbit_ok(&["plan", "--out", o]);
    let mut after = names(&out);
    assert!(after.contains(&"fig4a_contact.png".to_string()));
    after.retain(|n| !n.starts_with("plan"));
    assert_eq!(after, before);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let listed: Vec<&str> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    assert!(
        listed.contains(&"plan.csv") && listed.contains(&"summary.json"),
        "{listed:?}"
    );
    assert_eq!(m["run"], "paper_planar");
    // The next run into the folder removes what the manifest lists and it does not write.
    super::deorbit_ok(&["simulate", &short_paper(&dir, false), "--out", o]);
    assert!(!out.join("plan.csv").exists());
}

/// An interrupted run removes its staging folder (SIGINT and SIGTERM) and leaves the folder as
/// it was.
#[test]
fn an_interrupted_run_leaves_no_staging_folder() {
    let dir = scratch("rundir_signal");
    let out = dir.join("out");
    let p = dir.join("long.toml");
    // The one-day push takes seconds: long enough to be interrupted mid-run.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/sustained_push.toml"
    ))
    .unwrap()
    .replace("duration = 700.0", "duration = 86400.0");
    std::fs::write(&p, text).unwrap();
    for signal in ["INT", "TERM"] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_deorbit"))
            .args([
                "simulate",
                p.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Wait until the run is staging its files.
        let start = std::time::Instant::now();
        let staging = || out.exists() && names(&out).iter().any(|n| n.starts_with(".deorbit-tmp-"));
        while !staging() {
            assert!(start.elapsed().as_secs() < 60, "no staging folder appeared");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        let kill = std::process::Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = child.wait().unwrap();
        let code = if signal == "INT" { 130 } else { 143 };
        assert_eq!(status.code(), Some(code), "SIG{signal}");
        assert_eq!(names(&out), Vec::<String>::new(), "SIG{signal}");
    }
}

/// A file-size limit (`ulimit -f`: a full disk, for this process) ends the run with one line
/// naming the file and its error, and leaves the folder as it was: before, SIGXFSZ killed the
/// process at the write that crossed it, and its staging folder stayed behind.
#[test]
fn a_file_size_limit_is_an_error_and_leaves_no_staging_folder() {
    let dir = scratch("rundir_size_limit");
    let out = dir.join("out");
    let script = "ulimit -f 16 && exec \"$0\" \"$@\"";
    let ran = std::process::Command::new("bash")
        .args([
            "-c",
            script,
            env!("CARGO_BIN_EXE_deorbit"),
            "simulate",
            "examples/paper_planar.toml",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_one_line_error(&ran, "File too large");
    assert_eq!(ran.status.code(), Some(1));
    assert_eq!(names(&out), Vec::<String>::new());
}

/// Moving the world origin onto a drifting target (`simulation.recentre_distance`) is a change
/// of frame: an hour of `sustained_push` (the stack drifts 6 km) with the origin never moved,
/// moved every 1,000 m and every 50 m gives the same figures (the steady state
/// within 1e-9 e_ss, the momentum and the final positions as the trace writes them in the run's
/// own frame), a trace without jumps, and momentum bookkeeping that closes.
#[test]
fn moving_the_origin_with_a_drifting_target_changes_no_figure() {
    let dir = scratch("recentre_drift");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/sustained_push.toml"
    ))
    .unwrap()
    .replace(
        "\"../models/",
        concat!("\"", env!("CARGO_MANIFEST_DIR"), "/models/"),
    )
    .replace("duration = 700.0", "duration = 3600.0")
    .replace("trace_interval = 0.1", "trace_interval = 1.0");
    let run = |distance: &str| {
        let p = dir.join(format!("push_{distance}.toml"));
        let with = text.replace(
            "[simulation]\n",
            &format!("[simulation]\nrecentre_distance = {distance}\n"),
        );
        std::fs::write(&p, with).unwrap();
        let out = dir.join(format!("out_{distance}"));
        let s = super::simulate_summary(&p, &out);
        let csv = std::fs::read_to_string(out.join("traces.csv")).unwrap();
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = head.iter().position(|c| *c == "target_x").unwrap();
        let x: Vec<f64> = lines
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        (s, x)
    };
    let (never, x0) = run("1e12");
    let e_ss = never["e_ss"].as_f64().unwrap();
    let jump = |x: &[f64]| {
        x.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        x0.last().unwrap() > &5000.0,
        "the stack drifted {} m",
        x0.last().unwrap()
    );
    for distance in ["1000", "50"] {
        let (s, x) = run(distance);
        let f = |s: &serde_json::Value, k: &str| s[k].as_f64().unwrap();
        let d_ss = (f(&s, "steady_state_error") - f(&never, "steady_state_error")).abs();
        assert!(
            d_ss < 1e-9 * e_ss,
            "{distance}: steady state moved {d_ss:e} m"
        );
        assert!(f(&s, "momentum_bookkeeping_error") < 1e-9);
        let p = |s: &serde_json::Value, i: usize| s["momentum_change"][i].as_f64().unwrap();
        assert!((p(&s, 0) - p(&never, 0)).abs() < 1e-9 * p(&never, 0).abs());
        assert!((p(&s, 5) - p(&never, 5)).abs() < 1e-7 * p(&never, 5).abs());
        let last = (x.last().unwrap() - x0.last().unwrap()).abs();
        assert!(
            last < 1e-5,
            "{distance}: the target ends {last:e} m from the reference"
        );
        assert!(jump(&x) < 1.0001 * jump(&x0), "{distance}: the trace jumps");
    }
}
