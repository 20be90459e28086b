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
use crate::trace::{
    CONFIGURATION, FRICTION, HEAD, LVLH, ORBIT, RowSample, TAIL, TraceSchema, TraceSink, put,
};
use crate::{SimError, SteadyStateOptions, Summary};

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
        self.plant
            .retract_own(&self.plant.start, self.xi, self.state);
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
                let law = self.plant.contact_law();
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
        p.target_body()
            .acceleration_at(
                &self.state.target,
                &c.force_vector(),
                &c.application_point(),
                &p.target_reference(),
            )
            .control_torque
    }

    /// The plant's root joint.
    pub fn root(&self) -> RootJoint {
        self.plant.chaser().root()
    }

    /// The frame of a run in orbit (re-centred as the run goes), or `None`.
    pub fn orbit(&self) -> Option<&deorbit_dynamics::OrbitFrame> {
        self.plant.orbit.as_ref()
    }

    /// In orbit, the rotation from world axes to the target's LVLH axes at time `t` for the
    /// target state of the last [`Dense::contact_at`] (`None` out of orbit).
    pub fn world_to_lvlh(&self, t: f64) -> Option<UnitQuaternion<f64>> {
        let frame = self.plant.orbit.as_ref()?;
        let st = &self.state.target;
        let (r, v) = frame.absolute(&frame.reference_at(t), &st.position, &st.velocity);
        let lvlh_to_eci = deorbit_orbit::lvlh_rotation(&r, &v);
        let m = lvlh_to_eci.transpose() * frame.world_to_eci;
        Some(UnitQuaternion::from_matrix(&m))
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
    /// Where the world origin is in the run's own world frame
    /// ([`crate::Simulation::world_origin`]): positions in the states are from it.
    pub origin: Vector3<f64>,
    /// The step's dense output.
    pub dense: Dense<'a>,
}

/// The run as it stands when its summary is written: what an observer's figures may need
/// besides what it saw step by step.
pub struct RunEnd<'a> {
    /// The time reached (s).
    pub t: f64,
    /// The plant state at `t`.
    pub state: &'a PlantState,
    /// In orbit: the simulation frame at `t`.
    pub orbit: Option<&'a deorbit_orbit::OrbitFrame>,
    /// How many times the world origin was moved onto the target.
    pub recentrings: usize,
    /// In orbit: when the target fell below the entry altitude, ending the run (s).
    pub entered: Option<f64>,
}

/// Receives every accepted step, and writes its figures into the run's summary. The built-in
/// figures (undershoot, steady state, peaks, attitude disturbance, the orbit's outcome) are
/// observers attached to every run; a caller's are attached with
/// [`crate::Simulation::add_observer`] and see the same steps, after them.
pub trait Observer: Send {
    /// Called once per accepted step.
    fn on_step(&mut self, step: &mut StepView<'_>) -> Result<(), SimError>;

    /// Writes this observer's figures into `summary` (the fields it owns; called in attachment
    /// order, the built-ins first). The default writes nothing.
    fn summarize(&self, _end: &RunEnd<'_>, _summary: &mut Summary) {}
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

impl Undershoot {
    /// One step in contact since the first onset (no loss yet): `start_rate` and `end` are
    /// `e_dot` at its start and `(e, e_dot)` at its end; `minimum()` finds the minimum of `e`
    /// inside the step as `(t, e)` (called only at the first turn from falling to rising).
    pub fn update<E>(
        &mut self,
        start_rate: f64,
        end: (f64, f64),
        minimum: impl FnOnce() -> Result<(f64, f64), E>,
    ) -> Result<(), E> {
        let (end_error, end_rate) = end;
        if start_rate > 0.0 && end_rate <= 0.0 {
            self.past_first_max = true;
        }
        if self.past_first_max {
            self.min_error = Some(self.min_error.map_or(end_error, |m| m.min(end_error)));
        }
        if self.first.is_none() && start_rate < 0.0 && end_rate >= 0.0 {
            let (tm, em) = minimum()?;
            self.first = Some((em, tm));
            self.min_error = Some(self.min_error.map_or(em, |m| m.min(em)));
        }
        Ok(())
    }
}

impl Observer for Undershoot {
    fn summarize(&self, _end: &RunEnd<'_>, summary: &mut Summary) {
        summary.first_undershoot = self.first;
        summary.min_contact_error = self.min_error;
    }

    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        if !(s.contact_made && !s.contact_lost && s.contact) {
            return Ok(());
        }
        let (t0, t1, d) = (s.t0, s.t1, &mut s.dense);
        let end = (s.end_contact.error, s.end_contact.error_rate);
        self.update(s.start_error.1, end, || {
            golden_minimum(t0, t1, |tt| Ok::<_, SimError>(d.contact_at(tt).error))
        })
    }
}

/// The steady state: the mean contact error and force over a window after onset (whole contact
/// periods from onset + 5/(zeta_c omega_nc) to the end, or [`SteadyStateOptions`]), integrated on
/// the dense output of each step by Gauss-Legendre quadrature (four nodes on each piece of a
/// step inside the window, a piece at most an eighth of a period).
#[derive(Clone, Debug)]
pub struct SteadyState {
    damped_frequency: Option<f64>,
    settle: f64,
    t_end: f64,
    options: Option<SteadyStateOptions>,
    /// `(start, end, period)` once contact is made.
    window: Option<(f64, f64, f64)>,
    integral_error: f64,
    integral_force: f64,
    /// How much of the window the integrals cover (s).
    covered: f64,
}

/// Four-point Gauss-Legendre nodes on [-1, 1] and their weights: exact for polynomials of
/// degree 7, so for the dense output of a step (degree 4 in DOPRI5, 7 in DOP853) the error is
/// that of the contact error's curvature in the state, far below the integrator's.
const GAUSS_LEGENDRE_4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_85),
    (-0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_85),
];

