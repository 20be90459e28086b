//! The closed loop: plant + controller integrated with event location, sampled control, traces
//! and the run summary.

use std::time::Instant;

use deorbit_control::{
    ControlOutput, ControllerConfig, ImpedanceController, ImpedanceDesign, Measurement,
};
use deorbit_kinematics::{RootJoint, TaskSpace, check_configuration, check_velocity};
use deorbit_planner::ApproachPlan;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::integrator::{IntegratorKind, RkStepper};
use crate::plant::{ContactState, Plant, PlantState};
use crate::{Scenario, SimError};

/// Names of the trace columns (DESIGN.md's required ones first).
pub fn trace_columns(num_joints: usize) -> Vec<String> {
    let mut c: Vec<String> = [
        "t",
        "contact_error",
        "contact_error_rate",
        "f_ext",
        "f_des",
        "ee_velocity_n",
        "target_velocity_n",
        "in_contact",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for i in 1..=num_joints {
        c.push(format!("tau_{i}"));
    }
    for s in [
        "base_force_x",
        "base_force_y",
        "base_force_z",
        "base_torque_x",
        "base_torque_y",
        "base_torque_z",
    ] {
        c.push(s.to_string());
    }
    for s in [
        "ee_x",
        "ee_y",
        "ee_z",
        "target_x",
        "target_y",
        "target_z",
        "tracking_error",
        "w_c",
        "w_condition",
        "target_torque_x",
        "target_torque_y",
        "target_torque_z",
    ] {
        c.push(s.to_string());
    }
    c
}

/// A decimated trace: `columns` names, `data` row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
}

impl Trace {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[i * n..(i + 1) * n]
    }

    /// Column `name`, or `None`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some((0..self.rows()).map(|i| self.row(i)[j]).collect())
    }
}

/// What a run measured (DESIGN.md summary keys, and more).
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

struct Sampled {
    q: Vec<f64>,
    u: Vec<f64>,
    contact: ContactState,
    ee_rotation: Matrix3<f64>,
    target: deorbit_contact::TargetState,
}

/// SplitMix64 + Box-Muller: seeded Gaussian noise without extra dependencies.
struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    fn new(seed: u64) -> Self {
        Self {
            state: seed ^ 0x5DEE_CE66_D1CE_4E5B,
            spare: None,
        }
    }
    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (a, b) = (self.uniform(), self.uniform());
        let r = (-2.0 * a.ln()).sqrt();
        let th = 2.0 * std::f64::consts::PI * b;
        self.spare = Some(r * th.sin());
        r * th.cos()
    }
    fn vec3(&mut self, s: f64) -> Vector3<f64> {
        if s > 0.0 {
            Vector3::new(self.gauss(), self.gauss(), self.gauss()) * s
        } else {
            Vector3::zeros()
        }
    }
}

