//! What is checked before a run steps: its numbers ([`validate`], errors naming the scenario
//! key) and its step and trace-row budgets ([`RunBudget`]).

use deorbit_kinematics::{RootJoint, TaskSpace};

use crate::{Scenario, SimError};

/// The step and trace-row budgets of a run (`[simulation] max_steps`, `max_trace_rows`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunBudget {
    /// Largest number of accepted steps.
    pub max_steps: usize,
    /// Largest number of trace rows.
    pub max_trace_rows: usize,
}

/// Default step budget: ten times the fewest steps the run can take, at least a million, at
/// most a hundred million (about half an hour of a planar run on this project's machines).
pub const DEFAULT_MAX_STEPS_FLOOR: usize = 1_000_000;
/// Ceiling of the default step budget.
pub const DEFAULT_MAX_STEPS_CEILING: usize = 100_000_000;
/// Default trace-row budget (a streamed CSV of about 5 GB; 3 GB in memory).
pub const DEFAULT_MAX_TRACE_ROWS: usize = 10_000_000;

impl RunBudget {
    /// The fewest steps `scenario` can take by its settings: its duration over the largest
    /// step, and over the control period when control is sampled (every sample ends a step).
    /// The default step budget scales with it.
    pub fn min_steps(scenario: &Scenario) -> f64 {
        let mut n = scenario.duration / scenario.integrator.largest_step();
        if let Some(p) = scenario.controller.period {
            n = n.max(scenario.duration / p);
        }
        n.ceil()
    }

    /// The fewest steps the physics allows: [`RunBudget::min_steps`] and, for an adaptive
    /// integrator, the contact phase (the run's end past the approach) at no more than `pi`
    /// radians of the wrist spring's oscillation per step, at its lowest frequency
    /// `sqrt(k_e / m_target)`: no explicit method is stable beyond about that (Dormand-Prince
    /// 5(4): 3.3, RK4: 2.8), so no run can take fewer.
    pub fn min_steps_in_contact(scenario: &Scenario) -> f64 {
        let mut n = Self::min_steps(scenario);
        if scenario.integrator.tolerances().is_some() {
            n = n.max(contact_time(scenario) * contact_frequency(scenario) / std::f64::consts::PI);
        }
        n.ceil()
    }

    /// The trace rows `scenario` records.
    pub fn trace_rows(scenario: &Scenario) -> f64 {
        scenario
            .trace
            .interval
            .map_or(0.0, |dt| (scenario.duration / dt).floor() + 1.0)
    }

    /// The budgets of `scenario` (its own or the defaults), refused when the run cannot fit
    /// them.
    pub fn of(scenario: &Scenario) -> Result<Self, SimError> {
        let min_steps = Self::min_steps(scenario);
        let max_steps = match scenario.limits.max_steps {
            Some(m) => m,
            None => {
                let scaled = 10.0 * min_steps;
                (scaled.min(DEFAULT_MAX_STEPS_CEILING as f64) as usize)
                    .clamp(DEFAULT_MAX_STEPS_FLOOR, DEFAULT_MAX_STEPS_CEILING)
            }
        };
        let max_trace_rows = scenario
            .limits
            .max_trace_rows
            .unwrap_or(DEFAULT_MAX_TRACE_ROWS);
        let needed = Self::min_steps_in_contact(scenario);
        if needed > max_steps as f64 {
            return Err(SimError::TooLarge {
                what: "steps",
                needed,
                cap: max_steps,
                keys: "simulation.duration, simulation.max_step (or dt), controller.period, \
                       and for the contact phase contact.k_e and target.mass (the wrist spring \
                       oscillates at sqrt(k_e / m_target) or faster); the cap is \
                       simulation.max_steps",
            });
        }
        let rows = Self::trace_rows(scenario);
        if rows > max_trace_rows as f64 {
            return Err(SimError::TooLarge {
                what: "trace rows",
                needed: rows,
                cap: max_trace_rows,
                keys: "simulation.duration, simulation.trace_interval; the cap is \
                       simulation.max_trace_rows",
            });
        }
        Ok(Self {
            max_steps,
            max_trace_rows,
        })
    }
}

