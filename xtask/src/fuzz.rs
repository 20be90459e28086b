//! `cargo xtask fuzz [--seconds N] [--mutants N] [--seed S] [--jobs J] [--out DIR] [--bin PATH]
//! [--only NAME,..] [--family scenario,fs] [--python PYTHON [--python-calls N]]`: three families
//! of hostile input.
//!
//! - `scenario` (four fifths of the mutants): mutates the example scenarios key by key (zero,
//!   negative, tiny, huge, NaN, infinity, wrong type, missing, an extra array element; and three
//!   physical extremes: a million times smaller or larger, an angle of 180), two or three keys
//!   at once, or a whole table (removed, written as an array of tables, an `[orbit]` table added
//!   or removed), and runs `deorbit check` and `deorbit simulate` on each mutant (with a step
//!   budget of 250,000, [`MUTANT_MAX_STEPS`]).
//! - `fs` (a fifth): an example's run (cut to 20 s) written by `simulate` or `plan` into an
//!   output folder that meets a filesystem fault (`fuzz_faults.rs`: a file in its place, a full
//!   device, a name too long, a lock held, a user's file, a file-size limit, a second run).
//! - `python` (with `--python`, after the mutants): `python/tests/fuzz_api.py`'s seeded hostile
//!   calls of the package, classified by the script (`clean`, `passed_through`, `panic`,
//!   `other`).
//!
//! Each mutant runs as a separate process with a time limit (240 s of processor time, so that a
//! loaded machine does not turn a slow run into a timeout; 600 s of wall time at most), and
//! every outcome is classified:
//!
//! - `refused`: a non-zero exit with one line on stderr (a clean refusal);
//! - `finite`: a run that finished with a summary whose numbers are all finite (or `null`);
//! - `panic`, `abort` (killed by a signal), `timeout`, `non_finite` (a summary with NaN or
//!   infinity), `check_then_setup` (`check` accepted what `simulate` then refused at set-up or
//!   at t = 0), `multi_line` (an error of more than one line), `left_behind` (a filesystem
//!   fault left a staging folder, a refused run wrote a file, or a user's file changed), and the
//!   Python family's `panic` and `other`: the failures.
//!
//! Mutants are drawn at random (seeded) until `--seconds` are up or `--mutants` are done (a
//! fixed count gives the same mutants on every machine; default 60 s), in the order they are
//! drawn, and run by `--jobs` workers at once (default: one per core); the report lists them in
//! that order, so it does not depend on the number of workers. It writes `report.md` (counts
//! per class, then per family with the first outcome of each class), `summary.json` and every
//! failing mutant (`failures/`) into DIR (default `target/fuzz/`), and exits non-zero if
//! anything failed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use deorbit::sim::SplitMix64;
use serde_json::json;
use toml::Value;

use crate::fuzz_faults::FS_FAULTS;

/// One way to change a value: the nine of the issue, and three physical extremes a valid-looking
/// scenario can carry (a value a million times smaller or larger, an angle of half a turn).
const MUTATIONS: [&str; 12] = [
    "zero",
    "negative",
    "tiny",
    "huge",
    "nan",
    "infinity",
    "wrong_type",
    "missing",
    "extra",
    "scale_down",
    "scale_up",
    "half_turn",
];

/// Leaf key paths of a TOML table (arrays are leaves).
fn leaves(prefix: &[String], v: &Value, out: &mut Vec<Vec<String>>) {
    if let Value::Table(t) = v {
        for (k, x) in t {
            let mut p = prefix.to_vec();
            p.push(k.clone());
            if x.is_table() {
                leaves(&p, x, out);
            } else {
                out.push(p);
            }
        }
    }
}

