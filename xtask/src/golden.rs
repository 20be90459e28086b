//! `cargo xtask golden [--write]`: the results a refactor must keep.
//!
//! Runs the embedded default (the paper's planar example, as `validate planar` does), every
//! scenario in `examples/` (which include the `validate spatial` and `validate moving` cases) and
//! the default sweep (5,000 cases, seed 1), and compares their summaries with
//! `tests/golden/summaries.json` and `tests/golden/sweep.json`: bit for bit, since every number
//! is written in its shortest round-trip form. Wall times and rates are left out. The sweep's
//! `cases.csv` enters as its length and FNV-1a digest (every case's figures, bit for bit).
//! `--write` records the current results instead of comparing.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use deorbit::output::summary_json;
use deorbit::sim::simulate;
use rayon::prelude::*;
use serde_json::{Map, Value, json};

use crate::{root, sweep};

/// The example scenario files, sorted by name.
fn example_files() -> anyhow::Result<Vec<PathBuf>> {
    let dir = root().join("examples");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    Ok(files)
}

/// A summary without the figures that vary from run to run.
fn stable(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        for k in ["wall_time_s", "cases_per_minute", "label"] {
            o.remove(k);
        }
    }
    v
}

/// Summaries of the embedded default and every example, keyed by name.
pub fn scenario_summaries() -> anyhow::Result<Value> {
    let mut jobs: Vec<(String, Option<PathBuf>)> = vec![("default".into(), None)];
    for f in example_files()? {
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        jobs.push((name, Some(f)));
    }
    let results: Vec<anyhow::Result<(String, Value)>> = jobs
        .par_iter()
        .map(|(name, file)| {
            let mut scenario = match file {
                None => deorbit::scenario::paper_planar()?,
                Some(f) => deorbit::scenario::load(f)?,
            }
            .into_scenario();
            scenario.trace.interval = None;
            let r = simulate(&scenario, |_| {}).with_context(|| format!("simulating {name}"))?;
            Ok((name.clone(), stable(summary_json(&r.summary))))
        })
        .collect();
    let mut map = Map::new();
    for r in results {
        let (k, v) = r?;
        map.insert(k, v);
    }
    Ok(Value::Object(map))
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The default sweep's summary and a digest of its cases.
pub fn sweep_summary() -> anyhow::Result<Value> {
    let out = crate::target_dir().join("golden").join("sweep");
    let args = sweep::parse(&[], out.clone())?;
    sweep::run(&args)?;
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json"))?)?;
    let cases = std::fs::read(out.join("cases.csv"))?;
    Ok(json!({
        "summary": stable(summary),
        "cases_csv_bytes": cases.len(),
        "cases_csv_fnv1a": format!("{:016x}", fnv1a(&cases)),
    }))
}

/// Lists the keys whose values differ between `golden` and `now` (recursively, by path).
fn differences(path: &str, golden: &Value, now: &Value, out: &mut Vec<String>) {
    match (golden, now) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                let p = format!("{path}.{k}");
                match b.get(k) {
                    Some(vb) => differences(&p, va, vb, out),
                    None => out.push(format!("{p}: missing now (was {va})")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                out.push(format!("{path}.{k}: new (now {})", b[k]));
            }
        }
        _ if golden != now => out.push(format!("{path}: golden {golden}, now {now}")),
        _ => {}
    }
}

fn compare_or_write(file: &Path, now: &Value, write: bool) -> anyhow::Result<bool> {
    let text = serde_json::to_string_pretty(now)? + "\n";
    if write {
        deorbit::output::write_atomic(file, text.as_bytes())?;
        println!("wrote {}", file.display());
        return Ok(true);
    }
    let golden: Value = serde_json::from_str(
        &std::fs::read_to_string(file)
            .with_context(|| format!("cannot read {}", file.display()))?,
    )
    .with_context(|| format!("{} is not JSON", file.display()))?;
    let mut diff = Vec::new();
    differences("", &golden, now, &mut diff);
    if diff.is_empty() {
        println!("{}: identical", file.display());
    } else {
        println!("{}: {} differences", file.display(), diff.len());
        for d in &diff {
            println!("  {d}");
        }
    }
    Ok(diff.is_empty())
}

/// `cargo xtask golden [--write] [--no-sweep]`.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    let mut write = false;
    let mut with_sweep = true;
    for a in args {
        match a.as_str() {
            "--write" => write = true,
            "--no-sweep" => with_sweep = false,
            other => bail!("unknown golden option '{other}' (--write, --no-sweep)"),
        }
    }
    let dir = root().join("tests").join("golden");
    deorbit::output::ensure_dir(&dir)?;
    let mut ok = compare_or_write(&dir.join("summaries.json"), &scenario_summaries()?, write)?;
    if with_sweep {
        ok &= compare_or_write(&dir.join("sweep.json"), &sweep_summary()?, write)?;
    }
    Ok(ok)
}
