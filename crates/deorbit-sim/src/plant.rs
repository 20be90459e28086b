//! The plant: the chaser's dynamics, the target's (eqs. 1-2) and the contact between them, as a
//! tangent-space rate for the integrators, plus the observables a trace records.

use deorbit_contact::{ContactLaw, TargetBody, TargetState, target_gravity};

use crate::RunModel;
use deorbit_dynamics::{DynamicsWorkspace, OrbitFrame};
use deorbit_kinematics::{ChaserModel, EndEffector, RootJoint, dexp_inv, integrate_configuration};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

/// The plant's tangent layout: where each part of the state lives in a tangent vector (and in
/// its rate). `2 nv + 18` components: the chaser's configuration offset (`nv`, the base's first),
/// its velocity (`nv`), then the target's position, attitude (rotation vector), velocity and
/// angular velocity (3 each), then the actuators' external impulse (6: force, then moment about
/// the world origin); with friction, 4 more: the pad's stretch (2, tangent coordinates), the
/// distance it has slipped and the friction's work on the pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TangentLayout {
    /// Chaser velocity coordinates.
    pub nv: usize,
    /// The contact has friction (its four components follow the impulse).
    pub friction: bool,
}

impl TangentLayout {
    /// The layout of a chaser with `nv` velocity coordinates, frictionless.
    pub fn new(nv: usize) -> Self {
        Self {
            nv,
            friction: false,
        }
    }
    /// The layout of a run: its chaser's and, with friction, the friction's components.
    pub fn of(scenario: &crate::Scenario) -> Self {
        Self {
            nv: scenario.chaser.nv(),
            friction: scenario.contact.friction.is_some(),
        }
    }
    /// Tangent dimension.
    pub fn dim(&self) -> usize {
        2 * self.nv + 18 + if self.friction { 4 } else { 0 }
    }
    /// The friction's components: the stretch (2), the slip distance, the work.
    pub fn friction(&self) -> std::ops::Range<usize> {
        self.target() + 18..self.target() + 22
    }
    /// The chaser's configuration offset.
    pub fn configuration(&self) -> std::ops::Range<usize> {
        0..self.nv
    }
    /// The chaser's velocity.
    pub fn velocity(&self) -> std::ops::Range<usize> {
        self.nv..2 * self.nv
    }
    /// First index of the target's position (then attitude, velocity, angular velocity).
    pub fn target(&self) -> usize {
        2 * self.nv
    }
    /// The target's position.
    pub fn target_position(&self) -> std::ops::Range<usize> {
        self.target()..self.target() + 3
    }
    /// The target's attitude (rotation vector).
    pub fn target_attitude(&self) -> std::ops::Range<usize> {
        self.target() + 3..self.target() + 6
    }
    /// The target's velocity.
    pub fn target_velocity(&self) -> std::ops::Range<usize> {
        self.target() + 6..self.target() + 9
    }
    /// The target's angular velocity.
    pub fn target_angular_velocity(&self) -> std::ops::Range<usize> {
        self.target() + 9..self.target() + 12
    }
    /// The actuators' external impulse (force 3, moment 3).
    pub fn impulse(&self) -> std::ops::Range<usize> {
        self.target() + 12..self.target() + 18
    }
}

/// The full plant state.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantState {
    /// Chaser configuration.
    pub q: Vec<f64>,
    /// Chaser velocity.
    pub u: Vec<f64>,
    /// Target state.
    pub target: TargetState,
    /// Impulse of the external wrenches since t = 0: the chaser's thruster force (3), and the
    /// moment about the world origin of thruster force, wheel torque and the target's attitude
    /// control torque (3). Reaction wheels are not modelled as bodies, so their torque acts on
    /// the base from outside.
    pub impulse: [f64; 6],
    /// The friction's state (zero, and not integrated, on a frictionless contact).
    pub friction: FrictionState,
}

