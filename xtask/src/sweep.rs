//! `cargo xtask sweep`: full planar multibody simulations over the design space and the
//! robustness campaigns, in parallel, sharded and mergeable.
//!
//! ## The parameter space and why each bound is there
//! - `zeta_f in (0, 1]`: the paper's claim is for critically damped or underdamped free-space
//!   responses (an overdamped free space is slow, sec. IV-B).
//! - `omega_nf in [0.05, 5] rad/s`: slow enough for a large spacecraft's actuators, fast enough to
//!   track an approach of minutes.
//! - `k_d in [1, 1e4] N/m`, `k_e in [1, 1e6] N/m`: from a very soft to a stiff compliant wrist, and
//!   impedance stiffnesses around it.
//! - `F_d in [1e-3, 100] N`: from a gentle hold to a de-orbit push.
//! - `zeta_f omega_nf >= 0.05 1/s`: the free-space error settles within 4 / (zeta_f omega_nf) <=
//!   80 s, i.e. within a 100 s approach.
//! - `e_ss = F_d / (k_d + k_e) in [1e-7, 1e-2] m`: a compression a wrist can hold and a sensor can
//!   resolve.
//! - target mass log-uniform in [10, 1000] kg; contact normal within +-20 deg of +x; target within
//!   +-0.2 m of (2.5, 2.5) m.
//! - Blend parameters `a = a2 = 1e-6 F_ss` (`BlendParams::for_design`).
//!
//! Three cases in four are on design (`v0 = v_d`); every fourth is off design, with `v0 / v_d`
//! log-uniform in [0.1, 30], to map the envelope.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use deorbit::control::{DesignParams, ImpedanceDesign};
use deorbit::output::{ensure_dir, write_atomic, write_run};
use deorbit::plot::{MapPoint, plot_envelope_map, plot_histogram};
use deorbit::sim::{
    CaseMethod, DEFAULT_STEP_TOLERANCE, DesignSpace, DrawnCase, Summary, TraceOptions, simulate,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;

/// A case's parameters (drawn from the shared design space of `deorbit-sim`).
pub type CaseParams = DrawnCase;

/// Draws case `id` of `seed`.
pub fn draw_case(seed: u64, id: u64) -> CaseParams {
    DesignSpace::draw(seed, id)
}

/// One row of cases.csv.
#[derive(Clone, Debug, Default)]
pub struct CaseRow {
    pub values: BTreeMap<&'static str, f64>,
    pub id: u64,
    pub on_design: bool,
    pub lost: bool,
    pub error: String,
}

/// The columns of `cases.csv` (then `error`).
pub const COLUMNS: [&str; 28] = [
    "case_id",
    "on_design",
    "zeta_f",
    "omega_nf",
    "k_d",
    "k_e",
    "f_d",
    "target_mass",
    "normal_angle_deg",
    "target_dx",
    "target_dy",
    "impact_ratio",
    "zeta_c",
    "omega_nc",
    "e_ss",
    "v_d",
    "v_max_ratio",
    "contact_made",
    "contact_lost",
    "contact_losses",
    "impact_velocity",
    "min_error_ratio",
    "undershoot",
    "undershoot_eq57",
    "undershoot_ratio",
    "undershoot_deviation",
    "steady_state_deviation",
    "rhs_evaluations",
];

fn run_case(p: &CaseParams) -> CaseRow {
    let c = &p.case;
    let d = ImpedanceDesign::new(c.design).expect("drawn designs are valid");
    let mut v = BTreeMap::new();
    v.insert("case_id", p.id as f64);
    v.insert("on_design", if p.on_design { 1.0 } else { 0.0 });
    v.insert("zeta_f", c.design.zeta_f);
    v.insert("omega_nf", c.design.omega_nf);
    v.insert("k_d", c.design.k_d);
    v.insert("k_e", c.design.k_e);
    v.insert("f_d", c.design.f_d);
    v.insert("target_mass", c.target_mass);
    v.insert("normal_angle_deg", c.normal_angle.to_degrees());
    v.insert("target_dx", c.target_offset[0]);
    v.insert("target_dy", c.target_offset[1]);
    v.insert("impact_ratio", c.impact_ratio);
    v.insert("zeta_c", d.zeta_c);
    v.insert("omega_nc", d.omega_nc);
    v.insert("e_ss", d.e_ss);
    v.insert("v_d", d.v_d);
    v.insert("v_max_ratio", d.envelope_ratio().unwrap_or(f64::INFINITY));
    let mut row = CaseRow {
        id: p.id,
        on_design: p.on_design,
        ..CaseRow::default()
    };
    let result = c.scenario().and_then(|s| simulate(&s, |_| {}));
    match result {
        Ok(r) => {
            let s = &r.summary;
            fill_results(&mut v, s, &d);
            row.lost = s.contact_lost || !s.contact_made;
        }
        Err(e) => {
            row.error = e.to_string().replace(',', ";");
            row.lost = true;
            for k in COLUMNS.iter().skip(17) {
                v.insert(k, f64::NAN);
            }
        }
    }
    row.values = v;
    row
}

fn fill_results(v: &mut BTreeMap<&'static str, f64>, s: &Summary, d: &ImpedanceDesign) {
    let nan = f64::NAN;
    v.insert("contact_made", if s.contact_made { 1.0 } else { 0.0 });
    v.insert("contact_lost", if s.contact_lost { 1.0 } else { 0.0 });
    v.insert("contact_losses", s.contact_losses as f64);
    v.insert("impact_velocity", s.impact_velocity.unwrap_or(nan));
    v.insert(
        "min_error_ratio",
        s.min_contact_error.map_or(nan, |m| m / d.e_ss),
    );
    let u = s.first_undershoot.map_or(nan, |u| u.0);
    let u57 = d.undershoot().map_or(nan, |u| u.0);
    v.insert("undershoot", u);
    v.insert("undershoot_eq57", u57);
    v.insert("undershoot_ratio", u / u57);
    v.insert("undershoot_deviation", (u - u57).abs() / d.e_ss);
    v.insert(
        "steady_state_deviation",
        s.steady_state_error
            .map_or(nan, |e| (e - d.e_ss).abs() / d.e_ss),
    );
    v.insert("rhs_evaluations", s.rhs_evaluations as f64);
}

fn rows_csv(rows: &[CaseRow]) -> String {
    let mut out = COLUMNS.join(",");
    out.push_str(",error\n");
    for r in rows {
        let vals: Vec<String> = COLUMNS
            .iter()
            .map(|k| format!("{:e}", r.values.get(k).copied().unwrap_or(f64::NAN)))
            .collect();
        out.push_str(&vals.join(","));
        out.push(',');
        out.push_str(&r.error);
        out.push('\n');
    }
    out
}

pub(crate) fn read_rows(path: &Path) -> anyhow::Result<Vec<CaseRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .context("empty cases.csv")?
        .split(',')
        .collect();
    if header[..COLUMNS.len()] != COLUMNS {
        bail!("{}: not a sweep cases.csv (columns differ)", path.display());
    }
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.splitn(COLUMNS.len() + 1, ',').collect();
        if f.len() != COLUMNS.len() + 1 {
            bail!("{}: line {}: {} fields", path.display(), i + 2, f.len());
        }
        let mut v = BTreeMap::new();
        for (k, s) in COLUMNS.iter().zip(&f) {
            let x: f64 = s
                .parse()
                .with_context(|| format!("{}: line {}: column {k}", path.display(), i + 2))?;
            v.insert(*k, x);
        }
        let error = f[COLUMNS.len()].to_string();
        rows.push(CaseRow {
            id: v["case_id"] as u64,
            on_design: v["on_design"] == 1.0,
            lost: v["contact_lost"] != 0.0 || v["contact_made"] != 1.0 || !error.is_empty(),
            error,
            values: v,
        });
    }
    Ok(rows)
}

