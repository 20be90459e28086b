//! What is checked before a run steps: its numbers ([`validate`], errors naming the
//! [`Setting`]) and its step and trace-row budgets ([`RunBudget`]).

use deorbit_kinematics::{RootJoint, TaskSpace};

use crate::Setting::*;
use crate::simulation::{MAX_RATE, MAX_SPEED};
use crate::{Count, Scenario, Setting, SimError, message};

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
            let mut change = message![
                Duration,
                ", ",
                MaxStep,
                " (or ",
                Dt,
                "), ",
                ControllerPeriod,
                ", and for the contact phase ",
                ContactStiffness,
                " and ",
                TargetMass,
                " (the wrist spring oscillates at sqrt(k_e / m_target) or faster)",
            ];
            if scenario.contact.friction.is_some() {
                change.0.extend(
                    message![
                        ", and the friction's ",
                        TangentialStiffness,
                        " and ",
                        TangentialDamping,
                        " (sqrt(k_t / m_target), c_t / m_target)",
                    ]
                    .0,
                );
            }
            change.0.extend(message!["; the cap is ", MaxSteps].0);
            return Err(SimError::TooLarge {
                what: Count::Steps,
                needed,
                cap: max_steps,
                change,
            });
        }
        let rows = Self::trace_rows(scenario);
        if rows > max_trace_rows as f64 {
            return Err(trace_rows_too_large(rows, max_trace_rows));
        }
        Ok(Self {
            max_steps,
            max_trace_rows,
        })
    }
}

/// A trace of `rows` rows, more than the budget `cap`.
pub(crate) fn trace_rows_too_large(rows: f64, cap: usize) -> SimError {
    SimError::TooLarge {
        what: Count::TraceRows,
        needed: rows,
        cap,
        change: message![Duration, ", ", TraceInterval, "; the cap is ", MaxTraceRows],
    }
}

/// How long the run is past the approach (s): the contact phase, if the target is met on plan.
fn contact_time(scenario: &Scenario) -> f64 {
    (scenario.duration - scenario.trajectory.duration).max(0.0)
}

/// The wrist spring's lowest oscillation frequency in contact (rad/s): `sqrt(k_e / m_target)`
/// (the chaser's side only makes it faster).
fn contact_frequency(scenario: &Scenario) -> f64 {
    let m = scenario.target.mass;
    let normal = (scenario.contact.stiffness / m).sqrt();
    // With friction the stuck pad's spring oscillates at sqrt(k_t / m) or faster, and its
    // damper decays at c_t / m or faster: the steps resolve the fastest.
    match &scenario.contact.friction {
        Some(f) => normal.max((f.stiffness / m).sqrt()).max(f.damping / m),
        None => normal,
    }
}

/// RK4's step must keep the contact oscillation inside its stability region (`h omega < 2 sqrt 2`
/// on the imaginary axis); a larger one diverges in contact whatever else the run does.
fn validate_fixed_step(s: &Scenario) -> Result<(), SimError> {
    if let crate::IntegratorKind::Rk4 { dt } = s.integrator {
        let omega = contact_frequency(s);
        if contact_time(s) > 0.0 && dt * omega > 2.0 * std::f64::consts::SQRT_2 {
            return Err(SimError::invalid(
                Dt,
                message![
                    format!(
                        "{dt} s is beyond RK4's stability limit for the contact: the wrist spring oscillates at sqrt("
                    ),
                    ContactStiffness,
                    " / ",
                    TargetMass,
                    format!(
                        ") = {omega:.4e} rad/s or faster, so dt must be below 2.83 / omega = {:.4e} s (use dopri5, or a smaller dt)",
                        2.0 * std::f64::consts::SQRT_2 / omega
                    ),
                ],
            ));
        }
    }
    Ok(())
}

/// `v` of `setting` must be finite and positive.
pub(crate) fn positive(setting: Setting, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            setting,
            format!("{v} is invalid: it must be finite and positive"),
        ))
    }
}

/// `v` of `setting` must be finite and non-negative.
fn non_negative(setting: Setting, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            setting,
            format!("{v} is invalid: it must be finite and non-negative"),
        ))
    }
}