/// How long the run is past the approach (s): the contact phase, if the target is met on plan.
fn contact_time(scenario: &Scenario) -> f64 {
    (scenario.duration - scenario.trajectory.duration).max(0.0)
}

/// The wrist spring's lowest oscillation frequency in contact (rad/s): `sqrt(k_e / m_target)`
/// (the chaser's side only makes it faster).
fn contact_frequency(scenario: &Scenario) -> f64 {
    (scenario.contact.stiffness / scenario.target.mass).sqrt()
}

/// RK4's step must keep the contact oscillation inside its stability region (`h omega < 2 sqrt 2`
/// on the imaginary axis); a larger one diverges in contact whatever else the run does.
fn validate_fixed_step(s: &Scenario) -> Result<(), SimError> {
    if let crate::IntegratorKind::Rk4 { dt } = s.integrator {
        let omega = contact_frequency(s);
        if contact_time(s) > 0.0 && dt * omega > 2.0 * std::f64::consts::SQRT_2 {
            return Err(SimError::invalid(
                "simulation.dt",
                format!(
                    "{dt} s is beyond RK4's stability limit for the contact: the wrist spring oscillates at sqrt(contact.k_e / target.mass) = {omega:.4e} rad/s or faster, so dt must be below 2.83 / omega = {:.4e} s (use dopri5, or a smaller dt)",
                    2.0 * std::f64::consts::SQRT_2 / omega
                ),
            ));
        }
    }
    Ok(())
}

/// `v` at `key` must be finite and positive.
fn positive(key: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("{v} is invalid: it must be finite and positive"),
        ))
    }
}

/// `v` at `key` must be finite and non-negative.
fn non_negative(key: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("{v} is invalid: it must be finite and non-negative"),
        ))
    }
}

/// Checks a scenario's numbers before running it.
pub fn validate(s: &Scenario) -> Result<(), SimError> {
    positive("simulation.duration", s.duration)?;
    for (key, v) in s.integrator.settings() {
        positive(&format!("simulation.{key}"), v)?;
    }
    let c = &s.controller;
    if let Some(p) = c.period {
        positive("controller.period", p)?;
    }
    if c.period.is_none() && c.delay_periods > 0 {
        return Err(SimError::invalid(
            "controller.delay_periods",
            "a measurement delay needs a control period (controller.period)".into(),
        ));
    }
    if c.period.is_none() && c.noise.any() {
        return Err(SimError::invalid(
            "controller.noise",
            "measurement noise needs a control period (controller.period)".into(),
        ));
    }
    if c.delay_periods > MAX_DELAY_PERIODS {
        return Err(SimError::invalid(
            "controller.delay_periods",
            format!(
                "{} is more than {MAX_DELAY_PERIODS} (the delay line holds one sample per period)",
                c.delay_periods
            ),
        ));
    }
    if let Some(dt) = s.trace.interval {
        positive("simulation.trace_interval", dt)?;
    }
    validate_controller_options(s)?;
    if let Some(v) = s.trajectory.impact_velocity {
        positive("trajectory.impact_velocity", v)?;
    }
    positive("trajectory.duration", s.trajectory.duration)?;
    s.contact
        .validate()
        .map_err(|e| SimError::invalid("contact", e.to_string()))?;
    s.target
        .validate()
        .map_err(|e| SimError::invalid("target", e.to_string()))?;
    if s.space == TaskSpace::Planar && s.chaser.root() != RootJoint::Planar {
        return Err(SimError::invalid(
            "chaser.root",
            "a planar task space needs a planar root".into(),
        ));
    }
    if s.space == TaskSpace::Planar {
        validate_planar_target(s)?;
    }
    validate_fixed_step(s)
}