/// The sweep's figures over its rows.
struct Figures<'r> {
    on: Vec<&'r CaseRow>,
    off: usize,
    lost_on: Vec<&'r CaseRow>,
    worst_ratio: f64,
    worst_dev: f64,
    worst_ss: f64,
    /// Off-design cases whose outcome the analytic envelope predicts.
    agree: usize,
    disagree: Vec<u64>,
}

impl<'r> Figures<'r> {
    fn of(rows: &'r [CaseRow]) -> Self {
        let on: Vec<&CaseRow> = rows.iter().filter(|r| r.on_design).collect();
        let off: Vec<&CaseRow> = rows.iter().filter(|r| !r.on_design).collect();
        let lost_on: Vec<&CaseRow> = on.iter().copied().filter(|r| r.lost).collect();
        let fold = |it: &mut dyn Iterator<Item = f64>, max: bool| {
            it.filter(|x| x.is_finite()).fold(
                if max {
                    f64::NEG_INFINITY
                } else {
                    f64::INFINITY
                },
                |a, b| if max { a.max(b) } else { a.min(b) },
            )
        };
        let worst = |key: &str, max: bool| fold(&mut on.iter().map(|r| r.values[key]), max);
        let (worst_ratio, worst_dev, worst_ss) = (
            worst("undershoot_ratio", false),
            worst("undershoot_deviation", true),
            worst("steady_state_deviation", true),
        );
        // Off design: does the simulation agree with the analytic envelope?
        let mut agree = 0usize;
        let mut disagree = Vec::new();
        for r in &off {
            let predicted_kept = r.values["impact_ratio"] <= r.values["v_max_ratio"];
            if predicted_kept != r.lost {
                agree += 1;
            } else {
                disagree.push(r.id);
            }
        }
        Self {
            on,
            off: off.len(),
            lost_on,
            worst_ratio,
            worst_dev,
            worst_ss,
            agree,
            disagree,
        }
    }
}

