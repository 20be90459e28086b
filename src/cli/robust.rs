//! `deorbit design --robust SET.toml --out DIR`: the robust design and its certificate
//! (`docs/robust.md`).

use std::path::{Path, PathBuf};

use deorbit::robust::{
    Certificate, RobustRun, RobustSet, describe, design_robust, merge_shards, write_robust,
    write_shard,
};
use indicatif::{ProgressBar, ProgressStyle};

/// `--robust`'s options.
pub struct Options<'a> {
    pub out: Option<&'a Path>,
    pub samples: Option<usize>,
    pub json: bool,
    pub shard: Option<&'a str>,
    pub merge: &'a [PathBuf],
    pub slurm: Option<Slurm<'a>>,
}

/// `--slurm`'s options.
pub struct Slurm<'a> {
    pub shards: Option<usize>,
    pub partition: Option<&'a str>,
    pub time: Option<&'a str>,
    pub cpus_per_task: usize,
    pub dry_run: bool,
}

/// Runs the robust design of the set at `path` (whole, one shard, a merge, or on Slurm).
pub fn run(path: &Path, o: &Options<'_>) -> anyhow::Result<()> {
    let Some(out) = o.out else {
        anyhow::bail!("--robust needs --out DIR (the folder for robust.json and the plots)");
    };
    let shard = o.shard.map(parse_shard).transpose()?;
    let set = RobustSet::load(path)?;
    if let Some(slurm) = &o.slurm {
        return submit(path, out, o.samples, slurm);
    }
    let run = if o.merge.is_empty() {
        compute(&set, (o.samples, shard))?
    } else {
        merge_shards(&set, o.merge)?
    };
    // The files first: a closed standard output must not lose the result.
    if let Some((k, n)) = shard {
        let files = write_shard(out, &set, &run)?;
        say!(
            "shard {k}/{n}: {} runs, wrote {} files to {}",
            run.robust.runs.len() + run.nominal.runs.len(),
            files.len(),
            out.display()
        );
        return Ok(());
    }
    let files = write_robust(out, &set, &run)?;
    if o.json {
        let value = deorbit::robust::robust_json(&set, &run);
        say!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    report(&set, &run)?;
    say!("wrote {} files to {}", files.len(), out.display());
    Ok(())
}

/// `K/N` with `1 <= K <= N`.
fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let parsed = s
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) if k >= 1 && k <= n => Ok((k, n)),
        _ => anyhow::bail!("--shard {s}: give K/N with 1 <= K <= N"),
    }
}

/// The search and the certificates, with a progress bar.
fn compute(
    set: &RobustSet,
    sample: (Option<usize>, Option<(usize, usize)>),
) -> anyhow::Result<RobustRun> {
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} runs ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let say = |m: &str| bar.println(super::terminal_safe(m));
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    bar.set_prefix("certificate");
    let result = design_robust(set, sample, &say, &progress);
    bar.finish_and_clear();
    Ok(result?)
}

/// Copies the running binary into `out/bin`, writes the shards' job array and the merge job, and
/// submits them (or, `--dry-run`, prints them).
fn submit(path: &Path, out: &Path, samples: Option<usize>, o: &Slurm<'_>) -> anyhow::Result<()> {
    use deorbit::slurm::{max_array_size, sbatch};
    let n = o
        .shards
        .filter(|&n| n >= 1)
        .ok_or_else(|| anyhow::anyhow!("--slurm needs --shards N (N >= 1)"))?;
    if let Some(max) = max_array_size()
        && n as u64 >= max
    {
        anyhow::bail!(
            "--shards {n} exceeds this cluster's MaxArraySize = {max}: use at most {}",
            max - 1
        );
    }
    std::fs::create_dir_all(out.join("bin"))?;
    std::fs::create_dir_all(out.join("logs"))?;
    let dir = std::fs::canonicalize(out)?;
    let set = std::fs::canonicalize(path)?;
    let bin = dir.join("bin").join("deorbit");
    let tmp = dir.join("bin").join(".deorbit.tmp");
    std::fs::copy(std::env::current_exe()?, &tmp)?;
    std::fs::rename(&tmp, &bin)?;
    let version = deorbit::robust::code_version();
    let (shards, merge) = scripts(o, (&dir, &bin, &set), samples, n, &version);
    let (shards_path, merge_path) = (dir.join("robust.sbatch"), dir.join("merge.sbatch"));
    std::fs::write(&shards_path, &shards)?;
    std::fs::write(&merge_path, &merge)?;
    say!(
        "wrote {} ({}), {} and {}",
        bin.display(),
        version,
        shards_path.display(),
        merge_path.display()
    );
    if o.dry_run {
        say!("--dry-run: nothing submitted\n\n{shards}\n{merge}");
        return Ok(());
    }
    let array =
        sbatch(&["--parsable", &shards_path.display().to_string()]).map_err(anyhow::Error::msg)?;
    let after = format!("--dependency=afterany:{array}");
    let merge_id = sbatch(&["--parsable", &after, &merge_path.display().to_string()])
        .map_err(anyhow::Error::msg)?;
    say!(
        "submitted job array {array} ({n} shards) and merge job {merge_id} (after all of them, whatever their outcome)"
    );
    say!("the merged result will be in {}/merged", dir.display());
    Ok(())
}

