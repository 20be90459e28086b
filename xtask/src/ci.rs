//! `cargo xtask ci --quick`: the development loop. The lint gates (rustfmt on the workspace and
//! the Python crate, clippy with warnings denied, the function lengths) and the README's test
//! command, whose `golden` test is the golden examples (every example's summary against
//! `tests/golden/summaries.json`, bit for bit), each timed, with a table at the end.
//! On a built tree it takes a few minutes; the full gate is `bash .ci/run` (the replay, the
//! Python package, the sweep, fuzzing and Slurm as well), which `cargo xtask ci` without
//! `--quick` runs.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, bail};

/// One stage of the loop: its name and the command it runs from the repository root.
struct Stage {
    name: &'static str,
    program: &'static str,
    args: &'static [&'static str],
}

const QUICK: [Stage; 6] = [
    Stage {
        name: "fmt",
        program: "cargo",
        args: &["fmt", "--all", "--check"],
    },
    Stage {
        name: "fmt (python)",
        program: "cargo",
        args: &["fmt", "--manifest-path", "python/Cargo.toml", "--check"],
    },
    Stage {
        name: "clippy",
        program: "cargo",
        args: &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
    },
    Stage {
        name: "tests",
        program: "cargo",
        args: &["test", "--workspace"],
    },
    Stage {
        name: "fn-lengths",
        program: "cargo",
        args: &["xtask", "fn-lengths"],
    },
    Stage {
        name: "links",
        program: "cargo",
        args: &["xtask", "links"],
    },
];

/// `cargo xtask ci [--quick]`.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    let root = crate::root();
    match args {
        [] => {
            let status = Command::new("bash")
                .arg(".ci/run")
                .current_dir(&root)
                .status()
                .context("cannot run bash .ci/run")?;
            Ok(status.success())
        }
        [q] if q == "--quick" => quick(&root),
        _ => bail!("usage: cargo xtask ci [--quick]"),
    }
}

fn quick(root: &Path) -> anyhow::Result<bool> {
    let start = Instant::now();
    let mut rows = Vec::new();
    for stage in &QUICK {
        println!(
            "=== stage {}: {} {}",
            stage.name,
            stage.program,
            stage.args.join(" ")
        );
        let began = Instant::now();
        let status = Command::new(stage.program)
            .args(stage.args)
            .current_dir(root)
            .status()
            .with_context(|| format!("cannot run {}", stage.program))?;
        let secs = began.elapsed().as_secs_f64();
        rows.push((
            stage.name,
            secs,
            start.elapsed().as_secs_f64(),
            status.success(),
        ));
        if !status.success() {
            print_table(&rows);
            println!("FAILED: stage {} ({status})", stage.name);
            return Ok(false);
        }
    }
    print_table(&rows);
    Ok(true)
}

fn print_table(rows: &[(&str, f64, f64, bool)]) {
    println!("\n{:<20} {:>8} {:>8}  status", "stage", "seconds", "at");
    for (name, secs, at, ok) in rows {
        let status = if *ok { "ok" } else { "FAILED" };
        println!("{name:<20} {secs:>8.1} {at:>8.1}  {status}");
    }
}

/// Packages whose version in `python/Cargo.lock` or `fuzz/Cargo.lock` may differ from the
/// workspace's, with the reason: every other shared package is built once for all three.
const LOCK_EXCEPTIONS: [(&str, &str); 1] = [(
    "ndarray",
    "numpy 0.30 (python/) needs 0.17; the workspace has 0.16 only through rerun 0.36.3",
)];

/// The package versions a lock file holds, by name.
fn lock_versions(path: &Path) -> anyhow::Result<std::collections::BTreeMap<String, Vec<String>>> {
    let mut versions = std::collections::BTreeMap::<String, Vec<String>>::new();
    for (name, version, _) in lock_packages(path)? {
        versions.entry(name).or_default().push(version);
    }
    Ok(versions)
}