/// Checks a scenario's numbers before running it.
pub fn validate(s: &Scenario) -> Result<(), SimError> {
    positive(Duration, s.duration)?;
    if let Some(d) = s.limits.recentre_distance {
        positive(Setting::RecentreDistance, d)?;
    }
    for (name, v) in s.integrator.settings() {
        positive(Setting::of_integrator(name), v)?;
    }
    let c = &s.controller;
    if let Some(p) = c.period {
        positive(ControllerPeriod, p)?;
    }
    if c.period.is_none() && c.delay_periods > 0 {
        return Err(SimError::invalid(
            DelayPeriods,
            message![
                "a measurement delay needs a control period (",
                ControllerPeriod,
                ")"
            ],
        ));
    }
    if c.period.is_none() && c.noise.any() {
        return Err(SimError::invalid(
            Noise,
            message![
                "measurement noise needs a control period (",
                ControllerPeriod,
                ")"
            ],
        ));
    }
    if c.delay_periods > MAX_DELAY_PERIODS {
        return Err(SimError::invalid(
            DelayPeriods,
            format!(
                "{} is more than {MAX_DELAY_PERIODS} (the delay line holds one sample per period)",
                c.delay_periods
            ),
        ));
    }
    if let Some(dt) = s.trace.interval {
        positive(TraceInterval, dt)?;
    }
    validate_controller_options(s)?;
    if let Some(v) = s.trajectory.impact_velocity {
        positive(ImpactVelocity, v)?;
    }
    positive(TrajectoryDuration, s.trajectory.duration)?;
    s.contact
        .validate()
        .map_err(|e| SimError::invalid(Contact, e.to_string()))?;
    s.target
        .validate()
        .map_err(|e| SimError::invalid(Target, e.to_string()))?;
    validate_target_motion(s)?;
    validate_entry(s)?;
    if s.space == TaskSpace::Planar && s.chaser.root() != RootJoint::Planar {
        return Err(SimError::invalid(
            ChaserRoot,
            "a planar task space needs a planar root",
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
    for (setting, v) in [
        (NoiseForce, n.force),
        (NoisePosition, n.position),
        (NoiseAttitude, n.attitude),
        (NoiseVelocity, n.velocity),
        (NoiseAngularVelocity, n.angular_velocity),
        (ForceDeadband, c.law.force_deadband),
    ] {
        non_negative(setting, v)?;
    }
    for (setting, v) in [
        (JointTorqueLimit, c.law.limits.joint_torque),
        (BaseForceLimit, c.law.limits.base_force),
        (BaseTorqueLimit, c.law.limits.base_torque),
        (TargetMassEstimate, c.target_mass_estimate),
    ] {
        if let Some(v) = v {
            positive(setting, v)?;
        }
    }
    if let Some(p) = c.period
        && p > s.duration
    {
        return Err(SimError::invalid(
            ControllerPeriod,
            message![
                format!("{p} s is longer than the run ("),
                Duration,
                format!(" = {} s)", s.duration)
            ],
        ));
    }
    if let Some(p) = &c.law.posture {
        non_negative(PostureBaseVelocityDamping, p.base_velocity_damping)?;
        non_negative(PostureBaseAngularDamping, p.base_angular_damping)?;
        let nj = s.chaser.num_joints();
        for (setting, v) in [
            (PostureJointStiffness, &p.joint_stiffness),
            (PostureJointDamping, &p.joint_damping),
            (PostureJointReference, &p.joint_reference),
        ] {
            let reference = setting == PostureJointReference;
            if !(reference && v.is_empty()) && v.len() != nj {
                return Err(SimError::invalid(
                    setting,
                    format!("{} entries, the chaser has {nj} joints", v.len()),
                ));
            }
            if reference {
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(SimError::invalid(setting, "every entry must be finite"));
                }
            } else {
                for &x in v {
                    non_negative(setting, x)?;
                }
            }
        }
    }
    Ok(())
}

/// The target starts no faster than a run accepts ([`MAX_SPEED`], [`MAX_RATE`]: faster is the
/// divergence the run would report at its first step).
fn validate_target_motion(s: &Scenario) -> Result<(), SimError> {
    let t = &s.target_state;
    for (setting, v, max, unit) in [
        (TargetVelocity, t.velocity.norm(), MAX_SPEED, "m/s"),
        (
            TargetAngularVelocity,
            t.angular_velocity.norm(),
            MAX_RATE,
            "rad/s",
        ),
    ] {
        if v.is_nan() || v > max {
            return Err(SimError::invalid(
                setting,
                format!("{v:e} {unit} is faster than {max:e} {unit}, the fastest a run accepts"),
            ));
        }
    }
    Ok(())
}

/// In orbit, the target starts above the entry altitude (below it, it has entered already).
fn validate_entry(s: &Scenario) -> Result<(), SimError> {
    let Some(o) = &s.orbit else {
        return Ok(());
    };
    let earth = &o.frame.earth;
    let start = o.elements.to_state(earth.mu).0.norm() - earth.radius;
    if start < o.entry_altitude {
        return Err(SimError::invalid(
            EntryAltitude,
            format!(
                "{:.3} km: the target starts below it, at {:.3} km (its orbit's elements): it \
                 has entered the atmosphere already",
                o.entry_altitude / 1e3,
                start / 1e3
            ),
        ));
    }
    Ok(())
}

/// The longest measurement delay, in control periods (the delay line holds one sample each).
pub const MAX_DELAY_PERIODS: usize = 100_000;

/// The planar task sees the x-y plane only: the target must stay in it.
fn validate_planar_target(s: &Scenario) -> Result<(), SimError> {
    let t = &s.target_state;
    let n = t.attitude * s.normal_body;
    for (setting, what, v) in [
        (TargetVelocity, "z component", t.velocity.z),
        (TargetAngularVelocity, "x component", t.angular_velocity.x),
        (TargetAngularVelocity, "y component", t.angular_velocity.y),
        (TargetNormal, "z component in the world", n.z),
    ] {
        if v.abs() > 1e-12 {
            return Err(SimError::invalid(
                setting,
                format!("{what} = {v:e}: a planar scenario keeps the target in the x-y plane"),
            ));
        }
    }
    // The planar task measures one angle about z: a contact attitude that tips the plane over
    // (a roll or pitch) is a pose the chaser can never reach, and the approach would never end.
    let z = s.contact_attitude[(2, 2)];
    if (z - 1.0).abs() > 1e-9 {
        return Err(SimError::invalid(
            ContactAttitude,
            format!(
                "the contact attitude turns the z-axis away from world z (its z-z entry is {z:.6}): a planar scenario turns only about z, so roll and pitch must be 0"
            ),
        ));
    }
    Ok(())
}
