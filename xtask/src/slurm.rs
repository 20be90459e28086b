//! Sweeps on a Slurm cluster: the code version every shard records, the shard record the merge
//! checks, and `--slurm`, which writes and submits a job array of shards and a merge job.
//!
//! A shard writes its outputs into a hidden sibling folder and swaps it into place at the end, so
//! a shard that is rerun (requeued, preempted) replaces its own output whole, and a killed shard
//! leaves either its previous output or none, never half of one. `shard.json` beside the outputs
//! records the code version (crate version, git commit and dirty flag, SHA-256 of the binary),
//! the seed, the total case count, the step tolerance and the shard `K/N`; the merge refuses
//! shards that are missing, duplicated, or from another code version, seed, case count or
//! tolerance, naming them, unless `--partial` asks for what is there (and the report says so).

use std::path::{Path, PathBuf};
use std::process::Command;

use deorbit::sim::CaseMethod;
use deorbit::slurm::{max_array_size, quote};

use anyhow::{Context, bail};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};

/// What built a shard's results.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CodeVersion {
    /// The xtask crate's version (the workspace's).
    pub crate_version: String,
    /// Git commit (`DEORBIT_GIT_COMMIT`, set by `--slurm`, or `git rev-parse HEAD`; "unknown").
    pub git_commit: String,
    /// Whether the work tree had changes (`DEORBIT_GIT_DIRTY`, or `git status --porcelain`).
    pub git_dirty: bool,
    /// SHA-256 of the running binary.
    pub binary_sha256: String,
}

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The commit and dirty flag of the work tree the command runs in.
pub fn git_state() -> (String, bool) {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    (commit, dirty)
}

/// SHA-256 of a file, hex.
pub fn sha256_file(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

impl CodeVersion {
    /// The version of the running binary.
    pub fn current() -> anyhow::Result<Self> {
        let exe = std::env::current_exe().context("locating the running binary")?;
        let (commit, dirty) = match std::env::var("DEORBIT_GIT_COMMIT") {
            Ok(c) => (
                c,
                std::env::var("DEORBIT_GIT_DIRTY").is_ok_and(|d| d == "true"),
            ),
            Err(_) => git_state(),
        };
        Ok(Self {
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: commit,
            git_dirty: dirty,
            binary_sha256: sha256_file(&exe)?,
        })
    }

    fn json(&self) -> Value {
        json!({
            "crate_version": self.crate_version,
            "git_commit": self.git_commit,
            "git_dirty": self.git_dirty,
            "binary_sha256": self.binary_sha256,
        })
    }

    fn from_json(v: &Value) -> Option<Self> {
        Some(Self {
            crate_version: v["crate_version"].as_str()?.to_string(),
            git_commit: v["git_commit"].as_str()?.to_string(),
            git_dirty: v["git_dirty"].as_bool()?,
            binary_sha256: v["binary_sha256"].as_str()?.to_string(),
        })
    }
}

/// `shard.json`: what a shard ran.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardRecord {
    /// The code.
    pub code: CodeVersion,
    /// Seed.
    pub seed: u64,
    /// Total case count of the sweep (all shards).
    pub cases: u64,
    /// Step tolerance.
    pub step_tolerance: f64,
    /// The cases' integrator.
    pub method: CaseMethod,
    /// `(K, N)`.
    pub shard: (u64, u64),
    /// Cases this shard ran.
    pub shard_cases: usize,
}

/// The shard record's file name.
pub const SHARD_RECORD: &str = "shard.json";

impl ShardRecord {
    /// As JSON.
    pub fn json(&self) -> Value {
        json!({
            "schema_version": 1,
            "code": self.code.json(),
            "seed": self.seed,
            "cases": self.cases,
            "step_tolerance": self.step_tolerance,
            "method": self.method.name(),
            "shard": [self.shard.0, self.shard.1],
            "shard_cases": self.shard_cases,
        })
    }

