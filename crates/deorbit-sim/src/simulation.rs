//! The stepping engine: [`Simulation`] advances the closed loop (plant, sensors, controller) one
//! accepted integrator step at a time and reports what happened ([`Step`]), feeding every
//! accepted step to the observers. `simulate` (module `run`) is a short loop over it.
//!
//! Per step: a control sample if one is due (sampled control), attempts until the integrator
//! accepts, the contact-event location (sign test, a crossing hidden inside the step, bisection),
//! the dense output, the observers, then the step is taken.

use std::time::Instant;

use deorbit_control::ImpedanceDesign;
use deorbit_kinematics::RootJoint;
use nalgebra::Vector3;

use crate::OrbitObserver;
use crate::controller::{ControlReport, Controller};
use crate::events::{self, golden_minimum};
use crate::integrator::{Integrator, Trial};
use crate::model::{IntoRunModel, RunModel};
use crate::observers::{
    AttitudeDisturbance, ContactEvent, Dense, Observer, Peaks, RunEnd, SteadyState, StepView,
    TraceRows, Undershoot, continuous_measurement,
};
use crate::plant::{ContactState, Plant, PlantState};
use crate::scales::fill_scale;
use crate::sensing::{DelayLine, NoiseModel, SampleClock, WhiteNoise};
use crate::summary::Summary;
use crate::trace::{TraceSchema, TraceSink};
use crate::{SampledLoop, Setting, SimError};

/// What one call of [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// One step was accepted.
    Accepted(StepInfo),
    /// The run had already reached its end (or stopped at the first loss); nothing was done.
    Finished,
}

/// An accepted step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Start time (s).
    pub t0: f64,
    /// End time (s).
    pub t1: f64,
    /// Steps the integrator rejected before accepting this one.
    pub rejected: usize,
    /// Whether the controller sampled at the step's start (sampled control).
    pub control_sample: bool,
    /// A contact event at the step's end.
    pub event: Option<ContactEvent>,
    /// Whether the run has now reached its end.
    pub finished: bool,
}

/// How [`Simulation::run_until`] ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunUntil {
    /// The first accepted step end at or past the requested time was reached (the step sequence
    /// is that of an uninterrupted run: steps are never cut at the requested time).
    Reached {
        /// The time reached (>= the requested one).
        time: f64,
    },
    /// The run ended before the requested time.
    Finished {
        /// The end time.
        time: f64,
    },
}

/// The sensors of sampled control.
struct Sensors {
    clock: SampleClock,
    delay: DelayLine,
    noise: Box<dyn NoiseModel>,
}

/// The bookkeeping of the last right-hand-side evaluation.
struct StageRecord {
    command: Vec<f64>,
    report: ControlReport,
    evaluations: usize,
}

/// The closed loop of a [`Simulation`], borrowed field by field.
macro_rules! closed_loop {
    ($s:ident) => {
        ClosedLoop {
            plant: &mut $s.plant,
            controller: $s.controller.as_mut(),
            rec: &mut $s.data.rec,
            held: $s
                .data
                .sensors
                .is_some()
                .then_some(($s.data.held.as_slice(), $s.data.held_report)),
            share: $s.model.shares_plant_model(),
        }
    };
}

/// The plant driven by the controller, as the integrators' right-hand side.
struct ClosedLoop<'a> {
    plant: &'a mut Plant,
    controller: &'a mut dyn Controller,
    rec: &'a mut StageRecord,
    /// Sampled control: the held command and its sample's report.
    held: Option<(&'a [f64], ControlReport)>,
    /// The controller's model is the plant's: it computes H, its factor and c in the plant's
    /// workspace and the forward dynamics reuses them.
    share: bool,
}

impl ClosedLoop<'_> {
    /// The tangent rate at offset `xi` from the step's start, at time `t`.
    fn rate(&mut self, t: f64, xi: &[f64], out: &mut [f64]) -> Result<(), SimError> {
        let Self {
            plant,
            controller,
            rec,
            held,
            share,
        } = self;
        rec.evaluations += 1;
        let error_accel = plant.last_error_accel();
        let law = plant.contact_law();
        plant.time = t;
        plant.rate(xi, out, |st, cs, dynamics, q_act| {
            if let Some((h, report)) = held {
                q_act.copy_from_slice(h);
                rec.command.copy_from_slice(h);
                rec.report = *report;
                return Ok(false);
            }
            let m = continuous_measurement(t, st, cs, &law, error_accel);
            let (report, prepared) = if *share {
                controller.compute_in_plant(&m, dynamics, q_act)?
            } else {
                (controller.compute(&m, q_act)?, false)
            };
            rec.command.copy_from_slice(q_act);
            rec.report = report;
            Ok(prepared)
        })
    }
}

impl StageRecord {
    fn new(nv: usize) -> Self {
        Self {
            command: vec![0.0; nv],
            report: ControlReport::default(),
            evaluations: 0,
        }
    }
}

/// The closed loop as a stepping engine: the compiled model (shared, read-only), the plant, the
/// controller, the integrator, the run's data and the observers.
pub struct Simulation<'s> {
    model: RunModel,
    plant: Plant,
    controller: Box<dyn Controller + 's>,
    integrator: Box<dyn Integrator>,
    data: RunData,
    /// The built-in figures' observers, then the trace rows, then the caller's observers: each
    /// accepted step goes to them in that order, and the summary is written by them in it.
    builtins: Vec<Box<dyn Observer>>,
    trace: Option<TraceRows<'s>>,
    observers: Vec<Box<dyn Observer + 's>>,
    /// Whether the controller is the model's impedance law (its sampled loop's assessment then
    /// applies: [`RunModel::sampled_loop`]).
    impedance: bool,
}

