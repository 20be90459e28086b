//! Project automation, run as `cargo xtask <task>` (the dev profile, optimised like a release
//! build: `.cargo/config.toml`):
//! - `validate [planar|spatial|moving|all]`: the paper's planar example checked against the
//!   paper, and the spatial cases (the UR5 case of `examples/ur5_spatial.toml`; the drifting,
//!   tumbling target of `examples/moving_target.toml`) against the theory; writes
//!   `target/validate/<case>/` (summary.json, traces.csv, plots) and exits non-zero if a check
//!   fails. Without a case, all three.
//! - `sweep [--cases N] [--seed S] [--shard K/N] [--out DIR] [--merge DIR... [--partial]]
//!   [--replay ID] [--step-tolerance T] [--method dopri5|dop853]`: the full-simulation property
//!   sweep (see `sweep.rs`);
//!   `--slurm --shards N [--partition P] [--time T] [--cpus-per-task C] [--array-throttle K]
//!   [--sbatch-line LINE]... [--dry-run]` submits it to Slurm as a job array and a merge job
//!   (see `slurm.rs`).
//! - `fuzz [--seconds N | --mutants N] [--seed S] [--jobs J] [--out DIR] [--bin PATH]
//!   [--only NAME,..] [--family scenario,fs] [--python PYTHON [--python-calls N]]`:
//!   mutated example scenarios through `check` and `simulate`, output folders that meet
//!   filesystem faults, and hostile calls of the Python package, each outcome classified (see
//!   `fuzz.rs`, `fuzz_faults.rs`, `python/tests/fuzz_api.py`).
//! - `golden [--write] [--no-sweep]`: compares every example's summary and the default sweep's
//!   with `tests/golden/` bit for bit (see `golden.rs`).
//! - `ci [--quick]`: the lint gates, the tests and the golden examples, timed (`--quick`, the
//!   development loop), or the whole of `.ci/run` (see `ci.rs`).
//! - `locks`: `python/Cargo.lock` and `fuzz/Cargo.lock` hold the workspace's versions of the
//!   packages they share with it, so the one target directory builds each once (see `ci.rs`).
//! - `links`: every relative link of the README, ARCHITECTURE, CHANGELOG and `docs/` names a
//!   file that exists and a heading of it, and no book page links out of `docs/` (see `links.rs`).
//! - `fn-lengths`: no function over 80 lines in the library crates and the root package (tests
//!   included), none over 100 in `xtask/` and `python/src/` (see `fn_lengths.rs`).

mod campaign;
mod ci;
mod fn_lengths;
mod friction_map;
mod fuzz;
mod fuzz_faults;
mod golden;
mod links;
mod slurm;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use deorbit::output::{summary_json, write_run};
use deorbit::sim::simulate;

/// The repository root (the workspace's).
pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

pub(crate) fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

struct Check {
    name: &'static str,
    paper: String,
    measured: String,
    pass: bool,
}

/// The checks as a table: quantity, the reference (`reference` names its column), deorbit's
/// figure and the verdict.
fn print_checks(reference: &str, checks: &[Check]) {
    println!(
        "  {:<30} {:<36} {:<28} check",
        "quantity", reference, "deorbit"
    );
    for c in checks {
        println!(
            "  {:<30} {:<36} {:<28} {}",
            c.name,
            c.paper,
            c.measured,
            if c.pass { "ok" } else { "FAIL" }
        );
    }
}

fn validate_planar() -> anyhow::Result<bool> {
    let scenario = deorbit::scenario::paper_planar()?;
    let result = simulate(&scenario, |_| {}).context("simulating the paper example")?;
    let s = &result.summary;
    let checks = planar_checks(s);
    println!("validate planar: the paper's example (Nanos et al., section V)");
    print_checks("paper", &checks);
    for (n, p, m) in planar_figures(s) {
        println!("  {n:<30} {p:<36} {m:<28}");
    }
    write_validation("planar", &result, &checks)
}

