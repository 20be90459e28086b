//! A robust design's whole job (search, then both designs certified) and its outputs:
//! `robust.json`, `margins.svg/png` and the scenarios it names, written through a [`RunDir`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::certificate::{Certificate, certify};
use super::margins::DesignPoint;
use super::search::{SearchReport, Worst, search};
use super::{RobustError, RobustSet, describe};
use crate::files::{OutputError, RunDir, write_atomic};

/// The search and both designs' certificates.
#[derive(Clone, Debug)]
pub struct RobustRun {
    /// The search.
    pub search: SearchReport,
    /// The robust design's certificate.
    pub robust: Certificate,
    /// The scenario's own design's, over the same points.
    pub nominal: Certificate,
}

/// Searches, then certifies the robust and the nominal design over the same points (`samples`
/// space-filling points, the set's number unless given). `say` hears each stage, `progress`
/// each batch of runs.
pub fn design_robust(
    set: &RobustSet,
    (samples, shard): (Option<usize>, Option<(usize, usize)>),
    say: &dyn Fn(&str),
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<RobustRun, RobustError> {
    let search = search(set, say)?;
    say("certificate of the robust design");
    let robust = certify(set, &search.design, "robust", (samples, shard), progress)?;
    say("the same for the scenario's own design");
    let nominal = certify(
        set,
        &set.nominal_design(),
        "nominal",
        (samples, shard),
        progress,
    )?;
    Ok(RobustRun {
        search,
        robust,
        nominal,
    })
}

/// One shard's part of a robust design (`shard.json`): the search (every shard runs the same,
/// deterministic one) and its share of both certificates, with the set's and the scenario's text
/// and the code version, so that a merge takes only shards of one job.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    /// The code version ([`code_version`]).
    pub version: String,
    /// The set file's text.
    pub set: String,
    /// The nominal scenario's text.
    pub scenario: String,
    /// The search.
    pub search: SearchReport,
    /// The robust design's share of its certificate.
    pub robust: Certificate,
    /// The scenario's design's share.
    pub nominal: Certificate,
}

/// Writes a shard's `shard.json` into `dir` (all or nothing).
pub fn write_shard(
    dir: &Path,
    set: &RobustSet,
    run: &RobustRun,
) -> Result<Vec<PathBuf>, OutputError> {
    let out = RunDir::open(dir)?;
    let file = ShardFile {
        version: code_version(),
        set: set.text.clone(),
        scenario: set.scenario.to_toml(),
        search: run.search.clone(),
        robust: run.robust.clone(),
        nominal: run.nominal.clone(),
    };
    let text = serde_json::to_string(&file).expect("JSON serialises");
    write_atomic(&out.staging().join("shard.json"), text.as_bytes())?;
    out.commit("design --robust --shard")
}

/// The robust design of `set` from its shards' folders: each `shard.json` read, every one of
/// the same set, scenario, code version and search, the certificates merged
/// ([`Certificate::merge`]).
pub fn merge_shards(set: &RobustSet, dirs: &[PathBuf]) -> Result<RobustRun, RobustError> {
    let fail = |at: &Path, m: String| RobustError::Invalid {
        path: at.join("shard.json").display().to_string(),
        key: "shard".into(),
        message: m,
    };
    let version = code_version();
    let (mut robust, mut nominal, mut search) = (Vec::new(), Vec::new(), None);
    for dir in dirs {
        let path = dir.join("shard.json");
        let text = crate::scenario::read_text_bounded(&path, 1 << 30, "a shard")
            .map_err(|e| fail(dir, e.to_string()))?;
        let shard: ShardFile = serde_json::from_str(&text).map_err(|e| fail(dir, e.to_string()))?;
        if shard.set != set.text || shard.scenario != set.scenario.to_toml() {
            return Err(fail(
                dir,
                format!("not a shard of {} as it is now", set.path),
            ));
        }
        if shard.version != version {
            return Err(fail(
                dir,
                format!("made by {}, not {version}", shard.version),
            ));
        }
        match &search {
            Some(s) if !same_search(s, &shard.search) => {
                return Err(fail(dir, "its search found another design".into()));
            }
            Some(_) => {}
            None => search = Some(shard.search),
        }
        robust.push(shard.robust);
        nominal.push(shard.nominal);
    }
    let merged = |parts| Certificate::merge(parts).map_err(|m| fail(&dirs[0], m));
    Ok(RobustRun {
        search: search.ok_or_else(|| fail(Path::new("."), "no shard given".into()))?,
        robust: merged(robust)?,
        nominal: merged(nominal)?,
    })
}

