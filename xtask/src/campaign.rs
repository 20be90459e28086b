//! `cargo xtask sweep --campaign <name>`: robustness campaigns. Each disturbance is
//! applied to the paper's planar example (the full 130 s scenario) and to a set of random
//! on-design cases of the property sweep; the contact-retention rate is reported per level.
//!
//! - `delay`: measurement delay 0-100 ms at control periods of 1 ms and 10 ms (zero-order hold);
//! - `mass`: target-mass estimate m_t_hat / m_t from 0.5 to 2 (the x_d,c acceleration term);
//! - `model`: +-(0..20)% errors on every body mass and inertia of the controller's model (signs
//!   drawn per body from the seed);
//! - `noise`: white noise with standard deviation `level * F_d` on the force, `level * e_ss` on
//!   the end-effector position and `level * v_d` on its velocity (1 ms sampling);
//! - `saturation`: joint, thruster and wheel limits at a fraction of each run's unlimited peaks;
//! - `velocity`: impact velocity v0 / v_d from 0.1 to 30, against the analytic envelope;
//! - `friction`: a map over mu_s, the push's angle and the target's spin of where the pad sticks,
//!   slips but keeps contact, or loses contact (`friction_map.rs`; the paper example only).

use std::path::Path;
use std::time::Instant;

use deorbit::control::ImpedanceDesign;
use deorbit::kinematics::RigidInertia;
use deorbit::output::{ensure_dir, write_atomic};
use deorbit::plot::plot_retention;
use deorbit::sim::{NoiseOptions, RunLimits, Scenario, Summary, TraceOptions, simulate};
use rayon::prelude::*;
use serde_json::json;

use deorbit::sim::{DesignSpace, SplitMix64};

/// A robustness campaign: one disturbance applied at increasing levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Campaign {
    /// Measurement delay at 1 and 10 ms control periods.
    Delay,
    /// The controller's target-mass estimate.
    Mass,
    /// Errors of the controller's chaser masses and inertias.
    Model,
    /// Sensor noise.
    Noise,
    /// Actuator limits.
    Saturation,
    /// Impact velocity.
    Velocity,
    /// Friction: mu_s x push angle x target spin (a map, `friction_map.rs`).
    Friction,
}

impl Campaign {
    /// Every campaign, in order.
    pub const ALL: [Campaign; 7] = [
        Campaign::Delay,
        Campaign::Mass,
        Campaign::Model,
        Campaign::Noise,
        Campaign::Saturation,
        Campaign::Velocity,
        Campaign::Friction,
    ];

    /// Its name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Campaign::Delay => "delay",
            Campaign::Mass => "mass",
            Campaign::Model => "model",
            Campaign::Noise => "noise",
            Campaign::Saturation => "saturation",
            Campaign::Velocity => "velocity",
            Campaign::Friction => "friction",
        }
    }

    /// The campaigns `name` selects (`all`: every one).
    pub fn parse_list(name: &str) -> anyhow::Result<Vec<Campaign>> {
        if name == "all" {
            return Ok(Self::ALL.to_vec());
        }
        Self::ALL
            .iter()
            .find(|c| c.name() == name)
            .map(|c| vec![*c])
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|c| c.name()).collect();
                anyhow::anyhow!(
                    "unknown campaign '{name}' (one of {}, or all)",
                    names.join(", ")
                )
            })
    }
}

