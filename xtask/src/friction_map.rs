//! `cargo xtask sweep --campaign friction`: where the pad sticks, slips but keeps contact, or
//! loses contact, over the static friction coefficient, the push's angle from the face's normal
//! and the target's spin rate (`docs/friction.md`). Each case is the paper's planar example with
//! its contact point 0.2 m off the target's centre along the face (so a spinning target carries
//! it round), a 0.6 m x 1 m face about it, `mu_k = 0.8 mu_s` and the target's attitude held at a
//! constant spin about z. The design's prediction (the pad sticks once `mu_s` covers the peak
//! ratio the push asks, `ImpedanceDesign::friction_demand`) is set beside each cell.

use std::path::Path;
use std::time::Instant;

use deorbit::contact::{Face, Friction};
use deorbit::output::{ensure_dir, write_atomic};
use deorbit::sim::{RunLimits, RunModel, Scenario, Summary, TraceOptions, simulate};
use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;
use serde_json::json;

/// The static coefficients, push angles (deg) and spin rates (deg/s) of the map.
pub const MU_S: [f64; 7] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 1.0];
/// Push angles (deg).
pub const ANGLES: [f64; 6] = [0.0, 5.0, 10.0, 15.0, 20.0, 30.0];
/// Target spin rates about z (deg/s).
pub const SPINS: [f64; 3] = [0.0, 0.3, 1.0];

/// A case's outcome, the map's classes in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Contact kept and the pad stuck after its touchdown (at most the one slip at impact,
    /// over before the first undershoot).
    Stuck,
    /// Contact kept, the pad slipping on the face after the touchdown (it may stick again
    /// later, displaced, once the law's stiffness takes the rest of the load).
    Slips,
    /// Contact lost: separated along the normal, or slid off the face.
    Lost,
    /// The run failed.
    Failed,
}

impl Outcome {
    /// A run's outcome: stuck when its one slip is the touchdown's (it touches down sliding, at
    /// `v_d tan(theta)`) and ended before the first undershoot (`t_u`, eq. 57), ended stuck.
    fn of(r: &anyhow::Result<Summary>) -> Self {
        let Ok(s) = r else {
            return Outcome::Failed;
        };
        let f = s.friction.expect("a friction run");
        let t_u = s.design.undershoot().map_or(f64::INFINITY, |u| u.1);
        if !s.contact_made || s.contact_lost {
            Outcome::Lost
        } else if f.slips <= 1 && f.sticks == f.slips && f.time_slipping < t_u {
            Outcome::Stuck
        } else {
            Outcome::Slips
        }
    }

    fn name(self) -> &'static str {
        match self {
            Outcome::Stuck => "stuck",
            Outcome::Slips => "slips, contact kept",
            Outcome::Lost => "contact lost or slid off",
            Outcome::Failed => "run failed",
        }
    }
}

/// The case at `mu_s`, push angle `angle` (deg) and spin `spin` (deg/s).
pub fn case(mu_s: f64, angle: f64, spin: f64) -> anyhow::Result<Scenario> {
    let mut s = deorbit::scenario::paper_planar()?.into_scenario();
    // The contact point 0.2 m along the face from the centre, where it was in the world.
    let offset = Vector3::new(-0.5, 0.2, 0.0);
    s.target_state.position -= offset;
    s.target.contact_point = offset;
    s.target.face = Some(Face {
        axes: [1, 2],
        center: [0.2, 0.0],
        half: [0.3, 0.5],
    });
    s.target_state.angular_velocity = Vector3::new(0.0, 0.0, spin.to_radians());
    s.contact.friction = Some(Friction {
        mu_s,
        mu_k: 0.8 * mu_s,
        stiffness: s.contact.stiffness,
        damping: s.contact.stiffness / deorbit::control::ImpedanceDesign::new(s.design)?.omega_nc,
    });
    let tilt = Rotation3::from_axis_angle(&Vector3::z_axis(), angle.to_radians());
    s.contact_attitude *= tilt.matrix();
    s.trace = TraceOptions::default();
    s.limits = RunLimits {
        stop_at_first_loss: true,
        max_steps: Some(300_000),
        ..RunLimits::default()
    };
    Ok(s)
}

