//! The regression corpus (`tests/regressions/`): inputs that crashed, hung, ran to nonsense or
//! were accepted before issue 15's fixes. Each scenario names its expected outcome on its first
//! line (`# expect: refused KEY`, `# expect: runs`, or `# expect: warns TEXT`: `check` accepts it
//! with a warning holding TEXT, and `simulate` says it again, in its error or in the summary's
//! warnings); URDFs and state files must be refused in one line. The fuzz targets (`fuzz/`) use the same files as seeds.

use std::path::{Path, PathBuf};

use super::{assert_one_line_error, deorbit, scratch};

fn files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "{dir} is empty");
    v
}

#[test]
fn every_scenario_in_the_corpus_is_refused_by_key_or_runs() {
    for path in files("tests/regressions/scenario") {
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{}: no '# expect:' line", path.display()));
        let p = path.to_str().unwrap();
        let check = deorbit(&["check", p]);
        if let Some(text) = expect.strip_prefix("warns ") {
            expect_warning(&path, &check, text);
            continue;
        }
        match expect.strip_prefix("refused ") {
            Some(key) => {
                assert_one_line_error(&check, &format!(": {key}"));
                // `simulate` refuses it the same way, before writing anything.
                let dir = scratch(&format!(
                    "regression_{}",
                    path.file_stem().unwrap().to_str().unwrap()
                ));
                let out = dir.join("out");
                let sim = deorbit(&["simulate", p, "--out", out.to_str().unwrap()]);
                assert_one_line_error(&sim, &format!(": {key}"));
                assert!(
                    !out.exists(),
                    "{}: output written for a refused scenario",
                    path.display()
                );
            }
            None => {
                assert_eq!(expect, "runs", "{}", path.display());
                assert!(
                    check.status.success(),
                    "{}: {}",
                    path.display(),
                    String::from_utf8_lossy(&check.stderr)
                );
                let dir = scratch("regression_runs");
                let sim = deorbit(&["simulate", p, "--out", dir.join("out").to_str().unwrap()]);
                assert!(
                    sim.status.success(),
                    "{}: {}",
                    path.display(),
                    String::from_utf8_lossy(&sim.stderr)
                );
            }
        }
    }
}

/// `check` accepted the scenario at `path` with a warning holding `text`, and `simulate` says it
/// again: in its one-line error, or in `summary.json`'s warnings.
fn expect_warning(path: &Path, check: &std::process::Output, text: &str) {
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{}: {:?}", path.display(), check);
    assert!(
        stdout.contains(&format!("warning: {text}")),
        "{}: {stdout}",
        path.display()
    );
    let dir = scratch(&format!(
        "regression_{}",
        path.file_stem().unwrap().to_str().unwrap()
    ));
    let out = dir.join("out");
    let sim = deorbit(&[
        "simulate",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    if sim.status.success() {
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains(text), "{}: {summary}", path.display());
    } else {
        assert_one_line_error(&sim, text);
    }
}

#[test]
fn every_urdf_in_the_corpus_is_refused_in_one_line() {
    for path in files("tests/regressions/urdf") {
        for root in ["fixed", "planar", "free"] {
            let out = deorbit(&["inspect", "--urdf", path.to_str().unwrap(), "--root", root]);
            assert_one_line_error(&out, path.file_name().unwrap().to_str().unwrap());
        }
    }
}

#[test]
fn every_state_in_the_corpus_is_refused_in_one_line() {
    for path in files("tests/regressions/state") {
        for (model, root, ee) in [
            ("planar_table1", "planar", "end_effector"),
            ("ur5_on_base", "free", "tool0"),
        ] {
            let out = deorbit(&[
                "inspect",
                "--model",
                model,
                "--root",
                root,
                "--ee",
                ee,
                "--state",
                path.to_str().unwrap(),
            ]);
            assert_one_line_error(&out, path.file_name().unwrap().to_str().unwrap());
        }
    }
}