/// Summary, report and plots from the rows alone (so a merge equals the single run).
fn write_outputs(
    out: &Path,
    rows: &[CaseRow],
    seed: u64,
    (step_tolerance, method): (f64, CaseMethod),
    wall: f64,
    label: &str,
) -> anyhow::Result<bool> {
    ensure_dir(out)?;
    write_atomic(&out.join("cases.csv"), rows_csv(rows).as_bytes())?;
    let f = Figures::of(rows);
    let params = |r: &CaseRow| {
        json!({"case_id": r.id, "zeta_f": r.values["zeta_f"], "omega_nf": r.values["omega_nf"], "k_d": r.values["k_d"], "k_e": r.values["k_e"],
            "f_d": r.values["f_d"], "target_mass": r.values["target_mass"], "impact_ratio": r.values["impact_ratio"], "error": r.error})
    };
    let json = json!({
        "schema_version": 1,
        "label": label,
        "cases": rows.len(),
        "on_design_cases": f.on.len(),
        "off_design_cases": f.off,
        "seed": seed,
        "step_tolerance": step_tolerance,
        "method": method.name(),
        "lost_contact_cases": rows.iter().filter(|r| r.lost).map(params).collect::<Vec<_>>(),
        "lost_contact_on_design": f.lost_on.len(),
        "worst_undershoot_ratio": f.worst_ratio,
        "worst_undershoot_deviation": f.worst_dev,
        "worst_steady_state_deviation": f.worst_ss,
        "off_design": {"agree_with_envelope": f.agree, "disagree_case_ids": f.disagree},
        "wall_time_s": wall,
        "cases_per_minute": if wall > 0.0 { rows.len() as f64 / wall * 60.0 } else { 0.0 },
    });
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    let md = report_md(
        rows.len(),
        &f,
        (seed, (step_tolerance, method), wall),
        label,
    );
    write_atomic(&out.join("report.md"), md.as_bytes())?;
    plot_sweep(out, rows, &f.on)?;
    Ok(f.lost_on.is_empty())
}

/// The sweep's report in Markdown.
fn report_md(
    cases: usize,
    f: &Figures<'_>,
    (seed, accuracy, wall): (u64, (f64, CaseMethod), f64),
    label: &str,
) -> String {
    let tol = tolerance_flag(accuracy);
    let (worst_ratio, worst_dev, worst_ss) = (f.worst_ratio, f.worst_dev, f.worst_ss);
    let mut md = format!("# Sweep report ({label})\n\n| figure | value |\n|---|---|\n");
    md += &format!(
        "| cases | {cases} ({} on design, {} off design) |\n| seed | {seed} |\n| method, step tolerance | {}, {:e} e_ss |\n",
        f.on.len(),
        f.off,
        accuracy.1.name(),
        accuracy.0
    );
    md += &format!(
        "| on-design cases that lost contact | {} |\n",
        f.lost_on.len()
    );
    md += &format!(
        "| worst undershoot ratio (sim / eq. 57) | {worst_ratio:.6} |\n| worst undershoot deviation / e_ss | {worst_dev:.3e} |\n| worst steady-state deviation / e_ss | {worst_ss:.3e} |\n"
    );
    md += &format!(
        "| off-design cases agreeing with the analytic envelope | {} of {} |\n| wall time | {wall:.1} s |\n",
        f.agree, f.off
    );
    if !f.lost_on.is_empty() {
        md += "\n## On-design cases that lost contact\n\n";
        for r in &f.lost_on {
            md += &format!(
                "- case {}: `cargo xtask sweep --seed {seed}{tol} --replay {}` {}\n",
                r.id, r.id, r.error
            );
        }
    }
    md
}

/// The envelope map (every case against the analytic boundary) and the histogram of the
/// on-design cases' undershoot ratios.
fn plot_sweep(out: &Path, rows: &[CaseRow], on: &[&CaseRow]) -> anyhow::Result<()> {
    let points: Vec<MapPoint> = rows
        .iter()
        .filter(|r| r.values["min_error_ratio"].is_finite() || r.lost)
        .map(|r| MapPoint {
            zeta_c: r.values["zeta_c"],
            velocity_ratio: r.values["impact_ratio"],
            min_error_ratio: if r.lost {
                -1.0
            } else {
                r.values["min_error_ratio"]
            },
        })
        .collect();
    let boundary: Vec<(f64, f64)> = (1..200)
        .filter_map(|i| {
            let z = i as f64 / 200.0;
            envelope_ratio_at(z).map(|v| (z, v.min(60.0)))
        })
        .collect();
    plot_envelope_map(out, &points, &boundary)?;
    let ratios: Vec<f64> = on
        .iter()
        .map(|r| r.values["undershoot_ratio"])
        .filter(|v| v.is_finite())
        .collect();
    plot_histogram(
        out,
        "undershoot_ratio",
        "First undershoot, simulation / eq. (57), on-design cases",
        "e_u,sim / e_u,c",
        &ratios,
    )?;
    Ok(())
}