/// The friction's state at the pad ([`deorbit_contact::Friction`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionState {
    /// The pad's stretch from its anchor along the face's tangent axes (m); reset to zero at
    /// each contact onset.
    pub stretch: [f64; 2],
    /// The distance the pad has slipped over the face (m).
    pub slip_distance: f64,
    /// The friction's work on the chaser and the target together (J, negative: it dissipates,
    /// less what the stuck pad's spring holds).
    pub work: f64,
    /// Stuck or slipping.
    pub mode: deorbit_contact::FrictionMode,
}

/// Contact quantities at a state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactState {
    /// Contact error (compression) e, eq. (42).
    pub error: f64,
    /// Its rate.
    pub error_rate: f64,
    /// Normal force magnitude.
    pub force: f64,
    /// Contact normal (world).
    pub normal: Vector3<f64>,
    /// End-effector position (world).
    pub ee_position: Vector3<f64>,
    /// End-effector twist (world).
    pub ee_twist: Vector6<f64>,
    /// Target contact point (world).
    pub target_point: Vector3<f64>,
    /// Target contact-point velocity (world).
    pub target_point_velocity: Vector3<f64>,
    /// With a finite face: how far inside it the end-effector's point lies (m; negative off
    /// it), the margin's rate and the nearest edge; `face_edge` is `None` on an infinite face.
    pub face_margin: f64,
    /// The rate of `face_margin` (m/s).
    pub face_margin_rate: f64,
    /// The face edge nearest the end-effector's point.
    pub face_edge: Option<deorbit_contact::FaceEdge>,
    /// The friction at the pad; `None` on a frictionless contact.
    pub friction: Option<FrictionAt>,
}

impl FrictionAt {
    /// The rates of the friction's four state components under normal force `f_n`: the
    /// stretch's, the slip distance's (the slip speed while slipping) and the work's, the
    /// friction's power on the pair, `-f_t . v_s`.
    fn rates(&self, f_n: f64, out: &mut [f64]) {
        let slipping = self.mode == deorbit_contact::FrictionMode::Slipping && f_n > 0.0;
        out[0] = self.law.stretch_rate.x;
        out[1] = self.law.stretch_rate.y;
        out[2] = if slipping {
            self.slip_velocity.norm()
        } else {
            0.0
        };
        out[3] = -self.law.force.dot(&self.slip_velocity);
    }
}

/// The friction at the pad at one instant (tangent coordinates along the face's tangent axes,
/// [`crate::RunModel::friction_axes`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionAt {
    /// The law's outputs: force on the target, stretch rate, trial force, switch indicator.
    pub law: deorbit_contact::FrictionForce,
    /// The pad's velocity over the face (m/s).
    pub slip_velocity: nalgebra::Vector2<f64>,
    /// The pad's place on the face, from the target's CoM (m).
    pub place: nalgebra::Vector2<f64>,
    /// The anchor: the pad's place less its stretch (m).
    pub anchor: nalgebra::Vector2<f64>,
    /// The friction force on the target (world, N).
    pub world: Vector3<f64>,
    /// What the friction can give in its mode: `mu_s F_n` stuck, `mu_k F_n` slipping (N).
    pub limit: f64,
    /// The mode it was evaluated in.
    pub mode: deorbit_contact::FrictionMode,
}

impl ContactState {
    /// The signed distance from the contact's boundary the engine locates events on, and its
    /// rate: the contact error on an infinite face; on a finite one the smaller of the error
    /// and the face margin (in contact while both are positive).
    pub fn indicator(&self) -> (f64, f64) {
        match self.limiting_edge() {
            Some(_) => (self.face_margin, self.face_margin_rate),
            None => (self.error, self.error_rate),
        }
    }

    /// The face edge when the face margin, not the contact error, bounds the contact (so a
    /// loss here is the pad sliding off at that edge); `None` on an infinite face or when the
    /// error is the smaller.
    pub fn limiting_edge(&self) -> Option<deorbit_contact::FaceEdge> {
        self.face_edge.filter(|_| self.face_margin < self.error)
    }