/// Runs the map; writes `out/friction/` (summary.json, the map's SVG and PNG).
pub fn run(out: &Path) -> anyhow::Result<bool> {
    let start = Instant::now();
    let mut jobs = Vec::new();
    for (k, &spin) in SPINS.iter().enumerate() {
        for (i, &mu) in MU_S.iter().enumerate() {
            for (j, &angle) in ANGLES.iter().enumerate() {
                jobs.push((k, i, j, mu, angle, spin));
            }
        }
    }
    println!(
        "campaign friction: {} runs ({} mu_s x {} angles x {} spin rates)",
        jobs.len(),
        MU_S.len(),
        ANGLES.len(),
        SPINS.len()
    );
    let results: Vec<_> = jobs
        .par_iter()
        .map(|&(k, i, j, mu, angle, spin)| {
            let s = case(mu, angle, spin);
            let demand = s
                .as_ref()
                .ok()
                .and_then(|s| RunModel::compile(s.clone()).ok())
                .and_then(|m| m.friction_demand());
            let r = s.and_then(|s| Ok(simulate(&s, |_| {})?.summary));
            (k, i, j, demand, r)
        })
        .collect();
    let (cells, panels, agree) = report(&results);
    let dir = out.join("friction");
    ensure_dir(&dir)?;
    let json = json!({
        "schema_version": 1,
        "campaign": "friction",
        "mu_s": MU_S,
        "push_angle_deg": ANGLES,
        "spin_deg_s": SPINS,
        "mu_k_over_mu_s": 0.8,
        "prediction_agrees": agree,
        "cases": results.len(),
        "cells": cells,
        "wall_time_s": start.elapsed().as_secs_f64(),
    });
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    let legend: Vec<&str> = [
        Outcome::Stuck,
        Outcome::Slips,
        Outcome::Lost,
        Outcome::Failed,
    ]
    .iter()
    .map(|o| o.name())
    .collect();
    deorbit::plot::plot_class_map(
        &dir,
        "map",
        "Friction: where the pad sticks (paper example, mu_k = 0.8 mu_s)",
        ("push angle from the normal (deg)", &ANGLES),
        ("mu_s", &MU_S),
        &panels,
        &legend,
    )?;
    println!(
        "  the design's prediction (stuck iff mu_s >= the peak ratio the push asks) agrees on \
         {agree} of {} cases\nwrote {} in {:.1} s",
        results.len(),
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(results.iter().all(|r| r.4.is_ok()))
}

/// A case's place in the map (spin, mu_s, angle indices), its predicted demand and its run.
type Case = (
    usize,
    usize,
    usize,
    Option<deorbit::control::FrictionDemand>,
    anyhow::Result<Summary>,
);

/// The map's cells as JSON, its panels (one grid of outcomes per spin rate, printed as it goes)
/// and how many cases the design's prediction gets right.
fn report(
    results: &[Case],
) -> (
    Vec<serde_json::Value>,
    Vec<deorbit::plot::ClassPanel>,
    usize,
) {
    let mut cells = Vec::new();
    let mut panels = Vec::new();
    let mut agree = 0;
    for (k, &spin) in SPINS.iter().enumerate() {
        let mut grid = vec![vec![0usize; ANGLES.len()]; MU_S.len()];
        for (kk, i, j, demand, r) in results {
            if *kk != k {
                continue;
            }
            let outcome = Outcome::of(r);
            grid[*i][*j] = outcome as usize;
            let peak = demand.map(|d| d.peak());
            let predicted_stuck = peak.is_some_and(|p| MU_S[*i] >= p);
            if predicted_stuck == (outcome == Outcome::Stuck) {
                agree += 1;
            }
            let s = r.as_ref().ok();
            cells.push(json!({
                "spin_deg_s": spin,
                "mu_s": MU_S[*i],
                "push_angle_deg": ANGLES[*j],
                "outcome": outcome.name(),
                "predicted_peak_ratio": peak,
                "predicted_stuck": predicted_stuck,
                "error": r.as_ref().err().map(|e| format!("{e:#}")),
                "friction": s.and_then(|s| s.friction).map(|f| json!({
                    "slips": f.slips,
                    "sticks": f.sticks,
                    "slip_distance": f.slip_distance,
                    "time_slipping": f.time_slipping,
                    "peak_force_ratio": f.peak_force_ratio,
                })),
                "loss_reasons": s.map(|s| s.loss_reasons.clone()),
            }));
        }
        print_panel(spin, &grid);
        panels.push((format!("target spin {spin} deg/s"), grid));
    }
    (cells, panels, agree)
}

/// One spin rate's grid as text: a row per `mu_s`, a letter per angle (S stuck, s slips, L
/// lost, F failed).
fn print_panel(spin: f64, grid: &[Vec<usize>]) {
    println!("  spin {spin} deg/s; columns: push angle {ANGLES:?} deg");
    for (i, row) in grid.iter().enumerate().rev() {
        let letters: String = row
            .iter()
            .map(|&c| ['S', 's', 'L', 'F'][c.min(3)])
            .collect();
        println!("    mu_s {:>5}: {letters}", MU_S[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The map's corners on the paper example: a grippy face and a square push stick, a
    /// slippery one with a 30-degree lean slips and keeps contact.
    #[test]
    fn the_maps_corners() {
        let run = |mu, angle| {
            Outcome::of(&Ok(simulate(case(mu, angle, 0.0).unwrap(), |_| {})
                .unwrap()
                .summary))
        };
        assert_eq!(run(1.0, 5.0), Outcome::Stuck);
        assert_eq!(run(0.05, 30.0), Outcome::Slips);
    }
}