/// Builds the controller configuration and plan of a scenario.
pub fn controller_for(
    scenario: &Scenario,
) -> Result<(ImpedanceController, ApproachPlan), SimError> {
    let design = ImpedanceDesign::new(scenario.design)?;
    let impact = scenario.trajectory.impact_velocity.unwrap_or(design.v_d);
    // Initial end-effector pose relative to the contact pose, in {n}.
    let model = &scenario.chaser;
    check_configuration(model, &scenario.q0)?;
    check_velocity(model, &scenario.u0, "initial velocity u0")?;
    let rn = scenario.contact_attitude;
    let normal_world = scenario.target_state.attitude * scenario.normal_body.normalize();
    if (rn.column(0) - normal_world).norm() > 1e-6 {
        return Err(SimError::Scenario(format!(
            "the contact attitude's x-axis {:?} is not the contact normal {:?}",
            rn.column(0).as_slice(),
            normal_world.as_slice()
        )));
    }
    // The plan is relative to the target's contact frame, which turns with the target: start
    // pose and velocity of the end-effector relative to that frame at t = 0.
    let ts = &scenario.target_state;
    let w_t = ts.angular_velocity;
    let mut ws = deorbit_kinematics::KinematicsWorkspace::new(model);
    ws.update_configuration(model, &scenario.q0);
    ws.update_velocity(model, &scenario.u0);
    let (p, r) = ws.ee_position_rotation(&scenario.ee);
    let tw = ws.ee_twist(&scenario.ee);
    let rc =
        scenario.target.contact_point_world(ts) - rn.column(0) * scenario.contact.natural_length;
    let rel_p = rn.transpose() * (p - rc);
    // Relative to the target-fixed point where the end-effector is.
    let rel_v = rn.transpose()
        * (Vector3::new(tw[0], tw[1], tw[2]) - ts.velocity - w_t.cross(&(p - ts.position)));
    let rel_w = rn.transpose() * (Vector3::new(tw[3], tw[4], tw[5]) - w_t);
    let (start, start_v): (Vec<f64>, Vec<f64>) = match scenario.space {
        TaskSpace::Planar => {
            let rel = rn.transpose() * r;
            let th = rel[(1, 0)].atan2(rel[(0, 0)]);
            (vec![rel_p.x, rel_p.y, th], vec![rel_v.x, rel_v.y, rel_w.z])
        }
        TaskSpace::Spatial => {
            let rel = nalgebra::Rotation3::from_matrix_unchecked(rn.transpose() * r);
            let d = deorbit_kinematics::euler::euler_from_rotation(&rel);
            let dd = deorbit_kinematics::euler::euler_rate_inverse(&d, &rel_w)?;
            (
                vec![rel_p.x, rel_p.y, rel_p.z, d.x, d.y, d.z],
                vec![rel_v.x, rel_v.y, rel_v.z, dd.x, dd.y, dd.z],
            )
        }
    };
    let plan = ApproachPlan::new(
        scenario.trajectory.order,
        scenario.trajectory.duration,
        &start,
        &start_v,
        impact,
    )?;
    let ctl_model = scenario
        .controller
        .model
        .clone()
        .unwrap_or_else(|| model.clone());
    let config = ControllerConfig {
        design,
        blend: scenario
            .controller
            .blend
            .unwrap_or(deorbit_control::BlendParams::for_design(&design)),
        derivatives: scenario.controller.derivatives,
        force_deadband: scenario.controller.force_deadband,
        // The posture holds the initial joints unless a reference is given.
        posture: scenario.controller.posture.clone().map(|mut p| {
            if p.joint_reference.is_empty() {
                p.joint_reference = scenario.q0[model.root().base_coords()..].to_vec();
            }
            p
        }),
        limits: scenario.controller.limits,
        target: target_model(scenario),
        target_reference: ts.attitude,
        natural_length: scenario.contact.natural_length,
        contact_frame: expected_contact_frame(scenario),
        contact_frame_body: ts.attitude.to_rotation_matrix().matrix().transpose() * rn,
        plan: plan.clone(),
        space: scenario.space,
    };
    Ok((
        ImpedanceController::new(config, ctl_model, scenario.ee.clone())?,
        plan,
    ))
}

/// The controller's model of the target: the true one with the scenario's estimates in place.
pub fn target_model(scenario: &Scenario) -> deorbit_contact::TargetBody {
    let c = &scenario.controller;
    let mut t = scenario.target.clone();
    t.mass = c.target_mass_estimate.unwrap_or(t.mass);
    t.inertia = c.target_inertia_estimate.unwrap_or(t.inertia);
    t.attitude_mode = c.target_attitude_estimate.unwrap_or(t.attitude_mode);
    t
}

/// The contact frame expected at contact (the task's attitude reference): the initial contact
/// frame turned by the target's initial angular velocity over the approach duration T. For a
/// target that does not rotate it is the contact attitude itself.
pub fn expected_contact_frame(scenario: &Scenario) -> Matrix3<f64> {
    let turn = UnitQuaternion::from_scaled_axis(
        scenario.target_state.angular_velocity * scenario.trajectory.duration,
    );
    turn.to_rotation_matrix().matrix() * scenario.contact_attitude
}

fn measurement<'a>(t: f64, s: &'a Sampled) -> Measurement<'a> {
    Measurement {
        t,
        q: &s.q,
        u: &s.u,
        ee_pose: Some((s.contact.ee_position, s.ee_rotation)),
        ee_twist: Some(s.contact.ee_twist),
        f_ext: s.contact.force_vector(),
        f_ext_rate: Vector3::zeros(),
        target: s.target,
    }
}

/// What the last right-hand-side evaluation commanded (for peaks and reports).
#[derive(Clone, Debug, Default)]
struct StageRecord {
    command: Vec<f64>,
    condition: f64,
    saturated: bool,
    tracking: f64,
    evaluations: usize,
}

/// A failure inside a step becomes a divergence at the step's time (DESIGN: NaN or divergence
/// stops the run with a typed error carrying the time).
fn at_time(t: f64) -> impl Fn(SimError) -> SimError {
    move |e| match e {
        SimError::Diverged { .. } => e,
        other => SimError::Diverged {
            time: t,
            what: other.to_string(),
        },
    }
}