    /// Where the force acts on the target: the point of its face on the end-effector's line of
    /// action along n (the same line for both bodies, so the pair exerts no net moment).
    pub fn application_point(&self) -> Vector3<f64> {
        self.ee_position + self.normal * self.normal.dot(&(self.target_point - self.ee_position))
    }

    /// The moment about the end-effector's point of the contact force acting at the pad (with
    /// friction; zero without it, where the force is along n through that point): the chaser
    /// feels it through the full end-effector Jacobian.
    pub fn pad_moment(&self) -> Vector3<f64> {
        match self.friction {
            Some(_) => (self.application_point() - self.ee_position).cross(&self.force_vector()),
            None => Vector3::zeros(),
        }
    }

    /// The contact force on the target (world): the normal force and, with friction, the
    /// friction force.
    pub fn force_vector(&self) -> Vector3<f64> {
        match &self.friction {
            None => self.normal * self.force,
            Some(f) => self.normal * self.force + f.world,
        }
    }
}

/// The plant's data beside its compiled model: the dynamics workspace, the step's start state
/// and the stage being evaluated, the orbit frame (it moves when the run re-centres), and what
/// the last right-hand side left for the engine to read (contact, target torque, gravity, the
/// contact error's acceleration). The chaser, end effector, target body, contact law and normal
/// are the run model's, shared.
pub struct Plant {
    run: RunModel,
    layout: TangentLayout,
    pub(crate) dynamics: DynamicsWorkspace,
    /// The orbiting frame and its gravity; `None`: an inertial void (no gravity).
    pub(crate) orbit: Option<OrbitFrame>,
    /// The state at the start of the current step.
    pub(crate) start: PlantState,
    /// The stage state (scratch).
    stage: PlantState,
    force_buf: Vec<f64>,
    ext_buf: Vec<f64>,
    udot: Vec<f64>,
    /// Untangled rate of the last evaluation (for first-same-as-last).
    pub(crate) last_rate: Vec<f64>,
    last_contact: ContactState,
    /// Target control torque of the last evaluation.
    pub(crate) last_target_torque: Vector3<f64>,
    last_error_accel: f64,
    /// The time of the stage being evaluated (set by the caller before [`Plant::rate`]; only
    /// the orbit's reference depends on it).
    pub(crate) time: f64,
    /// Gravity's total force and moment about the world origin at the last evaluation.
    pub(crate) last_gravity: [Vector3<f64>; 2],
}

impl Plant {
    /// Tangent dimension of the plant state.
    pub fn tangent_dim(model: &ChaserModel) -> usize {
        TangentLayout::new(model.nv()).dim()
    }

    /// The plant of `run` starting from `state` (the orbit frame, if any, the model's at t = 0).
    pub fn new(run: &RunModel, state: PlantState) -> Self {
        let chaser = &run.scenario().chaser;
        let (nv, nt) = (chaser.nv(), TangentLayout::of(run.scenario()).dim());
        Self {
            layout: TangentLayout::of(run.scenario()),
            dynamics: DynamicsWorkspace::new(chaser),
            orbit: run.scenario().orbit.as_ref().map(|o| o.frame),
            run: run.clone(),
            stage: state.clone(),
            start: state,
            force_buf: vec![0.0; nv],
            ext_buf: vec![0.0; nv],
            udot: vec![0.0; nv],
            last_rate: vec![0.0; nt],
            last_contact: ContactState::default(),
            last_target_torque: Vector3::zeros(),
            last_error_accel: 0.0,
            time: 0.0,
            last_gravity: [Vector3::zeros(); 2],
        }
    }

    /// The plant's chaser model.
    pub fn chaser(&self) -> &ChaserModel {
        &self.run.scenario().chaser
    }

    /// The end effector.
    pub fn end_effector(&self) -> &EndEffector {
        &self.run.scenario().ee
    }

    /// The target body.
    pub fn target_body(&self) -> &TargetBody {
        &self.run.scenario().target
    }

    /// The attitude the target's PD controller holds: its attitude at t = 0.
    pub(crate) fn target_reference(&self) -> UnitQuaternion<f64> {
        self.run.initial_state().target.attitude
    }