fn mutate_number(v: &Value, how: &str) -> Option<Value> {
    let f = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        _ => return None,
    };
    Some(match how {
        "zero" => Value::Float(0.0),
        "negative" => Value::Float(-(f.abs().max(1.0))),
        "tiny" => Value::Float(1e-300),
        "huge" => Value::Float(1e300),
        "nan" => Value::Float(f64::NAN),
        "infinity" => Value::Float(f64::INFINITY),
        "scale_down" => Value::Float(f * 1e-6),
        "scale_up" => Value::Float(f * 1e6),
        "half_turn" => Value::Float(180.0),
        _ => return None,
    })
}

/// The mutated value, or `None` for removal; `Err` when the mutation does not apply.
fn mutate(v: &Value, how: &str) -> Result<Option<Value>, ()> {
    match (how, v) {
        ("missing", _) => Ok(None),
        ("wrong_type", Value::String(_)) => Ok(Some(Value::Float(1.0))),
        ("wrong_type", _) => Ok(Some(Value::String("x".into()))),
        ("extra", Value::Array(a)) => {
            let mut a = a.clone();
            a.push(a.first().cloned().unwrap_or(Value::Float(0.0)));
            Ok(Some(Value::Array(a)))
        }
        ("extra", _) => Err(()),
        (_, Value::Array(a)) if !a.is_empty() => {
            // One element of the array.
            let mut a = a.clone();
            let m = mutate_number(&a[0], how).ok_or(())?;
            a[0] = m;
            Ok(Some(Value::Array(a)))
        }
        _ => mutate_number(v, how).map(Some).ok_or(()),
    }
}

fn set(root: &mut Value, path: &[String], value: Option<Value>) {
    let mut t = root;
    for k in &path[..path.len() - 1] {
        t = t.get_mut(k).expect("path exists");
    }
    let table = t.as_table_mut().expect("a table");
    match value {
        Some(v) => {
            table.insert(path[path.len() - 1].clone(), v);
        }
        None => {
            table.remove(&path[path.len() - 1]);
        }
    }
}

/// What a process did.
pub(crate) struct Ran {
    code: Option<i32>,
    pub(crate) stderr: String,
    timed_out: bool,
}

/// How long a mutant may run: `cpu` of processor time (user and system, read from `/proc`, so the
/// limit means the same on a loaded machine as on an idle one), and `wall` of wall-clock time at
/// most (a process that waits instead of computing; the only limit where `/proc` is missing).
#[derive(Clone, Copy)]
pub(crate) struct Limit {
    cpu: Duration,
    wall: Duration,
}

/// The processor time a process has used so far (Linux `/proc/PID/stat`: utime and stime, fields
/// 14 and 15 of proc(5), in ticks of USER_HZ = 100), or `None` where it cannot be read.
fn cpu_time(pid: u32) -> Option<Duration> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The fields after the command name, which is in parentheses and may hold spaces.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let tick = |i: usize| fields.get(i)?.parse::<u64>().ok();
    Some(Duration::from_millis((tick(11)? + tick(12)?) * 10))
}

pub(crate) fn run(bin: &Path, args: &[&str], limit: Limit) -> anyhow::Result<Ran> {
    run_command(Command::new(bin), args, limit)
}

