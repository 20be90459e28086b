//! Robust design (`docs/robust.md`): the gains, the commanded force and the planned impact
//! velocity whose worst case over an uncertainty set has the largest margin to the mission's
//! requirements, and a certificate for it.
//!
//! - `set.rs`: the set file ([`RobustSet`]): the nominal scenario, the uncertain quantities, the
//!   design variables' bounds, the requirements, the search's budget, the certificate's sample;
//! - `margins.rs`: what a design does at one point ([`Outcome`]), from the closed forms
//!   ([`closed_form`]) or a run, and its [`margins`] to the requirements;
//! - `search.rs`: [`search`], the closed forms over the set's stiffness and impact-velocity
//!   extremes, then runs at the set's corners where the closed forms do not hold;
//! - `certificate.rs`: [`certify`], the corners and a seeded space-filling sample simulated;
//! - `report.rs`: [`design_robust`], the whole job, and its outputs ([`write_robust`]).

mod certificate;
mod margins;
mod report;
mod search;
mod set;

use std::path::Path;

use deorbit_sim::{IntoRunModel, Simulation, Step};

pub use certificate::{Certificate, RunPoint, certify, cover_corners, latin_hypercube};
pub use margins::{DesignPoint, Outcome, Requirement, closed_form, margins};
pub use report::{
    RobustRun, ShardFile, code_version, design_robust, merge_shards, robust_json, write_robust,
    write_shard,
};
pub use search::{Evaluation, SearchReport, Worst, evaluate_closed_form, search};
pub use set::{
    Bounds, CERTIFICATE_SAMPLES, CertificateOptions, DesignBounds, MAX_UNCERTAIN, Objective,
    Requirements, RobustSet, SearchOptions, Spread, Uncertain,
};

use crate::scenario::{ScenarioError, ScenarioFile};

/// What robust design refuses, each naming the file and key, or the requirement.
#[derive(Debug, thiserror::Error)]
pub enum RobustError {
    /// The nominal scenario (or one built at a point of the set).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A value of the set file.
    #[error("{path}: {key}: {message}")]
    Invalid {
        /// The set file.
        path: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// No design within the bounds meets a requirement everywhere in the set.
    #[error(
        "no design within the set's bounds meets `{requirement}` over the whole set: the best \
         found has a margin of -{shortfall:.4} on it (0 meets it) at {at} ({design})"
    )]
    Infeasible {
        /// The requirement that binds.
        requirement: &'static str,
        /// How far the best design misses it (minus its margin).
        shortfall: f64,
        /// Where in the set.
        at: String,
        /// The best design found.
        design: String,
    },
    /// A run at a point of the set failed.
    #[error("the run at {at} failed: {message}")]
    Run {
        /// Where in the set.
        at: String,
        /// The engine's error.
        message: String,
    },
}

/// A point of the set: each uncertain quantity's coordinate in [0, 1] (its lower end at 0), or
/// `None` where it stays at the scenario's value.
pub type Point = Vec<Option<f64>>;

/// `point` as a reader reads it: `key = value` for each quantity not at its nominal value.
pub fn describe(set: &RobustSet, design: &DesignPoint, point: &Point) -> String {
    let parts: Vec<String> = set
        .uncertain
        .iter()
        .zip(point)
        .filter_map(|(p, u)| {
            let u = (*u)?;
            Some(match p.achieved(u, design.impact_velocity) {
                Some(v) => format!("impact velocity {v:.4e} m/s"),
                None => format!("{} = {}", p.key, show(&p.toml_value(u))),
            })
        })
        .collect();
    if parts.is_empty() {
        "the nominal point".into()
    } else {
        parts.join(", ")
    }
}

fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => crate::scenario::number(*f),
        other => other.to_string(),
    }
}

impl DesignPoint {
    /// The design as a reader reads it.
    pub fn describe(&self) -> String {
        format!(
            "zeta_f = {:.4}, omega_nf = {:.4} rad/s, k_d = {:.4} N/m, F_d = {:.5} N, planned \
             impact velocity {:.4e} m/s",
            self.zeta_f, self.omega_nf, self.k_d, self.f_d, self.impact_velocity
        )
    }
}