    /// The contact law.
    pub fn contact_law(&self) -> ContactLaw {
        self.run.scenario().contact
    }

    /// The contact state of the last [`Plant::rate`] evaluation.
    pub fn last_contact(&self) -> &ContactState {
        &self.last_contact
    }

    /// The contact error's acceleration at the last evaluation (m/s^2), computed only where the
    /// contact law needs it (Hunt-Crossley damping, in contact; 0 otherwise). The force rate a
    /// measurement reports is taken with the previous stage's value: the acceleration depends
    /// on the command being computed from that measurement.
    pub fn last_error_accel(&self) -> f64 {
        self.last_error_accel
    }

    /// Total momentum of chaser + target at `state`: linear and angular about the world origin.
    pub(crate) fn total_momentum(&mut self, state: &PlantState) -> [f64; 6] {
        let sc = self.run.scenario();
        self.dynamics
            .update_unchecked(&sc.chaser, &state.q, &state.u);
        let m = self.dynamics.momentum(&sc.chaser);
        let (pt, lt) = sc.target.momentum(&state.target);
        let p = m.linear + pt;
        let l = m.angular + m.com.cross(&m.linear) + lt;
        [p.x, p.y, p.z, l.x, l.y, l.z]
    }

    /// `out = start (+) xi` for a frictionless layout ([`Plant::retract_in`]).
    pub fn retract(model: &ChaserModel, start: &PlantState, xi: &[f64], out: &mut PlantState) {
        Self::retract_in(TangentLayout::new(model.nv()), model, start, xi, out);
    }

    /// `out = start (+) xi` in the plant's own layout.
    pub fn retract_own(&self, start: &PlantState, xi: &[f64], out: &mut PlantState) {
        Self::retract_in(self.layout, self.chaser(), start, xi, out);
    }

    /// `out = start (+) xi` in layout `l`.
    pub fn retract_in(
        l: TangentLayout,
        model: &ChaserModel,
        start: &PlantState,
        xi: &[f64],
        out: &mut PlantState,
    ) {
        integrate_configuration(model, &start.q, &xi[l.configuration()], &mut out.q);
        for (k, d) in xi[l.velocity()].iter().enumerate() {
            out.u[k] = start.u[k] + d;
        }
        let v3 = |r: std::ops::Range<usize>| Vector3::from_column_slice(&xi[r]);
        out.target.position = start.target.position + v3(l.target_position());
        out.target.attitude =
            UnitQuaternion::from_scaled_axis(v3(l.target_attitude())) * start.target.attitude;
        out.target.velocity = start.target.velocity + v3(l.target_velocity());
        out.target.angular_velocity =
            start.target.angular_velocity + v3(l.target_angular_velocity());
        for (k, d) in xi[l.impulse()].iter().enumerate() {
            out.impulse[k] = start.impulse[k] + d;
        }
        out.friction.mode = start.friction.mode;
        if l.friction {
            let f = &xi[l.friction()];
            out.friction.stretch = [
                start.friction.stretch[0] + f[0],
                start.friction.stretch[1] + f[1],
            ];
            out.friction.slip_distance = start.friction.slip_distance + f[2];
            out.friction.work = start.friction.work + f[3];
        }
    }

    /// Updates the plant kinematics at `state` and computes the contact state there (the
    /// kinematics only: the workspace's world inertias are left as they were).
    pub fn contact_state(&mut self, state: &PlantState) -> ContactState {
        let (chaser, kin) = (&self.run.scenario().chaser, &mut self.dynamics.kin);
        kin.update_configuration(chaser, &state.q);
        kin.update_velocity(chaser, &state.u);
        self.contact_from_kinematics(&state.target, &state.friction)
    }