/// [`run`] of a command prepared by the caller (a shell that sets a limit first).
pub(crate) fn run_command(mut cmd: Command, args: &[&str], limit: Limit) -> anyhow::Result<Ran> {
    let mut child = cmd
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot run {}", cmd.get_program().to_string_lossy()))?;
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            let mut stderr = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut stderr);
            }
            return Ok(Ran {
                code: status.code(),
                stderr,
                timed_out: false,
            });
        }
        let cpu = cpu_time(child.id());
        if cpu.is_some_and(|t| t > limit.cpu) || start.elapsed() > limit.wall {
            let _ = child.kill();
            let _ = child.wait();
            let cpu = cpu.map_or("unknown".into(), |t| format!("{:.0} s", t.as_secs_f64()));
            return Ok(Ran {
                code: None,
                stderr: format!(
                    "killed after {cpu} of processor time, {:.0} s of wall time",
                    start.elapsed().as_secs_f64()
                ),
                timed_out: true,
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub(crate) fn classify(r: &Ran) -> &'static str {
    if r.timed_out {
        "timeout"
    } else if r.stderr.contains("panicked") {
        "panic"
    } else if r.code.is_none() {
        "abort"
    } else if r.code == Some(0) {
        "finite"
    } else if r.stderr.trim_end().lines().count() != 1 {
        "multi_line"
    } else {
        "refused"
    }
}

/// The summary keys that are `null` by contract when the figure does not exist
/// (`docs/outputs.md`); anywhere else `null` is how serde_json writes NaN or infinity.
const NULLABLE: [&str; 9] = [
    "v_max",
    "contact_onset_time",
    "impact_velocity",
    "first_undershoot",
    "steady_state_error",
    "steady_state_force",
    "first_undershoot_time",
    "undershoot_eq57",
    "min_contact_error",
];

/// Whether a summary holds only finite numbers (and `null` only where documented).
fn summary_is_finite(v: &serde_json::Value) -> bool {
    fn finite(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Null => false,
            serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            serde_json::Value::Array(a) => a.iter().all(finite),
            _ => true,
        }
    }
    v.as_object().is_some_and(|o| {
        o.iter()
            .all(|(k, x)| finite(x) || (x.is_null() && NULLABLE.contains(&k.as_str())))
    })
}

/// The fuzz options.
struct FuzzArgs {
    seconds: f64,
    mutants: usize,
    seed: u64,
    out: PathBuf,
    /// The binary to try (default the `deorbit` beside this xtask, i.e. of the same build): an
    /// older build for before/after counts.
    bin: Option<PathBuf>,
    /// How many mutants run at once.
    jobs: usize,
    /// Only these examples (file stems); default all.
    only: Vec<String>,
    /// The families drawn from: `scenario` (mutated keys and tables), `fs` (filesystem faults,
    /// `fuzz_faults.rs`); default both.
    families: Vec<String>,
    /// A Python interpreter with the package installed: the `python` family
    /// (`python/tests/fuzz_api.py`) runs with it after the mutants.
    python: Option<PathBuf>,
    /// How many Python calls (1000).
    python_calls: usize,
}

fn parse_args(args: &[String]) -> anyhow::Result<FuzzArgs> {
    let mut a = FuzzArgs {
        seconds: f64::INFINITY,
        mutants: usize::MAX,
        seed: 1,
        out: crate::target_dir().join("fuzz"),
        bin: None,
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        only: Vec::new(),
        families: vec!["scenario".into(), "fs".into()],
        python: None,
        python_calls: 1000,
    };
    let mut i = 0;
    while i < args.len() {
        let value = args.get(i + 1).context("an option needs a value")?;
        match args[i].as_str() {
            "--seconds" => a.seconds = value.parse().context("--seconds takes a number")?,
            "--mutants" => a.mutants = value.parse().context("--mutants takes a whole number")?,
            "--seed" => a.seed = value.parse().context("--seed takes a whole number")?,
            "--jobs" => {
                a.jobs = value
                    .parse()
                    .ok()
                    .filter(|&j| j > 0)
                    .context("--jobs takes a whole number of at least 1")?
            }
            "--out" => a.out = PathBuf::from(value),
            "--bin" => a.bin = Some(PathBuf::from(value)),
            "--only" => a.only = value.split(',').map(str::to_string).collect(),
            "--python" => a.python = Some(PathBuf::from(value)),
            "--python-calls" => {
                a.python_calls = value
                    .parse()
                    .context("--python-calls takes a whole number")?
            }
            "--family" => {
                a.families = value.split(',').map(str::to_string).collect();
                if let Some(f) = a
                    .families
                    .iter()
                    .find(|f| !["scenario", "fs"].contains(&f.as_str()))
                {
                    bail!("--family {f}: the families are scenario and fs");
                }
            }
            other => {
                bail!(
                    "unknown fuzz option '{other}' (--seconds N --mutants N --seed S --jobs J --out DIR --bin PATH --only NAME,NAME --family scenario,fs --python PYTHON --python-calls N)"
                )
            }
        }
        i += 2;
    }
    if a.seconds.is_infinite() && a.mutants == usize::MAX {
        a.seconds = 60.0;
    }
    Ok(a)
}

/// An example: its name, its TOML and its leaf key paths.
type Base = (String, Value, Vec<Vec<String>>);

fn load_examples(root: &Path) -> anyhow::Result<Vec<Base>> {
    let mut bases = Vec::new();
    for e in std::fs::read_dir(root.join("examples"))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "toml") {
            let v: Value = toml::from_str(&std::fs::read_to_string(&p)?)?;
            let mut paths = Vec::new();
            leaves(&[], &v, &mut paths);
            bases.push((
                p.file_stem().unwrap().to_string_lossy().to_string(),
                v,
                paths,
            ));
        }
    }
    bases.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(bases)
}