/// `v_max / v_d` as a function of zeta_c alone (the normalised response depends on nothing else).
pub fn envelope_ratio_at(zeta_c: f64) -> Option<f64> {
    let (k_d, k_e) = (1.0f64, 1e-9f64);
    let zeta_f = zeta_c / (k_d / (k_d + k_e)).sqrt();
    ImpedanceDesign::new(DesignParams {
        zeta_f,
        omega_nf: 1.0,
        k_d,
        k_e,
        f_d: 1.0,
    })
    .ok()?
    .envelope_ratio()
}

pub struct SweepArgs {
    pub cases: u64,
    pub seed: u64,
    pub shard: (u64, u64),
    pub out: PathBuf,
    pub merge: Vec<PathBuf>,
    pub replay: Option<u64>,
    pub campaign: Option<String>,
    /// Integration error per step as a fraction of e_ss (`PlanarCase::step_tolerance`).
    pub step_tolerance: f64,
    /// `--method dopri5|dop853`: the cases' integrator (`PlanarCase::method`).
    pub method: CaseMethod,
    /// `--partial`: merge the shards that are there.
    pub partial: bool,
    /// `--slurm`: submit the sweep as a job array (`slurm.rs`).
    pub slurm: Option<crate::slurm::SlurmOptions>,
}

/// ` --step-tolerance T --method M` for replay commands, each empty at its default.
fn tolerance_flag((t, method): (f64, CaseMethod)) -> String {
    let mut flags = String::new();
    if t != DEFAULT_STEP_TOLERANCE {
        flags += &format!(" --step-tolerance {t:e}");
    }
    if method != CaseMethod::default() {
        flags += &format!(" --method {}", method.name());
    }
    flags
}

/// `--method M`.
fn method(v: &str) -> anyhow::Result<CaseMethod> {
    CaseMethod::from_name(v)
        .with_context(|| format!("--method {v}: the methods are dopri5 (the default) and dop853"))
}

/// `--step-tolerance T`: a fraction of e_ss per step, `0 < T < 1`.
fn step_tolerance(v: &str) -> anyhow::Result<f64> {
    let t: f64 = v.parse().context("--step-tolerance takes a number")?;
    if !(t.is_finite() && t > 0.0 && t < 1.0) {
        bail!("--step-tolerance {t}: need 0 < T < 1 (a fraction of e_ss per step)");
    }
    Ok(t)
}

/// `--shard K/N`, `1 <= K <= N`.
fn shard(v: &str) -> anyhow::Result<(u64, u64)> {
    let (k, n) = v.split_once('/').context("--shard takes K/N")?;
    let (k, n): (u64, u64) = (
        k.parse().context("--shard K")?,
        n.parse().context("--shard N")?,
    );
    if n == 0 || k == 0 || k > n {
        bail!("--shard {v}: need 1 <= K <= N");
    }
    Ok((k, n))
}

/// One of the Slurm options that take a value.
fn slurm_option(
    flag: &str,
    v: String,
    slurm: &mut crate::slurm::SlurmOptions,
) -> anyhow::Result<()> {
    let whole = || -> anyhow::Result<u64> {
        v.parse()
            .with_context(|| format!("{flag} takes a whole number"))
    };
    match flag {
        "--shards" => slurm.shards = whole()?,
        "--cpus-per-task" => slurm.cpus_per_task = whole()?,
        "--array-throttle" => slurm.throttle = Some(whole()?),
        "--partition" => slurm.partition = Some(v),
        "--time" => slurm.time = Some(v),
        _ => slurm.extra.push(v),
    }
    Ok(())
}