    /// The contact error's acceleration at the last evaluated stage (kinematics updated there,
    /// `udot` solved): `d^2/dt^2 n . (r_E - r_t)` with `n` and the target point turning with the
    /// target,
    /// `n . (a_E - a_t) + 2 (omega x n) . (v_E - v_t) + (alpha x n + omega x (omega x n)) . (r_E - r_t)`.
    fn error_acceleration(
        &self,
        target: &TargetState,
        cs: &ContactState,
        acc: &deorbit_contact::TargetAcceleration,
    ) -> f64 {
        let sc = self.run.scenario();
        let a_ee = self
            .dynamics
            .kin
            .ee_acceleration(&sc.chaser, &sc.ee, &self.udot);
        let a_ee = Vector3::new(a_ee[0], a_ee[1], a_ee[2]);
        let a_tp = sc.target.contact_point_acceleration(target, acc);
        let (n, w, alpha) = (cs.normal, target.angular_velocity, acc.angular);
        let wn = w.cross(&n);
        let dv = cs.ee_twist.fixed_rows::<3>(0) - cs.target_point_velocity;
        let dp = cs.ee_position - cs.target_point;
        n.dot(&(a_ee - a_tp)) + 2.0 * wn.dot(&dv) + (alpha.cross(&n) + w.cross(&wn)).dot(&dp)
    }

    /// [`Plant::contact_state`] at the step's start state.
    pub fn contact_state_at_start(&mut self) -> ContactState {
        let (chaser, kin) = (&self.run.scenario().chaser, &mut self.dynamics.kin);
        kin.update_configuration(chaser, &self.start.q);
        kin.update_velocity(chaser, &self.start.u);
        self.contact_from_kinematics(&self.start.target, &self.start.friction)
    }

    fn contact_from_kinematics(&self, target: &TargetState, fr: &FrictionState) -> ContactState {
        let (sc, kin) = (self.run.scenario(), &self.dynamics.kin);
        let (p, _) = kin.ee_position_rotation(&sc.ee);
        let tw = kin.ee_twist(&sc.ee);
        let normal = target.attitude * self.run.contact_normal_body();
        let tp = sc.target.contact_point_world(target);
        let tv = sc.target.contact_point_velocity(target);
        let v_ee = Vector3::new(tw[0], tw[1], tw[2]);
        let error = sc.contact.error(&normal, &p, &tp);
        // d/dt of n . (r_E - r_t) with n turning with the target.
        let error_rate =
            normal.dot(&(v_ee - tv)) + target.angular_velocity.cross(&normal).dot(&(p - tp));
        let (face_margin, face_margin_rate, face_edge) =
            match sc.target.face_margin(target, &p, &v_ee) {
                Some((m, rate, edge)) => (m, rate, Some(edge)),
                None => (f64::INFINITY, 0.0, None),
            };
        // Off a finite face there is nothing to push on.
        let force = if face_margin > 0.0 {
            sc.contact.force(error, error_rate)
        } else {
            0.0
        };
        let mut cs = ContactState {
            error,
            error_rate,
            force,
            normal,
            ee_position: p,
            ee_twist: tw,
            target_point: tp,
            target_point_velocity: tv,
            face_margin,
            face_margin_rate,
            face_edge,
            friction: None,
        };
        if let Some(law) = &sc.contact.friction {
            cs.friction = Some(self.friction_at(law, target, fr, &cs));
        }
        cs
    }