impl RobustSet {
    /// The scenario's own design: its gains and force, and its planned impact velocity (its
    /// `trajectory.impact_velocity`, or `v_d` of eq. 55): the paper's recipe.
    pub fn nominal_design(&self) -> DesignPoint {
        let d = &self.scenario.design;
        let mut p = DesignPoint {
            zeta_f: d.zeta_f,
            omega_nf: d.omega_nf,
            k_d: d.k_d,
            f_d: d.f_d,
            impact_velocity: 0.0,
        };
        p.impact_velocity = self
            .scenario
            .trajectory
            .impact_velocity
            .unwrap_or_else(|| self.recipe_velocity(&p));
        p
    }

    /// The contact stiffness the design assumes: the scenario's `design.k_e`, or its contact's.
    pub fn design_stiffness(&self) -> f64 {
        self.scenario
            .design
            .k_e
            .unwrap_or(self.scenario.contact.k_e)
    }

    /// `v_d` of eq. (55) for `d`'s gains at the stiffness the design assumes.
    pub fn recipe_velocity(&self, d: &DesignPoint) -> f64 {
        d.design(self.design_stiffness())
            .map_or(f64::NAN, |x| x.v_d)
    }

    /// Whether the closed forms cover the set: only `contact.k_e` and the impact velocity are
    /// uncertain, no requirement needs the actuators' peaks, and the nominal scenario is the
    /// loop (41) describes: the law evaluated continuously, without delay or noise, on the
    /// controller's true model, unlimited, against a spring wrist without friction, out of
    /// orbit.
    pub fn closed_forms_suffice(&self) -> bool {
        let c = &self.scenario.controller;
        let one = |x: Option<f64>| x.is_none_or(|v| v == 1.0);
        let exact_loop = c.period.is_none()
            && c.delay_periods == 0
            && !c.noise.any()
            && c.target_mass_estimate.is_none()
            && one(c.target_inertia_scale)
            && one(c.mass_scale)
            && one(c.inertia_scale)
            && c.joint_torque_limit.is_none()
            && c.base_force_limit.is_none()
            && c.base_torque_limit.is_none()
            && self.scenario.contact.hunt_crossley == 0.0
            && !matches!(
                self.scenario.contact.friction,
                Some(crate::scenario::FrictionKind::Coulomb)
            )
            && self.scenario.contact.mu_s.is_none()
            && self.scenario.orbit.is_none();
        exact_loop
            && self.uncertain.iter().all(|p| {
                p.key == "contact.k_e" || matches!(p.spread, Spread::ImpactVelocity { .. })
            })
            && self.requirements.peak_base_force.is_none()
            && self.requirements.peak_joint_torque.is_none()
    }

    /// The nominal scenario with design `d` at `point`: the uncertain keys set, the design's own
    /// view (the stiffness it assumes, the controller's target-mass and inertia estimates) held
    /// at the scenario's values, the impact velocity the approach achieves, no trace, and the
    /// noise generator's seed `noise_seed` when given.
    pub fn scenario_at(
        &self,
        d: &DesignPoint,
        point: &Point,
        noise_seed: Option<u64>,
    ) -> Result<ScenarioFile, RobustError> {
        let mut file = self.scenario.clone();
        if self.find("contact.k_e").is_some() && file.design.k_e.is_none() {
            file.design.k_e = Some(self.scenario.contact.k_e);
        }
        if self.find("target.mass").is_some() && file.controller.target_mass_estimate.is_none() {
            file.controller.target_mass_estimate = Some(self.scenario.target.mass);
        }
        let mut v0 = d.impact_velocity;
        for (p, u) in self.uncertain.iter().zip(point) {
            let Some(u) = *u else { continue };
            if let Some(v) = p.achieved(u, d.impact_velocity) {
                v0 = v;
                continue;
            }
            let at = || format!("uncertain.\"{}\"", p.key);
            file.set(&p.key, Some(p.toml_value(u)))
                .map_err(|e| self.invalid(&at(), e.to_string()))?;
            if p.key == "target.inertia_diag" {
                // The controller keeps believing the scenario's inertia.
                let believed = self.scenario.controller.target_inertia_scale.unwrap_or(1.0);
                file.controller.target_inertia_scale = Some(believed / p.value(u));
            }
        }
        file.design.zeta_f = d.zeta_f;
        file.design.omega_nf = d.omega_nf;
        file.design.k_d = d.k_d;
        file.design.f_d = d.f_d;
        file.trajectory.impact_velocity = Some(v0);
        file.simulation.trace_interval = Some(0.0);
        if let Some(seed) = noise_seed {
            file.controller.noise.seed = seed;
        }
        Ok(file)
    }