/// The paper example's figures checked against the paper (section V) and the closed forms.
fn planar_checks(s: &deorbit::sim::Summary) -> Vec<Check> {
    let d = &s.design;
    let e_ss = d.e_ss;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let mut checks = vec![
        Check {
            name: "m_d (kg)",
            paper: "277.8".into(),
            measured: format!("{:.2}", d.m_d),
            pass: (d.m_d - 277.8).abs() < 0.05,
        },
        Check {
            name: "b_d (N s/m)",
            paper: "333.3".into(),
            measured: format!("{:.2}", d.b_d),
            pass: (d.b_d - 333.3).abs() < 0.05,
        },
        Check {
            name: "v_d (m/s)",
            paper: "5.9e-6".into(),
            measured: format!("{:.3e}", d.v_d),
            pass: (d.v_d - 5.9e-6).abs() < 0.05e-6,
        },
        Check {
            name: "e_ss (m)",
            paper: "about 1e-5".into(),
            measured: format!("{:.3e}", e_ss),
            pass: rel(e_ss, 1e-5) < 0.02,
        },
        Check {
            name: "contact never lost",
            paper: "yes".into(),
            measured: if s.contact_lost {
                format!("NO ({} losses)", s.contact_losses)
            } else if s.contact_made {
                "yes".into()
            } else {
                "no contact".into()
            },
            pass: s.contact_made && !s.contact_lost,
        },
    ];
    let impact = s.impact_velocity.unwrap_or(f64::NAN);
    checks.push(Check {
        name: "impact velocity (m/s)",
        paper: format!("v_d = {:.4e}", d.v_d),
        measured: format!("{impact:.4e}"),
        pass: rel(impact, d.v_d) < 1e-3,
    });
    let (e_u57, t_u) = d.undershoot().unwrap_or((f64::NAN, f64::NAN));
    let (e_u, t_m) = s.first_undershoot.unwrap_or((f64::NAN, f64::NAN));
    let onset = s.contact_onset_time.unwrap_or(f64::NAN);
    checks.push(Check {
        name: "first undershoot (m)",
        paper: format!("eq. (57): {e_u57:.4e} at {t_u:.3} s"),
        measured: format!("{e_u:.4e} at {:.3} s", t_m - onset),
        pass: (e_u - e_u57).abs() < 0.01 * e_ss,
    });
    let sse = s.steady_state_error.unwrap_or(f64::NAN);
    checks.push(Check {
        name: "steady-state error (m)",
        paper: format!("eq. (46): {e_ss:.4e}"),
        measured: format!("{sse:.4e}"),
        pass: rel(sse, e_ss) < 0.01,
    });
    let ssf = s.steady_state_force.unwrap_or(f64::NAN);
    checks.push(Check {
        name: "steady-state force (N)",
        paper: format!(
            "F_d k_e/(k_d+k_e) = {:.4e}",
            d.params.f_d * d.params.k_e / (d.params.k_d + d.params.k_e)
        ),
        measured: format!("{ssf:.4e}"),
        pass: rel(
            ssf,
            d.params.f_d * d.params.k_e / (d.params.k_d + d.params.k_e),
        ) < 0.01,
    });
    checks
}