    /// Reads `DIR/shard.json`.
    pub fn read(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join(SHARD_RECORD);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "{}: not a finished shard output (no {SHARD_RECORD})",
                dir.display()
            )
        })?;
        let v: Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
        let bad = || {
            anyhow::anyhow!(
                "{}: a field is missing or has the wrong type",
                path.display()
            )
        };
        Ok(Self {
            code: CodeVersion::from_json(&v["code"]).ok_or_else(bad)?,
            seed: v["seed"].as_u64().ok_or_else(bad)?,
            cases: v["cases"].as_u64().ok_or_else(bad)?,
            step_tolerance: v["step_tolerance"].as_f64().ok_or_else(bad)?,
            // A shard written before the method was recorded ran DOPRI5.
            method: match v.get("method") {
                None => CaseMethod::Dopri5,
                Some(m) => m.as_str().and_then(CaseMethod::from_name).ok_or_else(bad)?,
            },
            shard: (
                v["shard"][0].as_u64().ok_or_else(bad)?,
                v["shard"][1].as_u64().ok_or_else(bad)?,
            ),
            shard_cases: v["shard_cases"].as_u64().ok_or_else(bad)? as usize,
        })
    }
}

/// What a merge took.
#[derive(Clone, Debug, PartialEq)]
pub struct MergePlan {
    /// The record all shards share (its `shard` is the first's).
    pub record: ShardRecord,
    /// Shards present, `K` ascending, with their folders.
    pub present: Vec<(u64, PathBuf)>,
    /// Shards missing (`K`), when a partial merge was asked for.
    pub missing: Vec<u64>,
}

/// A shard record `r` (from `dir`) must come from the same sweep and code as the first one
/// `f` (from `fdir`): the error names the first field that differs.
fn same_sweep(
    (f, fdir): (&ShardRecord, &Path),
    (r, dir): (&ShardRecord, &Path),
) -> anyhow::Result<()> {
    let differs = |what: &str, a: String, b: String| {
        anyhow::anyhow!(
            "{}: {what} {b} differs from {}'s {a}; every shard of a merge must come from the same sweep and code",
            dir.display(),
            fdir.display()
        )
    };
    if f.code != r.code {
        let (what, a, b) = code_difference(&f.code, &r.code);
        return Err(differs(what, a, b));
    }
    let fields = [
        ("seed", f.seed.to_string(), r.seed.to_string()),
        ("case count", f.cases.to_string(), r.cases.to_string()),
        (
            "step tolerance",
            f.step_tolerance.to_string(),
            r.step_tolerance.to_string(),
        ),
        ("method", f.method.name().into(), r.method.name().into()),
        ("shard count", f.shard.1.to_string(), r.shard.1.to_string()),
    ];
    match fields.into_iter().find(|(_, a, b)| a != b) {
        Some((what, a, b)) => Err(differs(what, a, b)),
        None => Ok(()),
    }
}

/// The first of the crate version, the git commit and the binary's hash that differs between
/// two code versions: its name and the two values.
fn code_difference(a: &CodeVersion, b: &CodeVersion) -> (&'static str, String, String) {
    let commit = |c: &CodeVersion| {
        format!(
            "{}{}",
            c.git_commit,
            if c.git_dirty { " (dirty)" } else { "" }
        )
    };
    if a.crate_version != b.crate_version {
        (
            "crate version",
            a.crate_version.clone(),
            b.crate_version.clone(),
        )
    } else if a.git_commit != b.git_commit || a.git_dirty != b.git_dirty {
        ("git commit", commit(a), commit(b))
    } else {
        (
            "binary SHA-256",
            a.binary_sha256.clone(),
            b.binary_sha256.clone(),
        )
    }
}