/// The packages of a lock file: name, version, and whether it is local (no `source`: a crate of
/// this repository).
fn lock_packages(path: &Path) -> anyhow::Result<Vec<(String, String, bool)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let lock: toml::Table =
        toml::from_str(&text).with_context(|| format!("{} is not TOML", path.display()))?;
    let packages = lock.get("package").and_then(|p| p.as_array());
    Ok(packages
        .into_iter()
        .flatten()
        .map(|p| {
            let field = |k: &str| p.get(k).and_then(|v| v.as_str()).unwrap_or_default();
            let local = p.get("source").is_none();
            (
                field("name").to_string(),
                field("version").to_string(),
                local,
            )
        })
        .collect())
}

/// The dev profile's settings for every crate of ours (`.cargo/config.toml`): optimised, where
/// dependencies default to level 1 (a crate left out would run the tests and sweeps several
/// times slower), with the profile's checks and line tables, which the `"*"` entry takes away
/// from dependencies and from our crates where they are not members (in `fuzz/` and `python/`):
/// a crate of ours built with other settings there is compiled a second time.
const OURS: &str = r#"{ opt-level = 3, debug-assertions = true, overflow-checks = true, debug = "line-tables-only" }"#;

/// Every crate of this repository (the local packages of the three lock files) has the settings
/// [`OURS`] in the dev profile of `.cargo/config.toml`.
fn local_crates_optimised(root: &Path) -> anyhow::Result<bool> {
    let path = root.join(".cargo/config.toml");
    let text = std::fs::read_to_string(&path)?;
    let config: toml::Table = toml::from_str(&text).context(".cargo/config.toml is not TOML")?;
    let packages = config
        .get("profile")
        .and_then(|p| p.get("dev"))
        .and_then(|d| d.get("package"));
    let wanted: toml::Table = toml::from_str(&format!("x = {OURS}"))?;
    let mut ok = true;
    for lock in ["Cargo.lock", "python/Cargo.lock", "fuzz/Cargo.lock"] {
        for (name, _, local) in lock_packages(&root.join(lock))? {
            if local && packages.and_then(|p| p.get(&name)) != wanted.get("x") {
                println!(
                    "{lock}: {name} is ours: set `{name} = {OURS}` under [profile.dev.package] in .cargo/config.toml"
                );
                ok = false;
            }
        }
    }
    Ok(ok)
}

/// `cargo xtask locks`: every package that `python/Cargo.lock` or `fuzz/Cargo.lock` shares with
/// the workspace's `Cargo.lock` has a version the workspace locks too (so the shared target
/// directory builds it once), but for `LOCK_EXCEPTIONS`; and every crate of ours is optimised
/// ([`local_crates_optimised`]).
pub fn locks() -> anyhow::Result<bool> {
    let root = crate::root();
    let workspace = lock_versions(&root.join("Cargo.lock"))?;
    let mut ok = true;
    for other in ["python/Cargo.lock", "fuzz/Cargo.lock"] {
        let mut differ = 0;
        for (name, versions) in lock_versions(&root.join(other))? {
            let Some(ours) = workspace.get(&name) else {
                continue;
            };
            for v in versions.iter().filter(|v| !ours.contains(v)) {
                match LOCK_EXCEPTIONS.iter().find(|e| e.0 == name) {
                    Some((_, why)) => println!("{other}: {name} {v} (allowed: {why})"),
                    None => {
                        println!(
                            "{other}: {name} {v}, the workspace has {}: run `cargo update --manifest-path {} -p {name}@{v} --precise {}`",
                            ours.join(", "),
                            other.replace(".lock", ".toml"),
                            ours[0]
                        );
                        differ += 1;
                    }
                }
            }
        }
        println!("{other}: {differ} shared packages at another version than the workspace's");
        ok &= differ == 0;
    }
    Ok(local_crates_optimised(&root)? && ok)
}