/// The paper example's figures the paper gives no number for: (quantity, what the paper says,
/// deorbit's).
fn planar_figures(s: &deorbit::sim::Summary) -> [(&'static str, String, String); 7] {
    let d = &s.design;
    [
        (
            "peak joint torques (N m)",
            "small and smooth (Fig. 4b)".to_string(),
            format!("{:.3?}", s.peak_joint_torques),
        ),
        (
            "peak base force (N)",
            "small and smooth (Fig. 4c)".to_string(),
            format!("{:.3?}", &s.peak_base_force[..2]),
        ),
        (
            "peak base moment (N m)",
            "small and smooth (Fig. 4c)".to_string(),
            format!("{:.3}", s.peak_base_torque[2]),
        ),
        (
            "v_max (m/s)",
            "not given".to_string(),
            format!(
                "{:.4e} = {:.2} v_d",
                s.v_max.unwrap_or(f64::NAN),
                s.v_max.unwrap_or(f64::NAN) / d.v_d
            ),
        ),
        (
            "free-space tracking error (m)",
            "-".to_string(),
            format!("{:.2e}", s.max_free_space_tracking_error),
        ),
        (
            "steps / RHS evaluations",
            "-".to_string(),
            format!("{} / {}", s.steps, s.rhs_evaluations),
        ),
        (
            "wall time (s)",
            "-".to_string(),
            format!("{:.3}", s.wall_time_s),
        ),
    ]
}

/// The spatial cases: `spatial` (a UR5 on a free-floating bus, PD-held target, off-centre push)
/// and `moving` (the same chaser meeting a drifting, tumbling free target).
const SPATIAL_CASES: [(&str, &str, &str); 2] = [
    (
        "spatial",
        "examples/ur5_spatial.toml",
        "a UR5 on a 500 kg free-floating bus, n = Rz(15) Ry(10) x, PD-held target",
    ),
    (
        "moving",
        "examples/moving_target.toml",
        "the UR5 bus meets a free target drifting at 1.9 mm/s and tumbling at 0.3 deg/s",
    ),
];

fn validate_spatial(case: &str) -> anyhow::Result<bool> {
    let (_, file, title) = SPATIAL_CASES
        .iter()
        .find(|c| c.0 == case)
        .expect("a spatial case");
    let scenario = deorbit::scenario::load(&root().join(file))?;
    let result = simulate(&scenario, |_| {}).with_context(|| format!("simulating {file}"))?;
    let s = &result.summary;
    let d = &s.design;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let impact = s.impact_velocity.unwrap_or(f64::NAN);
    let (e_u57, _) = d.undershoot().unwrap_or((f64::NAN, f64::NAN));
    let (e_u, _) = s.first_undershoot.unwrap_or((f64::NAN, f64::NAN));
    let sse = s.steady_state_error.unwrap_or(f64::NAN);
    let checks = vec![
        Check {
            name: "contact never lost",
            paper: "claimed for spatial systems".into(),
            measured: if s.contact_lost {
                "NO".into()
            } else if s.contact_made {
                "yes".into()
            } else {
                "no contact".into()
            },
            pass: s.contact_made && !s.contact_lost,
        },
        Check {
            name: "impact velocity (m/s)",
            paper: format!("v_d = {:.4e}", d.v_d),
            measured: format!("{impact:.4e}"),
            pass: rel(impact, d.v_d) < 1e-3,
        },
        Check {
            name: "first undershoot (m)",
            paper: format!("eq. (57): {e_u57:.4e}"),
            measured: format!("{e_u:.4e}"),
            pass: (e_u - e_u57).abs() < 1e-3 * d.e_ss,
        },
        Check {
            name: "steady-state error (m)",
            paper: format!("eq. (46): {:.4e}", d.e_ss),
            measured: format!("{sse:.4e}"),
            pass: rel(sse, d.e_ss) < 1e-3,
        },
        Check {
            name: "momentum bookkeeping",
            paper: "dP = actuator impulse".into(),
            measured: format!("{:.2e}", s.momentum_bookkeeping_error),
            pass: s.momentum_bookkeeping_error < 1e-6,
        },
        Check {
            name: "worst W condition",
            paper: "bounded".into(),
            measured: format!("{:.1}", s.max_w_condition),
            pass: s.max_w_condition < 1e4,
        },
    ];
    println!("validate {case}: {title} ({file})");
    print_checks("theory", &checks);
    println!(
        "  {:<30} {:<36} {:.3?} N m",
        "peak joint torques", "-", s.peak_joint_torques
    );
    println!(
        "  {:<30} {:<36} {:.3?} m/s",
        "target final velocity", "-", s.target_final_velocity
    );
    println!(
        "  {:<30} {:<36} {:.3e} rad",
        "target attitude disturbance", "-", s.target_attitude_disturbance
    );
    write_validation(case, &result, &checks)
}

/// Writes `target/validate/<case>/` (run outputs, summary with the checks); true if all pass.
fn write_validation(
    case: &str,
    result: &deorbit::sim::RunResult,
    checks: &[Check],
) -> anyhow::Result<bool> {
    let dir = target_dir().join("validate").join(case);
    let files = write_run(&dir, &result.summary, &result.trace)?;
    let mut json = summary_json(&result.summary);
    json["checks"] = serde_json::json!(checks
        .iter()
        .map(|c| serde_json::json!({"name": c.name, "reference": c.paper, "measured": c.measured, "pass": c.pass}))
        .collect::<Vec<_>>());
    deorbit::output::write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    println!("wrote {} files to {}", files.len(), dir.display());
    Ok(checks.iter().all(|c| c.pass))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("validate") => match args.get(1).map(String::as_str) {
            Some("planar") => validate_planar(),
            Some(c) if SPATIAL_CASES.iter().any(|s| s.0 == c) => validate_spatial(c),
            None | Some("all") => validate_planar().and_then(|a| {
                let mut ok = a;
                for (c, _, _) in SPATIAL_CASES {
                    ok &= validate_spatial(c)?;
                }
                Ok(ok)
            }),
            Some(other) => Err(anyhow::anyhow!(
                "unknown validation case '{other}' (planar, spatial, moving)"
            )),
        },
        Some("golden") => golden::run(&args[1..]),
        Some("ci") => ci::run(&args[1..]),
        Some("locks") => ci::locks(),
        Some("fn-lengths") => fn_lengths::run(&args[1..]),
        Some("links") => links::run(&root()),
        Some("fuzz") => fuzz::fuzz(&args[1..]),
        Some("sweep") => {
            sweep::parse(&args[1..], target_dir().join("sweep")).and_then(|a| sweep::run(&a))
        }
        Some(other) => Err(anyhow::anyhow!(
            "unknown task '{other}'; tasks: validate, sweep, golden, fuzz, ci, locks, fn-lengths, links"
        )),
        None => Err(anyhow::anyhow!(
            "usage: cargo xtask validate [planar|spatial|moving|all] | cargo xtask sweep [--cases N ...] | cargo xtask golden [--write] [--no-sweep] | cargo xtask fuzz [--seconds N] [--seed S] | cargo xtask ci [--quick]"
        )),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("error: a validation check failed");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
