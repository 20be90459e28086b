//! A whole run: [`simulate`] over the stepping engine, the run's [`Summary`], its budgets
//! ([`RunBudget`]) and the checks of a scenario before it runs ([`validate`]).

use deorbit_kinematics::{RootJoint, TaskSpace};

use crate::plant::{Plant, PlantState};
use crate::simulation::{Simulation, Step};
use crate::trace::{Trace, TraceSchema};
use crate::{Scenario, SimError};
use deorbit_control::ImpedanceDesign;

/// What a run measured (the summary.json keys, and more).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The design the controller used.
    pub design: ImpedanceDesign,
    /// Upper end of the contact-retention envelope (`None`: unbounded).
    pub v_max: Option<f64>,
    /// The impact velocity the approach was planned for.
    pub planned_impact_velocity: f64,
    /// Whether contact was made.
    pub contact_made: bool,
    /// First contact onset time.
    pub contact_onset_time: Option<f64>,
    /// Relative velocity along n at onset.
    pub impact_velocity: Option<f64>,
    /// e at its first local minimum after onset, and when.
    pub first_undershoot: Option<(f64, f64)>,
    /// Smallest e after the first maximum following onset, until contact is first lost (the
    /// depth of the deepest undershoot; the onset itself, where e = 0, is excluded).
    pub min_contact_error: Option<f64>,
    /// Whether contact was lost after onset.
    pub contact_lost: bool,
    /// Number of losses.
    pub contact_losses: usize,
    /// Times of losses.
    pub loss_times: Vec<f64>,
    /// Mean e over whole contact periods from onset + 5/(zeta_c omega_nc) to the end.
    pub steady_state_error: Option<f64>,
    /// Mean F_ext over the same window.
    pub steady_state_force: Option<f64>,
    /// Peak |tau_i|.
    pub peak_joint_torques: Vec<f64>,
    /// Peak |base force| per world axis.
    pub peak_base_force: [f64; 3],
    /// Peak |base torque| per world axis.
    pub peak_base_torque: [f64; 3],
    /// Target CoM velocity at the end.
    pub target_final_velocity: [f64; 3],
    /// Largest norm of the position part of the task error before contact.
    pub max_free_space_tracking_error: f64,
    /// Largest rotation of the target away from the attitude it would have without contact (its
    /// own held, PD or free motion from the initial state), in rad, at step ends. For a target at
    /// rest this is the rotation from its initial attitude.
    pub target_attitude_disturbance: f64,
    /// Largest condition estimate of Lambda^-1 seen.
    pub max_w_condition: f64,
    /// Whether an actuator limit clipped the command.
    pub saturated: bool,
    /// Change of the total (chaser + target) momentum over the run: linear (3) and angular about
    /// the world origin (3).
    pub momentum_change: [f64; 6],
    /// Impulse of the actuators' external wrench (thrusters, wheel torque) over the run.
    pub actuator_impulse: [f64; 6],
    /// `|momentum_change - actuator_impulse| / max(|actuator_impulse|, |momentum_change|)`: zero
    /// up to integration error, since contact forces are internal to chaser + target.
    pub momentum_bookkeeping_error: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// End time reached.
    pub end_time: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Summary figures.
    pub summary: Summary,
    /// The trace (empty if disabled).
    pub trace: Trace,
    /// Final plant state.
    pub final_state: PlantState,
}

