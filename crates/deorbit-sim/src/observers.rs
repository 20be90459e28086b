//! Observers: what a run measures, each its own type fed every accepted step with its dense
//! output and the controller's evaluation ([`StepView`]). The summary's figures come from the
//! built-in ones; a user's own [`Observer`] is attached with `Simulation::add_observer`.

use deorbit_contact::{ContactLaw, TargetBody, TargetState};
use deorbit_control::{ImpedanceDesign, Measurement};
use deorbit_kinematics::RootJoint;
use nalgebra::{UnitQuaternion, Vector3};

use crate::controller::{ControlReport, Controller};
use crate::events::golden_minimum;
use crate::integrator::Integrator;
use crate::plant::{ContactState, Plant, PlantState};
use crate::trace::{TraceSchema, TraceSink};
use crate::{SimError, SteadyStateOptions};

/// A contact event at a step's end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactEvent {
    /// Contact began (the first time or again), with the relative velocity along n (m/s).
    Onset {
        /// Time (s).
        time: f64,
        /// The contact error's rate at onset: the impact velocity (m/s).
        impact_velocity: f64,
    },
    /// Contact was lost.
    Loss {
        /// Time (s).
        time: f64,
    },
}

/// The measurement of continuous control at a plant state: exact sensors, and the contact
/// force's rate from the contact law (`error_accel`: the contact error's acceleration, taken
/// from the previous right-hand-side evaluation).
pub fn continuous_measurement<'a>(
    t: f64,
    st: &'a PlantState,
    cs: &ContactState,
    law: &ContactLaw,
    error_accel: f64,
) -> Measurement<'a> {
    Measurement {
        t,
        q: &st.q,
        u: &st.u,
        ee_pose: None,
        ee_twist: None,
        f_ext: cs.force_vector(),
        f_ext_rate: cs.normal * law.force_rate(cs.error, cs.error_rate, error_accel),
        target: st.target,
    }
}

/// The dense output of an accepted step and the means to evaluate the controller on it.
pub struct Dense<'a> {
    pub(crate) plant: &'a mut Plant,
    pub(crate) integrator: &'a dyn Integrator,
    pub(crate) t0: f64,
    pub(crate) h: f64,
    pub(crate) xi: &'a mut [f64],
    pub(crate) state: &'a mut PlantState,
    pub(crate) controller: &'a mut dyn Controller,
    /// Sampled control: the held command and the report of its sample.
    pub(crate) held: Option<(&'a [f64], ControlReport)>,
    pub(crate) command: &'a mut [f64],
    pub(crate) error_accel: f64,
}

impl Dense<'_> {
    /// The plant state and contact at time `t` in the step (clamped to it).
    pub fn contact_at(&mut self, t: f64) -> ContactState {
        let theta = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        self.integrator.dense_offset(theta, self.xi);
        Plant::retract(&self.plant.model, &self.plant.start, self.xi, self.state);
        self.plant.contact_state(self.state)
    }

    /// The state of the last [`Dense::contact_at`].
    pub fn state(&self) -> &PlantState {
        self.state
    }

    /// The controller's command and report at time `t` in the step, with the contact there: the
    /// held ones under sampled control, a fresh evaluation at the dense state under continuous
    /// control.
    pub fn control_at(
        &mut self,
        t: f64,
    ) -> Result<(ContactState, &[f64], ControlReport), SimError> {
        let c = self.contact_at(t);
        match self.held {
            Some((cmd, report)) => Ok((c, cmd, report)),
            None => {
                let law = self.plant.contact;
                let m = continuous_measurement(t, self.state, &c, &law, self.error_accel);
                let report = self
                    .controller
                    .compute(&m, self.command)
                    .map_err(|e| SimError::at(t, e))?;
                Ok((c, self.command, report))
            }
        }
    }

    /// The target's attitude-control torque at the last dense state under contact `c`.
    pub fn target_torque(&self, c: &ContactState) -> Vector3<f64> {
        let p = &self.plant;
        p.target
            .acceleration_at(
                &self.state.target,
                &c.force_vector(),
                &c.application_point(),
                &p.target_reference,
            )
            .control_torque
    }

    /// The plant's root joint.
    pub fn root(&self) -> RootJoint {
        self.plant.model.root()
    }
}

/// One accepted step, as observers see it.
pub struct StepView<'a> {
    /// Start time (s).
    pub t0: f64,
    /// End time (s).
    pub t1: f64,
    /// Whether the chaser was in contact during the step (before an event at its end).
    pub contact: bool,
    /// Whether contact had been made before the step's end.
    pub contact_made: bool,
    /// Whether contact had been lost before the step's end.
    pub contact_lost: bool,
    /// The contact error and its rate at the step's start.
    pub start_error: (f64, f64),
    /// The contact at the step's end.
    pub end_contact: ContactState,
    /// The plant state at the step's end.
    pub end_state: &'a PlantState,
    /// The command in force at the step's end.
    pub end_command: &'a [f64],
    /// The controller's report at the step's end.
    pub end_report: ControlReport,
    /// A contact event at the step's end.
    pub event: Option<ContactEvent>,
    /// The step's dense output.
    pub dense: Dense<'a>,
}