/// Whether two shards' searches chose the same design, bit for bit.
fn same_search(a: &SearchReport, b: &SearchReport) -> bool {
    let bits =
        |d: &DesignPoint| [d.zeta_f, d.omega_nf, d.k_d, d.f_d, d.impact_velocity].map(f64::to_bits);
    bits(&a.design) == bits(&b.design)
}

/// The code version a certificate names: the package's version and, in a clone, its commit
/// (and whether the work tree had changes).
pub fn code_version() -> String {
    // A job script names the commit its copied binary was built from (`--slurm`).
    if let Ok(c) = std::env::var("DEORBIT_GIT_COMMIT") {
        let dirty = std::env::var("DEORBIT_GIT_DIRTY").is_ok_and(|d| d == "true");
        let note = if dirty {
            ", with uncommitted changes"
        } else {
            ""
        };
        return format!("deorbit {} ({c}{note})", env!("CARGO_PKG_VERSION"));
    }
    let commit = std::process::Command::new("git")
        .args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let dirty = std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "status",
            "--porcelain",
            "--untracked-files=no",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty());
    match commit {
        Some(c) if dirty => format!(
            "deorbit {} ({c}, with uncommitted changes)",
            env!("CARGO_PKG_VERSION")
        ),
        Some(c) => format!("deorbit {} ({c})", env!("CARGO_PKG_VERSION")),
        None => format!("deorbit {}", env!("CARGO_PKG_VERSION")),
    }
}

fn worst_json(set: &RobustSet, d: &DesignPoint, w: &[Worst]) -> Value {
    w.iter()
        .map(|w| {
            json!({
                "requirement": w.requirement.name(),
                "margin": w.margin,
                "value": w.value,
                "at": describe(set, d, &w.at),
                "from": if w.simulated { "run" } else { "closed forms" },
            })
        })
        .collect()
}

fn certificate_json(set: &RobustSet, c: &Certificate) -> Value {
    let failed = c.runs.iter().filter(|r| r.failed.is_some()).count();
    json!({
        "design": c.design,
        "closed_form": {
            "worst": worst_json(set, &c.design, &c.closed_form.worst),
            "amplitude_ratio": c.closed_form.amplitude,
        },
        "corners": c.corners,
        "samples": c.samples,
        "runs": c.runs.len(),
        "failed_runs": failed,
        "worst": worst_json(set, &c.design, &c.worst),
        "smallest_margin": c.binding().map(|w| w.margin),
        "binding": c.binding().map(|w| json!({
            "requirement": w.requirement.name(),
            "at": describe(set, &c.design, &w.at),
        })),
        "certified": c.certified,
        "wall_time_s": c.wall_time_s,
    })
}

/// `robust.json`: the set, the search, both designs and their certificates, and where the
/// nominal design is worst with both designs' margins there.
pub fn robust_json(set: &RobustSet, run: &RobustRun) -> Value {
    let s = &run.search;
    let at_nominal_worst = run.nominal.binding().map(|w| {
        let robust_there = run
            .robust
            .runs
            .iter()
            .filter(|r| r.point == w.at)
            .map(|r| r.min_margin())
            .fold(f64::INFINITY, f64::min);
        json!({
            "requirement": w.requirement.name(),
            "nominal": describe(set, &run.nominal.design, &w.at),
            "robust": describe(set, &run.robust.design, &w.at),
            "nominal_margin": w.margin,
            "robust_smallest_margin": robust_there,
        })
    });
    json!({
        "version": code_version(),
        "set": set.path,
        "seed": set.certificate.seed,
        "uncertain": set.uncertain.iter().map(|u| u.key.as_str()).collect::<Vec<_>>(),
        "objective": format!("{:?}", set.search.objective).to_lowercase(),
        "search": {
            "closed_form_evaluations": s.closed_form_evaluations,
            "runs": s.runs,
            "simulated": s.simulated,
            "wall_time_s": s.wall_time_s,
            "exhausted": s.exhausted,
            "at_bounds": s.at_bounds,
            "binding": {
                "requirement": s.evaluation.binding().requirement.name(),
                "margin": s.evaluation.min_margin(),
                "at": describe(set, &s.design, &s.evaluation.binding().at),
            },
            "robust": {"design": s.design, "worst": worst_json(set, &s.design, &s.evaluation.worst)},
            "nominal": {"design": s.nominal.design, "worst": worst_json(set, &s.nominal.design, &s.nominal.worst)},
        },
        "robust": certificate_json(set, &run.robust),
        "nominal": certificate_json(set, &run.nominal),
        "at_nominal_worst": at_nominal_worst,
    })
}

