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
//!
//! The reference's figures carry its own integration error: against the converged sweep in
//! `tests/golden/sweep_converged.csv` (the same cases with Dormand-Prince 8(5,3) at a tenth of
//! the default step tolerance, `cargo xtask sweep --method dop853 --step-tolerance 1.5e-5`;
//! within 7e-6 e_ss of DOP853 at 1.5e-6 on the first 500 cases) they are off by up to 2.7e-3
//! e_ss, and 311 of the 5,000 cases by more than 1e-4. A method more accurate than the
//! reference's moves those cases by their error. So a case that moves by more than
//! [`REFERENCE_TOLERANCE`] also passes when every figure is no farther from the converged
//! sweep's than the reference's was, plus [`REFERENCE_TOLERANCE`]. `--converged-from DIR`
//! records the converged sweep from a DOP853 sweep's folder.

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

/// Writes the reference columns of the sweep in `dir/cases.csv` to `out`; with `method`, the
/// sweep must have run with it (its `summary.json` says).
fn write_reference(dir: &Path, out: &Path, method: Option<&str>) -> anyhow::Result<()> {
    if let Some(m) = method {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let v: Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
        if v["method"].as_str() != Some(m) {
            bail!(
                "{}: the sweep ran with {}, not {m} (cargo xtask sweep --method {m} --step-tolerance 1.5e-5)",
                path.display(),
                v["method"]
                    .as_str()
                    .unwrap_or("dopri5 (no method recorded)")
            );
        }
    }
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
    let converged = read_reference(&golden.join("sweep_converged.csv"))?;
    let exceptions = read_exceptions(&golden.join("sweep_reference_exceptions.txt"))?;
    let rows = sweep::read_rows(&dir.join("cases.csv"))?;
    let mut ok = rows.len() == reference.len();
    let mut largest = [0.0f64; HELD.len()];
    let mut beyond = Vec::new();
    let mut errors = Errors::default();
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
        errors.add(r, was, converged.get(&r.id));
        if worst > REFERENCE_TOLERANCE {
            let own = converged.get(&r.id).and_then(|c| own_error(r, was, c));
            beyond.push((r.id, worst, (was[3] / was[4] - 1.0).abs(), own));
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
    errors.print(converged.len());
    for (id, moved, edge, own) in beyond {
        let why = if edge <= 0.01 {
            format!("within 1% of its envelope edge ({:.2}%)", 100.0 * edge)
        } else if let Some((then, now)) = own {
            format!(
                "within the reference's own integration error ({then:.2e} e_ss from the converged sweep; now {now:.2e})"
            )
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

/// A case's largest distance from the converged sweep `c`, the reference's (`was`) and now
/// (`r`), over the held figures, if now is within the reference's plus [`REFERENCE_TOLERANCE`]
/// for every figure.
fn own_error(r: &sweep::CaseRow, was: &[f64], c: &[f64]) -> Option<(f64, f64)> {
    let (mut then, mut now) = (0.0f64, 0.0f64);
    for (j, k) in HELD.iter().enumerate() {
        let (a, b, x) = (was[5 + j], r.values[k], c[5 + j]);
        if a.is_nan() && b.is_nan() && x.is_nan() {
            continue;
        }
        let (e_then, e_now) = ((a - x).abs(), (b - x).abs());
        // A NaN now (where the figure was a number) never passes.
        let within = e_now <= e_then + REFERENCE_TOLERANCE;
        if !within {
            return None;
        }
        then = then.max(e_then);
        now = now.max(e_now);
    }
    Some((then, now))
}

/// The largest distance of each held figure from the converged sweep, the reference's and now.
#[derive(Default)]
struct Errors {
    then: [f64; HELD.len()],
    now: [f64; HELD.len()],
    /// Cases with a figure more than [`REFERENCE_TOLERANCE`] from the converged sweep's.
    beyond: [usize; 2],
}

impl Errors {
    fn add(&mut self, r: &sweep::CaseRow, was: &[f64], c: Option<&Vec<f64>>) {
        let Some(c) = c else { return };
        let mut far = [false; 2];
        for (j, k) in HELD.iter().enumerate() {
            for (slot, v) in [(0, was[5 + j]), (1, r.values[k])] {
                let e = (v - c[5 + j]).abs();
                if e.is_nan() {
                    continue;
                }
                let worst = if slot == 0 {
                    &mut self.then
                } else {
                    &mut self.now
                };
                worst[j] = worst[j].max(e);
                far[slot] |= e > REFERENCE_TOLERANCE;
            }
        }
        for slot in 0..2 {
            self.beyond[slot] += far[slot] as usize;
        }
    }

    fn print(&self, cases: usize) {
        let list = |w: &[f64; HELD.len()]| {
            HELD.iter()
                .zip(w)
                .map(|(k, m)| format!("{k} {m:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "against the converged sweep ({cases} cases, DOP853 at 1.5e-5): largest errors now {} e_ss ({} cases beyond {REFERENCE_TOLERANCE:e}); the reference's {} ({} cases)",
            list(&self.now),
            self.beyond[1],
            list(&self.then),
            self.beyond[0]
        );
    }
}

/// `cargo xtask golden [--write] [--no-sweep] [--reference-from DIR] [--converged-from DIR]`.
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
                write_reference(Path::new(from), &dir.join("sweep_reference.csv"), None)?;
                return Ok(true);
            }
            "--converged-from" => {
                let from = it.next().context("--converged-from takes a sweep folder")?;
                let out = dir.join("sweep_converged.csv");
                write_reference(Path::new(from), &out, Some("dop853"))?;
                return Ok(true);
            }
            other => bail!(
                "unknown golden option '{other}' (--write, --no-sweep, --reference-from DIR, --converged-from DIR)"
            ),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A reference row: id, verdicts, ratios, then the held figures.
    fn row(figures: [f64; 3]) -> Vec<f64> {
        let mut v = vec![7.0, 1.0, 0.0, 1.0, 20.0];
        v.extend(figures);
        v
    }

    fn case(figures: [f64; 3]) -> sweep::CaseRow {
        let mut r = sweep::CaseRow {
            id: 7,
            on_design: true,
            ..Default::default()
        };
        for (k, v) in HELD.iter().zip(figures) {
            r.values.insert(k, v);
        }
        r
    }

    #[test]
    fn a_move_within_the_references_own_error_passes_and_one_beyond_it_does_not() {
        // The reference is 5e-4 off the converged first minimum and undershoot.
        let converged = row([0.100, 1e-5, 2e-4]);
        let reference = row([0.1005, 5.1e-4, 2e-4]);
        // Moved 4e-4 towards the converged figures: passes, 1e-4 from them.
        let closer = case([0.1001, 1.1e-4, 2.5e-4]);
        let (then, now) = own_error(&closer, &reference, &converged).expect("closer passes");
        assert!(
            (then - 5e-4).abs() < 1e-12 && (now - 1e-4).abs() < 1e-12,
            "{then} {now}"
        );
        // Moved 3e-4 away from them (8e-4 off): beyond the reference's error plus 1e-4.
        let farther = case([0.1008, 8.1e-4, 2e-4]);
        assert_eq!(own_error(&farther, &reference, &converged), None);
        // A figure that is NaN now but not in the converged sweep does not pass.
        let lost = case([f64::NAN, 1e-5, 2e-4]);
        assert_eq!(own_error(&lost, &reference, &converged), None);
        // The printed errors count a case once, however many figures are off.
        let mut e = Errors::default();
        e.add(&farther, &reference, Some(&converged));
        assert_eq!(e.beyond, [1, 1]);
        assert!((e.now[0] - 8e-4).abs() < 1e-12 && (e.then[1] - 5e-4).abs() < 1e-12);
    }

    #[test]
    fn the_converged_sweep_must_come_from_dop853() {
        let dir = std::env::temp_dir().join(format!("deorbit_golden_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("converged.csv");
        for (summary, said) in [
            (r#"{"method": "dopri5"}"#, "ran with dopri5, not dop853"),
            ("{}", "ran with dopri5 (no method recorded), not dop853"),
        ] {
            std::fs::write(dir.join("summary.json"), summary).unwrap();
            let err = write_reference(&dir, &out, Some("dop853"))
                .unwrap_err()
                .to_string();
            assert!(err.contains(said), "{err}");
        }
        assert!(!out.exists(), "nothing is written for a refused sweep");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
