//! `deorbit plan`, `plot`, `check` and `--help`.

use crate::{assert_one_line_error, deorbit, deorbit_ok, scratch};

#[test]
fn plan_prints_coefficients_and_writes_profile() {
    let dir = scratch("plan");
    let out = deorbit_ok(&[
        "plan",
        "examples/paper_planar.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("impact velocity 5.9406e-6"), "{text}");
    assert!(
        text.contains("-2.30000e0"),
        "x_n starts 2.3 m before the contact pose: {text}"
    );
    let csv = std::fs::read_to_string(dir.join("plan.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last[0], 100.0);
    assert!(last[1].abs() < 1e-12 && (last[2] - 5.9405940594059415e-6).abs() < 1e-15);
    assert!(dir.join("plan.png").exists() && dir.join("plan.svg").exists());
}

#[test]
fn plot_redraws_from_a_trace_and_rejects_bad_files() {
    let dir = scratch("plot");
    let run = dir.join("run");
    let scen = dir.join("short.toml");
    std::fs::write(
        &scen,
        std::fs::read_to_string("examples/paper_planar.toml")
            .unwrap()
            .replace("duration = 130.0", "duration = 101.0"),
    )
    .unwrap();
    assert!(
        deorbit(&[
            "simulate",
            scen.to_str().unwrap(),
            "--out",
            run.to_str().unwrap()
        ])
        .status
        .success()
    );
    let replot = dir.join("replot");
    deorbit_ok(&[
        "plot",
        run.join("traces.csv").to_str().unwrap(),
        "--out",
        replot.to_str().unwrap(),
    ]);
    assert!(replot.join("fig4a_contact.png").exists());
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,contact_error,f_ext\n0,1,x\n").unwrap();
    assert_one_line_error(
        &deorbit(&["plot", bad.to_str().unwrap()]),
        "line 2: column 'f_ext' is not a number",
    );
    std::fs::write(&bad, "a,b\n1,2\n").unwrap();
    assert_one_line_error(
        &deorbit(&["plot", bad.to_str().unwrap()]),
        "missing column 't'",
    );
    assert_one_line_error(&deorbit(&["plot", "nope.csv"]), "nope.csv");
}

#[test]
fn check_accepts_good_and_refuses_bad_scenarios() {
    let out = deorbit(&["check", "examples/paper_planar.toml"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("ok: "));
    let dir = scratch("check");
    let scen = dir.join("bad.toml");
    std::fs::write(
        &scen,
        std::fs::read_to_string("examples/paper_planar.toml")
            .unwrap()
            .replace("root = \"planar\"", "root = \"wobbly\""),
    )
    .unwrap();
    assert_one_line_error(&deorbit(&["check", scen.to_str().unwrap()]), "chaser.root");
    std::fs::write(
        &scen,
        std::fs::read_to_string("examples/paper_planar.toml")
            .unwrap()
            .replace(
                "ee_position = [0.1, 0.1, 0.0]",
                "ee_position = [40.0, 0.1, 0.0]",
            ),
    )
    .unwrap();
    assert_one_line_error(&deorbit(&["check", scen.to_str().unwrap()]), "unreachable");
    std::fs::write(&scen, "name = [").unwrap();
    assert_one_line_error(&deorbit(&["check", scen.to_str().unwrap()]), "line 1");
}

#[test]
fn every_verb_has_help_with_an_example() {
    for verb in ["inspect", "design", "simulate", "plan", "plot", "check"] {
        let out = deorbit(&[verb, "--help"]);
        assert!(out.status.success(), "{verb}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Example"), "{verb} --help lacks an example");
        assert!(text.contains(&format!("deorbit {verb}")), "{verb}");
    }
}
