//! The fuzzer's filesystem-fault family: an unchanged example (its run cut to 20 s) written to an
//! output folder that meets a fault, by `simulate` or `plan`:
//!
//! - `out_is_file`: `--out` names a regular file;
//! - `out_under_file`: `--out` is a folder inside a regular file;
//! - `dev_full`: `--out` is under `/dev/full`;
//! - `long_name`: a folder name of 300 bytes (longer than a name may be);
//! - `locked`: another process holds the folder's lock;
//! - `foreign_scenario`: the folder holds a `scenario.toml` no run wrote;
//! - `size_limit`: a file-size limit (`ulimit -f`, a full disk for this process) of 1 to 256 KiB;
//! - `rerun`: the same folder written twice (the second run replaces the first's files).
//!
//! Beyond the run's own class ([`crate::fuzz`]), a fault fails as `left_behind` when the folder
//! holds a staging folder (`.deorbit-tmp-*`) after the process ended, when a refused run wrote
//! any file, or when a file deorbit did not write was changed.

use std::path::Path;
use std::process::Command;

use anyhow::Context;
use deorbit::sim::SplitMix64;

use crate::fuzz::{Limit, Ran, classify, run};

/// The faults, in the order the module docs list them.
pub const FS_FAULTS: [&str; 8] = [
    "out_is_file",
    "out_under_file",
    "dev_full",
    "long_name",
    "locked",
    "foreign_scenario",
    "size_limit",
    "rerun",
];

/// A user's file the fault puts in the folder; it must come out unchanged.
const USERS_FILE: &str = "# the user's own scenario, with comments\nname = \"mine\"\n";

/// Runs `verb` (`simulate` or `plan`) of the scenario `file` into a folder under `dir` that meets
/// `fault` (drawn with `g` where it has a parameter): its class and the stderr that explains it.
pub fn run_fault(
    bin: &Path,
    file: &Path,
    dir: &Path,
    (fault, verb): (&str, &str),
    g: &mut SplitMix64,
    limit: Limit,
) -> anyhow::Result<(&'static str, String)> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir)?;
    let mut out = dir.join("out");
    let mut size_limit = None;
    let mut lock = None;
    match fault {
        "out_is_file" => std::fs::write(&out, USERS_FILE)?,
        "out_under_file" => {
            std::fs::write(&out, USERS_FILE)?;
            out = out.join("inner");
        }
        "dev_full" => out = Path::new("/dev/full").join("out"),
        "long_name" => out = dir.join("n".repeat(300)),
        "locked" => {
            std::fs::create_dir_all(&out)?;
            let f = std::fs::File::open(&out)?;
            f.lock()
                .context("locking the folder as another run would")?;
            lock = Some(f);
        }
        "foreign_scenario" => {
            std::fs::create_dir_all(&out)?;
            std::fs::write(out.join("scenario.toml"), USERS_FILE)?;
        }
        "size_limit" => size_limit = Some(1u64 << (g.next_u64() % 9)),
        "rerun" => {
            let first = run_verb(bin, verb, file, &out, None, limit)?;
            if classify(&first) != "finite" {
                return Ok((classify(&first), first.stderr.trim().to_string()));
            }
        }
        other => anyhow::bail!("unknown filesystem fault {other}"),
    }
    let ran = run_verb(bin, verb, file, &out, size_limit, limit)?;
    drop(lock);
    let mut class = classify(&ran);
    let mut stderr = ran.stderr.trim().to_string();
    if let Some(why) = left_behind(dir, &out, fault, class) {
        class = "left_behind";
        stderr = format!("{why} ({stderr})");
    }
    let _ = std::fs::remove_dir_all(dir);
    Ok((class, stderr))
}

/// `deorbit VERB FILE --out OUT`, under a file-size limit of `kib` KiB when given.
fn run_verb(
    bin: &Path,
    verb: &str,
    file: &Path,
    out: &Path,
    kib: Option<u64>,
    limit: Limit,
) -> anyhow::Result<Ran> {
    let (file, out) = (file.to_str().unwrap(), out.to_str().unwrap());
    match kib {
        None => run(bin, &[verb, file, "--out", out], limit),
        Some(kib) => {
            // `ulimit -f` counts blocks of 1 KiB in bash.
            let script = format!("ulimit -f {kib} && exec \"$0\" \"$@\"");
            let sh = Command::new("bash");
            crate::fuzz::run_command(
                sh,
                &[
                    "-c",
                    &script,
                    bin.to_str().unwrap(),
                    verb,
                    file,
                    "--out",
                    out,
                ],
                limit,
            )
        }
    }
}

/// Why the folder is not as the rules leave it, if it is not.
fn left_behind(dir: &Path, out: &Path, fault: &str, class: &str) -> Option<String> {
    let staging = walk(dir).into_iter().find(|p| {
        p.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(".deorbit-tmp-"))
    });
    if let Some(p) = staging {
        return Some(format!("a staging folder was left behind: {}", p.display()));
    }
    let users = match fault {
        "out_is_file" | "out_under_file" => Some(dir.join("out")),
        "foreign_scenario" => Some(out.join("scenario.toml")),
        _ => None,
    };
    if let Some(u) = users
        && std::fs::read_to_string(&u).ok().as_deref() != Some(USERS_FILE)
    {
        return Some(format!("the user's file {} was changed", u.display()));
    }
    if class == "refused" && fault != "rerun" && out.is_dir() {
        let written: Vec<_> = walk(out)
            .into_iter()
            .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != "scenario.toml"))
            .collect();
        if let Some(p) = written.first() {
            return Some(format!("a refused run wrote {}", p.display()));
        }
    }
    None
}

/// Every path under `dir` (not following links).
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(p.clone());
            }
            out.push(p);
        }
    }
    out
}