/// `check`, then (if accepted) `simulate`, on one mutant file: its class and the stderr that
/// explains it.
fn run_mutant(
    bin: &Path,
    file: &Path,
    run_dir: &Path,
    limit: Limit,
) -> anyhow::Result<(&'static str, String)> {
    let check = run(bin, &["check", file.to_str().unwrap()], limit)?;
    let class = classify(&check);
    if class != "finite" {
        return Ok((class, check.stderr.trim().to_string()));
    }
    let sim = run(
        bin,
        &[
            "simulate",
            file.to_str().unwrap(),
            "--out",
            run_dir.to_str().unwrap(),
        ],
        limit,
    )?;
    let mut class = classify(&sim);
    // Set-up, or a failure at t = 0 (the first step, which `check` takes too).
    if class == "refused"
        && (sim.stderr.contains("setting up") || sim.stderr.contains("at t = 0.000000 s"))
    {
        class = "check_then_setup";
    }
    if class == "finite" {
        let summary = std::fs::read_to_string(run_dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        if !summary.as_ref().is_some_and(summary_is_finite) {
            class = "non_finite";
        }
    }
    let _ = std::fs::remove_dir_all(run_dir);
    Ok((class, sim.stderr.trim().to_string()))
}

/// One drawn mutant: its number in drawing order, what was changed, and its TOML.
struct Mutant {
    n: usize,
    label: String,
    text: String,
    /// A filesystem fault and the verb that meets it (the `fs` family), with the generator
    /// state its parameter is drawn from.
    fault: Option<(&'static str, &'static str, u64)>,
}

/// What a mutant did: its class and the stderr that explains it.
struct Outcome {
    n: usize,
    label: String,
    class: &'static str,
    stderr: String,
    text: String,
}

/// The seeded stream of mutants: the same sequence whatever the number of workers.
struct Draw {
    bases: Vec<Base>,
    families: Vec<String>,
    g: SplitMix64,
    drawn: usize,
    mutants: usize,
    seconds: f64,
    start: Instant,
}

impl Draw {
    /// The next mutant: one key changed (half of them), two or three keys at once (a quarter),
    /// or a whole table changed (a quarter: removed, written as an array, or an `[orbit]` table
    /// added to or removed from the example, [`TABLE_MUTATIONS`]).
    fn next(&mut self) -> anyhow::Result<Option<Mutant>> {
        while self.start.elapsed().as_secs_f64() < self.seconds && self.drawn < self.mutants {
            let g = &mut self.g;
            let (name, base, paths) =
                &self.bases[(g.next_u64() % self.bases.len() as u64) as usize];
            let mut v = base.clone();
            let fs = match self.families.len() {
                1 => self.families[0] == "fs",
                _ => g.next_u64() % 5 == 4,
            };
            if fs {
                let fault = FS_FAULTS[(g.next_u64() % FS_FAULTS.len() as u64) as usize];
                let verb = if g.next_u64().is_multiple_of(4) {
                    "plan"
                } else {
                    "simulate"
                };
                shorten(&mut v);
                let n = self.drawn;
                self.drawn += 1;
                return Ok(Some(Mutant {
                    n,
                    label: format!("{name}: {verb} meets {fault}"),
                    text: toml::to_string(&v)?,
                    fault: Some((fault, verb, g.next_u64())),
                }));
            }
            let family = g.next_u64() % 4;
            let label = if family == 3 {
                let how = TABLE_MUTATIONS[(g.next_u64() % TABLE_MUTATIONS.len() as u64) as usize];
                let Some(label) = mutate_table(&mut v, how, g) else {
                    continue;
                };
                label
            } else {
                let keys = if family == 2 {
                    2 + (g.next_u64() % 2) as usize
                } else {
                    1
                };
                let mut labels = Vec::new();
                for _ in 0..keys {
                    let path = &paths[(g.next_u64() % paths.len() as u64) as usize];
                    let how = MUTATIONS[(g.next_u64() % MUTATIONS.len() as u64) as usize];
                    let Some(leaf) = path.iter().try_fold(&v, |v, k| v.get(k)) else {
                        continue;
                    };
                    let Ok(value) = mutate(leaf, how) else {
                        continue;
                    };
                    set(&mut v, path, value);
                    cap_steps(&mut v, path);
                    labels.push(format!("{} {how}", path.join(".")));
                }
                if labels.is_empty() {
                    continue;
                }
                labels.join(" + ")
            };
            let n = self.drawn;
            self.drawn += 1;
            return Ok(Some(Mutant {
                n,
                label: format!("{name}: {label}"),
                text: toml::to_string(&v)?,
                fault: None,
            }));
        }
        Ok(None)
    }
}

/// Cuts an example's run to 20 s (a filesystem fault needs a run, not a long one).
fn shorten(v: &mut Value) {
    if let Some(t) = v.get_mut("simulation").and_then(|s| s.as_table_mut())
        && let Some(d) = t.get("duration").and_then(Value::as_float)
    {
        t.insert("duration".into(), Value::Float(d.min(20.0)));
    }
}

/// Changes of a whole table.
const TABLE_MUTATIONS: [&str; 3] = ["table_missing", "table_as_array", "orbit_toggled"];

/// Applies a table mutation to `v` (a table drawn with `g`): its label, or `None` when it does
/// not apply.
fn mutate_table(v: &mut Value, how: &str, g: &mut SplitMix64) -> Option<String> {
    let root = v.as_table_mut()?;
    if how == "orbit_toggled" {
        if root.remove("orbit").is_some() {
            return Some("orbit removed".into());
        }
        let orbit: Value =
            toml::from_str("altitude = 500e3\ninclination_deg = 51.6\ntarget_drag_area = 1.0\n")
                .ok()?;
        root.insert("orbit".into(), orbit);
        return Some("orbit added (500 km)".into());
    }
    let tables: Vec<String> = root
        .iter()
        .filter(|(_, x)| x.is_table())
        .map(|(k, _)| k.clone())
        .collect();
    if tables.is_empty() {
        return None;
    }
    let key = tables[(g.next_u64() % tables.len() as u64) as usize].clone();
    if how == "table_missing" {
        root.remove(&key);
    } else {
        let t = root.remove(&key)?;
        root.insert(key.clone(), Value::Array(vec![t]));
    }
    Some(format!("{key} {how}"))
}

/// The step budget of every mutant (`simulation.max_steps`, unless the mutant changes that key):
/// a quarter of the default budget's floor and twice the most any example takes (115,001 steps,
/// `sampled_control`). A mutant that makes the run stiff reaches it in about 15 s of processor
/// time instead of a minute at the default budget, through the same refusal; the step budget's
/// own handling is the part of a run this leaves out past 250,000 steps.
const MUTANT_MAX_STEPS: i64 = 250_000;

/// Sets [`MUTANT_MAX_STEPS`] in `scenario` unless `mutated` is the budget's own key.
fn cap_steps(scenario: &mut Value, mutated: &[String]) {
    if mutated == ["simulation", "max_steps"] {
        return;
    }
    if let Some(t) = scenario
        .get_mut("simulation")
        .and_then(|s| s.as_table_mut())
    {
        t.entry("max_steps")
            .or_insert(Value::Integer(MUTANT_MAX_STEPS));
    }
}

/// Runs mutants from `draw` until it is empty (one worker).
fn work(
    bin: &Path,
    dir: &Path,
    draw: &Mutex<Draw>,
    done: &Mutex<Vec<Outcome>>,
) -> anyhow::Result<()> {
    // A timeout is a run that does not stop at its step budget: a UR5 mutant that uses a budget
    // of 1,000,000 steps in full takes 57 s of processor time on the machine the limit was set
    // on (the mutants' budget is a quarter of that), and machines of this kind differ by up to
    // 1.8 times.
    let limit = Limit {
        cpu: Duration::from_secs(240),
        wall: Duration::from_secs(600),
    };
    loop {
        let next = draw.lock().expect("no worker panics").next()?;
        let Some(m) = next else { return Ok(()) };
        let file = dir.join("examples").join(format!("m{}.toml", m.n));
        std::fs::write(&file, &m.text)?;
        let run_dir = dir.join(format!("run{}", m.n));
        let (class, stderr) = match m.fault {
            None => run_mutant(bin, &file, &run_dir, limit)?,
            Some((fault, verb, seed)) => {
                let mut g = SplitMix64::new(seed);
                crate::fuzz_faults::run_fault(bin, &file, &run_dir, (fault, verb), &mut g, limit)?
            }
        };
        let _ = std::fs::remove_file(&file);
        done.lock().expect("no worker panics").push(Outcome {
            n: m.n,
            label: m.label,
            class,
            stderr,
            text: m.text,
        });
    }
}

/// `cargo xtask fuzz`.
pub fn fuzz(args: &[String]) -> anyhow::Result<bool> {
    let a = parse_args(args)?;
    let root = crate::root();
    let bin = match &a.bin {
        Some(bin) => bin.clone(),
        None => std::env::current_exe()
            .context("locating the running binary")?
            .with_file_name("deorbit"),
    };
    if !bin.exists() {
        bail!(
            "{} is missing: build it with `cargo build --bin deorbit` (or give --bin PATH)",
            bin.display()
        );
    }
    // Mutants live in OUT/work/examples so the examples' relative URDF paths resolve.
    let (out, work_dir) = (&a.out, a.out.join("work"));
    let _ = std::fs::remove_dir_all(out);
    std::fs::create_dir_all(work_dir.join("examples"))?;
    std::fs::create_dir_all(out.join("failures"))?;
    #[cfg(unix)]
    std::os::unix::fs::symlink(root.join("models"), work_dir.join("models"))?;
    let mut bases = load_examples(&root)?;
    if !a.only.is_empty() {
        bases.retain(|b| a.only.contains(&b.0));
        if bases.is_empty() {
            bail!("--only {}: no such example", a.only.join(","));
        }
    }
    let start = Instant::now();
    let draw = Mutex::new(Draw {
        bases,
        families: a.families.clone(),
        g: SplitMix64::new(a.seed),
        drawn: 0,
        mutants: a.mutants,
        seconds: a.seconds,
        start,
    });
    let done = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..a.jobs)
            .map(|_| s.spawn(|| work(&bin, &work_dir, &draw, &done)))
            .collect();
        workers
            .into_iter()
            .try_for_each(|w| w.join().expect("no worker panics"))
    })?;
    let mut outcomes = done.into_inner().expect("no worker panics");
    outcomes.sort_by_key(|o| o.n);
    let (mut counts, mut families, mut failures) = tally(&outcomes, out)?;
    let mut n = outcomes.len();
    if let Some(py) = &a.python {
        n += python_family(
            py,
            &root,
            (a.seed, a.python_calls),
            &mut counts,
            &mut families,
            &mut failures,
        )?;
    }
    write_report(
        out,
        (a.seed, n, start.elapsed().as_secs_f64()),
        &counts,
        &families,
        &failures,
    )?;
    Ok(failures.is_empty())
}