/// Everything of a run that changes while it steps, besides the plant's and the integrator's
/// own buffers: time and step counts, the contact history, sample-and-hold with its sensors
/// (clock, delay line, noise), the last right-hand side's record, and scratch.
struct RunData {
    t: f64,
    steps: usize,
    rejected: usize,
    finished: bool,
    /// Whether the chaser is in contact at `t`.
    contact: bool,
    /// The contact error and its rate at `t`.
    prev_error: f64,
    prev_rate: f64,
    /// The event indicator and its rate at the last step's end ([`ContactState::indicator`]).
    prev_indicator: (f64, f64),
    end_contact: ContactState,
    /// The first onset (time, impact velocity) and every loss's time.
    onset: Option<(f64, f64)>,
    /// The sampled loop assessed at the first contact onset (impedance law, sampled control).
    onset_loop: Option<SampledLoop>,
    /// Every loss: its time and the face edge the pad slid off (`None`: it separated along n).
    losses: Vec<(f64, Option<deorbit_contact::FaceEdge>)>,
    /// With friction: its events and times.
    friction: FrictionLog,
    /// How many times the world origin was moved onto the target (in orbit).
    recentrings: usize,
    /// Without an orbit: where the world origin is now, in the run's own world frame (moved
    /// onto the target by [`DRIFT_RECENTRE_DISTANCE`]s as the stack drifts; zero until then).
    origin: Vector3<f64>,
    /// In orbit: when the target fell below the entry altitude (the run ended there).
    entered: Option<f64>,
    sensors: Option<Sensors>,
    held: Vec<f64>,
    held_report: ControlReport,
    rec: StageRecord,
    command_buf: Vec<f64>,
    scale: Vec<f64>,
    xi: Vec<f64>,
    probe: PlantState,
    scratch: PlantState,
    started: Instant,
    /// The error the run stopped with; the run does not step again.
    failure: Option<SimError>,
}

impl RunData {
    /// A run of `model` at t = 0, its contact taken from `plant` (updated there).
    fn new(model: &RunModel, plant: &mut Plant, started: Instant) -> Self {
        let scenario = model.scenario();
        let chaser = &scenario.chaser;
        let (nq, nv) = (chaser.nq(), chaser.nv());
        let nt = crate::TangentLayout::of(scenario).dim();
        let init = model.initial_state();
        let opts = &scenario.controller;
        let sensors = opts.period.map(|p| Sensors {
            clock: SampleClock::new(p),
            delay: DelayLine::new(opts.delay_periods, nq, nv),
            noise: Box::new(WhiteNoise::new(opts.noise)),
        });
        let end_contact = plant.contact_state(init);
        Self {
            t: 0.0,
            steps: 0,
            rejected: 0,
            finished: false,
            contact: end_contact.indicator().0 > 0.0,
            prev_error: end_contact.error,
            prev_rate: 0.0,
            prev_indicator: (end_contact.indicator().0, 0.0),
            end_contact,
            onset: None,
            onset_loop: None,
            losses: Vec::new(),
            friction: FrictionLog::default(),
            recentrings: 0,
            origin: Vector3::zeros(),
            entered: None,
            sensors,
            held: vec![0.0; nv],
            held_report: ControlReport::default(),
            rec: StageRecord::new(nv),
            command_buf: vec![0.0; nv],
            scale: model.error_scales().0.to_vec(),
            xi: vec![0.0; nt],
            probe: init.clone(),
            scratch: init.clone(),
            started,
            failure: None,
        }
    }
}

/// The built-in figures of a run of `model`, as observers: the undershoot, the steady state,
/// the peaks, the target's attitude disturbance and, in orbit, the push's outcome.
fn builtin_observers(model: &RunModel, plant: &Plant) -> Vec<Box<dyn Observer>> {
    let scenario = model.scenario();
    let root = scenario.chaser.root();
    let mut out: Vec<Box<dyn Observer>> = vec![
        Box::new(Undershoot::default()),
        Box::new(SteadyState::new(
            model.design(),
            scenario.duration,
            scenario.steady_state,
        )),
        Box::new(Peaks::new(root, scenario.chaser.num_joints())),
        Box::new(AttitudeDisturbance::new(
            scenario.target.clone(),
            scenario.target_state,
            plant.target_reference(),
        )),
    ];
    if let Some(o) = &scenario.orbit {
        out.push(Box::new(OrbitObserver::new(
            o.clone(),
            root,
            scenario.target.mass,
        )));
    }
    out
}

/// How far a drifting target may go from the world origin before a run without an orbit moves
/// the origin onto it (m): a double resolves 1.5e-11 m there, a hundredth of the error a step
/// of the one-day push may make (1.5e-4 of its e_ss); at 3,700 km, where that push ends without
/// it, 40% of it.
pub const DRIFT_RECENTRE_DISTANCE: f64 = 1e5;

/// The fastest speed a state may reach (m/s) before the run counts as diverged.
pub const MAX_SPEED: f64 = 1e6;
/// The fastest angular or joint rate (rad/s, m/s for prismatic joints) likewise.
pub const MAX_RATE: f64 = 1e4;

