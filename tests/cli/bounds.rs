//! Issue 27, class 7: input that reaches the terminal is bounded and escaped, and every file is
//! read with a size limit.

use super::{assert_one_line_error, deorbit, deorbit_ok, scratch};

const PAPER: &str = include_str!("../../examples/paper_planar.toml");

#[test]
fn a_ten_megabyte_unknown_key_is_echoed_as_a_short_excerpt() {
    let dir = scratch("bounds_big_key");
    let p = dir.join("s.toml");
    let key = "x".repeat(10_000_000);
    std::fs::write(
        &p,
        PAPER.replace("[contact]", &format!("[contact]\n{key} = 1.0")),
    )
    .unwrap();
    let out = deorbit(&["check", p.to_str().unwrap()]);
    assert_one_line_error(&out, "(10000000 bytes)");
    assert!(out.stderr.len() < 400, "{} bytes", out.stderr.len());
}

#[test]
fn control_characters_of_a_scenario_name_reach_the_terminal_escaped() {
    let dir = scratch("bounds_name");
    let p = dir.join("s.toml");
    let evil = r#"name = "evil\u001b[31mred\u0007""#;
    std::fs::write(&p, PAPER.replace(r#"name = "paper_planar""#, evil)).unwrap();
    let out = deorbit_ok(&["check", p.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(r"evil\u{1b}[31mred\u{7}"), "{text}");
    assert!(
        !text.chars().any(|c| c.is_control() && c != '\n'),
        "{text:?}"
    );
}

#[test]
fn a_urdf_or_a_state_that_never_ends_is_refused_at_its_limit() {
    let dir = scratch("bounds_dev_zero");
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        PAPER.replace(r#"model = "planar_table1""#, r#"urdf = "/dev/zero""#),
    )
    .unwrap();
    let out = deorbit(&["check", p.to_str().unwrap()]);
    assert_one_line_error(&out, "larger than 64 MiB, the limit for a URDF");
    let out = deorbit(&[
        "inspect",
        "--model",
        "planar_table1",
        "--root",
        "planar",
        "--ee",
        "end_effector",
        "--state",
        "/dev/zero",
    ]);
    assert_one_line_error(&out, "larger than 16 MiB, the limit for a state file");
    std::fs::write(&p, "").unwrap();
    let out = deorbit(&["check", "/dev/zero"]);
    assert_one_line_error(&out, "larger than 16 MiB, the limit for a scenario file");
}

#[test]
fn replay_options_are_checked_in_every_build() {
    for (flag, v) in [
        ("--replay-rate", "nan"),
        ("--replay-rate", "0"),
        ("--replay-rate", "inf"),
        ("--replay-rate", "1e9"),
        ("--replay-max-frames", "0"),
        ("--replay-max-frames", "1"),
    ] {
        let dir = scratch("bounds_replay");
        let out = dir.join("out");
        let o = deorbit(&["simulate", "--out", out.to_str().unwrap(), flag, v]);
        assert!(!o.status.success(), "{flag} {v} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("invalid value '{v}' for '{flag}")),
            "{err}"
        );
        assert!(!out.exists(), "{flag} {v}: output written");
    }
}