    /// Runs design `d` at `point` (with `noise_seed`) and says what it did.
    pub fn run_at(
        &self,
        d: &DesignPoint,
        point: &Point,
        noise_seed: Option<u64>,
    ) -> Result<Outcome, RobustError> {
        let at = || describe(self, d, point);
        let file = self.scenario_at(d, point, noise_seed)?;
        let model = file.build(&self.scenario_dir, &self.path)?;
        let failed = |e: deorbit_sim::SimError| RobustError::Run {
            at: at(),
            message: crate::scenario::explain(&e),
        };
        let model = model.into_run_model().map_err(failed)?;
        let mut probe = Probe::default();
        let summary = {
            let mut sim = Simulation::new(&model).map_err(failed)?;
            sim.add_observer(Box::new(&mut probe));
            while let Step::Accepted(_) = sim.step().map_err(failed)? {}
            sim.summary()
        };
        let k_e = file.contact.k_e;
        let e_ss = d.f_d / (d.k_d + k_e);
        let mut outcome = probe.outcome(&summary, e_ss, self.requirements.settling_band);
        // The engine's approach touches where it plans: a gap the set gives is closed at the
        // achieved velocity after it (`docs/robust.md`).
        let v0 = file.trajectory.impact_velocity.unwrap_or(d.impact_velocity);
        let late = self
            .uncertain
            .iter()
            .map(|p| p.lateness(v0))
            .fold(0.0, f64::max);
        outcome.contact_at = outcome.contact_at.map(|t| t + late);
        Ok(outcome)
    }

    /// The folder relative paths of the scenario resolve in.
    pub fn scenario_dir(&self) -> &Path {
        &self.scenario_dir
    }
}

/// Watches a run for what the summary does not give: the contact force's peak and last value,
/// and the contact error after onset (for the settling time).
#[derive(Default)]
struct Probe {
    peak_force: f64,
    last_force: f64,
    errors: Vec<(f64, f64)>,
}

impl deorbit_sim::Observer for &mut Probe {
    fn on_step(
        &mut self,
        step: &mut deorbit_sim::StepView<'_>,
    ) -> Result<(), deorbit_sim::SimError> {
        if step.contact_made && !step.contact_lost {
            let c = &step.end_contact;
            self.peak_force = self.peak_force.max(c.force);
            self.last_force = c.force;
            self.errors.push((step.t1, c.error));
        }
        Ok(())
    }
}

impl Probe {
    /// The outcome: `e_ss` the closed form's steady error at the run's stiffness, the settling
    /// time measured at the steps' ends against the run's own steady error.
    fn outcome(&self, s: &deorbit_sim::Summary, e_ss: f64, band: f64) -> Outcome {
        let onset = s.contact_onset_time.filter(|_| s.contact_made);
        let settling = match (onset, s.steady_state_error) {
            (Some(t0), Some(e_final)) => {
                let outside = |e: f64| (e - e_final).abs() > band * e_final;
                match self.errors.iter().rposition(|&(_, e)| outside(e)) {
                    Some(i) if i + 1 == self.errors.len() => None,
                    Some(i) => Some(self.errors[i + 1].0 - t0),
                    None => Some(0.0),
                }
            }
            _ => None,
        };
        let max = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        Outcome {
            contact_at: onset,
            lost: s.contact_lost,
            e_min: s.min_contact_error.unwrap_or(0.0),
            e_ss,
            // A run that never settles is measured on its last force, so a search sees how far.
            steady_force: s.steady_state_force.or(onset.map(|_| self.last_force)),
            settling,
            peak_force: self.peak_force,
            peak_base_force: Some(max(&s.peak_base_force)),
            peak_joint_torque: Some(max(&s.peak_joint_torques)),
            amplitude: None,
        }
    }
}