/// A state that is not finite, or moves faster than [`MAX_SPEED`] / [`MAX_RATE`], is a
/// divergence: an unstable integration (a step too large for the dynamics) or an unstable
/// closed loop (`loop_changes`: the settings that make the loop differ from the designed one,
/// [`RunModel::loop_changes`]) blows the state up long before it overflows.
fn check_physical(
    s: &PlantState,
    translations: usize,
    t: f64,
    loop_changes: &[Setting],
    sampled: Option<&SampledLoop>,
) -> Result<(), SimError> {
    if s.q.iter().chain(s.u.iter()).any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite {
            time: t,
            what: "plant state",
        });
    }
    let speed = s.u[..translations]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt()
        .max(s.target.velocity.norm());
    let rate = s.u[translations..]
        .iter()
        .fold(s.target.angular_velocity.amax(), |m, v| m.max(v.abs()));
    if speed > MAX_SPEED || rate > MAX_RATE {
        let blew_up = format!("the state blew up (speed {speed:.3e} m/s, rate {rate:.3e} rad/s): ");
        let what = if loop_changes.is_empty() {
            crate::message![
                format!("{blew_up}the integration is unstable; reduce "),
                Setting::Dt,
                " or ",
                Setting::MaxStep,
            ]
        } else {
            let mut m = crate::message![format!(
                "{blew_up}the closed loop is likely unstable rather than the integration (if a \
                 smaller step diverges at the same time, it is): these settings make it differ \
                 from the designed loop: "
            )];
            m.push_settings(loop_changes);
            if let Some(w) = sampled.and_then(SampledLoop::warning) {
                m.0.push("; and ".into());
                m.0.extend(w.0);
            }
            m
        };
        return Err(SimError::Diverged { time: t, what });
    }
    Ok(())
}

impl<'s> Simulation<'s> {
    /// A run of `model` (a [`RunModel`], or a [`Scenario`](crate::Scenario) compiled here) with its impedance
    /// controller, at t = 0. No trace is recorded until a sink is attached.
    pub fn new(model: impl IntoRunModel) -> Result<Self, SimError> {
        let model = model.into_run_model()?;
        let controller = model.impedance_controller()?;
        let mut sim = Self::with_controller(model, Box::new(controller))?;
        sim.impedance = true;
        Ok(sim)
    }

    /// The same with a controller of the caller's (called at each control sample under sampled
    /// control, at every right-hand-side evaluation otherwise). The model's design still
    /// names the figures of the summary (v_d, e_ss, ...).
    pub fn with_controller(
        model: impl IntoRunModel,
        controller: Box<dyn Controller + 's>,
    ) -> Result<Self, SimError> {
        let started = Instant::now();
        let model = model.into_run_model()?;
        let mut plant = Plant::new(&model, model.initial_state().clone());
        let integrator = model
            .scenario()
            .integrator
            .build(crate::TangentLayout::of(model.scenario()).dim());
        let data = RunData::new(&model, &mut plant, started);
        let builtins = builtin_observers(&model, &plant);
        Ok(Self {
            model,
            plant,
            controller,
            integrator,
            data,
            builtins,
            trace: None,
            observers: Vec::new(),
            impedance: false,
        })
    }

    /// Records trace rows every `interval` seconds (from t = 0) into `sink`. Call before the
    /// first step.
    pub fn set_trace_sink(
        &mut self,
        interval: f64,
        sink: Box<dyn TraceSink + 's>,
    ) -> Result<(), SimError> {
        // The same rules as the scenario's trace interval (an interval of 0 would write rows at
        // t = 0 for ever).
        crate::budget::positive(Setting::TraceInterval, interval)?;
        let rows = (self.model.scenario().duration / interval).floor() + 1.0;
        let cap = self.model.budget().max_trace_rows;
        if rows > cap as f64 {
            return Err(crate::budget::trace_rows_too_large(rows, cap));
        }
        self.trace = Some(TraceRows::new(
            self.model.schema(),
            interval,
            self.model.scenario().duration,
            sink,
        )?);
        Ok(())
    }

    /// Replaces the sensors' noise model (sampled control only; the scenario's white noise by
    /// default). Returns false, changing nothing, under continuous control.
    pub fn set_noise_model(&mut self, model: Box<dyn NoiseModel>) -> bool {
        match &mut self.data.sensors {
            Some(s) => {
                s.noise = model;
                true
            }
            None => false,
        }
    }

    /// Attaches an observer of every accepted step.
    pub fn add_observer(&mut self, observer: Box<dyn Observer + 's>) {
        self.observers.push(observer);
    }

    /// The trace schema of this run.
    pub fn schema(&self) -> &TraceSchema {
        self.model.schema()
    }

    /// The sampled loop's assessment when the controller is the model's impedance law (a
    /// caller's controller has its own loop): at the first contact onset once there is one,
    /// at set-up before.
    pub fn assessed_loop(&self) -> Option<&SampledLoop> {
        self.data
            .onset_loop
            .as_ref()
            .or(self.model.sampled_loop().filter(|_| self.impedance))
    }

    /// The compiled model this run steps.
    pub fn model(&self) -> &RunModel {
        &self.model
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.t
    }

    /// End time (s).
    pub fn end_time(&self) -> f64 {
        self.model.scenario().duration
    }

    /// The plant state now.
    pub fn state(&self) -> &PlantState {
        &self.plant.start
    }

    /// The contact now.
    pub fn contact(&self) -> &ContactState {
        &self.data.end_contact
    }