impl SteadyState {
    /// For `design`, a run ending at `t_end`.
    pub fn new(design: &ImpedanceDesign, t_end: f64, options: Option<SteadyStateOptions>) -> Self {
        Self {
            damped_frequency: design.damped_frequency(),
            settle: 5.0 / (design.zeta_c * design.omega_nc),
            t_end,
            options,
            window: None,
            integral_error: 0.0,
            integral_force: 0.0,
            covered: 0.0,
        }
    }

    /// `(mean error, mean force)`, if the window was reached.
    pub fn means(&self) -> Option<(f64, f64)> {
        (self.covered > 0.0).then(|| {
            (
                self.integral_error / self.covered,
                self.integral_force / self.covered,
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
            self.window = Some((ws, we, p));
        }
    }
}

impl SteadyState {
    /// Integrates the window's part of the step `[t0, t1]` with `contact_at(t) -> (e, F)`, then
    /// opens the window if contact was first made at `onset`.
    pub fn update(
        &mut self,
        (t0, t1): (f64, f64),
        mut contact_at: impl FnMut(f64) -> (f64, f64),
        first_onset: Option<f64>,
    ) {
        if let Some((ws, we, p)) = self.window {
            let (a, b) = (t0.max(ws), t1.min(we));
            if b > a {
                let pieces = ((b - a) / (p / 8.0)).ceil().max(1.0);
                let half = 0.5 * (b - a) / pieces;
                for k in 0..pieces as usize {
                    let mid = a + (2 * k + 1) as f64 * half;
                    for (x, w) in GAUSS_LEGENDRE_4 {
                        let (e, f) = contact_at(mid + half * x);
                        self.integral_error += half * w * e;
                        self.integral_force += half * w * f;
                    }
                }
                self.covered += b - a;
            }
        }
        if let Some(t) = first_onset {
            self.open_window(t);
        }
    }
}

impl Observer for SteadyState {
    fn summarize(&self, _end: &RunEnd<'_>, summary: &mut Summary) {
        let means = self.means();
        summary.steady_state_error = means.map(|m| m.0);
        summary.steady_state_force = means.map(|m| m.1);
    }

    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let first_onset = match s.event {
            Some(ContactEvent::Onset { time, .. }) if !s.contact_made => Some(time),
            _ => None,
        };
        let d = &mut s.dense;
        self.update(
            (s.t0, s.t1),
            |t| {
                let c = d.contact_at(t);
                (c.error, c.force)
            },
            first_onset,
        );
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

impl Peaks {
    /// The command and report at a step's end; the tracking error counts before contact.
    pub fn record(&mut self, command: &[f64], r: &ControlReport, before_contact: bool) {
        self.w_condition = self.w_condition.max(r.condition);
        self.saturated |= r.saturated;
        if before_contact {
            self.free_space_tracking_error = self.free_space_tracking_error.max(r.tracking_error);
        }
        let nb = self.root.base_dofs();
        for (p, v) in self.joint_torques.iter_mut().zip(&command[nb..]) {
            *p = p.max(v.abs());
        }
        let (bf, bt) = self.root.base_wrench(command);
        for k in 0..3 {
            self.base_force[k] = self.base_force[k].max(bf[k].abs());
            self.base_torque[k] = self.base_torque[k].max(bt[k].abs());
        }
    }
}

impl Observer for Peaks {
    fn summarize(&self, _end: &RunEnd<'_>, summary: &mut Summary) {
        summary.peak_joint_torques.clone_from(&self.joint_torques);
        summary.peak_base_force = self.base_force;
        summary.peak_base_torque = self.base_torque;
        summary.max_free_space_tracking_error = self.free_space_tracking_error;
        summary.max_w_condition = self.w_condition;
        summary.saturated = self.saturated;
    }

    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        self.record(s.end_command, &s.end_report, !s.contact_made);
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

impl AttitudeDisturbance {
    /// The target's own motion advanced by `dt`, against its actual `attitude` then.
    pub fn update(&mut self, dt: f64, attitude: &UnitQuaternion<f64>) {
        self.coasting = self.target.coast(&self.coasting, dt, &self.reference);
        self.max = self.max.max(attitude.angle_to(&self.coasting.attitude));
    }
}

impl Observer for AttitudeDisturbance {
    fn summarize(&self, _end: &RunEnd<'_>, summary: &mut Summary) {
        summary.target_attitude_disturbance = self.max;
    }

    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        self.update(s.t1 - s.t0, &s.end_state.target.attitude);
        Ok(())
    }
}

/// Trace rows at a fixed interval, on the dense output, into a [`TraceSink`].
pub struct TraceRows<'s> {
    configuration: bool,
    friction: bool,
    interval: f64,
    t_end: f64,
    next: f64,
    rows: usize,
    row: Vec<f64>,
    /// The joints' efforts of the row being written.
    efforts: Vec<f64>,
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
            configuration: schema.has_configuration(),
            friction: schema.has_friction(),
            interval,
            t_end,
            next: 0.0,
            rows: 0,
            row: Vec::with_capacity(schema.len()),
            efforts: Vec::with_capacity(schema.len()),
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

/// The target's osculating semi-major axis, perigee and apogee altitudes at `t` (NaN where its
/// state has no elliptic orbit).
fn osculating(frame: &deorbit_dynamics::OrbitFrame, t: f64, state: &PlantState) -> [f64; 3] {
    let st = &state.target;
    let (r, v) = frame.absolute(&frame.reference_at(t), &st.position, &st.velocity);
    let radius = frame.earth.radius;
    match deorbit_orbit::Elements::from_state(&r, &v, frame.earth.mu) {
        Ok(el) => [
            el.a,
            el.perigee_radius() - radius,
            el.apogee_radius() - radius,
        ],
        Err(_) => [f64::NAN; 3],
    }
}

impl Observer for TraceRows<'_> {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let t1 = s.t1;
        while self.next <= t1 + 1e-9 * (1.0 + t1) {
            let tt = self.next.min(t1);
            let root = s.dense.root();
            let (c, cmd, r) = s.dense.control_at(tt)?;
            let base_wrench = root.base_wrench(cmd);
            self.efforts.clear();
            self.efforts.extend_from_slice(&cmd[root.base_dofs()..]);
            let target_torque = s.dense.target_torque(&c);
            let orbit = s.dense.plant.orbit.as_ref();
            let st = s.dense.state();
            let sample = RowSample {
                t: tt,
                contact: &c,
                report: &r,
                base_wrench,
                state: st,
                target_torque,
                elements: orbit.map_or([f64::NAN; 3], |frame| osculating(frame, tt, st)),
                world_to_lvlh: UnitQuaternion::identity(),
                origin: s.origin,
            };
            let row = &mut self.row;
            row.clear();
            put(row, &HEAD, &sample);
            row.extend_from_slice(&self.efforts);
            put(row, &TAIL, &sample);
            if orbit.is_some() {
                put(row, &ORBIT, &sample);
            }
            if self.friction {
                put(row, &FRICTION, &sample);
            }
            if self.configuration {
                let base = row.len();
                row.extend_from_slice(&st.q);
                // The base's position from the run's own origin (the target's is a column above).
                for k in 0..root.base_translations() {
                    row[base + k] += s.origin[k];
                }
                put(row, &CONFIGURATION, &sample);
                if let Some(world_to_lvlh) = s.dense.world_to_lvlh(tt) {
                    put(
                        row,
                        &LVLH,
                        &RowSample {
                            world_to_lvlh,
                            ..sample
                        },
                    );
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use deorbit_control::DesignParams;
    use nalgebra::Matrix3;

    #[test]
    fn undershoot_finds_the_first_minimum_and_the_deepest_after_the_first_maximum() {
        let mut u = Undershoot::default();
        // e(t) = 1 - cos(t) e^{-0.1 t} sampled at step ends; the first turn is a rise.
        let e = |t: f64| 1.0 - (t).cos() * (-0.1 * t).exp();
        let de = |t: f64| (t).sin() * (-0.1 * t).exp() + 0.1 * (t).cos() * (-0.1 * t).exp();
        let h = 0.1;
        for k in 0..200 {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            u.update(de(t0), (e(t1), de(t1)), || {
                golden_minimum(t0, t1, |t| Ok::<_, ()>(e(t)))
            })
            .unwrap();
        }
        // The first minimum after the first maximum is near t = 2 pi (where e_dot = 0).
        let (em, tm) = u.first.unwrap();
        assert!((tm - 2.0 * std::f64::consts::PI).abs() < 0.1, "{tm}");
        assert!((em - e(tm)).abs() < 1e-15);
        assert!(u.min_error.unwrap() <= em);
    }

    #[test]
    fn steady_state_averages_whole_periods_after_settling() {
        let design = ImpedanceDesign::new(DesignParams::default()).unwrap();
        let wd = design.damped_frequency().unwrap();
        let p = 2.0 * std::f64::consts::PI / wd;
        let mut ss = SteadyState::new(&design, 200.0, None);
        // A constant plus a sine of the contact period: the mean over whole periods is the
        // constant (to the quadrature's error), on steps that do not line up with the window.
        let signal = |t: f64| (2.0 + (wd * t).sin(), 3.0);
        ss.update((99.0, 100.0), signal, Some(100.0));
        let mut t: f64 = 100.0;
        while t < 200.0 {
            let t1 = (t + 0.37).min(200.0);
            ss.update((t, t1), signal, None);
            t = t1;
        }
        let (e, f) = ss.means().unwrap();
        assert!(
            (e - 2.0).abs() < 1e-12 && (f - 3.0).abs() < 1e-12,
            "{e} {f}"
        );
        // The window is the whole periods after settling that end at the run's end.
        let k = ((100.0 - 5.0 / (design.zeta_c * design.omega_nc)) / p).floor();
        assert!(
            (ss.covered - k * p).abs() < 1e-9,
            "{} {}",
            ss.covered,
            k * p
        );
    }

    #[test]
    fn peaks_split_base_wrench_and_joints() {
        let mut pk = Peaks::new(RootJoint::Planar, 2);
        let r = ControlReport {
            condition: 7.0,
            tracking_error: 0.5,
            ..ControlReport::default()
        };
        pk.record(&[1.0, -2.0, 3.0, -4.0, 5.0], &r, true);
        pk.record(
            &[-0.5, 0.0, 0.0, 1.0, -6.0],
            &ControlReport::default(),
            false,
        );
        assert_eq!(pk.base_force, [1.0, 2.0, 0.0]);
        assert_eq!(pk.base_torque, [0.0, 0.0, 3.0]);
        assert_eq!(pk.joint_torques, vec![4.0, 6.0]);
        assert_eq!((pk.w_condition, pk.free_space_tracking_error), (7.0, 0.5));
    }

    #[test]
    fn a_target_left_alone_is_not_disturbed() {
        let mut target =
            TargetBody::new(10.0, Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0))).unwrap();
        target.attitude_mode = deorbit_contact::AttitudeMode::Free;
        let mut s0 = TargetState::at_rest(Vector3::zeros());
        s0.angular_velocity = Vector3::new(0.1, 0.0, 0.2);
        let reference = s0.attitude;
        let mut d = AttitudeDisturbance::new(target.clone(), s0, reference);
        // The actual motion is the same coasting motion: no disturbance.
        let mut actual = s0;
        for _ in 0..10 {
            actual = target.coast(&actual, 0.5, &reference);
            d.update(0.5, &actual.attitude);
        }
        assert!(d.max < 1e-12, "{}", d.max);
        // A rotation of 0.01 rad about x is seen as 0.01 rad.
        let turned =
            UnitQuaternion::from_scaled_axis(Vector3::new(0.01, 0.0, 0.0)) * actual.attitude;
        let mut d2 = d.clone();
        d2.update(0.0, &turned);
        assert!((d2.max - 0.01).abs() < 1e-12, "{}", d2.max);
    }
}