/// Checks the shard folders for a merge (module docs).
pub fn check_shards(dirs: &[PathBuf], partial: bool) -> anyhow::Result<MergePlan> {
    let mut first: Option<(ShardRecord, PathBuf)> = None;
    let mut present: Vec<(u64, PathBuf)> = Vec::new();
    for dir in dirs {
        let r = ShardRecord::read(dir)?;
        if let Some((f, fdir)) = &first {
            same_sweep((f, fdir), (&r, dir))?;
        } else {
            first = Some((r.clone(), dir.clone()));
        }
        if let Some((_, other)) = present.iter().find(|(k, _)| *k == r.shard.0) {
            bail!(
                "shard {}/{} is there twice: {} and {}",
                r.shard.0,
                r.shard.1,
                other.display(),
                dir.display()
            );
        }
        present.push((r.shard.0, dir.clone()));
    }
    let Some((record, _)) = first else {
        bail!("no shard folders to merge");
    };
    present.sort_by_key(|(k, _)| *k);
    let n = record.shard.1;
    let missing: Vec<u64> = (1..=n)
        .filter(|k| !present.iter().any(|(p, _)| p == k))
        .collect();
    if !missing.is_empty() && !partial {
        bail!(
            "shards {} of {n} are missing (no finished output among the folders given; a failed or unfinished shard leaves none): rerun them, or merge what is there with --partial",
            missing
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(MergePlan {
        record,
        present,
        missing,
    })
}

/// Writes a sweep's outputs through `write(dir)` into a hidden sibling of `out` and swaps it into
/// place: a rerun replaces the whole folder, a killed run leaves the old one.
pub fn write_swapped(
    out: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<bool>,
) -> anyhow::Result<bool> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
    let name = out
        .file_name()
        .context("--out needs a folder name")?
        .to_string_lossy()
        .to_string();
    let pid = std::process::id();
    let tmp = parent.join(format!(".{name}.tmp-{pid}"));
    let old = parent.join(format!(".{name}.old-{pid}"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    let ok = match write(&tmp) {
        Ok(ok) => ok,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    if out.exists() {
        std::fs::rename(out, &old)
            .with_context(|| format!("moving the previous {} aside", out.display()))?;
    }
    std::fs::rename(&tmp, out)
        .with_context(|| format!("moving the new {} into place", out.display()))?;
    if old.exists() {
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("removing the previous output {}", old.display()))?;
    }
    Ok(ok)
}

/// `--slurm` options.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmOptions {
    /// Number of shards (array tasks).
    pub shards: u64,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` per shard (Slurm's formats, e.g. `01:00:00`).
    pub time: Option<String>,
    /// CPUs per shard (1).
    pub cpus_per_task: u64,
    /// At most this many shards at once (`--array=1-N%K`).
    pub throttle: Option<u64>,
    /// Extra `#SBATCH` lines, as given (e.g. `--account=abc`).
    pub extra: Vec<String>,
    /// Write and print the scripts, submit nothing.
    pub dry_run: bool,
}

/// The job-array and merge scripts for a sweep of `cases` cases with `seed`, tolerance `tol` and
/// `method` in `dir` (absolute), with the code version `(commit, dirty)`.
pub fn scripts(
    o: &SlurmOptions,
    dir: &Path,
    (cases, seed): (u64, u64),
    (tol, method): (f64, CaseMethod),
    (commit, dirty): (&str, bool),
) -> (String, String) {
    let d = dir.display().to_string();
    let n = o.shards;
    let mut head = String::from("#!/bin/bash\n");
    let mut common = Vec::new();
    if let Some(p) = &o.partition {
        common.push(format!("#SBATCH --partition={p}"));
    }
    for l in &o.extra {
        common.push(format!("#SBATCH {l}"));
    }
    let env = format!(
        "export DEORBIT_GIT_COMMIT={}\nexport DEORBIT_GIT_DIRTY={dirty}\nset -euo pipefail\n",
        quote(commit)
    );
    let array = match o.throttle {
        Some(k) => format!("1-{n}%{k}"),
        None => format!("1-{n}"),
    };
    head += &format!(
        "#SBATCH --job-name=deorbit-sweep\n#SBATCH --array={array}\n#SBATCH --cpus-per-task={}\n#SBATCH --output={d}/logs/shard_%a.out\n#SBATCH --requeue\n",
        o.cpus_per_task
    );
    if let Some(t) = &o.time {
        head += &format!("#SBATCH --time={t}\n");
    }
    for l in &common {
        head += l;
        head += "\n";
    }
    let sweep = format!(
        "{head}{env}export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\nexec {}/bin/xtask sweep --cases {cases} --seed {seed} --step-tolerance {tol:e} --method {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --out {}/shard_\"${{SLURM_ARRAY_TASK_ID}}\"\n",
        quote(&d),
        method.name(),
        quote(&d)
    );
    let mut merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=deorbit-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={d}/logs/merge.out\n"
    );
    for l in &common {
        merge += l;
        merge += "\n";
    }
    merge += &format!(
        "{env}shopt -s nullglob\nshards=({}/shard_*)\nif [ ${{#shards[@]}} -eq 0 ]; then echo \"no shard finished: nothing to merge in {d}\" >&2; exit 1; fi\n# The merge checks that all {n} shards are there and from the same code (afterany: it runs even if a shard failed).\nexec {}/bin/xtask sweep --merge \"${{shards[@]}}\" --out {}/merged\n",
        quote(&d),
        quote(&d),
        quote(&d)
    );
    (sweep, merge)
}

/// Copies the running binary into `DIR/bin`, writes the scripts and submits them (module docs).
pub fn submit(
    o: &SlurmOptions,
    out: &Path,
    (cases, seed): (u64, u64),
    accuracy: (f64, CaseMethod),
) -> anyhow::Result<()> {
    if o.shards == 0 {
        bail!("--slurm needs --shards N (N >= 1)");
    }
    if o.cpus_per_task == 0 {
        bail!("--cpus-per-task must be at least 1");
    }
    if o.shards > cases {
        bail!("--shards {} is more than the {cases} cases", o.shards);
    }
    if let Some(max) = max_array_size()
        && o.shards >= max
    {
        bail!(
            "--shards {} exceeds this cluster's MaxArraySize = {max} (array indices 0 to {}): use at most {} shards, each taking more cases",
            o.shards,
            max - 1,
            max - 1
        );
    }
    std::fs::create_dir_all(out.join("bin"))?;
    std::fs::create_dir_all(out.join("logs"))?;
    let dir = std::fs::canonicalize(out).with_context(|| format!("resolving {}", out.display()))?;
    let exe = std::env::current_exe().context("locating the running binary")?;
    let bin = dir.join("bin").join("xtask");
    let tmp = dir.join("bin").join(".xtask.tmp");
    std::fs::copy(&exe, &tmp)
        .with_context(|| format!("copying {} into {}", exe.display(), bin.display()))?;
    std::fs::rename(&tmp, &bin)?;
    let (commit, dirty) = git_state();
    let (sweep, merge) = scripts(o, &dir, (cases, seed), accuracy, (&commit, dirty));
    let sweep_path = dir.join("sweep.sbatch");
    let merge_path = dir.join("merge.sbatch");
    std::fs::write(&sweep_path, &sweep)?;
    std::fs::write(&merge_path, &merge)?;
    println!(
        "wrote {} (binary {}, commit {commit}{}), {} and {}",
        bin.display(),
        &sha256_file(&bin)?[..12],
        if dirty { ", dirty" } else { "" },
        sweep_path.display(),
        merge_path.display()
    );
    if o.dry_run {
        println!(
            "--dry-run: nothing submitted\n\n# {}\n{sweep}\n# {}\n{merge}",
            sweep_path.display(),
            merge_path.display()
        );
        return Ok(());
    }
    let sbatch = |args: &[&str]| deorbit::slurm::sbatch(args).map_err(anyhow::Error::msg);
    let array = sbatch(&["--parsable", &sweep_path.display().to_string()])?;
    let merge_id = sbatch(&[
        "--parsable",
        &format!("--dependency=afterany:{array}"),
        &merge_path.display().to_string(),
    ])?;
    println!(
        "submitted job array {array} ({} shards) and merge job {merge_id} (after all of them, whatever their outcome)",
        o.shards
    );
    println!("follow with: squeue -j {array},{merge_id}    scontrol show job {merge_id}");
    println!(
        "logs in {}/logs; the merged sweep will be in {}/merged",
        dir.display(),
        dir.display()
    );
    Ok(())
}