    /// Whether the chaser is in contact now.
    pub fn in_contact(&self) -> bool {
        self.data.contact
    }

    /// The command in force at the last step's end and the controller's report.
    pub fn command(&self) -> (&[f64], ControlReport) {
        (&self.data.rec.command, self.data.rec.report)
    }

    /// Whether the run has ended.
    pub fn is_finished(&self) -> bool {
        self.data.finished
    }

    /// Accepted steps so far.
    pub fn steps(&self) -> usize {
        self.data.steps
    }

    /// Right-hand-side evaluations so far.
    pub fn rhs_evaluations(&self) -> usize {
        self.data.rec.evaluations
    }

    /// The summary of the run so far.
    pub fn summary(&mut self) -> Summary {
        summary_of(self)
    }

    /// Rows the trace sink received.
    pub fn trace_rows(&self) -> usize {
        self.trace.as_ref().map_or(0, TraceRows::rows)
    }

    /// Ends the run's use of the trace sink and hands it back.
    pub fn take_trace_sink(&mut self) -> Option<Box<dyn TraceSink + 's>> {
        self.trace.take().map(TraceRows::into_sink)
    }

    /// The design the summary's figures refer to.
    pub fn design(&self) -> &ImpedanceDesign {
        self.model.design()
    }

    /// Steps until the first accepted step end at or past `t` (or the end of the run). The steps
    /// are those of an uninterrupted run: none is cut at `t`.
    pub fn run_until(&mut self, t: f64) -> Result<RunUntil, SimError> {
        while self.data.t < t {
            if let Step::Finished = self.step()? {
                break;
            }
        }
        Ok(if self.data.t >= t {
            RunUntil::Reached { time: self.data.t }
        } else {
            RunUntil::Finished { time: self.data.t }
        })
    }

    /// Takes a control sample if one is due: measure (noise, delay), compute, hold.
    fn sample_if_due(&mut self) -> Result<bool, SimError> {
        let t = self.data.t;
        let Some(s) = &mut self.data.sensors else {
            return Ok(false);
        };
        if !s.clock.due(t) {
            return Ok(false);
        }
        let plant = &mut self.plant;
        let cs = plant.contact_state_at_start();
        let (_, r) = plant
            .dynamics
            .kin
            .ee_position_rotation(plant.end_effector());
        let start = &plant.start;
        let slot = s.delay.slot();
        slot.q.copy_from_slice(&start.q);
        slot.u.copy_from_slice(&start.u);
        slot.contact = cs;
        slot.ee_rotation = r;
        slot.target = start.target;
        s.noise.perturb(slot, self.model.scenario().space);
        s.delay.commit();
        let m = s.delay.delayed().measurement(t);
        self.data.held_report = self
            .controller
            .compute(&m, &mut self.data.held)
            .map_err(|e| SimError::at(t, e))?;
        if let Some((k, v)) = self
            .data
            .held
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
        {
            let what = format!(
                "the controller's command is not finite (component {} of the generalized force is {v})",
                k + 1
            );
            return Err(SimError::at(
                t,
                SimError::invalid(Setting::Controller, what),
            ));
        }
        s.clock.advance();
        self.integrator.restart();
        Ok(true)
    }

    /// Advances one accepted step and reports it. After an error the run stays where it failed:
    /// every later call returns the same error.
    pub fn step(&mut self) -> Result<Step, SimError> {
        if let Some(e) = &self.data.failure {
            return Err(e.clone());
        }
        let step = self.advance();
        if let Err(e) = &step {
            self.data.failure = Some(e.clone());
        }
        step
    }

    fn advance(&mut self) -> Result<Step, SimError> {
        if self.data.finished || self.data.t >= self.model.scenario().duration * (1.0 - 1e-15) {
            self.data.finished = true;
            return Ok(Step::Finished);
        }
        let control_sample = self.sample_if_due()?;
        let t0 = self.data.t;
        let (step_h, rejected) = self.attempt(t0)?;
        let (h, event, end) = self.locate_event(t0, step_h)?;
        let t1 = t0 + h;
        let switch = event && friction_switches(self.data.contact, &end);
        let event = event && events::crossed(self.data.contact, end.indicator().0);
        let contact_event = event.then_some(if self.data.contact {
            ContactEvent::Loss { time: t1 }
        } else {
            ContactEvent::Onset {
                time: t1,
                impact_velocity: end.error_rate,
            }
        });
        self.observe(t0, h, end, contact_event)?;
        self.take(h, end, contact_event, switch)?;
        self.recentre_if_due()?;
        Ok(Step::Accepted(StepInfo {
            t0,
            t1,
            rejected,
            control_sample,
            event: contact_event,
            finished: self.data.finished,
        }))
    }

    /// In orbit: moves the world origin onto the target once it is farther than
    /// `orbit.recentre_distance` (module `deorbit_dynamics::orbit`), at a step's end. Every
    /// world position and velocity the run holds moves with it (the plant state, the delayed
    /// measurements, the controller's orbit model); the jump of the total momentum (a change of
    /// frame, not a force) goes into the impulse, so the bookkeeping still closes; the
    /// integrator evaluates its next first stage anew.
    fn recentre_if_due(&mut self) -> Result<(), SimError> {
        let (Some(frame), Some(options)) = (
            self.plant.orbit.as_mut(),
            self.model.scenario().orbit.as_ref(),
        ) else {
            self.follow_drift();
            return Ok(());
        };
        let (p, v) = (
            self.plant.start.target.position,
            self.plant.start.target.velocity,
        );
        if p.norm() <= options.recentre_distance {
            return Ok(());
        }
        let t = self.data.t;
        let orbit_error = |e: deorbit_orbit::OrbitError| SimError::Diverged {
            time: t,
            what: format!("re-centring the orbit frame: {e}").into(),
        };
        frame.recentre(t, &p, &v).map_err(orbit_error)?;
        self.data.recentrings += 1;
        let root = self.plant.chaser().root();
        let mut state = self.plant.start.clone();
        let before = self.plant.total_momentum(&state);
        state.shift_origin(root, &p, &v);
        let after = self.plant.total_momentum(&state);
        for k in 0..6 {
            state.impulse[k] += after[k] - before[k];
        }
        self.plant.start = state;
        if let Some(s) = &mut self.data.sensors {
            s.delay.shift_origin(root, &p, &v);
        }
        self.controller.recentre(t, &p, &v)?;
        self.data.end_contact = self.plant.contact_state_at_start();
        self.integrator.restart();
        Ok(())
    }

    /// Without an orbit, under the impedance law: moves the world origin onto the target once it
    /// is farther than [`DRIFT_RECENTRE_DISTANCE`], at a step's end. A translation of an
    /// inertial frame, exact: positions keep the resolution of a double near the origin (a
    /// day-long push carries the stack thousands of kilometres, where an ulp of position nears
    /// the integrator's tolerance and steps are rejected for rounding). The plant state and the
    /// delayed measurements move; the impulse's moment is taken about the new origin (as the
    /// momentum's is); velocities do not change; the origin's place in the run's own world
    /// frame is kept ([`Simulation::world_origin`]), and the trace, the summary and the state a
    /// caller reads add it back. A caller's controller, which may hold world positions, and a
    /// fixed base, which cannot move, keep the origin where it is.
    fn follow_drift(&mut self) {
        let root = self.plant.chaser().root();
        if !self.impedance || root == RootJoint::Fixed {
            return;
        }
        let mut p = self.plant.start.target.position;
        if root == RootJoint::Planar {
            p.z = 0.0;
        }
        let distance = self.model.scenario().limits.recentre_distance;
        if p.norm() <= distance.unwrap_or(DRIFT_RECENTRE_DISTANCE) {
            return;
        }
        let zero = Vector3::zeros();
        let state = &mut self.plant.start;
        state.shift_origin(root, &p, &zero);
        let lin = Vector3::new(state.impulse[0], state.impulse[1], state.impulse[2]);
        let moment = p.cross(&lin);
        for k in 0..3 {
            state.impulse[3 + k] -= moment[k];
        }
        if let Some(s) = &mut self.data.sensors {
            s.delay.shift_origin(root, &p, &zero);
        }
        self.data.origin += p;
        self.data.end_contact = self.plant.contact_state_at_start();
        self.integrator.restart();
    }

    /// Where the world origin is, in the run's own world frame: zero, unless a run without an
    /// orbit has moved it onto its drifting target (`Simulation::follow_drift`). The state
    /// ([`Simulation::state`]) holds positions from it; add it for the run's own frame
    /// ([`Simulation::state_in_own_frame`]).
    pub fn world_origin(&self) -> Vector3<f64> {
        self.data.origin
    }

    /// The state with positions in the run's own world frame (a copy:
    /// [`Simulation::state`] with [`Simulation::world_origin`] added back).
    pub fn state_in_own_frame(&self) -> PlantState {
        let mut s = self.plant.start.clone();
        let root = self.plant.chaser().root();
        s.shift_origin(root, &-self.data.origin, &Vector3::zeros());
        s
    }

    /// Attempts steps from `t0` until the integrator accepts one: `(its size, rejections)`.
    fn attempt(&mut self, t0: f64) -> Result<(f64, usize), SimError> {
        let t_stop = match &self.data.sensors {
            Some(s) => self.model.scenario().duration.min(s.clock.next()),
            None => self.model.scenario().duration,
        };
        let mut cl = closed_loop!(self);
        let mut rejected = 0;
        loop {
            let mut h = self.integrator.next_step();
            if t0 + h >= t_stop - 1e-12 * t_stop.max(1.0) {
                h = t_stop - t0;
            }
            if let Some((rtol, atol)) = self.model.error_scales().1 {
                fill_scale(
                    cl.plant.chaser(),
                    &cl.plant.start,
                    rtol,
                    atol,
                    &mut self.data.scale,
                );
            }
            let trial = self
                .integrator
                .attempt(t0, h, &self.data.scale, &mut |tt, xi, out| {
                    cl.rate(tt, xi, out)
                })
                .map_err(|e| SimError::at(t0, e))?;
            match trial {
                Trial::Accepted => return Ok((h, rejected)),
                Trial::Rejected => {
                    rejected += 1;
                    self.data.rejected += 1;
                }
            }
        }
    }

    /// Contact events in the accepted step of size `step_h`: the sign at its end, a crossing
    /// hidden inside it, then bisection on the step size so that the step ends just past the
    /// crossing. Prepares the dense output. Returns `(step size, event, contact at the end)`.
    fn locate_event(
        &mut self,
        t0: f64,
        step_h: f64,
    ) -> Result<(f64, bool, ContactState), SimError> {
        let contact = self.data.contact;
        let mut end = self.end_contact_of_step();
        let mut event =
            events::crossed(contact, end.indicator().0) || friction_switches(contact, &end);
        let mut bound = step_h;
        let mut dense_ready = false;
        if !event
            && events::may_hide_crossing(contact, self.data.prev_indicator, end.indicator(), step_h)
        {
            dense_ready = true;
            if let Some(t_min) = self.hidden_crossing(t0, step_h)? {
                event = true;
                bound = t_min - t0;
            }
        }
        let mut h = step_h;
        let mut cl = closed_loop!(self);
        if event {
            let (integrator, probe) = (&mut self.integrator, &mut self.data.probe);
            let tol = 1e-12 * (1.0 + t0);
            let (hi, last) = events::bisect_step(bound, tol, |mid| {
                integrator.shorten(t0, mid, &mut |tt, xi, out| cl.rate(tt, xi, out))?;
                cl.plant
                    .retract_own(&cl.plant.start, integrator.end_offset(), probe);
                let cs = cl.plant.contact_state(probe);
                Ok::<_, SimError>(
                    events::crossed(contact, cs.indicator().0) || friction_switches(contact, &cs),
                )
            })
            .map_err(|e| SimError::at(t0, e))?;
            if last.unwrap_or(step_h) != hi {
                integrator
                    .shorten(t0, hi, &mut |tt, xi, out| cl.rate(tt, xi, out))
                    .map_err(|e| SimError::at(t0, e))?;
            }
            h = hi;
            end = self.end_contact_of_step();
            cl = closed_loop!(self);
            dense_ready = false;
        }
        if !dense_ready {
            self.integrator
                .prepare_dense(t0, h, &mut |tt, xi, out| cl.rate(tt, xi, out))
                .map_err(|e| SimError::at(t0, e))?;
        }
        Ok((h, event, end))
    }

    /// The candidate end state of the last step (into `probe`) and its contact.
    fn end_contact_of_step(&mut self) -> ContactState {
        let p = &mut self.plant;
        p.retract_own(&p.start, self.integrator.end_offset(), &mut self.data.probe);
        p.contact_state(&self.data.probe)
    }

    /// The extremum of the contact error inside a step that ends on the side it started, on the
    /// dense output (which this prepares): `Some(its time)` if it is past zero.
    fn hidden_crossing(&mut self, t0: f64, step_h: f64) -> Result<Option<f64>, SimError> {
        let contact = self.data.contact;
        let mut cl = closed_loop!(self);
        let integrator = &mut self.integrator;
        integrator
            .prepare_dense(t0, step_h, &mut |tt, xi, out| cl.rate(tt, xi, out))
            .map_err(|e| SimError::at(t0, e))?;
        let sign = events::side_sign(contact);
        let (xi, scratch, plant) = (&mut self.data.xi, &mut self.data.scratch, cl.plant);
        let (tm, em) = golden_minimum(t0, t0 + step_h, |tt| {
            integrator.dense_offset(((tt - t0) / step_h).clamp(0.0, 1.0), xi);
            plant.retract_own(&plant.start, xi, scratch);
            Ok::<_, SimError>(sign * plant.contact_state(scratch).indicator().0)
        })?;
        Ok(((sign * em > 0.0) != contact).then_some(tm))
    }

    /// Feeds the accepted step (from `t0`, of size `h`) to the observers, before it is taken.
    fn observe(
        &mut self,
        t0: f64,
        h: f64,
        end: ContactState,
        event: Option<ContactEvent>,
    ) -> Result<(), SimError> {
        let cl = closed_loop!(self);
        let end_report = match cl.held {
            Some((_, r)) => r,
            None => cl.rec.report,
        };
        let error_accel = cl.plant.last_error_accel();
        let mut view = StepView {
            t0,
            t1: t0 + h,
            contact: self.data.contact,
            contact_made: self.data.onset.is_some(),
            contact_lost: !self.data.losses.is_empty(),
            start_error: (self.data.prev_error, self.data.prev_rate),
            end_contact: end,
            end_state: &self.data.probe,
            end_command: &cl.rec.command,
            end_report,
            event,
            origin: self.data.origin,
            dense: Dense {
                plant: cl.plant,
                integrator: self.integrator.as_ref(),
                t0,
                h,
                xi: &mut self.data.xi,
                state: &mut self.data.scratch,
                controller: cl.controller,
                held: cl.held,
                command: &mut self.data.command_buf,
                error_accel,
            },
        };
        for o in &mut self.builtins {
            o.on_step(&mut view)?;
        }
        if let Some(tr) = &mut self.trace {
            tr.on_step(&mut view)?;
        }
        for o in &mut self.observers {
            o.on_step(&mut view)?;
        }
        Ok(())
    }

    /// Takes the accepted step of size `h`: the end state becomes the state, the contact log
    /// and the budget are updated.
    /// Records a contact event: onset (the first one's time, impact velocity and sampled-loop
    /// assessment at the state it touches in) or loss.
    fn record_event(&mut self, event: Option<ContactEvent>, end: &ContactState) {
        match event {
            Some(ContactEvent::Onset {
                time,
                impact_velocity,
            }) => {
                self.data.contact = true;
                if self.data.onset.is_none() {
                    self.data.onset = Some((time, impact_velocity));
                    if self.impedance {
                        let st = &self.plant.start;
                        let (s, d) = (self.model.scenario(), self.model.design());
                        self.data.onset_loop = SampledLoop::at(s, d, &st.q, &st.target, Some(time));
                    }
                }
            }
            Some(ContactEvent::Loss { time }) => {
                self.data.contact = false;
                self.data.losses.push((time, end.limiting_edge()));
            }
            None => {}
        }
    }

    /// With friction, at the end of an accepted step of size `h` (its end state taken): the
    /// time stuck or slipping, the mode's switch (`switch`) and, at a contact onset, the pad
    /// stuck afresh where it touched (its stretch reset to zero), or slipping if it touched
    /// down sliding.
    /// Returns the contact at the step's end as the next step starts from it.
    fn friction_step(
        &mut self,
        h: f64,
        was_in_contact: bool,
        switch: bool,
        event: Option<ContactEvent>,
        end: ContactState,
    ) -> ContactState {
        if end.friction.is_none() {
            return end;
        }
        self.friction_switch(h, was_in_contact, switch, event);
        let end = self.plant.contact_state_at_start();
        self.friction_ratio(&end);
        end
    }

    /// [`Simulation::friction_step`]'s times, switch and onset.
    fn friction_switch(
        &mut self,
        h: f64,
        was_in_contact: bool,
        switch: bool,
        event: Option<ContactEvent>,
    ) {
        use deorbit_contact::FrictionMode::{Slipping, Stuck};
        let (log, fr) = (&mut self.data.friction, &mut self.plant.start.friction);
        if was_in_contact {
            match fr.mode {
                Stuck => log.time_stuck += h,
                Slipping => log.time_slipping += h,
            }
        }
        if switch {
            fr.mode = match fr.mode {
                Stuck => {
                    log.slips += 1;
                    log.first_slip.get_or_insert(self.data.t);
                    Slipping
                }
                Slipping => {
                    log.sticks += 1;
                    Stuck
                }
            };
        }
        if matches!(event, Some(ContactEvent::Onset { .. })) {
            // The pad sticks afresh where it touched, unless it touches down sliding: at onset
            // the normal force is still zero, so any slip velocity starts a slip at once.
            fr.stretch = [0.0; 2];
            fr.mode = Stuck;
            let touch = self.plant.contact_state_at_start();
            if friction_switches(true, &touch)
                || touch.friction.is_some_and(|f| f.law.indicator < 0.0)
            {
                let log = &mut self.data.friction;
                log.slips += 1;
                log.first_slip.get_or_insert(self.data.t);
                self.plant.start.friction.mode = Slipping;
            }
        }
    }

    /// The peak tangential-to-normal ratio, at a taken step's end in contact `end` (its mode's
    /// own state: a state past its switch, as just after an onset, is left out).
    fn friction_ratio(&mut self, end: &ContactState) {
        if let Some(fa) = &end.friction
            && self.data.contact
            && end.force > 0.0
            && fa.law.indicator >= 0.0
        {
            let log = &mut self.data.friction;
            log.peak_ratio = log.peak_ratio.max(fa.law.force.norm() / end.force);
        }
    }

    fn take(
        &mut self,
        h: f64,
        end: ContactState,
        event: Option<ContactEvent>,
        switch: bool,
    ) -> Result<(), SimError> {
        let plant = &mut self.plant;
        std::mem::swap(&mut plant.start, &mut self.data.probe);
        self.data.t += h;
        self.data.steps += 1;
        let was_in_contact = self.data.contact;
        self.integrator
            .accept(h, event.is_some() || switch, &plant.last_rate);
        self.record_event(event, &end);
        let end = self.friction_step(h, was_in_contact, switch, event, end);
        let plant = &mut self.plant;
        self.data.prev_rate = end.error_rate;
        self.data.prev_error = end.error;
        self.data.prev_indicator = end.indicator();
        self.data.end_contact = end;
        check_physical(
            &plant.start,
            plant.chaser().root().base_translations(),
            self.data.t,
            self.model.loop_changes(),
            self.data
                .onset_loop
                .as_ref()
                .or(self.model.sampled_loop().filter(|_| self.impedance)),
        )?;
        if let (Some(frame), Some(o)) = (plant.orbit.as_ref(), self.model.scenario().orbit.as_ref())
        {
            let target = &plant.start.target;
            let reference = frame.reference_at(self.data.t);
            let (r, _) = frame.absolute(&reference, &target.position, &target.velocity);
            if r.norm() - frame.earth.radius < o.entry_altitude {
                self.data.entered = Some(self.data.t);
            }
        }
        let stopped = (self.model.scenario().limits.stop_at_first_loss
            && !self.data.losses.is_empty())
            || self.data.entered.is_some();
        if !stopped && self.data.steps >= self.model.budget().max_steps {
            let mean_step = self.data.t / self.data.steps as f64;
            let why = match (self.data.contact, self.data.onset) {
                (true, Some((onset, _))) => crate::message![
                    format!(
                        ". In contact since t = {onset:.6} s, the wrist spring oscillates at sqrt("
                    ),
                    Setting::ContactStiffness,
                    " / ",
                    Setting::TargetMass,
                    format!(
                        ") = {:.4e} rad/s or faster, and the steps must resolve it: a lighter \
                         target or a stiffer spring costs steps",
                        (plant.contact_law().stiffness / plant.target_body().mass).sqrt()
                    ),
                ],
                _ => format!(". Mean step {mean_step:.3e} s").into(),
            };
            // A loop known to be unstable grows until its steps shrink to nothing: say so.
            let mut why = why;
            if let Some(w) = self.assessed_loop().and_then(SampledLoop::warning) {
                why.0.push("; and ".into());
                why.0.extend(w.0);
            }
            return Err(SimError::StepBudget {
                time: self.data.t,
                steps: self.data.steps,
                why,
            });
        }
        self.data.finished =
            stopped || self.data.t >= self.model.scenario().duration * (1.0 - 1e-15);
        Ok(())
    }
}