fn task_position_error(space: TaskSpace, e: &Vector6<f64>) -> f64 {
    match space {
        TaskSpace::Planar => e.fixed_rows::<2>(0).norm(),
        TaskSpace::Spatial => e.fixed_rows::<3>(0).norm(),
    }
}

fn continuous_measurement<'a>(
    t: f64,
    st: &'a PlantState,
    cs: &ContactState,
    k_e: f64,
) -> Measurement<'a> {
    Measurement {
        t,
        q: &st.q,
        u: &st.u,
        ee_pose: None,
        ee_twist: None,
        f_ext: cs.force_vector(),
        f_ext_rate: cs.normal
            * if cs.force > 0.0 {
                k_e * cs.error_rate
            } else {
                0.0
            },
        target: st.target,
    }
}

/// How a stage is actuated.
#[derive(Clone, Copy)]
enum Actuation<'a> {
    /// Sampled control: the command held since the last sample.
    Held(&'a [f64]),
    /// The law evaluated at the stage; with `share_dynamics` (the controller's model is the
    /// plant's) it computes H, its factor and c in the plant's workspace and the plant's forward
    /// dynamics reuses them (same numbers, half the work).
    Continuous { share_dynamics: bool },
}

/// The plant's tangent rate with the controller in the loop (continuous) or the held command.
#[allow(clippy::too_many_arguments)]
fn closed_loop_rate(
    plant: &mut Plant,
    ctl: &mut ImpedanceController,
    actuation: Actuation<'_>,
    space: TaskSpace,
    k_e: f64,
    t: f64,
    xi: &[f64],
    out: &mut [f64],
    rec: &mut StageRecord,
) -> Result<(), SimError> {
    rec.evaluations += 1;
    plant.rate(xi, out, |st, cs, dynamics, q_act| {
        let share = match actuation {
            Actuation::Held(h) => {
                q_act.copy_from_slice(h);
                rec.command.copy_from_slice(h);
                return Ok(false);
            }
            Actuation::Continuous { share_dynamics } => share_dynamics,
        };
        let m = continuous_measurement(t, st, cs, k_e);
        let o = if share {
            ctl.compute_with(&m, dynamics)?
        } else {
            ctl.compute(&m)?
        };
        q_act.copy_from_slice(&o.generalized_force);
        rec.command.copy_from_slice(&o.generalized_force);
        rec.condition = o.condition;
        rec.saturated = o.saturated;
        rec.tracking = task_position_error(space, &o.error);
        Ok(share)
    })
}