/// The job array's and the merge job's scripts for `n` shards of the set `set` into `dir`, run
/// by the copied binary `bin` of `version`.
fn scripts(
    o: &Slurm<'_>,
    (dir, bin, set): (&Path, &Path, &Path),
    samples: Option<usize>,
    n: usize,
    version: &str,
) -> (String, String) {
    use deorbit::slurm::quote;
    let commit = version
        .split(['(', ',', ')'])
        .nth(1)
        .unwrap_or("unknown")
        .trim()
        .to_string();
    let dirty = version.contains("uncommitted");
    let (d, b, s) = (
        quote(&dir.display().to_string()),
        quote(&bin.display().to_string()),
        quote(&set.display().to_string()),
    );
    let mut head = String::new();
    if let Some(p) = o.partition {
        head += &format!("#SBATCH --partition={p}\n");
    }
    let env = format!(
        "export DEORBIT_GIT_COMMIT={}\nexport DEORBIT_GIT_DIRTY={dirty}\nset -euo pipefail\n",
        quote(&commit)
    );
    let samples = samples
        .map(|s| format!(" --samples {s}"))
        .unwrap_or_default();
    let time = o
        .time
        .map(|t| format!("#SBATCH --time={t}\n"))
        .unwrap_or_default();
    let shards = format!(
        "#!/bin/bash\n#SBATCH --job-name=deorbit-robust\n#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task={}\n#SBATCH --output={}/logs/shard_%a.out\n#SBATCH --requeue\n{time}{head}{env}export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\nexec {b} design --robust {s}{samples} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --out {d}/shard_\"${{SLURM_ARRAY_TASK_ID}}\"\n",
        o.cpus_per_task,
        dir.display()
    );
    let merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=deorbit-robust-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={}/logs/merge.out\n{head}{env}# The merge checks that all {n} shards are there, of this set and this code (afterany).\nexec {b} design --robust {s}{samples} --merge {d}/shard_* --out {d}/merged\n",
        dir.display()
    );
    (shards, merge)
}

fn report(set: &RobustSet, run: &RobustRun) -> anyhow::Result<()> {
    let s = &run.search;
    say!(
        "robust design over {} uncertain quantities ({}):",
        set.uncertain.len(),
        set.uncertain
            .iter()
            .map(|u| u.key.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    say!(
        "  search: {} closed-form evaluations, {} runs, {:.1} s{}",
        s.closed_form_evaluations,
        s.runs,
        s.wall_time_s,
        s.exhausted
            .as_ref()
            .map(|e| format!(" (the budget's {e} ran out)"))
            .unwrap_or_default()
    );
    say!("  nominal: {}", run.nominal.design.describe());
    say!("  robust:  {}", s.design.describe());
    if !s.at_bounds.is_empty() {
        say!(
            "  at an end of its bounds in the set: {} (a wider bound may do better)",
            s.at_bounds.join(", ")
        );
    }
    let b = s.evaluation.binding();
    say!(
        "  binding: {} (margin {:.4}) at {}",
        b.requirement.name(),
        b.margin,
        describe(set, &s.design, &b.at)
    );
    for c in [&run.nominal, &run.robust] {
        certificate(set, c)?;
    }
    Ok(())
}

fn certificate(set: &RobustSet, c: &Certificate) -> anyhow::Result<()> {
    say!(
        "  {} design, {} runs ({} corners, {} sample points{}) in {:.1} s:",
        c.label,
        c.runs.len(),
        c.corners,
        c.samples,
        if c.certified {
            ""
        } else {
            ": too few for a certificate"
        },
        c.wall_time_s
    );
    for w in &c.worst {
        say!(
            "    {:<18} worst margin {:>9.4} (value {:.4e}) at {}",
            w.requirement.name(),
            w.margin,
            w.value,
            describe(set, &c.design, &w.at)
        );
    }
    Ok(())
}