/// The friction's events and times over a run (with friction).
#[derive(Clone, Copy, Debug, Default)]
struct FrictionLog {
    /// The first stick-to-slip switch's time.
    first_slip: Option<f64>,
    /// Stick-to-slip switches.
    slips: usize,
    /// Slip-to-stick switches.
    sticks: usize,
    /// Time in contact with the pad stuck, and slipping (s).
    time_stuck: f64,
    time_slipping: f64,
    /// The largest `|f_t| / F_n` at a step's end in contact.
    peak_ratio: f64,
}

impl FrictionLog {
    /// The summary's figures, with the state's slip distance and work at the end.
    fn figures(
        &self,
        end: &crate::FrictionState,
        demand: Option<deorbit_control::FrictionDemand>,
        mu_s: f64,
    ) -> crate::FrictionFigures {
        let demand = demand.unwrap_or(deorbit_control::FrictionDemand {
            steady: 0.0,
            normal_dip: 1.0,
            at_undershoot: 0.0,
        });
        crate::FrictionFigures {
            demand_steady: demand.steady,
            demand_peak: demand.peak(),
            normal_dip: demand.normal_dip,
            mu_s,
            first_slip_time: self.first_slip,
            slips: self.slips,
            sticks: self.sticks,
            slip_distance: end.slip_distance,
            time_stuck: self.time_stuck,
            time_slipping: self.time_slipping,
            peak_force_ratio: self.peak_ratio,
            work: end.work,
        }
    }
}