/// Runs a scenario to its end time. `progress(t)` is called after every accepted step.
pub fn simulate(scenario: &Scenario, mut progress: impl FnMut(f64)) -> Result<RunResult, SimError> {
    let wall = Instant::now();
    validate(scenario)?;
    let (mut ctl, plan) = controller_for(scenario)?;
    let design = ctl.config.design;
    let model = scenario.chaser.clone();
    let space = scenario.space;
    let nv = model.nv();
    let nb = model.root().base_dofs();
    let nj = model.num_joints();
    let init = PlantState {
        q: scenario.q0.clone(),
        u: scenario.u0.clone(),
        target: scenario.target_state,
        impulse: [0.0; 6],
    };
    let mut plant = Plant::new(
        model.clone(),
        scenario.ee.clone(),
        scenario.target.clone(),
        scenario.contact,
        scenario.normal_body,
        init.clone(),
    );
    let nt = Plant::tangent_dim(&model);
    let mut stepper = RkStepper::new(nt);
    let opts = &scenario.controller;
    let period = opts.period;
    let k_e = scenario.contact.stiffness;
    let t_end = scenario.duration;

    let mut held = vec![0.0; nv];
    let mut held_out: Option<ControlOutput> = None;
    let mut delay_line: Vec<Sampled> = Vec::with_capacity(opts.delay_periods + 1);
    let mut noise = Noise::new(opts.noise.seed);
    let mut sample_index: usize = 0;
    let mut next_sample = 0.0f64;

    let mut rec = StageRecord {
        command: vec![0.0; nv],
        ..StageRecord::default()
    };
    let mut peaks_tau = vec![0.0f64; nj];
    let mut peak_f = [0.0f64; 3];
    let mut peak_n = [0.0f64; 3];
    let mut max_track = 0.0f64;
    let mut max_cond = 0.0f64;
    let mut max_attitude = 0.0f64;
    // The target as it would move without contact, for its attitude disturbance.
    let mut coasting = scenario.target_state;
    let mut saturated = false;

    let columns = trace_columns(nj);
    let mut trace = Trace {
        columns: columns.clone(),
        data: Vec::new(),
    };
    let trace_dt = scenario.trace.interval;
    if let Some(dt) = trace_dt {
        trace
            .data
            .reserve(((t_end / dt) as usize + 2) * columns.len());
    }
    let mut next_trace = if trace_dt.is_some() {
        0.0
    } else {
        f64::INFINITY
    };
    let mut row: Vec<f64> = Vec::with_capacity(columns.len());

    let mut t = 0.0f64;
    let mut contact_now = plant.contact_state(&init).error > 0.0;
    let mut onset: Option<f64> = None;
    let mut impact_velocity = None;
    let mut losses: Vec<f64> = Vec::new();
    let mut first_min: Option<(f64, f64)> = None;
    let mut min_error: Option<f64> = None;
    let mut prev_rate = 0.0f64;
    let mut prev_error = plant.contact_state(&init).error;
    let mut past_first_max = false;
    let wd = design.damped_frequency();
    let mut ss_window: Option<(f64, f64, f64)> = None;
    let mut next_ss = f64::INFINITY;
    let (mut ss_sum_e, mut ss_sum_f, mut ss_n) = (0.0f64, 0.0f64, 0usize);

    let (mut steps, mut rejected) = (0usize, 0usize);
    let (mut h, max_step, rtol, atol, fixed) = match scenario.integrator {
        IntegratorKind::Rk4 { dt } => (dt, dt, 0.0, 0.0, true),
        IntegratorKind::Dopri5 {
            rtol,
            atol,
            max_step,
        } => (1e-3f64.min(max_step), max_step, rtol, atol, false),
    };
    let mut scale = vec![0.0; nt];
    // Design-scaled tolerances are constant over the run; the default ones follow the state.
    if let Some(es) = &scenario.error_scales {
        fill_physical_scale(&model, es, rtol, atol, &mut scale);
    }
    let mut fsal = vec![0.0; nt];
    let mut have_fsal = false;
    let mut k1 = vec![0.0; nt];
    let mut xi_buf = vec![0.0; nt];
    let mut probe = init.clone();
    let mut sample_state = init.clone();

    while t < t_end * (1.0 - 1e-15) {
        // Sampled control: measure and command at the sample instant (zero-order hold).
        if let Some(tc) = period
            && t >= next_sample - 1e-9 * tc
        {
            let start = plant.start.clone();
            let cs = plant.contact_state(&start);
            let (_, r) = plant.dynamics.kin.ee_position_rotation(&plant.ee);
            let mut s = Sampled {
                q: start.q.clone(),
                u: start.u.clone(),
                contact: cs,
                ee_rotation: r,
                target: start.target,
            };
            let nz = &opts.noise;
            if nz.any() {
                let fvec = s.contact.force_vector() + noise.vec3(nz.force);
                let fmag = fvec.norm();
                if fmag > 0.0 {
                    s.contact.normal = fvec / fmag;
                }
                s.contact.force = fmag;
                s.contact.ee_position += noise.vec3(nz.position);
                let dv = noise.vec3(nz.velocity);
                let dw = noise.vec3(nz.angular_velocity);
                s.contact.ee_twist += Vector6::new(dv.x, dv.y, dv.z, dw.x, dw.y, dw.z);
                let da = noise.vec3(nz.attitude);
                s.ee_rotation = UnitQuaternion::from_scaled_axis(da)
                    .to_rotation_matrix()
                    .matrix()
                    * s.ee_rotation;
                if space == TaskSpace::Planar {
                    s.contact.ee_position.z = cs.ee_position.z;
                    s.contact.normal.z = 0.0;
                }
            }
            if delay_line.len() > opts.delay_periods {
                delay_line.remove(0);
            }
            delay_line.push(s);
            let out = ctl
                .compute(&measurement(t, &delay_line[0]))
                .map_err(|e| at_time(t)(e.into()))?;
            held.copy_from_slice(&out.generalized_force);
            held_out = Some(out.clone());
            sample_index += 1;
            next_sample = sample_index as f64 * tc;
            have_fsal = false;
        }
        let t_stop = if period.is_some() {
            t_end.min(next_sample)
        } else {
            t_end
        };
        let mut step_h = h.min(max_step);
        if t + step_h >= t_stop - 1e-12 * t_stop.max(1.0) {
            step_h = t_stop - t;
        }
        let actuation = match period {
            Some(_) => Actuation::Held(&held),
            None => Actuation::Continuous {
                share_dynamics: opts.model.is_none(),
            },
        };
        let t0 = t;
        if !fixed && scenario.error_scales.is_none() {
            fill_scale(&model, &plant.start, rtol, atol, &mut scale);
        }
        let first = have_fsal.then_some(fsal.as_slice());
        let err = stepper
            .step(fixed, t0, step_h, first, &scale, |tt, xi, out| {
                closed_loop_rate(
                    &mut plant, &mut ctl, actuation, space, k_e, tt, xi, out, &mut rec,
                )
            })
            .map_err(at_time(t0))?;
        if !err.is_finite() {
            return Err(SimError::Diverged {
                time: t,
                what: "error estimate is not finite".into(),
            });
        }
        if err > 1.0 {
            rejected += 1;
            if !have_fsal {
                fsal.copy_from_slice(stepper.first_rate());
                have_fsal = true;
            }
            h = step_h * (0.9 * err.powf(-0.2)).max(0.2);
            if h < 1e-12 * (1.0 + t) {
                return Err(SimError::Diverged {
                    time: t,
                    what: format!("step size underflow ({h:e} s)"),
                });
            }
            continue;
        }
        // Candidate end state; a contact onset or loss inside the step is located by bisection on
        // the step size, and the step ends just past it (the integrator restarts there).
        Plant::retract(&model, &plant.start, &stepper.end, &mut probe);
        let mut cs_end = plant.contact_state(&probe);
        let mut accepted_h = step_h;
        let mut event = (cs_end.error > 0.0) != contact_now;
        let mut event_bound = step_h;
        if !event && !fixed {
            // A dip through zero and back within one step (e.g. an undershoot just below zero
            // lasting less than a step) leaves the same sign at both ends: where e_dot turns
            // towards the boundary inside the step, find the extremum on the dense output and,
            // if it is past zero, locate the first crossing before it.
            let turning = if contact_now {
                prev_rate < 0.0 && cs_end.error_rate >= 0.0
            } else {
                prev_rate > 0.0 && cs_end.error_rate <= 0.0
            };
            // The cubic Hermite of (e, e_dot) at the step ends bounds the extremum well enough to
            // skip the search when it stays clear of zero (by half the smaller end value).
            let sign = sign_of_side(contact_now);
            let (e0, e1) = (sign * prev_error, sign * cs_end.error);
            let near = turning
                && hermite_minimum(
                    e0,
                    e1,
                    sign * prev_rate * step_h,
                    sign * cs_end.error_rate * step_h,
                ) < 0.5 * e0.min(e1);
            if near {
                stepper.prepare_dense(step_h);
                let (tm, em) = golden_minimum(t0, t0 + step_h, |tt| {
                    stepper.dense_offset(((tt - t0) / step_h).clamp(0.0, 1.0), &mut xi_buf);
                    Plant::retract(&model, &plant.start, &xi_buf, &mut sample_state);
                    sign * plant.contact_state(&sample_state).error
                });
                if (sign * em > 0.0) != contact_now {
                    event = true;
                    event_bound = tm - t0;
                }
            }
        }
        if event {
            k1.copy_from_slice(stepper.first_rate());
            let (mut lo, mut hi) = (0.0f64, event_bound);
            let tol = 1e-12 * (1.0 + t0);
            let mut last = step_h;
            while hi - lo > tol {
                let mid = 0.5 * (lo + hi);
                stepper
                    .step(fixed, t0, mid, Some(&k1), &scale, |tt, xi, out| {
                        closed_loop_rate(
                            &mut plant, &mut ctl, actuation, space, k_e, tt, xi, out, &mut rec,
                        )
                    })
                    .map_err(at_time(t0))?;
                last = mid;
                Plant::retract(&model, &plant.start, &stepper.end, &mut probe);
                let e = plant.contact_state(&probe).error;
                if (e > 0.0) != contact_now {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            if last != hi {
                stepper
                    .step(fixed, t0, hi, Some(&k1), &scale, |tt, xi, out| {
                        closed_loop_rate(
                            &mut plant, &mut ctl, actuation, space, k_e, tt, xi, out, &mut rec,
                        )
                    })
                    .map_err(at_time(t0))?;
            }
            accepted_h = hi;
            Plant::retract(&model, &plant.start, &stepper.end, &mut probe);
            cs_end = plant.contact_state(&probe);
        }
        if !fixed {
            stepper.prepare_dense(accepted_h);
        }
        let t1 = t0 + accepted_h;
        let dense =
            |tt: f64, plant: &mut Plant, xi: &mut [f64], st: &mut PlantState| -> ContactState {
                let theta = ((tt - t0) / accepted_h).clamp(0.0, 1.0);
                if fixed {
                    for i in 0..nt {
                        xi[i] = theta * stepper.end[i];
                    }
                } else {
                    stepper.dense_offset(theta, xi);
                }
                Plant::retract(&model, &plant.start, xi, st);
                plant.contact_state(st)
            };
        // The first local minimum of e after onset (e_dot turns from - to +): golden section on the
        // dense output.
        if onset.is_some() && losses.is_empty() && contact_now {
            if prev_rate > 0.0 && cs_end.error_rate <= 0.0 {
                past_first_max = true;
            }
            if past_first_max {
                min_error = Some(min_error.map_or(cs_end.error, |m| m.min(cs_end.error)));
            }
            if first_min.is_none() && prev_rate < 0.0 && cs_end.error_rate >= 0.0 {
                let (tm, em) = golden_minimum(t0, t1, |tt| {
                    dense(tt, &mut plant, &mut xi_buf, &mut sample_state).error
                });
                first_min = Some((em, tm));
                min_error = Some(min_error.map_or(em, |m| m.min(em)));
            }
        }
        if let Some((ws, we, dt_ss)) = ss_window {
            while next_ss <= t1 && next_ss < we {
                if next_ss >= ws {
                    let c = dense(next_ss, &mut plant, &mut xi_buf, &mut sample_state);
                    ss_sum_e += c.error;
                    ss_sum_f += c.force;
                    ss_n += 1;
                }
                next_ss += dt_ss;
            }
        }
        while next_trace <= t1 + 1e-9 * (1.0 + t1) {
            let tt = next_trace.min(t1);
            let c = dense(tt, &mut plant, &mut xi_buf, &mut sample_state);
            let out: Option<ControlOutput> = match period {
                Some(_) => held_out.clone(),
                None => Some(
                    ctl.compute(&continuous_measurement(tt, &sample_state, &c, k_e))
                        .map_err(|e| at_time(tt)(e.into()))?
                        .clone(),
                ),
            };
            let cmd = out
                .as_ref()
                .map(|o| o.generalized_force.as_slice())
                .unwrap_or(&held);
            row.clear();
            let vn = c
                .normal
                .dot(&Vector3::new(c.ee_twist[0], c.ee_twist[1], c.ee_twist[2]));
            let tvn = c.normal.dot(&c.target_point_velocity);
            let f_des = out.as_ref().map_or(0.0, |o| o.f_des);
            row.extend_from_slice(&[
                tt,
                c.error,
                c.error_rate,
                c.force,
                f_des,
                vn,
                tvn,
                if c.error > 0.0 { 1.0 } else { 0.0 },
            ]);
            row.extend_from_slice(&cmd[nb..]);
            let (bf, bt) = base_wrench(model.root(), cmd);
            row.extend_from_slice(&[bf.x, bf.y, bf.z, bt.x, bt.y, bt.z]);
            let tp = sample_state.target.position;
            let track = out
                .as_ref()
                .map_or(0.0, |o| task_position_error(space, &o.error));
            let (wc, cond) = out
                .as_ref()
                .map_or((0.0, 0.0), |o| (o.weights.1, o.condition));
            row.extend_from_slice(&[
                c.ee_position.x,
                c.ee_position.y,
                c.ee_position.z,
                tp.x,
                tp.y,
                tp.z,
                track,
                wc,
                cond,
            ]);
            let f = c.force_vector();
            let torque = plant
                .target
                .acceleration_at(
                    &sample_state.target,
                    &f,
                    &c.application_point(),
                    &plant.target_reference,
                )
                .control_torque;
            row.extend_from_slice(&[torque.x, torque.y, torque.z]);
            trace.data.extend_from_slice(&row);
            next_trace = match trace_dt {
                Some(dt) => {
                    let n = (trace.rows()) as f64;
                    let nt_ = n * dt;
                    if nt_ > t_end + 1e-9 {
                        f64::INFINITY
                    } else {
                        nt_
                    }
                }
                None => f64::INFINITY,
            };
        }
        // Accept the step.
        std::mem::swap(&mut plant.start, &mut probe);
        coasting = plant
            .target
            .coast(&coasting, t1 - t, &plant.target_reference);
        t = t1;
        steps += 1;
        // Command at the step's end: Dormand-Prince's last stage is evaluated exactly there; RK4's
        // is not, so RK4 evaluates it once more.
        if fixed && period.is_none() {
            let st = plant.start.clone();
            let o = ctl
                .compute(&continuous_measurement(t, &st, &cs_end, k_e))
                .map_err(|e| at_time(t)(e.into()))?;
            rec.command.copy_from_slice(&o.generalized_force);
            rec.condition = o.condition;
            rec.saturated = o.saturated;
            rec.tracking = task_position_error(space, &o.error);
        }
        if let Some(o) = &held_out {
            rec.condition = o.condition;
            rec.saturated = o.saturated;
            rec.tracking = task_position_error(space, &o.error);
        }
        max_cond = max_cond.max(rec.condition);
        saturated |= rec.saturated;
        if onset.is_none() {
            max_track = max_track.max(rec.tracking);
        }
        for j in 0..nj {
            peaks_tau[j] = peaks_tau[j].max(rec.command[nb + j].abs());
        }
        max_attitude = max_attitude.max(plant.start.target.attitude.angle_to(&coasting.attitude));
        let (bf, bt) = base_wrench(model.root(), &rec.command);
        for k in 0..3 {
            peak_f[k] = peak_f[k].max(bf[k].abs());
            peak_n[k] = peak_n[k].max(bt[k].abs());
        }
        if event {
            contact_now = !contact_now;
            if contact_now && onset.is_none() {
                onset = Some(t);
                impact_velocity = Some(cs_end.error_rate);
                if let Some(wd) = wd {
                    let p = 2.0 * std::f64::consts::PI / wd;
                    let settle = 5.0 / (design.zeta_c * design.omega_nc);
                    let window = match scenario.steady_state {
                        // DESIGN.md: whole periods from onset + 5 / (zeta_c omega_nc) to the end.
                        None => {
                            let k = ((t_end - t - settle) / p).floor();
                            (k >= 1.0).then_some((t_end - k * p, t_end))
                        }
                        Some(o) => {
                            let start = t + settle.min(o.max_settle_periods * p);
                            let end = start + o.periods as f64 * p;
                            (o.periods >= 1 && end <= t_end * (1.0 + 1e-12)).then_some((start, end))
                        }
                    };
                    if let Some((ws, we)) = window {
                        let dt_ss = p / 400.0;
                        ss_window = Some((ws, we, dt_ss));
                        next_ss = ws + 0.5 * dt_ss;
                    }
                }
            } else if !contact_now {
                losses.push(t);
            }
            have_fsal = false;
        } else if !fixed {
            fsal.copy_from_slice(&plant.last_rate);
            have_fsal = true;
        }
        prev_rate = cs_end.error_rate;
        prev_error = cs_end.error;
        if !fixed {
            h = accepted_h * (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
            if event {
                h = h.max(1e-6);
            }
        }
        if plant
            .start
            .q
            .iter()
            .chain(plant.start.u.iter())
            .any(|v| !v.is_finite())
        {
            return Err(SimError::Diverged {
                time: t,
                what: "plant state".into(),
            });
        }
        progress(t);
        if scenario.limits.stop_at_first_loss && !losses.is_empty() {
            break;
        }
        if scenario.limits.max_steps.is_some_and(|m| steps >= m) {
            return Err(SimError::Diverged {
                time: t,
                what: format!("step budget of {steps} steps exhausted"),
            });
        }
    }
    let steady = (ss_n > 0).then(|| (ss_sum_e / ss_n as f64, ss_sum_f / ss_n as f64));
    let end_state = plant.start.clone();
    let m_end = total_momentum(&mut plant, &end_state);
    let m_start = total_momentum(&mut plant, &init);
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
    let v = plant.start.target.velocity;
    Ok(RunResult {
        summary: Summary {
            design,
            v_max: design.envelope_max(),
            planned_impact_velocity: plan.impact_velocity,
            contact_made: onset.is_some(),
            contact_onset_time: onset,
            impact_velocity,
            first_undershoot: first_min,
            min_contact_error: min_error,
            contact_lost: !losses.is_empty(),
            contact_losses: losses.len(),
            loss_times: losses,
            steady_state_error: steady.map(|s| s.0),
            steady_state_force: steady.map(|s| s.1),
            peak_joint_torques: peaks_tau,
            peak_base_force: peak_f,
            peak_base_torque: peak_n,
            target_final_velocity: [v.x, v.y, v.z],
            max_free_space_tracking_error: max_track,
            max_w_condition: max_cond,
            target_attitude_disturbance: max_attitude,
            saturated,
            momentum_change,
            actuator_impulse: imp,
            momentum_bookkeeping_error,
            steps,
            rejected_steps: rejected,
            rhs_evaluations: rec.evaluations,
            end_time: t,
            wall_time_s: wall.elapsed().as_secs_f64(),
        },
        trace,
        final_state: plant.start,
    })
}

fn base_wrench(root: RootJoint, q_act: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    match root {
        RootJoint::Free => (
            Vector3::new(q_act[0], q_act[1], q_act[2]),
            Vector3::new(q_act[3], q_act[4], q_act[5]),
        ),
        RootJoint::Planar => (
            Vector3::new(q_act[0], q_act[1], 0.0),
            Vector3::new(0.0, 0.0, q_act[2]),
        ),
        RootJoint::Fixed => (Vector3::zeros(), Vector3::zeros()),
    }
}

/// Error scales of the tangent components: `atol + rtol * magnitude`. Positions and velocities of
/// the free bodies (chaser base, target) use a fixed 1 m, 1 m/s magnitude rather than their own:
/// their absolute values depend on the frame (a target pushed for minutes is kilometres away and
/// metres per second fast), and a tolerance relative to them would let the contact error, a small
/// difference of two large positions, drift. Joint angles and rates, and attitudes, are relative.
fn fill_scale(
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

/// +1 in contact (the error must stay positive), -1 in free flight.
fn sign_of_side(contact: bool) -> f64 {
    if contact { 1.0 } else { -1.0 }
}

/// The minimum over `[0, 1]` of the cubic Hermite with end values `y0`, `y1` and end slopes
/// `d0`, `d1` (per unit of the interval), sampled finely enough for a bound.
fn hermite_minimum(y0: f64, y1: f64, d0: f64, d1: f64) -> f64 {
    let mut lo = y0.min(y1);
    for k in 1..16 {
        let s = k as f64 / 16.0;
        let (s2, s3) = (s * s, s * s * s);
        let y = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
            + (s3 - 2.0 * s2 + s) * d0
            + (-2.0 * s3 + 3.0 * s2) * y1
            + (s3 - s2) * d1;
        lo = lo.min(y);
    }
    lo
}

/// The minimum of a unimodal `f` on `[a, b]` by golden-section search: `(t, f(t))`.
/// One new evaluation per iteration; 45 iterations shrink the bracket by 0.618^45 = 4e-10.
fn golden_minimum(mut a: f64, mut b: f64, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..45 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let t = 0.5 * (a + b);
    (t, f(t))
}

/// Tolerances from [`crate::ErrorScales`] (constant over the run).
fn fill_physical_scale(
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
    let bad = |what: &str, v: f64| SimError::Scenario(format!("{what} = {v} is invalid"));
    if !(s.duration.is_finite() && s.duration > 0.0) {
        return Err(bad("duration", s.duration));
    }
    match s.integrator {
        IntegratorKind::Rk4 { dt } => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(bad("integrator dt", dt));
            }
        }
        IntegratorKind::Dopri5 {
            rtol,
            atol,
            max_step,
        } => {
            for (n, v) in [("rtol", rtol), ("atol", atol), ("max_step", max_step)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(n, v));
                }
            }
        }
    }
    if let Some(p) = s.controller.period
        && !(p.is_finite() && p > 0.0)
    {
        return Err(bad("control period", p));
    }
    if s.controller.period.is_none() && (s.controller.delay_periods > 0 || s.controller.noise.any())
    {
        return Err(SimError::Scenario(
            "measurement delay and noise need a control period".into(),
        ));
    }
    if let Some(dt) = s.trace.interval
        && !(dt.is_finite() && dt > 0.0)
    {
        return Err(bad("trace interval", dt));
    }
    s.contact.validate()?;
    s.target.validate()?;
    if s.space == TaskSpace::Planar && s.chaser.root() != RootJoint::Planar {
        return Err(SimError::Scenario(
            "a planar task space needs a planar root".into(),
        ));
    }
    if s.space == TaskSpace::Planar {
        // The planar task sees the x-y plane only: the target must stay in it.
        let t = &s.target_state;
        let n = t.attitude * s.normal_body;
        for (what, v) in [
            ("target velocity z", t.velocity.z),
            ("target angular velocity x", t.angular_velocity.x),
            ("target angular velocity y", t.angular_velocity.y),
            ("contact normal z (world)", n.z),
        ] {
            if v.abs() > 1e-12 {
                return Err(SimError::Scenario(format!(
                    "{what} = {v:e}: a planar scenario keeps the target in the x-y plane"
                )));
            }
        }
    }
    Ok(())
}
