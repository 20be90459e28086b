//! CLI integration tests: run the `deorbit` binary for every verb and each error path.

mod bounds;
mod design;
mod inspect;
mod outcomes;
mod plan;
mod regressions;
mod simulate;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `deorbit` with `args` from the workspace root.
pub fn deorbit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deorbit"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run deorbit")
}

/// Runs `deorbit` with `args` and asserts it succeeded (stderr in the message if not).
pub fn deorbit_ok(args: &[&str]) -> Output {
    let out = deorbit(args);
    assert!(
        out.status.success(),
        "deorbit {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `deorbit simulate SCENARIO --out OUT`, asserted to succeed: the run's `summary.json`.
pub fn simulate_summary(scenario: &Path, out: &Path) -> serde_json::Value {
    deorbit_ok(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// A fresh scratch directory under the target directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Asserts a failed run with exactly one line on stderr containing `needle`.
pub fn assert_one_line_error(out: &Output, needle: &str) {
    assert!(!out.status.success(), "expected failure");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "stderr: {err}");
    assert!(err.contains(needle), "stderr {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked"), "{err}");
}