/// The controller's numbers: noise levels and deadband finite and non-negative (NaN would
/// silently mean "off"), limits and estimates finite and positive, a period within the run,
/// a posture reference of the right length.
fn validate_controller_options(s: &Scenario) -> Result<(), SimError> {
    let c = &s.controller;
    let n = &c.noise;
    for (key, v) in [
        ("controller.noise.force", n.force),
        ("controller.noise.position", n.position),
        ("controller.noise.attitude", n.attitude),
        ("controller.noise.velocity", n.velocity),
        ("controller.noise.angular_velocity", n.angular_velocity),
        ("controller.force_deadband", c.force_deadband),
    ] {
        non_negative(key, v)?;
    }
    for (key, v) in [
        ("controller.joint_torque_limit", c.limits.joint_torque),
        ("controller.base_force_limit", c.limits.base_force),
        ("controller.base_torque_limit", c.limits.base_torque),
        ("controller.target_mass_estimate", c.target_mass_estimate),
    ] {
        if let Some(v) = v {
            positive(key, v)?;
        }
    }
    if let Some(p) = c.period
        && p > s.duration
    {
        return Err(SimError::invalid(
            "controller.period",
            format!(
                "{p} s is longer than the run (simulation.duration = {} s)",
                s.duration
            ),
        ));
    }
    if let Some(p) = &c.posture {
        for (key, v) in [
            (
                "controller.posture.base_velocity_damping",
                p.base_velocity_damping,
            ),
            (
                "controller.posture.base_angular_damping",
                p.base_angular_damping,
            ),
        ] {
            non_negative(key, v)?;
        }
        let nj = s.chaser.num_joints();
        for (key, v) in [
            ("controller.posture.joint_stiffness", &p.joint_stiffness),
            ("controller.posture.joint_damping", &p.joint_damping),
            ("controller.posture.joint_reference", &p.joint_reference),
        ] {
            let optional = key.ends_with("joint_reference") && v.is_empty();
            if !optional && v.len() != nj {
                return Err(SimError::invalid(
                    key,
                    format!("{} entries, the chaser has {nj} joints", v.len()),
                ));
            }
            if key.ends_with("joint_reference") {
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(SimError::invalid(key, "every entry must be finite".into()));
                }
            } else {
                for &x in v {
                    non_negative(key, x)?;
                }
            }
        }
    }
    Ok(())
}

/// The longest measurement delay, in control periods (the delay line holds one sample each).
pub const MAX_DELAY_PERIODS: usize = 100_000;

/// The planar task sees the x-y plane only: the target must stay in it.
fn validate_planar_target(s: &Scenario) -> Result<(), SimError> {
    let t = &s.target_state;
    let n = t.attitude * s.normal_body;
    for (key, what, v) in [
        ("target.velocity", "z component", t.velocity.z),
        (
            "target.angular_velocity",
            "x component",
            t.angular_velocity.x,
        ),
        (
            "target.angular_velocity",
            "y component",
            t.angular_velocity.y,
        ),
        ("target.normal", "z component in the world", n.z),
    ] {
        if v.abs() > 1e-12 {
            return Err(SimError::invalid(
                key,
                format!("{what} = {v:e}: a planar scenario keeps the target in the x-y plane"),
            ));
        }
    }
    // The planar task measures one angle about z: a contact attitude that tips the plane over
    // (a roll or pitch) is a pose the chaser can never reach, and the approach would never end.
    let z = s.contact_attitude[(2, 2)];
    if (z - 1.0).abs() > 1e-9 {
        return Err(SimError::invalid(
            "trajectory.contact_rpy_deg",
            format!(
                "the contact attitude turns the z-axis away from world z (its z-z entry is {z:.6}): a planar scenario turns only about z, so roll and pitch must be 0"
            ),
        ));
    }
    Ok(())
}