/// Receives every accepted step.
pub trait Observer {
    /// Called once per accepted step.
    fn on_step(&mut self, step: &mut StepView<'_>) -> Result<(), SimError>;
}

/// The first local minimum of the contact error after onset (golden section on the dense
/// output), and the deepest undershoot after the first maximum, until contact is first lost.
#[derive(Clone, Debug, Default)]
pub struct Undershoot {
    /// `(e, t)` at the first minimum.
    pub first: Option<(f64, f64)>,
    /// Smallest e after the first maximum.
    pub min_error: Option<f64>,
    past_first_max: bool,
}

impl Observer for Undershoot {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        if !(s.contact_made && !s.contact_lost && s.contact) {
            return Ok(());
        }
        let (prev_rate, end) = (s.start_error.1, s.end_contact);
        if prev_rate > 0.0 && end.error_rate <= 0.0 {
            self.past_first_max = true;
        }
        if self.past_first_max {
            self.min_error = Some(self.min_error.map_or(end.error, |m| m.min(end.error)));
        }
        if self.first.is_none() && prev_rate < 0.0 && end.error_rate >= 0.0 {
            let d = &mut s.dense;
            let (tm, em) =
                golden_minimum(s.t0, s.t1, |tt| Ok::<_, SimError>(d.contact_at(tt).error))?;
            self.first = Some((em, tm));
            self.min_error = Some(self.min_error.map_or(em, |m| m.min(em)));
        }
        Ok(())
    }
}

/// The steady state: the mean contact error and force over a window after onset (whole contact
/// periods from onset + 5/(zeta_c omega_nc) to the end, or [`SteadyStateOptions`]), sampled on
/// the dense output at 400 points per period.
#[derive(Clone, Debug)]
pub struct SteadyState {
    damped_frequency: Option<f64>,
    settle: f64,
    t_end: f64,
    options: Option<SteadyStateOptions>,
    window: Option<(f64, f64, f64)>,
    next: f64,
    sum_error: f64,
    sum_force: f64,
    samples: usize,
}

impl SteadyState {
    /// For `design`, a run ending at `t_end`.
    pub fn new(design: &ImpedanceDesign, t_end: f64, options: Option<SteadyStateOptions>) -> Self {
        Self {
            damped_frequency: design.damped_frequency(),
            settle: 5.0 / (design.zeta_c * design.omega_nc),
            t_end,
            options,
            window: None,
            next: f64::INFINITY,
            sum_error: 0.0,
            sum_force: 0.0,
            samples: 0,
        }
    }

    /// `(mean error, mean force)`, if the window was reached.
    pub fn means(&self) -> Option<(f64, f64)> {
        (self.samples > 0).then(|| {
            (
                self.sum_error / self.samples as f64,
                self.sum_force / self.samples as f64,
            )
        })
    }

    fn open_window(&mut self, onset: f64) {
        let Some(wd) = self.damped_frequency else {
            return;
        };
        let p = 2.0 * std::f64::consts::PI / wd;
        let (t, t_end, settle) = (onset, self.t_end, self.settle);
        let window = match self.options {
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
            let dt = p / 400.0;
            self.window = Some((ws, we, dt));
            self.next = ws + 0.5 * dt;
        }
    }
}

impl Observer for SteadyState {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        if let Some((ws, we, dt)) = self.window {
            while self.next <= s.t1 && self.next < we {
                if self.next >= ws {
                    let c = s.dense.contact_at(self.next);
                    self.sum_error += c.error;
                    self.sum_force += c.force;
                    self.samples += 1;
                }
                self.next += dt;
            }
        }
        if let Some(ContactEvent::Onset { time, .. }) = s.event
            && !s.contact_made
        {
            self.open_window(time);
        }
        Ok(())
    }
}

/// Peak actuation and the controller's worst figures, at step ends.
#[derive(Clone, Debug)]
pub struct Peaks {
    root: RootJoint,
    /// Peak |tau_i|.
    pub joint_torques: Vec<f64>,
    /// Peak |base force| per world axis.
    pub base_force: [f64; 3],
    /// Peak |base torque| per world axis.
    pub base_torque: [f64; 3],
    /// Largest tracking error before contact.
    pub free_space_tracking_error: f64,
    /// Largest condition estimate of Lambda^-1.
    pub w_condition: f64,
    /// Whether an actuator limit clipped the command.
    pub saturated: bool,
}

