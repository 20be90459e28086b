//! `cargo xtask golden [--write]`: the results a refactor must keep.
//!
//! Runs the embedded default (the paper's planar example, as `validate planar` does), every
//! scenario in `examples/` (which include the `validate spatial` and `validate moving` cases) and
//! the default sweep (5,000 cases, seed 1), and compares their summaries with
//! `tests/golden/summaries.json` and `tests/golden/sweep.json`: bit for bit, since every number
//! is written in its shortest round-trip form. Wall times and rates are left out. The sweep's
//! `cases.csv` enters as its length and FNV-1a digest (every case's figures, bit for bit).
//! `--write` records the current results instead of comparing.
//!
//! The sweep is also held, case by case, to `tests/golden/sweep_reference.csv`: the figures of
//! the sweep as it ran before the throughput work (main at `ce6c1d7`). Every case keeps its
//! verdict, and its figures in e_ss (first minimum, undershoot and steady-state deviations) move
//! by at most [`REFERENCE_TOLERANCE`], except cases within 1% of their envelope edge and the
//! cases `tests/golden/sweep_reference_exceptions.txt` lists with the measured reason; each is
//! printed. `--reference-from DIR` records the reference from a sweep's `DIR/cases.csv`.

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

/// How far a case's figures (in e_ss) may move from the reference sweep's.
pub const REFERENCE_TOLERANCE: f64 = 1e-4;

/// The reference's columns: the case, its verdict, where it sits against its envelope and its
/// figures in e_ss.
const REFERENCE_COLUMNS: [&str; 8] = [
    "case_id",
    "on_design",
    "lost",
    "impact_ratio",
    "v_max_ratio",
    "min_error_ratio",
    "undershoot_deviation",
    "steady_state_deviation",
];

/// The figures held to [`REFERENCE_TOLERANCE`].
const HELD: [&str; 3] = [
    "min_error_ratio",
    "undershoot_deviation",
    "steady_state_deviation",
];

/// Writes the reference columns of the sweep in `dir/cases.csv` to `out`.
fn write_reference(dir: &Path, out: &Path) -> anyhow::Result<()> {
    let rows = sweep::read_rows(&dir.join("cases.csv"))?;
    let mut text = REFERENCE_COLUMNS.join(",") + "\n";
    for r in &rows {
        let mut cells = vec![
            r.id.to_string(),
            (r.on_design as u8).to_string(),
            (r.lost as u8).to_string(),
        ];
        for k in &REFERENCE_COLUMNS[3..] {
            cells.push(format!("{:e}", r.values[k]));
        }
        text += &(cells.join(",") + "\n");
    }
    deorbit::output::write_atomic(out, text.as_bytes())?;
    println!("wrote {} ({} cases)", out.display(), rows.len());
    Ok(())
}

/// `case id -> reference values` (in [`REFERENCE_COLUMNS`] order).
fn read_reference(path: &Path) -> anyhow::Result<std::collections::BTreeMap<u64, Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(REFERENCE_COLUMNS.join(",").as_str()) {
        bail!("{}: not a sweep reference (columns differ)", path.display());
    }
    let mut out = std::collections::BTreeMap::new();
    for (i, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}: line {}", path.display(), i + 2))?;
        if v.len() != REFERENCE_COLUMNS.len() {
            bail!("{}: line {}: {} fields", path.display(), i + 2, v.len());
        }
        out.insert(v[0] as u64, v);
    }
    Ok(out)
}

/// `case id -> reason` from the exceptions file (`ID: reason` per line, `#` comments).
fn read_exceptions(path: &Path) -> anyhow::Result<std::collections::BTreeMap<u64, String>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = std::collections::BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (id, reason) = line
            .split_once(':')
            .with_context(|| format!("{}: line {}: not 'ID: reason'", path.display(), i + 1))?;
        let id = id
            .trim()
            .parse()
            .with_context(|| format!("{}: line {}: case id", path.display(), i + 1))?;
        out.insert(id, reason.trim().to_string());
    }
    Ok(out)
}

/// Holds the sweep in `dir` to the reference case by case (module docs); prints the largest
/// move of each figure and every case beyond the tolerance.
fn check_reference(dir: &Path, golden: &Path) -> anyhow::Result<bool> {
    let reference = read_reference(&golden.join("sweep_reference.csv"))?;
    let exceptions = read_exceptions(&golden.join("sweep_reference_exceptions.txt"))?;
    let rows = sweep::read_rows(&dir.join("cases.csv"))?;
    let mut ok = rows.len() == reference.len();
    let mut largest = [0.0f64; HELD.len()];
    let mut beyond = Vec::new();
    for r in &rows {
        let Some(was) = reference.get(&r.id) else {
            println!("  case {}: not in the reference", r.id);
            ok = false;
            continue;
        };
        if (was[2] != 0.0) != r.lost {
            println!(
                "  case {}: verdict changed (lost: {} -> {})",
                r.id,
                was[2] != 0.0,
                r.lost
            );
            ok = false;
        }
        let mut worst = 0.0f64;
        for (j, k) in HELD.iter().enumerate() {
            let old = was[5 + j];
            let now = r.values[k];
            let moved = if old.is_nan() && now.is_nan() {
                0.0
            } else {
                (now - old).abs()
            };
            let moved = if moved.is_nan() { f64::INFINITY } else { moved };
            largest[j] = largest[j].max(moved);
            worst = worst.max(moved);
        }
        if worst > REFERENCE_TOLERANCE {
            beyond.push((r.id, worst, (was[3] / was[4] - 1.0).abs()));
        }
    }
    println!(
        "sweep against {} cases of the reference (ce6c1d7): largest moves {} e_ss",
        reference.len(),
        HELD.iter()
            .zip(largest)
            .map(|(k, m)| format!("{k} {m:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (id, moved, edge) in beyond {
        let why = if edge <= 0.01 {
            format!("within 1% of its envelope edge ({:.2}%)", 100.0 * edge)
        } else if let Some(reason) = exceptions.get(&id) {
            reason.clone()
        } else {
            ok = false;
            "NOT EXPLAINED".to_string()
        };
        println!("  case {id}: moved {moved:.2e} e_ss: {why}");
    }
    Ok(ok)
}

/// `cargo xtask golden [--write] [--no-sweep] [--reference-from DIR]`.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    let mut write = false;
    let mut with_sweep = true;
    let mut it = args.iter();
    let dir = root().join("tests").join("golden");
    while let Some(a) = it.next() {
        match a.as_str() {
            "--write" => write = true,
            "--no-sweep" => with_sweep = false,
            "--reference-from" => {
                let from = it.next().context("--reference-from takes a sweep folder")?;
                write_reference(Path::new(from), &dir.join("sweep_reference.csv"))?;
                return Ok(true);
            }
            other => {
                bail!("unknown golden option '{other}' (--write, --no-sweep, --reference-from DIR)")
            }
        }
    }
    deorbit::output::ensure_dir(&dir)?;
    let mut ok = compare_or_write(&dir.join("summaries.json"), &scenario_summaries()?, write)?;
    if with_sweep {
        ok &= compare_or_write(&dir.join("sweep.json"), &sweep_summary()?, write)?;
        ok &= check_reference(&crate::target_dir().join("golden").join("sweep"), &dir)?;
    }
    Ok(ok)
}