/// Runs a scenario to its end time with its impedance controller, recording the trace in memory
/// (if the scenario asks for one). `progress(t)` is called after every accepted step.
pub fn simulate(scenario: &Scenario, mut progress: impl FnMut(f64)) -> Result<RunResult, SimError> {
    let mut trace = Trace {
        columns: TraceSchema::new(scenario.chaser.num_joints())
            .names()
            .to_vec(),
        data: Vec::new(),
    };
    let (summary, final_state) = {
        let mut sim = Simulation::new(scenario)?;
        if let Some(dt) = scenario.trace.interval {
            sim.set_trace_sink(dt, Box::new(&mut trace))?;
        }
        while let Step::Accepted(_) = sim.step()? {
            progress(sim.time());
        }
        (sim.summary(), sim.state().clone())
    };
    Ok(RunResult {
        summary,
        trace,
        final_state,
    })
}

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
    /// The fewest steps `scenario` can take: its duration over the largest step, and over the
    /// control period when control is sampled (every sample ends a step).
    pub fn min_steps(scenario: &Scenario) -> f64 {
        let mut n = scenario.duration / scenario.integrator.largest_step();
        if let Some(p) = scenario.controller.period {
            n = n.max(scenario.duration / p);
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
        if min_steps > max_steps as f64 {
            return Err(SimError::TooLarge {
                what: "steps",
                needed: min_steps,
                cap: max_steps,
                keys: "simulation.duration, simulation.max_step (or dt), controller.period; \
                       the cap is simulation.max_steps",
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

/// The summary of a run so far.
pub(crate) fn summary_of(sim: &mut Simulation<'_>) -> Summary {
    let design: ImpedanceDesign = *sim.design();
    let end_state = sim.state().clone();
    let m_end = total_momentum(&mut sim.plant, &end_state);
    let m_start = total_momentum(&mut sim.plant, &sim.init);
    let mut momentum_change = [0.0; 6];
    for k in 0..6 {
        momentum_change[k] = m_end[k] - m_start[k];
    }
    let imp = end_state.impulse;
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = (0..6).map(|k| momentum_change[k] - imp[k]).collect();
    let scale = norm(&imp)
        .max(norm(&momentum_change))
        .max(f64::MIN_POSITIVE);
    let momentum_bookkeeping_error = norm(&diff) / scale;
    let v = end_state.target.velocity;
    let steady = sim.steady.means();
    let p = &sim.peaks;
    Summary {
        design,
        v_max: design.envelope_max(),
        planned_impact_velocity: sim.planned_impact_velocity(),
        contact_made: sim.onset.is_some(),
        contact_onset_time: sim.onset.map(|o| o.0),
        impact_velocity: sim.onset.map(|o| o.1),
        first_undershoot: sim.undershoot.first,
        min_contact_error: sim.undershoot.min_error,
        contact_lost: !sim.losses.is_empty(),
        contact_losses: sim.losses.len(),
        loss_times: sim.losses.clone(),
        steady_state_error: steady.map(|s| s.0),
        steady_state_force: steady.map(|s| s.1),
        peak_joint_torques: p.joint_torques.clone(),
        peak_base_force: p.base_force,
        peak_base_torque: p.base_torque,
        target_final_velocity: [v.x, v.y, v.z],
        max_free_space_tracking_error: p.free_space_tracking_error,
        max_w_condition: p.w_condition,
        target_attitude_disturbance: sim.disturbance.max,
        saturated: p.saturated,
        momentum_change,
        actuator_impulse: imp,
        momentum_bookkeeping_error,
        steps: sim.steps,
        rejected_steps: sim.rejected,
        rhs_evaluations: sim.rhs_count(),
        end_time: sim.time(),
        wall_time_s: sim.started.elapsed().as_secs_f64(),
    }
}

/// Error scales of the tangent components: `atol + rtol * magnitude`. Positions and velocities of
/// the free bodies (chaser base, target) use a fixed 1 m, 1 m/s magnitude rather than their own:
/// their absolute values depend on the frame (a target pushed for minutes is kilometres away and
/// metres per second fast), and a tolerance relative to them would let the contact error, a small
/// difference of two large positions, drift. Joint angles and rates, and attitudes, are relative.
pub(crate) fn fill_scale(
    model: &deorbit_kinematics::ChaserModel,
    s: &PlantState,
    rtol: f64,
    atol: f64,
    scale: &mut [f64],
) {
    let nv = model.nv();
    let nb = model.root().base_coords();
    let nbv = model.root().base_dofs();
    let translational = match model.root() {
        RootJoint::Free => 3,
        RootJoint::Planar => 2,
        RootJoint::Fixed => 0,
    };
    for k in 0..nv {
        let (qv, uv) = if k < translational {
            (1.0, 1.0)
        } else if k < nbv {
            (1.0, s.u[k].abs())
        } else {
            (s.q[nb + k - nbv].abs(), s.u[k].abs())
        };
        scale[k] = atol + rtol * qv;
        scale[nv + k] = atol + rtol * uv;
    }
    let o = 2 * nv;
    for i in 0..3 {
        scale[o + i] = atol + rtol;
        scale[o + 3 + i] = atol + rtol;
        scale[o + 6 + i] = atol + rtol;
        scale[o + 9 + i] = atol + rtol * s.target.angular_velocity[i].abs();
    }
    // The actuator impulse is bookkeeping: it follows the steps the physics needs.
    for k in 0..6 {
        scale[o + 12 + k] = f64::INFINITY;
    }
}

/// Tolerances from [`crate::ErrorScales`] (constant over the run).
pub(crate) fn fill_physical_scale(
    model: &deorbit_kinematics::ChaserModel,
    es: &crate::ErrorScales,
    rtol: f64,
    atol: f64,
    scale: &mut [f64],
) {
    let nv = model.nv();
    let translational = match model.root() {
        RootJoint::Free => 3,
        RootJoint::Planar => 2,
        RootJoint::Fixed => 0,
    };
    let (x, v) = (es.length, es.velocity);
    let (a, w) = (x / es.reach, v / es.reach);
    for k in 0..nv {
        let (qs, us) = if k < translational { (x, v) } else { (a, w) };
        scale[k] = atol + rtol * qs;
        scale[nv + k] = atol + rtol * us;
    }
    let o = 2 * nv;
    for i in 0..3 {
        scale[o + i] = atol + rtol * x;
        scale[o + 3 + i] = atol + rtol * a;
        scale[o + 6 + i] = atol + rtol * v;
        scale[o + 9 + i] = atol + rtol * w;
    }
    for k in 0..6 {
        scale[o + 12 + k] = f64::INFINITY;
    }
}

/// Total momentum of chaser + target: linear and angular about the world origin.
fn total_momentum(plant: &mut Plant, state: &PlantState) -> [f64; 6] {
    plant
        .dynamics
        .update_unchecked(&plant.model, &state.q, &state.u);
    let m = plant.dynamics.momentum(&plant.model);
    let (pt, lt) = plant.target.momentum(&state.target);
    let p = m.linear + pt;
    let l = m.angular + m.com.cross(&m.linear) + lt;
    [p.x, p.y, p.z, l.x, l.y, l.z]
}

/// Checks a scenario's numbers before running it.
pub fn validate(s: &Scenario) -> Result<(), SimError> {
    let positive = |key: &'static str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SimError::invalid(
                key,
                format!("{v} is invalid: it must be finite and positive"),
            ))
        }
    };
    positive("simulation.duration", s.duration)?;
    for (key, v) in s.integrator.settings() {
        if !(v.is_finite() && v > 0.0) {
            return Err(SimError::Invalid {
                key: format!("simulation.{key}"),
                message: format!("{v} is invalid: it must be finite and positive"),
            });
        }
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
    Ok(())
}