/// Whether the friction's mode switches at a step's end with contact `end` (in contact on
/// both sides: the mode's indicator has crossed zero while the normal force pushes).
fn friction_switches(contact: bool, end: &ContactState) -> bool {
    contact && end.force > 0.0 && end.friction.is_some_and(|f| f.law.indicator < 0.0)
}

/// The summary of a run so far: the engine's own figures (the design, contact onset and losses,
/// momentum, step counts, times), then each observer's ([`Observer::summarize`]).
fn summary_of(sim: &mut Simulation<'_>) -> Summary {
    let design: ImpedanceDesign = *sim.design();
    let end_state = sim.state().clone();
    let m_end = sim.plant.total_momentum(&end_state);
    let m_start = sim.plant.total_momentum(sim.model.initial_state());
    // The end's momentum and the impulse's moments are about the world origin now; the start's
    // about the run's own: both about the run's own (moments move by origin x linear part).
    let o = sim.data.origin;
    let about_own = |mut v: [f64; 6]| {
        let m = o.cross(&Vector3::new(v[0], v[1], v[2]));
        for k in 0..3 {
            v[3 + k] += m[k];
        }
        v
    };
    let m_end = about_own(m_end);
    let mut momentum_change = [0.0; 6];
    for k in 0..6 {
        momentum_change[k] = m_end[k] - m_start[k];
    }
    let imp = about_own(end_state.impulse);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = (0..6).map(|k| momentum_change[k] - imp[k]).collect();
    let scale = norm(&imp)
        .max(norm(&momentum_change))
        .max(f64::MIN_POSITIVE);
    let v = end_state.target.velocity;
    let mut summary = Summary {
        planned_impact_velocity: sim.model.planned_impact_velocity(),
        contact_made: sim.data.onset.is_some(),
        contact_onset_time: sim.data.onset.map(|o| o.0),
        impact_velocity: sim.data.onset.map(|o| o.1),
        contact_lost: !sim.data.losses.is_empty(),
        contact_losses: sim.data.losses.len(),
        loss_times: sim.data.losses.iter().map(|(t, _)| *t).collect(),
        loss_reasons: sim
            .data
            .losses
            .iter()
            .map(|(t, e)| match e {
                Some(edge) => format!("slid off the face at edge {edge}, t = {t:.6} s"),
                None => format!("separated along the normal, t = {t:.6} s"),
            })
            .collect(),
        target_final_velocity: [v.x, v.y, v.z],
        momentum_change,
        actuator_impulse: imp,
        momentum_bookkeeping_error: norm(&diff) / scale,
        steps: sim.data.steps,
        rejected_steps: sim.data.rejected,
        rhs_evaluations: sim.rhs_evaluations(),
        end_time: sim.time(),
        wall_time_s: sim.data.started.elapsed().as_secs_f64(),
        loop_changes: sim.model.loop_changes().to_vec(),
        sampled_loop: sim.assessed_loop().copied(),
        friction: sim.model.scenario().contact.friction.map(|f| {
            let demand = sim.model.friction_demand();
            sim.data
                .friction
                .figures(&end_state.friction, demand, f.mu_s)
        }),
        ..Summary::of_design(design)
    };
    let end = RunEnd {
        t: sim.data.t,
        state: &end_state,
        orbit: sim.plant.orbit.as_ref(),
        recentrings: sim.data.recentrings,
        entered: sim.data.entered,
    };
    for o in sim.builtins.iter().chain(&sim.observers) {
        o.summarize(&end, &mut summary);
    }
    summary
}

/// A simulation can move to another thread (a Python `Simulation` does), with whatever
/// controller, observers and sink it was given: the traits ask for `Send`.
const _: fn() = || {
    fn send<T: Send>() {}
    send::<Simulation<'static>>();
};