/// The panels of `margins.svg`: each run's smallest margin against each uncertain quantity's
/// value there (the impact velocity: the one achieved), both designs.
fn panels(set: &RobustSet, run: &RobustRun) -> Vec<crate::plot::ScatterPanel> {
    set.uncertain
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let series = [&run.nominal, &run.robust]
                .iter()
                .map(|c| {
                    let points = c
                        .runs
                        .iter()
                        .filter_map(|r| {
                            let u = r.point[i]?;
                            let x = p
                                .achieved(u, c.design.impact_velocity)
                                .unwrap_or_else(|| p.value(u));
                            Some((x, r.min_margin().max(-1.0)))
                        })
                        .collect();
                    (format!("{} design", c.label), points)
                })
                .collect();
            let label = match p.spread {
                super::Spread::ImpactVelocity { .. } => "achieved impact velocity (m/s)".into(),
                _ => p.key.clone(),
            };
            (label, series)
        })
        .collect()
}

/// Writes `robust.json`, `margins.svg/png`, `robust_scenario.toml` (the nominal scenario with
/// the robust design, its paths absolute: `deorbit simulate` runs it) and both designs at the
/// point where the scenario's own is worst (`nominal_at_nominal_worst.toml`,
/// `robust_at_nominal_worst.toml`) into `dir`, all or nothing.
pub fn write_robust(
    dir: &Path,
    set: &RobustSet,
    run: &RobustRun,
) -> Result<Vec<PathBuf>, OutputError> {
    let out = RunDir::open(dir)?;
    let staging = out.staging().to_path_buf();
    let text = serde_json::to_string_pretty(&robust_json(set, run)).expect("JSON serialises");
    write_atomic(&staging.join("robust.json"), text.as_bytes())?;
    crate::plot::plot_scatter(
        &staging,
        "margins",
        "smallest margin of each run: the scenario's design against the robust one",
        "smallest margin (0: a requirement at its limit)",
        &panels(set, run),
    )?;
    let d = &run.search.design;
    let mut file = set.scenario.resolved(&set.scenario_dir);
    file.name = format!("{}_robust", file.name);
    file.design.zeta_f = d.zeta_f;
    file.design.omega_nf = d.omega_nf;
    file.design.k_d = d.k_d;
    file.design.f_d = d.f_d;
    file.trajectory.impact_velocity = Some(d.impact_velocity);
    write_atomic(
        &staging.join("robust_scenario.toml"),
        file.to_toml().as_bytes(),
    )?;
    // Both designs at the point where the scenario's own is worst, to run and look at.
    if let Some(w) = run.nominal.binding() {
        for (name, d) in [("nominal", &run.nominal.design), ("robust", d)] {
            let Ok(mut at) = set.scenario_at(d, &w.at, None) else {
                continue;
            };
            at = at.resolved(&set.scenario_dir);
            at.name = format!("{}_{name}_at_nominal_worst", set.scenario.name);
            at.simulation.trace_interval = set.scenario.simulation.trace_interval;
            let path = staging.join(format!("{name}_at_nominal_worst.toml"));
            write_atomic(&path, at.to_toml().as_bytes())?;
        }
    }
    out.commit("design --robust")
}