pub fn parse(args: &[String], default_out: PathBuf) -> anyhow::Result<SweepArgs> {
    let mut a = SweepArgs {
        cases: 5000,
        seed: 1,
        shard: (1, 1),
        out: default_out,
        merge: Vec::new(),
        replay: None,
        campaign: None,
        step_tolerance: DEFAULT_STEP_TOLERANCE,
        method: CaseMethod::default(),
        partial: false,
        slurm: None,
    };
    let mut slurm = crate::slurm::SlurmOptions {
        cpus_per_task: 1,
        ..Default::default()
    };
    let mut slurm_asked = false;
    let mut cases_given = false;
    let mut i = 0;
    let value = |i: usize| {
        args.get(i + 1)
            .cloned()
            .with_context(|| format!("{} needs a value", args[i]))
    };
    while i < args.len() {
        match args[i].as_str() {
            "--cases" => {
                a.cases = value(i)?.parse().context("--cases takes a whole number")?;
                cases_given = true;
            }
            "--campaign" => a.campaign = Some(value(i)?),
            "--seed" => a.seed = value(i)?.parse().context("--seed takes a whole number")?,
            "--step-tolerance" => a.step_tolerance = step_tolerance(&value(i)?)?,
            "--method" => a.method = method(&value(i)?)?,
            "--out" => a.out = PathBuf::from(value(i)?),
            "--replay" => a.replay = Some(value(i)?.parse().context("--replay takes a case id")?),
            "--shard" => a.shard = shard(&value(i)?)?,
            "--slurm" | "--dry-run" | "--partial" => {
                match args[i].as_str() {
                    "--slurm" => slurm_asked = true,
                    "--dry-run" => slurm.dry_run = true,
                    _ => a.partial = true,
                }
                i += 1;
                continue;
            }
            flag @ ("--shards" | "--partition" | "--time" | "--cpus-per-task"
            | "--array-throttle" | "--sbatch-line") => slurm_option(flag, value(i)?, &mut slurm)?,
            "--merge" => {
                i += 1;
                while i < args.len() && !args[i].starts_with("--") {
                    a.merge.push(PathBuf::from(&args[i]));
                    i += 1;
                }
                if a.merge.is_empty() {
                    bail!("--merge needs at least one folder");
                }
                continue;
            }
            other => bail!(
                "unknown sweep option '{other}' (--cases N --seed S --shard K/N --out DIR --merge DIR... [--partial] --replay ID --step-tolerance T --method dopri5|dop853; --slurm --shards N [--partition P --time T --cpus-per-task C --array-throttle K --sbatch-line LINE --dry-run])"
            ),
        }
        i += 2;
    }
    if slurm_asked {
        a.slurm = Some(slurm);
    } else if slurm.shards > 0 || slurm.dry_run || !slurm.extra.is_empty() {
        bail!("--shards, --dry-run and the Slurm options go with --slurm");
    }
    if a.campaign.is_some() && !cases_given {
        a.cases = 24;
    }
    Ok(a)
}

pub fn run(a: &SweepArgs) -> anyhow::Result<bool> {
    if let Some(name) = &a.campaign {
        let mut ok = true;
        for c in crate::campaign::Campaign::parse_list(name)? {
            ok &= crate::campaign::run(c, a.cases, a.seed, &a.out)?;
        }
        return Ok(ok);
    }
    if let Some(o) = &a.slurm {
        crate::slurm::submit(o, &a.out, (a.cases, a.seed), (a.step_tolerance, a.method))?;
        return Ok(true);
    }
    if let Some(id) = a.replay {
        return replay_case(a, id);
    }
    if !a.merge.is_empty() {
        return merge(a);
    }
    run_shard(a)
}

/// `--replay ID`: case `id` again, with a trace, its run folder written.
fn replay_case(a: &SweepArgs, id: u64) -> anyhow::Result<bool> {
    let mut p = draw_case(a.seed, id);
    p.case.step_tolerance = a.step_tolerance;
    p.case.method = a.method;
    let mut s = p.case.scenario()?;
    s.trace = TraceOptions {
        interval: Some((s.duration / 4000.0).max(1e-4)),
        ..TraceOptions::default()
    };
    let r = simulate(&s, |_| {})?;
    let dir = a.out.join(format!("replay_{id}"));
    write_run(&dir, &r.summary, &r.trace)?;
    println!("case {id} (seed {}): {:?}", a.seed, p.case);
    print!("{}", deorbit::output::summary_table(&r.summary));
    println!("wrote {}", dir.display());
    Ok(!r.summary.contact_lost)
}

