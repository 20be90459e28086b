//! The live replay: an observer of the engine that writes a frame every interval on the dense
//! output (constant memory: nothing is kept but the thinned end-effector path).

use deorbit_sim::{ContactEvent, Observer, SimError, StepView};
use nalgebra::UnitQuaternion;

use super::{FrameData, Recorder, ReplayError};

/// Writes a [`Recorder`]'s frames as a run goes (attach with `Simulation::add_observer`).
pub struct ReplayObserver<'r> {
    recorder: &'r mut Recorder,
    interval: f64,
    t_end: f64,
    next: f64,
    grid: usize,
    last_t: f64,
    /// The first error (the run stops with it).
    error: Option<ReplayError>,
}

impl<'r> ReplayObserver<'r> {
    /// Frames every `interval` seconds from t = 0 to `t_end` (and one at `t_end`).
    pub fn new(recorder: &'r mut Recorder, interval: f64, t_end: f64) -> Self {
        Self {
            recorder,
            interval,
            t_end,
            next: 0.0,
            grid: 0,
            last_t: f64::NEG_INFINITY,
            error: None,
        }
    }

    /// The frame at time `t` of the step.
    fn frame_at(s: &mut StepView<'_>, t: f64) -> Result<FrameData, SimError> {
        let root = s.dense.root();
        let (c, cmd, r) = s.dense.control_at(t)?;
        let (f_ext, f_des) = (c.force, r.f_des);
        let (base_force, base_torque) = root.base_wrench(cmd);
        let tau = cmd[root.base_dofs()..].to_vec();
        let view = s
            .dense
            .world_to_lvlh(t)
            .unwrap_or_else(UnitQuaternion::identity);
        let st = s.dense.state();
        Ok(FrameData {
            t,
            q: st.q.clone(),
            target_position: st.target.position,
            target_attitude: st.target.attitude,
            error: c.error,
            force: f_ext,
            f_des,
            base_force,
            base_torque,
            tau,
            tracking_error: r.tracking_error,
            condition: r.condition,
            world_to_view: view,
            friction: c.friction.map(|fa| super::recorder::FrameFriction {
                force: fa.world,
                limit: fa.limit,
                stuck: fa.mode == deorbit_contact::FrictionMode::Stuck && c.indicator().0 > 0.0,
            }),
        })
    }

    /// The first recording error, which stopped the run (the run's own error says only that
    /// the replay failed).
    pub fn take_error(&mut self) -> Option<ReplayError> {
        self.error.take()
    }

    fn write(&mut self, s: &mut StepView<'_>, t: f64) -> Result<(), SimError> {
        let f = Self::frame_at(s, t)?;
        self.recorder.frame(&f).map_err(|e| self.fail(t, e))?;
        self.last_t = t;
        Ok(())
    }

    fn fail(&mut self, t: f64, e: ReplayError) -> SimError {
        let what = e.to_string();
        self.error = Some(e);
        SimError::Observer { time: t, what }
    }
}

impl Observer for ReplayObserver<'_> {
    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let t1 = s.t1;
        let eps = |t: f64| 1e-9 * (1.0 + t);
        while self.next <= t1 + eps(t1) {
            self.write(s, self.next.min(t1))?;
            self.grid += 1;
            let nt = self.grid as f64 * self.interval;
            self.next = if nt > self.t_end + eps(self.t_end) {
                f64::INFINITY
            } else {
                nt
            };
        }
        if let Some(event) = s.event {
            let (t, onset) = match event {
                ContactEvent::Onset { time, .. } => (time, true),
                ContactEvent::Loss { time } => (time, false),
            };
            let f = Self::frame_at(s, t1)?;
            self.recorder
                .event(t, onset, &f)
                .map_err(|e| self.fail(t, e))?;
        }
        // The run's last instant, when the frames' grid does not fall on it.
        if t1 >= self.t_end - eps(self.t_end) && self.last_t < t1 - eps(t1) {
            self.write(s, t1)?;
        }
        Ok(())
    }
}