/// Counts per class, per family, and the failures (input, class, stderr).
type Tally = (
    BTreeMap<&'static str, usize>,
    Families,
    Vec<(String, &'static str, String)>,
);

/// The mutants' counts per class and per family (`scenario`, `fs FAULT`), and their failures,
/// each failing mutant written into `out/failures/`.
fn tally(outcomes: &[Outcome], out: &Path) -> anyhow::Result<Tally> {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut families = Families::new();
    let mut failures = Vec::new();
    for o in outcomes {
        *counts.entry(o.class).or_default() += 1;
        let family = match o.label.split_once(" meets ") {
            Some((_, fault)) => format!("fs {fault}"),
            None => "scenario".to_string(),
        };
        let f = families.entry(family).or_default();
        *f.0.entry(o.class).or_default() += 1;
        f.1.entry(o.class)
            .or_insert_with(|| format!("{}: {}", o.label, o.stderr));
        if !matches!(o.class, "finite" | "refused") {
            failures.push((o.label.clone(), o.class, o.stderr.clone()));
            std::fs::write(out.join("failures").join(format!("m{}.toml", o.n)), &o.text)?;
        }
    }
    Ok((counts, families, failures))
}

/// The `python` family: `python/tests/fuzz_api.py` run by `py` with `seed` for `calls` calls
/// (each call's runs are short: about 5 ms a call), its classes merged into the counts (`panic`
/// and `other` are failures). Returns the number of calls.
fn python_family(
    py: &Path,
    root: &Path,
    (seed, calls): (u64, usize),
    counts: &mut BTreeMap<&'static str, usize>,
    families: &mut Families,
    failures: &mut Vec<(String, &'static str, String)>,
) -> anyhow::Result<usize> {
    let script = root.join("python/tests/fuzz_api.py");
    let out = Command::new(py)
        .arg(&script)
        .args(["--seed", &seed.to_string(), "--calls", &calls.to_string()])
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("cannot run {}", py.display()))?;
    if !out.status.success() {
        bail!(
            "{} {} failed: {}",
            py.display(),
            script.display(),
            out.status
        );
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .with_context(|| format!("{} printed no JSON", script.display()))?;
    let family = families.entry("python".to_string()).or_default();
    for (class, c) in v["counts"].as_object().into_iter().flatten() {
        let class: &'static str = match class.as_str() {
            "clean" => "clean",
            "passed_through" => "passed_through",
            "panic" => "panic",
            _ => "other",
        };
        let c = c.as_u64().unwrap_or(0) as usize;
        *counts.entry(class).or_default() += c;
        *family.0.entry(class).or_default() += c;
    }
    for f in v["failures"].as_array().into_iter().flatten() {
        let class = if f["class"] == "panic" {
            "panic"
        } else {
            "other"
        };
        let (input, error) = (f["input"].to_string(), f["error"].to_string());
        family
            .1
            .entry(class)
            .or_insert_with(|| format!("{input}: {error}"));
        failures.push((format!("python: {input}"), class, error));
    }
    Ok(calls)
}

/// Counts per family (`scenario`, `fs FAULT`) and class, with the first outcome of each class.
type Families = BTreeMap<
    String,
    (
        BTreeMap<&'static str, usize>,
        BTreeMap<&'static str, String>,
    ),
>;

/// `text` on one line, cut to `max` characters.
pub(crate) fn shorten_line(text: &str, max: usize) -> String {
    let one = text.replace('\n', " ");
    match one.char_indices().nth(max) {
        Some((i, _)) => format!("{}...", &one[..i]),
        None => one,
    }
}

/// `report.md` and `summary.json`; prints the report.
fn write_report(
    out: &Path,
    (seed, n, wall): (u64, usize, f64),
    counts: &BTreeMap<&str, usize>,
    families: &Families,
    failures: &[(String, &str, String)],
) -> anyhow::Result<()> {
    let mut md = format!("# Fuzz (seed {seed}, {n} mutants, {wall:.0} s)\n\n");
    for (k, c) in counts {
        md += &format!("- {k}: {c}\n");
    }
    md += "\n## By family (the first outcome of each class)\n\n";
    for (family, (c, first)) in families {
        md += &format!("- {family}: {c:?}\n");
        for (class, example) in first {
            md += &format!("  - {class}: {}\n", crate::fuzz::shorten_line(example, 300));
        }
    }
    md += "\n## Failures\n\n";
    for (label, class, err) in failures {
        md += &format!("- {class}: {label}: {}\n", err.replace('\n', " "));
    }
    std::fs::write(out.join("report.md"), &md)?;
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&json!({
            "schema_version": 1,
            "seed": seed,
            "mutants": n,
            "counts": counts,
            "by_family": families.iter().map(|(k, v)| (k.clone(), json!(v.0))).collect::<BTreeMap<_, _>>(),
            "failures": failures.iter().map(|f| json!({"input": f.0, "class": f.1, "stderr": f.2})).collect::<Vec<_>>(),
        }))?,
    )?;
    print!("{md}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn processor_time_grows_while_this_process_computes() {
        let before = cpu_time(std::process::id()).expect("/proc/PID/stat on Linux");
        let start = Instant::now();
        let mut x = 0u64;
        while start.elapsed() < Duration::from_millis(300) {
            x = std::hint::black_box(x.wrapping_add(1));
        }
        let after = cpu_time(std::process::id()).expect("/proc/PID/stat on Linux");
        assert!(after > before, "{before:?} -> {after:?}");
    }

    #[test]
    fn mutations_change_what_they_say() {
        let v = Value::Float(2.5);
        assert_eq!(mutate(&v, "negative").unwrap(), Some(Value::Float(-2.5)));
        assert!(matches!(mutate(&v, "nan").unwrap(), Some(Value::Float(f)) if f.is_nan()));
        assert_eq!(mutate(&v, "missing").unwrap(), None);
        assert_eq!(
            mutate(&v, "wrong_type").unwrap(),
            Some(Value::String("x".into()))
        );
        assert!(mutate(&v, "extra").is_err());
        let a = Value::Array(vec![Value::Float(1.0), Value::Float(2.0)]);
        let Some(Value::Array(b)) = mutate(&a, "extra").unwrap() else {
            panic!("an array")
        };
        assert_eq!(b.len(), 3);
        let Some(Value::Array(c)) = mutate(&a, "huge").unwrap() else {
            panic!("an array")
        };
        assert_eq!(c[0], Value::Float(1e300));
        assert!(mutate(&Value::Boolean(true), "zero").is_err());
    }

    #[test]
    fn a_summary_with_an_undocumented_null_is_not_finite() {
        let ok = json!({"v_max": null, "steps": 3, "peak_base_force": [1.0, 0.0, 0.0]});
        assert!(summary_is_finite(&ok));
        // NaN is written as null: in a field that is never null it is a non-finite output.
        let nan = json!({"max_w_condition": null});
        assert!(!summary_is_finite(&nan));
        let nan_in_array = json!({"peak_joint_torques": [1.0, null]});
        assert!(!summary_is_finite(&nan_in_array));
    }

    #[test]
    fn outcomes_are_classified() {
        let ran = |code: Option<i32>, stderr: &str, timed_out: bool| Ran {
            code,
            stderr: stderr.into(),
            timed_out,
        };
        assert_eq!(classify(&ran(Some(0), "", false)), "finite");
        assert_eq!(
            classify(&ran(Some(1), "error: x.toml: k: bad\n", false)),
            "refused"
        );
        assert_eq!(classify(&ran(Some(1), "a\nb\n", false)), "multi_line");
        assert_eq!(
            classify(&ran(Some(101), "thread 'main' panicked at", false)),
            "panic"
        );
        assert_eq!(classify(&ran(None, "", false)), "abort");
        assert_eq!(classify(&ran(None, "", true)), "timeout");
    }
}