/// `--merge DIR...`: the shards' cases as one sweep (a partial one with `--partial`).
fn merge(a: &SweepArgs) -> anyhow::Result<bool> {
    let plan = crate::slurm::check_shards(&a.merge, a.partial)?;
    let mut rows = Vec::new();
    let mut wall = 0.0f64;
    for (_, dir) in &plan.present {
        rows.extend(read_rows(&dir.join("cases.csv"))?);
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("summary.json"))
                .with_context(|| format!("cannot read {}/summary.json", dir.display()))?,
        )?;
        wall = wall.max(s["wall_time_s"].as_f64().unwrap_or(0.0));
    }
    rows.sort_by_key(|r| r.id);
    let n = plan.record.shard.1;
    let label = if plan.missing.is_empty() {
        "merged".to_string()
    } else {
        format!(
            "merged, PARTIAL: shards {} of {n} missing",
            plan.missing
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let r = &plan.record;
    let ok = crate::slurm::write_swapped(&a.out, |dir| {
        let accuracy = (r.step_tolerance, r.method);
        let ok = write_outputs(dir, &rows, r.seed, accuracy, wall, &label)?;
        let report = serde_json::json!({
            "schema_version": 1,
            "shards": n,
            "merged": plan.present.iter().map(|(k, d)| serde_json::json!({"shard": k, "folder": d.display().to_string()})).collect::<Vec<_>>(),
            "missing": plan.missing,
            "partial": !plan.missing.is_empty(),
            "cases": rows.len(),
            "expected_cases": r.cases,
            "seed": r.seed,
            "step_tolerance": r.step_tolerance,
            "method": r.method.name(),
            "code": crate::slurm::ShardRecord { shard: (0, n), shard_cases: rows.len(), ..r.clone() }.json()["code"],
        });
        write_atomic(
            &dir.join("merge.json"),
            serde_json::to_string_pretty(&report)?.as_bytes(),
        )?;
        Ok(ok)
    })?;
    println!(
        "{label}: {} cases from {} shards into {}",
        rows.len(),
        plan.present.len(),
        a.out.display()
    );
    Ok(ok)
}

/// A line for each case that lost contact, on design first, with the command that replays it.
fn print_losses(a: &SweepArgs, rows: &[CaseRow]) {
    let tol = tolerance_flag((a.step_tolerance, a.method));
    for r in rows.iter().filter(|r| r.lost && r.on_design) {
        println!(
            "LOST contact on design: case {} -> cargo xtask sweep --seed {}{tol} --replay {}",
            r.id, a.seed, r.id
        );
    }
    for r in rows.iter().filter(|r| r.lost && !r.on_design) {
        println!(
            "lost contact off design (v0/v_d = {:.2}, v_max/v_d = {:.2}): case {} -> cargo xtask sweep --seed {}{tol} --replay {}",
            r.values["impact_ratio"], r.values["v_max_ratio"], r.id, a.seed, r.id
        );
    }
}

/// The sweep's cases (those of shard `--shard K/N`) run in parallel, their outputs written.
fn run_shard(a: &SweepArgs) -> anyhow::Result<bool> {
    let (k, n) = a.shard;
    let ids: Vec<u64> = (0..a.cases).filter(|id| id % n == k - 1).collect();
    let bar = ProgressBar::new(ids.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} cases ({per_sec}, eta {eta})")
            .expect("template")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let mut rows: Vec<CaseRow> = ids
        .par_iter()
        .map(|&id| {
            let mut p = draw_case(a.seed, id);
            p.case.step_tolerance = a.step_tolerance;
            p.case.method = a.method;
            let row = run_case(&p);
            bar.inc(1);
            row
        })
        .collect();
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    rows.sort_by_key(|r| r.id);
    print_losses(a, &rows);
    let record = crate::slurm::ShardRecord {
        code: crate::slurm::CodeVersion::current()?,
        seed: a.seed,
        cases: a.cases,
        step_tolerance: a.step_tolerance,
        method: a.method,
        shard: (k, n),
        shard_cases: rows.len(),
    };
    let ok = crate::slurm::write_swapped(&a.out, |dir| {
        let ok = write_outputs(
            dir,
            &rows,
            a.seed,
            (a.step_tolerance, a.method),
            wall,
            &format!("shard {k}/{n}"),
        )?;
        // Last: a folder with shard.json is a finished shard.
        write_atomic(
            &dir.join(crate::slurm::SHARD_RECORD),
            serde_json::to_string_pretty(&record.json())?.as_bytes(),
        )?;
        Ok(ok)
    })?;
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.out.join("summary.json"))?)?;
    println!(
        "{} cases in {wall:.1} s ({:.0} cases/min on {} threads): {} on design lost contact; worst undershoot ratio {:.6}, worst undershoot deviation {:.2e} e_ss, worst steady-state deviation {:.2e} e_ss; off design {} of {} agree with the envelope",
        rows.len(),
        s["cases_per_minute"].as_f64().unwrap_or(0.0),
        rayon::current_num_threads(),
        s["lost_contact_on_design"],
        s["worst_undershoot_ratio"].as_f64().unwrap_or(f64::NAN),
        s["worst_undershoot_deviation"].as_f64().unwrap_or(f64::NAN),
        s["worst_steady_state_deviation"]
            .as_f64()
            .unwrap_or(f64::NAN),
        s["off_design"]["agree_with_envelope"],
        s["off_design_cases"],
    );
    println!("wrote {}", a.out.display());
    Ok(ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_depend_only_on_seed_and_id_and_respect_the_bounds() {
        for id in 0..200 {
            let a = draw_case(3, id);
            let b = draw_case(3, id);
            assert_eq!(format!("{:?}", a.case), format!("{:?}", b.case));
            let d = a.case.design;
            assert!(d.zeta_f > 0.0 && d.zeta_f <= 1.0 && d.zeta_f * d.omega_nf >= 0.05);
            assert!(
                (0.05..=5.0).contains(&d.omega_nf)
                    && (1.0..=1e4).contains(&d.k_d)
                    && (1.0..=1e6).contains(&d.k_e)
            );
            let e_ss = d.f_d / (d.k_d + d.k_e);
            assert!((1e-7..=1e-2).contains(&e_ss));
            assert!((10.0..=1000.0).contains(&a.case.target_mass));
            assert_eq!(a.on_design, a.case.impact_ratio == 1.0);
        }
        assert_ne!(
            format!("{:?}", draw_case(3, 1).case),
            format!("{:?}", draw_case(4, 1).case)
        );
    }

    /// A 12-case sweep (seed 5, step tolerance 3e-4) of shard `shard` into `out`.
    fn test_args(out: PathBuf, shard: (u64, u64)) -> SweepArgs {
        SweepArgs {
            cases: 12,
            seed: 5,
            shard,
            out,
            merge: Vec::new(),
            replay: None,
            campaign: None,
            step_tolerance: 3e-4,
            method: CaseMethod::Dopri5,
            partial: false,
            slurm: None,
        }
    }

    /// The merge of the shard folders `dirs` (under `base`) into `base/out`.
    fn merge_of(base: &Path, dirs: &[&str], out: &str) -> SweepArgs {
        SweepArgs {
            merge: dirs.iter().map(|d| base.join(d)).collect(),
            ..test_args(base.join(out), (1, 1))
        }
    }

    #[test]
    fn merged_shards_equal_the_single_run() {
        let base = std::env::temp_dir().join(format!("deorbit_sweep_test_{}", std::process::id()));
        let dir = |n: &str| base.join(n);
        assert!(run(&test_args(dir("single"), (1, 1))).unwrap());
        assert!(run(&test_args(dir("s1"), (1, 2))).unwrap());
        assert!(run(&test_args(dir("s2"), (2, 2))).unwrap());
        assert!(run(&merge_of(&base, &["s2", "s1"], "merged")).unwrap());
        let single = std::fs::read_to_string(dir("single").join("cases.csv")).unwrap();
        let merged = std::fs::read_to_string(dir("merged").join("cases.csv")).unwrap();
        assert_eq!(single, merged);
        let strip = |p: PathBuf| {
            let mut v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            for k in ["wall_time_s", "cases_per_minute", "label"] {
                v.as_object_mut().unwrap().remove(k);
            }
            v
        };
        let merged_summary = strip(dir("merged").join("summary.json"));
        assert_eq!(strip(dir("single").join("summary.json")), merged_summary);
        assert_eq!(merged_summary["step_tolerance"], 3e-4);
        partial_merges_say_so(&base);
        mismatched_shards_are_refused(&base);
        reruns_replace_the_folder(&base);
        let _ = std::fs::remove_dir_all(&base);
    }

    /// A missing shard is refused by number; --partial merges what is there and says so.
    fn partial_merges_say_so(base: &Path) {
        let only_one = merge_of(base, &["s1"], "part");
        let err = run(&only_one).unwrap_err().to_string();
        assert!(err.contains("shards 2 of 2 are missing"), "{err}");
        assert!(
            !base.join("part").exists(),
            "a refused merge writes nothing"
        );
        assert!(
            run(&SweepArgs {
                partial: true,
                ..only_one
            })
            .unwrap()
        );
        let part = base.join("part");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(part.join("merge.json")).unwrap())
                .unwrap();
        assert_eq!(report["partial"], true);
        assert_eq!(report["missing"], serde_json::json!([2]));
        assert!(
            std::fs::read_to_string(part.join("report.md"))
                .unwrap()
                .contains("PARTIAL")
        );
    }

    /// A duplicated shard, another seed, another case count, a folder that is no finished
    /// shard: refused, naming the folders.
    fn mismatched_shards_are_refused(base: &Path) {
        let dup = merge_of(base, &["s1", "s2", "s1"], "dup");
        assert!(run(&dup).unwrap_err().to_string().contains("twice"));
        assert!(
            run(&SweepArgs {
                seed: 6,
                ..test_args(base.join("s2b"), (2, 2))
            })
            .unwrap()
        );
        let err = run(&merge_of(base, &["s1", "s2b"], "seeds"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("seed 6 differs") && err.contains("s2b"),
            "{err}"
        );
        assert!(
            run(&SweepArgs {
                cases: 14,
                ..test_args(base.join("s2c"), (2, 2))
            })
            .unwrap()
        );
        assert!(
            run(&merge_of(base, &["s1", "s2c"], "counts"))
                .unwrap_err()
                .to_string()
                .contains("case count 14 differs")
        );
        assert!(
            run(&SweepArgs {
                method: CaseMethod::Dop853,
                ..test_args(base.join("s2d"), (2, 2))
            })
            .unwrap()
        );
        let err = run(&merge_of(base, &["s1", "s2d"], "methods"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("method dop853 differs"), "{err}");
        std::fs::create_dir_all(base.join("empty")).unwrap();
        assert!(
            run(&merge_of(base, &["s1", "empty"], "none"))
                .unwrap_err()
                .to_string()
                .contains("no shard.json")
        );
    }

    /// A rerun shard replaces its folder whole (a stray file of the old one is gone) and leaves
    /// no temporary folder.
    fn reruns_replace_the_folder(base: &Path) {
        let s1 = base.join("s1");
        std::fs::write(s1.join("stray.txt"), "old").unwrap();
        assert!(run(&test_args(s1.clone(), (1, 2))).unwrap());
        assert!(!s1.join("stray.txt").exists());
        let leftovers: Vec<_> = std::fs::read_dir(base)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        let record = crate::slurm::ShardRecord::read(&s1).unwrap();
        assert_eq!((record.shard, record.cases, record.seed), ((1, 2), 12, 5));
        assert_eq!(record.code.binary_sha256.len(), 64);
    }

    #[test]
    fn slurm_scripts_run_the_copied_binary_and_merge_after_any_outcome() {
        let o = crate::slurm::SlurmOptions {
            shards: 4,
            partition: Some("debug".into()),
            time: Some("00:10:00".into()),
            cpus_per_task: 1,
            throttle: Some(2),
            extra: vec!["--account=abc".into()],
            dry_run: true,
        };
        let (sweep, merge) = crate::slurm::scripts(
            &o,
            Path::new("/data/run"),
            (300, 3),
            (1.5e-4, CaseMethod::Dop853),
            ("abc123", true),
        );
        for l in [
            "#SBATCH --array=1-4%2",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --partition=debug",
            "#SBATCH --time=00:10:00",
            "#SBATCH --account=abc",
            "#SBATCH --requeue",
            "export DEORBIT_GIT_COMMIT='abc123'",
            "export DEORBIT_GIT_DIRTY=true",
            "exec '/data/run'/bin/xtask sweep --cases 300 --seed 3 --step-tolerance 1.5e-4 --method dop853 --shard \"${SLURM_ARRAY_TASK_ID}/4\"",
        ] {
            assert!(sweep.contains(l), "{l} not in\n{sweep}");
        }
        assert!(!sweep.contains("cargo"));
        assert!(
            merge.contains("--merge \"${shards[@]}\" --out '/data/run'/merged"),
            "{merge}"
        );
        assert!(merge.contains("#SBATCH --partition=debug"));
    }

    #[test]
    fn options_parse_and_bad_ones_are_refused() {
        let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let a = parse(
            &v(&["--cases", "7", "--step-tolerance", "3e-4"]),
            PathBuf::new(),
        )
        .unwrap();
        assert_eq!((a.cases, a.step_tolerance), (7, 3e-4));
        assert_eq!(a.method, CaseMethod::Dopri5);
        let a = parse(&v(&["--method", "dop853"]), PathBuf::new()).unwrap();
        assert_eq!(a.method, CaseMethod::Dop853);
        assert_eq!(
            parse(&[], PathBuf::new()).unwrap().step_tolerance,
            DEFAULT_STEP_TOLERANCE
        );
        for bad in [
            &["--step-tolerance", "0"][..],
            &["--step-tolerance", "x"],
            &["--step-tolerance", "2"],
            &["--method", "rk45"],
            &["--shard", "3/2"],
            &["--shards", "4"],
            &["--slurm", "--shards", "x"],
            &["--bogus"],
        ] {
            assert!(parse(&v(bad), PathBuf::new()).is_err(), "{bad:?}");
        }
        let dopri5 = CaseMethod::Dopri5;
        assert_eq!(tolerance_flag((DEFAULT_STEP_TOLERANCE, dopri5)), "");
        assert_eq!(tolerance_flag((3e-4, dopri5)), " --step-tolerance 3e-4");
        assert_eq!(
            tolerance_flag((1.5e-5, CaseMethod::Dop853)),
            " --step-tolerance 1.5e-5 --method dop853"
        );
    }

    #[test]
    fn envelope_ratio_depends_on_zeta_c_only() {
        let paper = ImpedanceDesign::new(DesignParams::default()).unwrap();
        let r = envelope_ratio_at(paper.zeta_c).unwrap();
        assert!((r - paper.envelope_ratio().unwrap()).abs() < 1e-9 * r);
    }
}