    /// The friction at the pad, the end-effector's point on the face along n
    /// ([`ContactState::application_point`]), carried by the end-effector's body.
    fn friction_at(
        &self,
        law: &deorbit_contact::Friction,
        target: &TargetState,
        fr: &FrictionState,
        cs: &ContactState,
    ) -> FrictionAt {
        let [t1, t2] = self.run.friction_axes();
        let dims = self.run.friction_dims();
        let pad = cs.application_point();
        let tw = &cs.ee_twist;
        let (v_ee, w_ee) = (
            Vector3::new(tw[0], tw[1], tw[2]),
            Vector3::new(tw[3], tw[4], tw[5]),
        );
        // The pad's and the face's material velocities there.
        let arm = pad - target.position;
        let rel = v_ee + w_ee.cross(&(pad - cs.ee_position))
            - target.velocity
            - target.angular_velocity.cross(&arm);
        let inv = target.attitude.inverse();
        let (rel_b, arm_b) = (inv * rel, inv * arm);
        let along = |v: &Vector3<f64>| {
            nalgebra::Vector2::new(t1.dot(v), if dims == 2 { t2.dot(v) } else { 0.0 })
        };
        let (slip_velocity, place) = (along(&rel_b), along(&arm_b));
        let stretch = nalgebra::Vector2::new(fr.stretch[0], fr.stretch[1]);
        let out = law.evaluate(fr.mode, &stretch, &slip_velocity, cs.force);
        FrictionAt {
            law: out,
            slip_velocity,
            place,
            anchor: place - stretch,
            world: target.attitude * (t1 * out.force.x + t2 * out.force.y),
            limit: cs.force.max(0.0)
                * match fr.mode {
                    deorbit_contact::FrictionMode::Stuck => law.mu_s,
                    deorbit_contact::FrictionMode::Slipping => law.mu_k,
                },
            mode: fr.mode,
        }
    }

    /// The tangent rate at offset `xi` from `self.start` under actuator force `q_act` computed by
    /// `actuate(state, contact, dynamics, out)` (continuous control) or held. `dynamics` is the
    /// plant's workspace, updated at the state; `actuate` returns true when it has computed H,
    /// its factor and c there (a controller sharing the plant's model), and the forward dynamics
    /// then reuses them.
    pub fn rate(
        &mut self,
        xi: &[f64],
        out: &mut [f64],
        mut actuate: impl FnMut(
            &PlantState,
            &ContactState,
            &mut DynamicsWorkspace,
            &mut [f64],
        ) -> Result<bool, crate::SimError>,
    ) -> Result<(), crate::SimError> {
        let sc = self.run.scenario();
        let model = &sc.chaser;
        let nv = model.nv();
        let mut stage = std::mem::replace(&mut self.stage, self.start.clone_shallow());
        Self::retract_in(self.layout, model, &self.start, xi, &mut stage);
        self.dynamics.update_unchecked(model, &stage.q, &stage.u);
        let cs = self.contact_from_kinematics(&stage.target, &stage.friction);
        let prepared = actuate(&stage, &cs, &mut self.dynamics, &mut self.force_buf)?;
        // The actuators' external wrench (thrusters at r_C0, wheel torque), for the impulse.
        let (fs, ns) = model.root().base_wrench(&self.force_buf);
        let moment = ns + self.dynamics.kin.base_com.cross(&fs);
        let gravity = self.orbit.map(|frame| {
            let r_ref = frame.reference_at(self.time);
            let (f, m) =
                self.dynamics
                    .add_orbit_gravity(model, &frame, &r_ref.0, &mut self.force_buf);
            (frame, r_ref, f, m)
        });
        // H u_dot + c = Q_act - J_v^T [F_ext; 0].
        self.ext_buf.fill(0.0);
        let f = cs.force_vector();
        self.dynamics
            .add_ee_wrench(model, &sc.ee, &f, &cs.pad_moment(), &mut self.ext_buf);
        for k in 0..nv {
            self.force_buf[k] -= self.ext_buf[k];
        }
        if prepared {
            self.dynamics
                .solve_forward_dynamics(&self.force_buf, &mut self.udot)?;
        } else {
            self.dynamics
                .forward_dynamics(model, &self.force_buf, &mut self.udot)?;
        }
        let mut acc = sc.target.acceleration_at(
            &stage.target,
            &f,
            &cs.application_point(),
            &self.run.initial_state().target.attitude,
        );
        let mut gravity_wrench = [Vector3::zeros(); 2];
        if let Some((frame, r_ref, fc, mc)) = gravity {
            let [tf, tm] = target_gravity(&frame, &r_ref, &sc.target, &stage.target, &mut acc);
            gravity_wrench = [fc + tf, mc + tm];
        }
        self.last_error_accel = if sc.contact.hunt_crossley > 0.0 && cs.error > 0.0 {
            self.error_acceleration(&stage.target, &cs, &acc)
        } else {
            0.0
        };
        // Raw rates, then the dexp^-1 corrections of the rotation parts at offset xi. The
        // target's own attitude controller is an external torque too, and so is gravity.
        let external = [
            fs + gravity_wrench[0],
            moment + acc.control_torque + gravity_wrench[1],
        ];
        self.raw_rate(&stage, &acc, &external, out);
        if let Some(fa) = &cs.friction {
            fa.rates(cs.force, &mut out[self.layout.friction()]);
        }
        self.last_gravity = gravity_wrench;
        self.last_rate.copy_from_slice(out);
        self.tangent_corrections(xi, &stage.target.angular_velocity, out);
        self.last_contact = cs;
        self.last_target_torque = acc.control_torque;
        self.stage = stage;
        Ok(())
    }
}