impl std::fmt::Display for Campaign {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

struct Series {
    label: String,
    unit: &'static str,
    levels: Vec<f64>,
    /// Index of the undisturbed (or design) level.
    nominal: usize,
}

fn series(name: Campaign) -> Vec<Series> {
    match name {
        Campaign::Delay => vec![
            Series {
                label: "delay at 1 ms period".into(),
                unit: "s",
                levels: vec![0.0, 0.005, 0.01, 0.02, 0.05, 0.1],
                nominal: 0,
            },
            Series {
                label: "delay at 10 ms period".into(),
                unit: "s",
                levels: vec![0.0, 0.01, 0.02, 0.05, 0.1],
                nominal: 0,
            },
        ],
        Campaign::Mass => vec![Series {
            label: "m_t_hat / m_t".into(),
            unit: "",
            levels: vec![0.5, 0.67, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0],
            nominal: 4,
        }],
        Campaign::Model => vec![Series {
            label: "model error".into(),
            unit: "fraction",
            levels: vec![0.0, 0.05, 0.1, 0.15, 0.2],
            nominal: 0,
        }],
        Campaign::Noise => vec![Series {
            label: "noise level".into(),
            unit: "x (F_d, e_ss, v_d)",
            levels: vec![0.0, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3],
            nominal: 0,
        }],
        Campaign::Saturation => vec![Series {
            label: "limit / unlimited peak".into(),
            unit: "",
            levels: vec![0.25, 0.5, 0.75, 0.9, 1.0, 1.5],
            nominal: 5,
        }],
        Campaign::Velocity => vec![Series {
            label: "v0 / v_d".into(),
            unit: "",
            levels: vec![0.1, 0.3, 1.0, 3.0, 5.0, 10.0, 14.0, 15.5, 20.0, 30.0],
            nominal: 2,
        }],
        // Its map's rows; `friction_map` runs it.
        Campaign::Friction => vec![Series {
            label: "mu_s".into(),
            unit: "",
            levels: crate::friction_map::MU_S.to_vec(),
            nominal: crate::friction_map::MU_S.len() - 1,
        }],
    }
}

/// Applies level `x` of series `k` of campaign `name` to `s`; `peaks` are the unlimited run's.
fn apply(
    name: Campaign,
    k: usize,
    x: f64,
    s: &mut Scenario,
    id: u64,
    seed: u64,
    peaks: Option<&Summary>,
) -> anyhow::Result<()> {
    let d = ImpedanceDesign::new(s.design)?;
    match name {
        Campaign::Delay => {
            let tc = if k == 0 { 1e-3 } else { 1e-2 };
            s.controller.period = Some(tc);
            s.controller.delay_periods = (x / tc).round() as usize;
        }
        Campaign::Mass => s.controller.target_mass_estimate = Some(x * s.target.mass),
        Campaign::Model => {
            // Each body's mass and inertia errors take their signs from the case's own stream.
            let mut g = SplitMix64::keyed(seed ^ 0xA5A5, id);
            let mut sign = move || g.sign();
            let model = s.chaser.with_inertias(|_, b| {
                RigidInertia::new(
                    b.mass * (1.0 + x * sign()),
                    b.com,
                    b.inertia * (1.0 + x * sign()),
                )
            })?;
            s.controller.model = Some(model);
        }
        Campaign::Noise => {
            s.controller.period = Some(1e-3);
            s.controller.noise = NoiseOptions {
                force: x * s.design.f_d,
                position: x * d.e_ss,
                velocity: x * d.v_d,
                seed: seed ^ id,
                ..NoiseOptions::default()
            };
        }
        Campaign::Saturation => {
            let p = peaks.expect("saturation needs the unlimited peaks");
            let tau = p.peak_joint_torques.iter().copied().fold(0.0, f64::max);
            let f = p.peak_base_force.iter().copied().fold(0.0, f64::max);
            let n = p.peak_base_torque.iter().copied().fold(0.0, f64::max);
            s.controller.law.limits.joint_torque = Some(x * tau);
            s.controller.law.limits.base_force = Some(x * f);
            s.controller.law.limits.base_torque = Some(x * n);
        }
        Campaign::Velocity => s.trajectory.impact_velocity = Some(x * d.v_d),
        Campaign::Friction => {
            anyhow::bail!("the friction campaign is a map of its own (friction_map.rs)")
        }
    }
    Ok(())
}

fn kept(r: &anyhow::Result<Summary>) -> bool {
    matches!(r, Ok(s) if s.contact_made && !s.contact_lost)
}

fn run_one(
    name: Campaign,
    k: usize,
    x: f64,
    base: &Scenario,
    id: u64,
    seed: u64,
) -> anyhow::Result<Summary> {
    let mut s = base.clone();
    s.trace = TraceOptions::default();
    s.limits = RunLimits {
        stop_at_first_loss: true,
        max_steps: Some(300_000),
        ..RunLimits::default()
    };
    let peaks = if name == Campaign::Saturation {
        Some(simulate(&s, |_| {})?.summary)
    } else {
        None
    };
    apply(name, k, x, &mut s, id, seed, peaks.as_ref())?;
    Ok(simulate(&s, |_| {})?.summary)
}

/// One run of a campaign: series `k`, level `j`, the random design's id (`None`: the paper
/// example) and its summary.
type Outcome = (usize, usize, Option<u64>, anyhow::Result<Summary>);

/// Runs campaign `name` with `cases` random designs per level; writes `out/<name>/`.
pub fn run(name: Campaign, cases: u64, seed: u64, out: &Path) -> anyhow::Result<bool> {
    if name == Campaign::Friction {
        return crate::friction_map::run(out);
    }
    let all = series(name);
    let start = Instant::now();
    let (designs, results) = run_levels(name, &all, cases, seed)?;
    let dir = out.join(name.name());
    ensure_dir(&dir)?;
    let mut levels_json = Vec::new();
    let mut plot_series = Vec::new();
    let mut largest = Vec::new();
    for (k, ser) in all.iter().enumerate() {
        let (rates, paper_rates) = report_levels(ser, k, &results, &mut levels_json);
        largest.push(tolerated(ser, &paper_rates));
        plot_series.push((format!("{} (random designs)", ser.label), rates));
        plot_series.push((format!("{} (paper example)", ser.label), paper_rates));
    }
    let json = json!({
        "schema_version": 1,
        "campaign": name.name(),
        "seed": seed,
        "random_designs_per_level": designs,
        "largest_tolerated": largest,
        "levels": levels_json,
        "wall_time_s": start.elapsed().as_secs_f64(),
    });
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    plot_campaign(&dir, name, &all, plot_series)?;
    for l in &largest {
        println!(
            "  tolerated on the paper example ({}): {} (first failing levels {})",
            l["series"], l["tolerated_range_on_paper_example"], l["first_failing_levels"]
        );
    }
    println!(
        "wrote {} in {:.1} s",
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(true)
}

/// Every level of every series on the paper example and on `cases` random on-design designs,
/// in parallel: the number of random designs and the outcomes.
fn run_levels(
    name: Campaign,
    all: &[Series],
    cases: u64,
    seed: u64,
) -> anyhow::Result<(usize, Vec<Outcome>)> {
    let paper = deorbit::scenario::paper_planar()?.into_scenario();
    let random: Vec<(u64, Scenario)> = (0..)
        .map(|i| DesignSpace::draw(seed, i))
        .filter(|c| c.on_design)
        .take(cases as usize)
        .map(|c| Ok((c.id, c.case.scenario()?)))
        .collect::<anyhow::Result<_>>()?;
    let mut jobs = Vec::new();
    for (k, ser) in all.iter().enumerate() {
        for (j, &x) in ser.levels.iter().enumerate() {
            jobs.push((k, j, x, None));
            for (id, _) in &random {
                jobs.push((k, j, x, Some(*id)));
            }
        }
    }
    println!(
        "campaign {name}: {} runs ({} levels x (paper + {} random designs))",
        jobs.len(),
        all.iter().map(|s| s.levels.len()).sum::<usize>(),
        random.len()
    );
    let results = jobs
        .par_iter()
        .map(|&(k, j, x, id)| {
            let base = match id {
                None => &paper,
                Some(i) => &random.iter().find(|(r, _)| *r == i).expect("drawn").1,
            };
            (
                k,
                j,
                id,
                run_one(name, k, x, base, id.unwrap_or(u64::MAX), seed),
            )
        })
        .collect();
    Ok((random.len(), results))
}

/// Series `k`'s levels: each one's JSON (into `levels_json`) and printed line; the retention
/// rate of the random designs and of the paper example (0 or 1) per level.
fn report_levels(
    ser: &Series,
    k: usize,
    results: &[Outcome],
    levels_json: &mut Vec<serde_json::Value>,
) -> (Vec<f64>, Vec<f64>) {
    let mut rates = Vec::new();
    let mut paper_rates = Vec::new();
    for (j, &x) in ser.levels.iter().enumerate() {
        let here: Vec<&Outcome> = results.iter().filter(|r| r.0 == k && r.1 == j).collect();
        let p = here.iter().find(|r| r.2.is_none()).expect("paper run");
        let rnd: Vec<_> = here.iter().filter(|r| r.2.is_some()).collect();
        let kept_n = rnd.iter().filter(|r| kept(&r.3)).count();
        let rate = if rnd.is_empty() {
            f64::NAN
        } else {
            kept_n as f64 / rnd.len() as f64
        };
        rates.push(rate);
        let pk = kept(&p.3);
        paper_rates.push(if pk { 1.0 } else { 0.0 });
        let ps = p.3.as_ref().ok();
        levels_json.push(json!({
            "series": ser.label,
            "level": x,
            "paper": {
                "kept": pk,
                "error": p.3.as_ref().err().map(|e| format!("{e:#}")),
                "min_contact_error": ps.and_then(|s| s.min_contact_error),
                "first_undershoot": ps.and_then(|s| s.first_undershoot.map(|u| u.0)),
                "impact_velocity": ps.and_then(|s| s.impact_velocity),
                "contact_losses": ps.map(|s| s.contact_losses),
            },
            "random": {"cases": rnd.len(), "kept": kept_n, "retention_rate": rate},
        }));
        println!(
            "  {:<28} {:>10.3e} {:<18} paper: {:<5} random: {}/{} kept",
            ser.label,
            x,
            ser.unit,
            if pk { "kept" } else { "LOST" },
            kept_n,
            rnd.len()
        );
    }
    (rates, paper_rates)
}

/// The contiguous range of levels around the nominal one that keep contact on the paper
/// example, and the first failing levels either side.
fn tolerated(ser: &Series, paper_rates: &[f64]) -> serde_json::Value {
    let (mut lo, mut hi) = (ser.nominal, ser.nominal);
    let ok = |j: usize| paper_rates[j] == 1.0;
    let range = if ok(ser.nominal) {
        while lo > 0 && ok(lo - 1) {
            lo -= 1;
        }
        while hi + 1 < ser.levels.len() && ok(hi + 1) {
            hi += 1;
        }
        Some([ser.levels[lo], ser.levels[hi]])
    } else {
        None
    };
    json!({"series": ser.label, "unit": ser.unit, "tolerated_range_on_paper_example": range,
        "first_failing_levels": [lo.checked_sub(1).map(|j| ser.levels[j]), ser.levels.get(hi + 1).copied()]})
}

/// The retention plot: the first series' levels on x (several series share it only when they
/// share levels; else the first is plotted).
fn plot_campaign(
    dir: &Path,
    name: Campaign,
    all: &[Series],
    plot_series: Vec<(String, Vec<f64>)>,
) -> anyhow::Result<()> {
    let series_for_plot: Vec<(String, Vec<f64>)> = if all.len() == 1 {
        plot_series
    } else {
        plot_series.into_iter().take(2).collect()
    };
    plot_retention(
        dir,
        "retention",
        &format!("Robustness: {name}"),
        &if all[0].unit.is_empty() {
            all[0].label.clone()
        } else {
            format!("{} ({})", all[0].label, all[0].unit)
        },
        &all[0].levels,
        &series_for_plot,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_campaign_has_levels_with_a_nominal_one() {
        for name in Campaign::ALL {
            let s = series(name);
            assert!(!s.is_empty(), "{name}");
            for ser in &s {
                assert!(ser.nominal < ser.levels.len());
                assert!(
                    ser.levels.windows(2).all(|w| w[0] < w[1]),
                    "{name}: levels ascend"
                );
            }
        }
        assert!(Campaign::parse_list("nope").is_err());
        assert_eq!(Campaign::parse_list("all").unwrap().len(), 7);
        assert_eq!(Campaign::parse_list("mass").unwrap(), vec![Campaign::Mass]);
    }

    #[test]
    fn disturbances_reach_the_scenario() {
        let paper = deorbit::scenario::paper_planar().unwrap().into_scenario();
        let mut s = paper.clone();
        apply(Campaign::Delay, 1, 0.05, &mut s, 0, 1, None).unwrap();
        assert_eq!(
            (s.controller.period, s.controller.delay_periods),
            (Some(1e-2), 5)
        );
        let mut s = paper.clone();
        apply(Campaign::Mass, 0, 2.0, &mut s, 0, 1, None).unwrap();
        assert_eq!(s.controller.target_mass_estimate, Some(200.0));
        let mut s = paper.clone();
        apply(Campaign::Model, 0, 0.2, &mut s, 3, 1, None).unwrap();
        let m = s.controller.model.as_ref().unwrap();
        for (a, b) in m.bodies().iter().zip(paper.chaser.bodies()) {
            let r = a.inertia.mass / b.inertia.mass;
            assert!((r - 1.2).abs() < 1e-12 || (r - 0.8).abs() < 1e-12, "{r}");
        }
        let mut s = paper.clone();
        apply(Campaign::Velocity, 0, 3.0, &mut s, 0, 1, None).unwrap();
        let d = ImpedanceDesign::new(paper.design).unwrap();
        assert!((s.trajectory.impact_velocity.unwrap() - 3.0 * d.v_d).abs() < 1e-18);
        // The velocity campaign's edges on the paper example: 14 v_d keeps contact, 15.5 v_d loses it.
        assert!(kept(&run_one(Campaign::Velocity, 0, 14.0, &paper, 0, 1)));
        assert!(!kept(&run_one(Campaign::Velocity, 0, 15.5, &paper, 0, 1)));
    }
}
