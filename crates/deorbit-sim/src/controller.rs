//! What drives the plant: the [`Controller`] trait, called with the sensors' [`Measurement`] and
//! writing the generalized actuator force, and its default implementation, the impedance
//! controller of eq. (24), configured from a scenario when it is compiled (module `model`).

use deorbit_control::{
    ControllerConfig, ImpedanceController, ImpedanceDesign, LawSettings, Measurement,
};
use deorbit_dynamics::DynamicsWorkspace;
use deorbit_kinematics::TaskSpace;
use deorbit_planner::ApproachPlan;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::{Scenario, Setting, SimError};

/// What a controller reports with its command, for traces and summaries. A controller without
/// such notions reports zeros.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlReport {
    /// Magnitude of the desired contact force (N), eq. (45).
    pub f_des: f64,
    /// Norm of the position part of the task error (m).
    pub tracking_error: f64,
    /// The contact-trajectory weight `w_c` of eq. (44).
    pub w_c: f64,
    /// Condition estimate of `Lambda^-1`.
    pub condition: f64,
    /// Whether an actuator limit clipped the command.
    pub saturated: bool,
}

/// A controller of the chaser: called with a [`Measurement`] (at every right-hand-side
/// evaluation under continuous control, at each sample under sampled control, its command then
/// held), it writes the generalized actuator force `Q_act` (`[F_s; n_s; tau]`, length `nv`).
pub trait Controller: Send {
    /// Computes the command at measurement `m` into `q_act`.
    fn compute(
        &mut self,
        m: &Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError>;

    /// The same with the plant's dynamics workspace, updated (kinematics) at `m.q`, `m.u`. Used
    /// only when the controller's model is the plant's: an implementation may compute H, its
    /// factor and c *into* `dynamics` and return `true`, and the plant's forward dynamics then
    /// reuses them. The default ignores the workspace.
    fn compute_in_plant(
        &mut self,
        m: &Measurement<'_>,
        dynamics: &mut DynamicsWorkspace,
        q_act: &mut [f64],
    ) -> Result<(ControlReport, bool), SimError> {
        let _ = dynamics;
        Ok((self.compute(m, q_act)?, false))
    }

    /// In orbit, the simulation moved the world origin at time `t` to the point then at world
    /// position `p`, moving at `v` (module `deorbit_dynamics::orbit`): measurements after it are
    /// in the new coordinates. A controller that keeps world positions or an orbit model of its
    /// own moves them likewise; the default keeps nothing.
    fn recentre(&mut self, t: f64, p: &Vector3<f64>, v: &Vector3<f64>) -> Result<(), SimError> {
        let _ = (t, p, v);
        Ok(())
    }
}

fn task_position_error(space: TaskSpace, e: &Vector6<f64>) -> f64 {
    match space {
        TaskSpace::Planar => e.fixed_rows::<2>(0).norm(),
        TaskSpace::Spatial => e.fixed_rows::<3>(0).norm(),
    }
}

fn report(o: &deorbit_control::ControlOutput, space: TaskSpace) -> ControlReport {
    ControlReport {
        f_des: o.f_des,
        tracking_error: task_position_error(space, &o.error),
        w_c: o.weights.1,
        condition: o.condition,
        saturated: o.saturated,
    }
}

impl Controller for ImpedanceController {
    fn compute(
        &mut self,
        m: &Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError> {
        let space = self.config.space;
        let o = ImpedanceController::compute(self, m)?;
        q_act.copy_from_slice(&o.generalized_force);
        Ok(report(o, space))
    }

    fn compute_in_plant(
        &mut self,
        m: &Measurement<'_>,
        dynamics: &mut DynamicsWorkspace,
        q_act: &mut [f64],
    ) -> Result<(ControlReport, bool), SimError> {
        let space = self.config.space;
        let o = self.compute_with(m, dynamics)?;
        q_act.copy_from_slice(&o.generalized_force);
        Ok((report(o, space), true))
    }

    fn recentre(&mut self, t: f64, p: &Vector3<f64>, v: &Vector3<f64>) -> Result<(), SimError> {
        if let Some(frame) = self.config.orbit.as_mut() {
            frame.recentre(t, p, v).map_err(|e| SimError::Diverged {
                time: t,
                what: format!("the controller's orbit after re-centring: {e}").into(),
            })?;
        }
        Ok(())
    }
}

/// The impedance controller's configuration for `scenario` with `design`, its approach planned
/// for the impact velocity `impact` (module `model` calls it once per compiled run).
pub(crate) fn controller_config(
    scenario: &Scenario,
    design: ImpedanceDesign,
    impact: f64,
) -> Result<ControllerConfig, SimError> {
    let (start, start_v) = plan_start(scenario)?;
    // The planned impact velocity is the normal one: along a push at theta to the normal the
    // end-effector arrives at impact / cos(theta).
    let plan = ApproachPlan::new(
        scenario.trajectory.order,
        scenario.trajectory.duration,
        &start,
        &start_v,
        impact / push_cosine_of(scenario),
    )?;
    let ts = &scenario.target_state;
    let rn = scenario.contact_attitude;
    let c = &scenario.controller;
    Ok(ControllerConfig {
        design,
        blend: c.blend.resolve(&design),
        law: LawSettings {
            // The posture holds the initial joints unless a reference is given.
            posture: c.law.posture.clone().map(|mut p| {
                if p.joint_reference.is_empty() {
                    p.joint_reference =
                        scenario.q0[scenario.chaser.root().base_coords()..].to_vec();
                }
                p
            }),
            // With friction the contact force has a tangential part, acting at the pad.
            pad_moment: scenario.contact.friction.is_some(),
            ..c.law.clone()
        },
        orbit: scenario.orbit.as_ref().and_then(|o| o.controller_frame),
        target: target_model(scenario),
        target_reference: ts.attitude,
        natural_length: scenario.contact.natural_length,
        contact_frame: expected_contact_frame(scenario),
        contact_frame_body: ts.attitude.to_rotation_matrix().matrix().transpose() * rn,
        normal_body: scenario.normal_body.normalize(),
        plan,
        space: scenario.space,
    })
}

/// The approach plan's start: the end-effector's pose and velocity relative to the target's
/// contact frame at t = 0 (which turns with the target), per task coordinate; `q0` and `u0` are
/// checked already (module `model`).
fn plan_start(scenario: &Scenario) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let model = &scenario.chaser;
    let rn = scenario.contact_attitude;
    let normal_world = scenario.target_state.attitude * scenario.normal_body.normalize();
    let cos = push_cosine_of(scenario);
    let angle = cos.acos().to_degrees();
    if angle > deorbit_control::MAX_PUSH_ANGLE_DEG + 1e-9 || angle.is_nan() {
        return Err(SimError::invalid(
            Setting::ContactAttitude,
            crate::message![
                format!(
                    "the contact attitude's x-axis (the push direction) {:?} is {angle:.4} deg \
                     from the contact normal {:?} (",
                    rn.column(0).as_slice(),
                    normal_world.as_slice()
                ),
                Setting::TargetNormal,
                format!(
                    "); a push may be at most {} deg off the normal",
                    deorbit_control::MAX_PUSH_ANGLE_DEG
                ),
            ],
        ));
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
    // Where the end-effector touches the face: l0 / cos(theta) short of the contact point
    // along the push direction.
    let rc = scenario.target.contact_point_world(ts)
        - rn.column(0) * (scenario.contact.natural_length / cos);
    let rel_p = rn.transpose() * (p - rc);
    // Relative to the target-fixed point where the end-effector is.
    let rel_v = rn.transpose()
        * (Vector3::new(tw[0], tw[1], tw[2]) - ts.velocity - w_t.cross(&(p - ts.position)));
    let rel_w = rn.transpose() * (Vector3::new(tw[3], tw[4], tw[5]) - w_t);
    Ok(match scenario.space {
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
    })
}

/// The cosine of the angle between the push direction (the contact attitude's x-axis) and the
/// contact normal at t = 0 ([`deorbit_control::push_cosine`]: exactly 1 for an aligned push).
pub fn push_cosine_of(scenario: &Scenario) -> f64 {
    let n = scenario.target_state.attitude * scenario.normal_body.normalize();
    deorbit_control::push_cosine(&scenario.contact_attitude.column(0).into_owned(), &n)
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