impl Peaks {
    /// For a chaser with `root` and `num_joints` joints.
    pub fn new(root: RootJoint, num_joints: usize) -> Self {
        Self {
            root,
            joint_torques: vec![0.0; num_joints],
            base_force: [0.0; 3],
            base_torque: [0.0; 3],
            free_space_tracking_error: 0.0,
            w_condition: 0.0,
            saturated: false,
        }
    }
}

impl Observer for Peaks {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let r = s.end_report;
        self.w_condition = self.w_condition.max(r.condition);
        self.saturated |= r.saturated;
        if !s.contact_made {
            self.free_space_tracking_error = self.free_space_tracking_error.max(r.tracking_error);
        }
        let nb = self.root.base_dofs();
        for (p, v) in self.joint_torques.iter_mut().zip(&s.end_command[nb..]) {
            *p = p.max(v.abs());
        }
        let (bf, bt) = self.root.base_wrench(s.end_command);
        for k in 0..3 {
            self.base_force[k] = self.base_force[k].max(bf[k].abs());
            self.base_torque[k] = self.base_torque[k].max(bt[k].abs());
        }
        Ok(())
    }
}

/// The target's largest rotation away from the attitude it would have without contact (its own
/// held, PD or free motion, propagated alongside), at step ends.
#[derive(Clone, Debug)]
pub struct AttitudeDisturbance {
    target: TargetBody,
    reference: UnitQuaternion<f64>,
    coasting: TargetState,
    /// The largest rotation so far (rad).
    pub max: f64,
}

impl AttitudeDisturbance {
    /// For `target` starting at `initial`, its attitude controller holding `reference`.
    pub fn new(target: TargetBody, initial: TargetState, reference: UnitQuaternion<f64>) -> Self {
        Self {
            target,
            reference,
            coasting: initial,
            max: 0.0,
        }
    }
}

impl Observer for AttitudeDisturbance {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        self.coasting = self
            .target
            .coast(&self.coasting, s.t1 - s.t0, &self.reference);
        self.max = self.max.max(
            s.end_state
                .target
                .attitude
                .angle_to(&self.coasting.attitude),
        );
        Ok(())
    }
}

/// Trace rows at a fixed interval, on the dense output, into a [`TraceSink`].
pub struct TraceRows<'s> {
    interval: f64,
    t_end: f64,
    next: f64,
    rows: usize,
    row: Vec<f64>,
    sink: Box<dyn TraceSink + 's>,
}

impl<'s> TraceRows<'s> {
    /// Rows every `interval` seconds from t = 0 to `t_end` into `sink` (which gets the schema).
    pub fn new(
        schema: &TraceSchema,
        interval: f64,
        t_end: f64,
        mut sink: Box<dyn TraceSink + 's>,
    ) -> Result<Self, SimError> {
        sink.begin(schema).map_err(|e| SimError::at(0.0, e))?;
        Ok(Self {
            interval,
            t_end,
            next: 0.0,
            rows: 0,
            row: Vec::with_capacity(schema.len()),
            sink,
        })
    }

    /// Rows written.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Hands the sink back.
    pub fn into_sink(self) -> Box<dyn TraceSink + 's> {
        self.sink
    }
}

impl Observer for TraceRows<'_> {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let t1 = s.t1;
        while self.next <= t1 + 1e-9 * (1.0 + t1) {
            let tt = self.next.min(t1);
            let root = s.dense.root();
            let (c, cmd, r) = s.dense.control_at(tt)?;
            let row = &mut self.row;
            row.clear();
            let vn = c.normal.dot(&c.ee_twist.fixed_rows::<3>(0));
            let tvn = c.normal.dot(&c.target_point_velocity);
            row.extend_from_slice(&[
                tt,
                c.error,
                c.error_rate,
                c.force,
                r.f_des,
                vn,
                tvn,
                if c.error > 0.0 { 1.0 } else { 0.0 },
            ]);
            row.extend_from_slice(&cmd[root.base_dofs()..]);
            let (bf, bt) = root.base_wrench(cmd);
            row.extend_from_slice(&[bf.x, bf.y, bf.z, bt.x, bt.y, bt.z]);
            let tp = s.dense.state().target.position;
            let cp = c.ee_position;
            row.extend_from_slice(&[
                cp.x,
                cp.y,
                cp.z,
                tp.x,
                tp.y,
                tp.z,
                r.tracking_error,
                r.w_c,
                r.condition,
            ]);
            let torque = s.dense.target_torque(&c);
            row.extend_from_slice(&[torque.x, torque.y, torque.z]);
            self.sink.write_row(row).map_err(|e| SimError::at(tt, e))?;
            self.rows += 1;
            let nt = self.rows as f64 * self.interval;
            self.next = if nt > self.t_end + 1e-9 {
                f64::INFINITY
            } else {
                nt
            };
        }
        Ok(())
    }
}