impl Plant {
    /// The raw (untangled) rate at `stage` into `out`: the chaser's velocities and
    /// accelerations (solved into `udot`), the target's, and the external force and moment
    /// (`external`) whose integral is the impulse.
    fn raw_rate(
        &self,
        stage: &PlantState,
        acc: &deorbit_contact::TargetAcceleration,
        external: &[Vector3<f64>; 2],
        out: &mut [f64],
    ) {
        let l = self.layout;
        out[l.configuration()].copy_from_slice(&stage.u);
        out[l.velocity()].copy_from_slice(&self.udot);
        let put = |out: &mut [f64], r: std::ops::Range<usize>, v: &Vector3<f64>| {
            out[r].copy_from_slice(v.as_slice());
        };
        put(out, l.target_position(), &stage.target.velocity);
        put(out, l.target_attitude(), &stage.target.angular_velocity);
        put(out, l.target_velocity(), &acc.linear);
        put(out, l.target_angular_velocity(), &acc.angular);
        let imp = l.impulse();
        put(out, imp.start..imp.start + 3, &external[0]);
        put(out, imp.start + 3..imp.end, &external[1]);
    }

    /// The `dexp^-1` corrections of the rotation parts of a raw rate at offset `xi` (the free
    /// base's attitude and the target's), in place.
    fn tangent_corrections(&self, xi: &[f64], target_omega: &Vector3<f64>, out: &mut [f64]) {
        if self.chaser().root() == RootJoint::Free {
            let th = Vector3::new(xi[3], xi[4], xi[5]);
            let w = Vector3::new(out[3], out[4], out[5]);
            let r = dexp_inv(&th, &w);
            out[3] = r.x;
            out[4] = r.y;
            out[5] = r.z;
        }
        let l = self.layout;
        let th = Vector3::from_column_slice(&xi[l.target_attitude()]);
        let r = dexp_inv(&th, target_omega);
        out[l.target_attitude()].copy_from_slice(r.as_slice());
    }
}

impl PlantState {
    /// The same state with the world origin moved to the point at `p` moving at `v` (the
    /// chaser's base and the target shifted back by them; a planar chaser and its target in the
    /// plane only, a fixed base not at all).
    pub fn shift_origin(&mut self, root: RootJoint, p: &Vector3<f64>, v: &Vector3<f64>) {
        let n = match root {
            RootJoint::Free => 3,
            RootJoint::Planar => 2,
            RootJoint::Fixed => 0,
        };
        for k in 0..n {
            self.q[k] -= p[k];
            self.u[k] -= v[k];
        }
        let (mut p3, mut v3) = (*p, *v);
        if root == RootJoint::Planar {
            p3.z = 0.0;
            v3.z = 0.0;
        }
        self.target.position -= p3;
        self.target.velocity -= v3;
    }

    /// A clone that reuses no buffers (used only to swap out the stage buffer without
    /// allocating: the vectors are moved back immediately).
    fn clone_shallow(&self) -> PlantState {
        PlantState {
            q: Vec::new(),
            u: Vec::new(),
            target: self.target,
            impulse: self.impulse,
            friction: self.friction,
        }
    }
}
