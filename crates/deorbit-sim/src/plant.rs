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
/// the world origin).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TangentLayout {
    /// Chaser velocity coordinates.
    pub nv: usize,
}

impl TangentLayout {
    /// The layout of a chaser with `nv` velocity coordinates.
    pub fn new(nv: usize) -> Self {
        Self { nv }
    }
    /// Tangent dimension.
    pub fn dim(&self) -> usize {
        2 * self.nv + 18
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

    /// The contact force on the target (world).
    pub fn force_vector(&self) -> Vector3<f64> {
        self.normal * self.force
    }
}

/// The plant's data beside its compiled model: the dynamics workspace, the step's start state
/// and the stage being evaluated, the orbit frame (it moves when the run re-centres), and what
/// the last right-hand side left for the engine to read (contact, target torque, gravity, the
/// contact error's acceleration). The chaser, end effector, target body, contact law and normal
/// are the run model's, shared.
pub struct Plant {
    run: RunModel,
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
        let (nv, nt) = (chaser.nv(), Self::tangent_dim(chaser));
        Self {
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

    /// `out = start (+) xi`.
    pub fn retract(model: &ChaserModel, start: &PlantState, xi: &[f64], out: &mut PlantState) {
        let l = TangentLayout::new(model.nv());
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
    }

    /// Updates the plant kinematics at `state` and computes the contact state there (the
    /// kinematics only: the workspace's world inertias are left as they were).
    pub fn contact_state(&mut self, state: &PlantState) -> ContactState {
        let (chaser, kin) = (&self.run.scenario().chaser, &mut self.dynamics.kin);
        kin.update_configuration(chaser, &state.q);
        kin.update_velocity(chaser, &state.u);
        self.contact_from_kinematics(&state.target)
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
        self.contact_from_kinematics(&self.start.target)
    }

    fn contact_from_kinematics(&self, target: &TargetState) -> ContactState {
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
        ContactState {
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
        Self::retract(model, &self.start, xi, &mut stage);
        self.dynamics.update_unchecked(model, &stage.q, &stage.u);
        let cs = self.contact_from_kinematics(&stage.target);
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
            .add_ee_wrench(model, &sc.ee, &f, &Vector3::zeros(), &mut self.ext_buf);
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
        let l = TangentLayout::new(self.chaser().nv());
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
        let l = TangentLayout::new(self.chaser().nv());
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
        }
    }
}
