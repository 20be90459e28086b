//! The impedance control law (24) with the desired-trajectory blend (44), the desired-force blend
//! (45), the target-acceleration estimate for `x_d,c_ddot`, and the actuator mapping (25).
//!
//! **One controller, no switching.** The same gains and the same expression run in free space and
//! in contact; only the measured contact force moves the blend weights.
//!
//! **Blend derivatives.** The paper does not say how to differentiate the blended `x_d`. The
//! default, [`BlendDerivatives::Frozen`], holds the weights constant over the derivative:
//! `x_d_dot = w_f x_d,f_dot + w_c x_d,c_dot` (likewise for the acceleration). The alternative
//! [`BlendDerivatives::WithForceRate`] adds the weight-rate terms from the measured force rate,
//! `x_d_dot += w_c_dot (x_d,c - x_d,f)`, `x_d_ddot += 2 w_c_dot (x_d,c_dot - x_d,f_dot)` (the
//! `w_c_ddot` term needs the force's second derivative and is left out). Because `x_d,f` is planned
//! relative to the target (`docs/paper-notes.md`), `x_d,c - x_d,f` stays of order `v_d (t - T)` and the two
//! choices differ little; the simulator's validation measures by how much.
//!
//! **Moving targets.** The contact frame {n} is fixed to the target (`R_n = R_t R_n,body`) and
//! turns with it; the plan's components are the end-effector's pose relative to that frame. With
//! the target's measured state (CoM `r_t`, `v_t`, attitude, `omega_t`) and the accelerations its
//! model predicts under the measured force (`a_t = F_ext / m_t_hat`; `alpha_t` from eq. (2) with
//! the inertia estimate, the force acting where the end-effector's line of action meets the face,
//! and the gyroscopic term; zero for a target whose attitude is held), a point at `r_c + p`
//! (`p = R_n p_plan`, `r_c` the contact pose's target-fixed origin) has
//!
//! ```text
//! x_d      = r_c + p
//! x_d_dot  = v_t + omega_t x (r_c - r_t + p) + p_dot
//! x_d_ddot = a_t + alpha_t x arm + omega_t x (omega_t x arm) + 2 omega_t x p_dot + p_ddot
//! ```
//!
//! with `arm = r_c - r_t + p`; `x_d,c` is the same with `p = 0`. The attitude reference is
//! `R_d = R_n R(delta_plan)` (`R_n` in contact), with `omega_d = omega_t + R_n E delta_plan_dot`,
//! expressed as Euler angles relative to the task's fixed reference `contact_frame` (the contact
//! frame expected at contact): `delta_d_dot = E^-1 R_ref^T omega_d` and `delta_d_ddot = E^-1
//! (R_ref^T alpha_d - E_dot delta_d_dot)`. For a target that does not rotate all of this reduces
//! to the plan plus the target's translation.

use deorbit_contact::{TargetBody, TargetState};
use deorbit_dynamics::{DynamicsWorkspace, OperationalSpace};
use deorbit_kinematics::euler::{
    euler_from_rotation, euler_rate_inverse, euler_rate_matrix, euler_rate_matrix_dot,
    rotation_from_euler,
};
use deorbit_kinematics::{ChaserModel, EndEffector, TaskSpace};
use deorbit_planner::ApproachPlan;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector6};

use crate::{ControlError, ImpedanceDesign, PostureControl};

/// Default blend parameters as a fraction of the steady contact force ([`BlendParams::for_design`]).
pub const BLEND_FRACTION: f64 = 1e-6;

/// The blend parameters of (44)-(45). `docs/paper-notes.md`: `a1 = 1 / a2` so the trajectory weights sum to
/// one exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendParams {
    /// `a` of eq. (45) (N).
    pub a: f64,
    /// `a2` of eq. (44) (N); `a1 = 1 / a2`.
    pub a2: f64,
}

impl BlendParams {
    /// Both parameters at [`BLEND_FRACTION`] of the steady contact force
    /// `F_ss = F_d k_e / (k_d + k_e)`: small against the force that holds contact (`docs/paper-notes.md`).
    ///
    /// In contact the leftover weight `w_f = a2 / (|F| + a2)` multiplies `x_d,f - x_d,c`, which
    /// grows as `v_d (t - T)` while `x_d,f` keeps advancing, so the contact error drifts from (46)
    /// by about `(a2 / F_ss) v_d (t - T)`, i.e. `(a2 / F_ss) zeta_c omega_nc (t - T)` of `e_ss`.
    /// Two choices that look natural fail: `a2 = 1e-4 F_d` (with a soft wrist, `k_e << k_d`,
    /// `F_ss` is far below `F_d`), and `a2 = 1e-4 F_ss` (a 200 s contact phase of a well damped
    /// design drifts by 2%). `1e-6 F_ss` keeps the drift below 5e-4 `e_ss` over the whole
    /// parameter space of the property sweeps and over a 10-minute push.
    pub fn for_design(design: &crate::ImpedanceDesign) -> Self {
        let f_ss = design.steady_force();
        Self {
            a: BLEND_FRACTION * f_ss,
            a2: BLEND_FRACTION * f_ss,
        }
    }

    /// Trajectory weights `(w_f, w_c)` of eq. (44) with `a1 = 1/a2`: `w_c = |F| / (|F| + a2)`,
    /// `w_f = 1 / (1 + a1 |F|) = 1 - w_c`.
    #[inline]
    pub fn weights(&self, force: f64) -> (f64, f64) {
        let wc = force / (force + self.a2);
        (1.0 - wc, wc)
    }

    /// `d w_c / d|F|`.
    #[inline]
    pub fn weight_slope(&self, force: f64) -> f64 {
        self.a2 / ((force + self.a2) * (force + self.a2))
    }

    /// The desired force of eq. (45): `F_d |F| / (|F| + a)`.
    #[inline]
    pub fn desired_force(&self, f_d: f64, force: f64) -> f64 {
        f_d * force / (force + self.a)
    }
}

/// How the blend's time derivatives are formed (module docs); `design.blend_derivatives =
/// "frozen"` or `"force_rate"` in a scenario file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum BlendDerivatives {
    /// Weights frozen over the derivative (default).
    #[default]
    Frozen,
    /// Include the weight-rate terms from the measured force rate.
    #[cfg_attr(feature = "serde", serde(rename = "force_rate"))]
    WithForceRate,
}

/// Optional actuator limits; outputs beyond them are clipped and reported.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorLimits {
    /// Largest joint torque magnitude (N m or N), per joint.
    pub joint_torque: Option<f64>,
    /// Largest thruster force per axis (N).
    pub base_force: Option<f64>,
    /// Largest reaction-wheel torque per axis (N m).
    pub base_torque: Option<f64>,
}

/// The law's settings beyond its gains and frames: what a scenario's `[controller]` section
/// sets and the compiled run hands to the law as it is (a new setting of the law is a field
/// here, read in this file, and a key of the scenario file).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LawSettings {
    /// Blend-derivative handling.
    pub derivatives: BlendDerivatives,
    /// Actuator limits.
    pub limits: ActuatorLimits,
    /// Force-sensor deadband (N) for the blends (44)-(45): they see `max(|F_ext| - deadband, 0)`.
    /// 0 (default) is the paper's law. A deadband of a few noise standard deviations keeps sensor
    /// noise from moving `x_d` in free space; it is continuous, so nothing switches.
    pub force_deadband: f64,
    /// Null-space posture control (`None`: the paper's law, `Q_act = J_v^T F_act`).
    pub posture: Option<PostureControl>,
    /// The measured contact force acts at the pad, the end-effector point's projection on the
    /// face along n, not at the end-effector's point: the law then cancels its moment about
    /// that point, `(r_pad - r_E) x F_ext`, as it cancels the force (a friction force's moment
    /// would otherwise turn the wrist and, through the arm's inertia, move the pad). Without
    /// friction the force is along n and the moment zero; `false` (the default) leaves it out.
    pub pad_moment: bool,
}

impl LawSettings {
    /// Checks the settings for a chaser of `joints` joints: the posture gains and the deadband.
    pub fn validate(&self, joints: usize) -> Result<(), ControlError> {
        if let Some(p) = &self.posture {
            p.validate(joints)?;
        }
        if !(self.force_deadband.is_finite() && self.force_deadband >= 0.0) {
            return Err(ControlError::InvalidParameter {
                name: "force deadband",
                value: self.force_deadband,
                reason: "must be finite and non-negative",
            });
        }
        Ok(())
    }
}

/// Everything the controller is configured with (its own model is passed to
/// [`ImpedanceController::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The designed gains.
    pub design: ImpedanceDesign,
    /// Blend parameters.
    pub blend: BlendParams,
    /// Deadband, derivatives, limits and posture.
    pub law: LawSettings,
    /// The controller's model of the target (module docs, "Moving targets"): its mass and
    /// inertia estimates, its attitude behaviour and the contact point on it (body frame). It
    /// gives the target's accelerations under the measured contact force, for the acceleration
    /// of `x_d,c` (and of the target-relative `x_d,f`).
    pub target: TargetBody,
    /// Attitude the target's PD attitude controller holds, if the model says it has one.
    pub target_reference: UnitQuaternion<f64>,
    /// Natural length `l0` of the wrist spring (m), known to the controller.
    pub natural_length: f64,
    /// The task's fixed reference attitude (world): the contact frame {n} expected at contact.
    /// The task attitude is measured relative to it (`docs/conventions.md`), and its x-axis is the normal
    /// at contact for a target that does not rotate.
    pub contact_frame: Matrix3<f64>,
    /// The contact frame {n} in the target's body axes: at target attitude `R_t` the frame is
    /// `R_t contact_frame_body`, turning with the target. Its x-axis is the push direction `d`.
    pub contact_frame_body: Matrix3<f64>,
    /// The face's normal `n` in the target's body axes (unit). The push direction may lie at an
    /// angle `theta` to it, at most [`MAX_PUSH_ANGLE_DEG`]: then the law asks `F_d / cos(theta)`
    /// along `d`, so that the force along `n` is the design's `F_d`, and the plan ends where the
    /// end-effector touches the face (`l0 / cos(theta)` short of it along `d`).
    pub normal_body: Vector3<f64>,
    /// The approach plan (relative to the target's contact frame).
    pub plan: ApproachPlan,
    /// Task space.
    pub space: TaskSpace,
    /// The controller's knowledge of the orbit (`None`: none, the law as in an inertial void).
    /// With it, the gravity of the orbiting frame is part of the bias the law cancels: `c` is
    /// replaced by `c - Q_g(q, t)` (the generalized gravity on its own chaser model), and the
    /// target model's accelerations include the gravity at its measured position (and, for a
    /// target held in LVLH, the frame's angular acceleration).
    pub orbit: Option<deorbit_dynamics::OrbitFrame>,
}

/// The cosine of the angle between the unit push direction `d` and the unit normal `n`:
/// exactly 1 when they agree within 1e-9 rad.
pub fn push_cosine(d: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
    if d.cross(n).norm() <= 1e-9 && d.dot(n) > 0.0 {
        1.0
    } else {
        d.dot(n).clamp(-1.0, 1.0)
    }
}

/// The largest angle between the push direction and the face's normal (deg): beyond it the
/// tangential force a push asks (`F_d tan(theta)`) would exceed its normal force.
pub const MAX_PUSH_ANGLE_DEG: f64 = 45.0;

impl ControllerConfig {
    /// The cosine of the angle between the push direction and the face's normal: exactly 1
    /// when they agree within 1e-9 rad (an aligned push, the paper's, whose law then takes the
    /// push direction as the normal, as it always did).
    pub fn push_cosine(&self) -> f64 {
        push_cosine(
            &self.contact_frame_body.column(0).into_owned(),
            &self.normal_body,
        )
    }

    /// Checks the configuration for a chaser of `joints` joints: the plan's dimension, the
    /// target model, the posture gains, the deadband, the blends and the frames.
    pub fn validate(&self, joints: usize) -> Result<(), ControlError> {
        let m = self.space.dim();
        if self.plan.components.len() != m {
            return Err(ControlError::Dimension {
                what: "approach plan components",
                expected: m,
                got: self.plan.components.len(),
            });
        }
        self.target.validate()?;
        self.law.validate(joints)?;
        for (name, v) in [("blend a", self.blend.a), ("blend a2", self.blend.a2)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be positive and finite",
                });
            }
        }
        for (name, r) in [
            ("contact frame determinant", &self.contact_frame),
            ("body contact frame determinant", &self.contact_frame_body),
        ] {
            if (r.transpose() * r - Matrix3::identity()).norm() > 1e-9
                || (r.determinant() - 1.0).abs() > 1e-9
            {
                return Err(ControlError::InvalidParameter {
                    name,
                    value: r.determinant(),
                    reason: "must be a rotation matrix",
                });
            }
        }
        let norm = self.normal_body.norm();
        if (norm - 1.0).abs() > 1e-9 || norm.is_nan() {
            return Err(ControlError::InvalidParameter {
                name: "contact normal (body) length",
                value: norm,
                reason: "must be a unit vector",
            });
        }
        let angle = self.push_cosine().acos().to_degrees();
        if angle > MAX_PUSH_ANGLE_DEG + 1e-9 || angle.is_nan() {
            return Err(ControlError::InvalidParameter {
                name: "push angle (deg) between the contact frame's x-axis and the normal",
                value: angle,
                reason: "must be at most 45 degrees",
            });
        }
        Ok(())
    }
}

/// The controller's inputs at one instant: its sensors.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// Time (s).
    pub t: f64,
    /// Chaser configuration.
    pub q: &'a [f64],
    /// Chaser velocity.
    pub u: &'a [f64],
    /// Measured end-effector position and rotation (world); `None`: computed from `q` with the
    /// controller's model.
    pub ee_pose: Option<(Vector3<f64>, Matrix3<f64>)>,
    /// Measured end-effector twist `[v; omega]` (world); `None`: computed from `(q, u)`.
    pub ee_twist: Option<Vector6<f64>>,
    /// Measured contact force on the target (world).
    pub f_ext: Vector3<f64>,
    /// Its time derivative (used only with [`BlendDerivatives::WithForceRate`]).
    pub f_ext_rate: Vector3<f64>,
    /// The target's measured state: CoM position and velocity, attitude and angular velocity
    /// (world). Its accelerations come from the controller's target model.
    pub target: TargetState,
}

/// The controller's outputs at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlOutput {
    /// Generalized actuator force `Q_act = J_v^T F_act` (= `[F_s; n_s; tau]`, eq. 25), nv.
    pub generalized_force: Vec<f64>,
    /// The end-effector wrench `F_act` of eq. (24) (task dims).
    pub f_act: Vector6<f64>,
    /// Task error `e = x - x_d` (eq. 22).
    pub error: Vector6<f64>,
    /// Its rate.
    pub error_rate: Vector6<f64>,
    /// Desired task coordinates `x_d` (eq. 44).
    pub desired: Vector6<f64>,
    /// `x_d_dot` as used by the law.
    pub desired_rate: Vector6<f64>,
    /// `x_d_ddot` as used by the law.
    pub desired_acceleration: Vector6<f64>,
    /// Magnitude of the desired force of eq. (45).
    pub f_des: f64,
    /// Trajectory weights `(w_f, w_c)`.
    pub weights: (f64, f64),
    /// Whether any actuator limit clipped the output.
    pub saturated: bool,
    /// Condition estimate of `Lambda^-1`.
    pub condition: f64,
}

/// The target's attitude matrix and contact frame at one attitude (a cache: a target whose
/// attitude is held does not need them recomputed).
#[derive(Clone, Copy, Debug, Default)]
struct TargetFrame {
    attitude: Option<UnitQuaternion<f64>>,
    body: Matrix3<f64>,
    reference: Matrix3<f64>,
    rt: Matrix3<f64>,
    rn: Matrix3<f64>,
    /// Angle of `rn` about z relative to the task reference (planar task).
    planar_angle: f64,
}

/// A reference's value, rate and acceleration (three components each).
type Kinematic3 = [Vector3<f64>; 3];

/// The impedance controller (24), holding its own model of the chaser.
pub struct ImpedanceController {
    /// Configuration.
    pub config: ControllerConfig,
    model: ChaserModel,
    ee: EndEffector,
    dynamics: DynamicsWorkspace,
    opspace: OperationalSpace,
    posture_force: Vec<f64>,
    plan_x: [f64; 6],
    plan_v: [f64; 6],
    plan_a: [f64; 6],
    frame: TargetFrame,
    out: ControlOutput,
    gravity: Vec<f64>,
    saved_bias: Vec<f64>,
}

impl ImpedanceController {
    /// A controller with its own chaser model `model` (possibly different from the plant) and
    /// end-effector `ee`.
    pub fn new(
        config: ControllerConfig,
        model: ChaserModel,
        ee: EndEffector,
    ) -> Result<Self, ControlError> {
        config.validate(model.num_joints())?;
        let nv = model.nv();
        Ok(Self {
            dynamics: DynamicsWorkspace::new(&model),
            opspace: OperationalSpace::new(&model, config.space),
            posture_force: vec![0.0; nv],
            plan_x: [0.0; 6],
            plan_v: [0.0; 6],
            plan_a: [0.0; 6],
            frame: TargetFrame::default(),
            gravity: vec![0.0; nv],
            saved_bias: vec![0.0; nv],
            out: ControlOutput {
                generalized_force: vec![0.0; nv],
                f_act: Vector6::zeros(),
                error: Vector6::zeros(),
                error_rate: Vector6::zeros(),
                desired: Vector6::zeros(),
                desired_rate: Vector6::zeros(),
                desired_acceleration: Vector6::zeros(),
                f_des: 0.0,
                weights: (1.0, 0.0),
                saturated: false,
                condition: 1.0,
            },
            config,
            model,
            ee,
        })
    }

    /// The controller's chaser model.
    pub fn model(&self) -> &ChaserModel {
        &self.model
    }

    /// The controller's dynamics workspace (valid after [`ImpedanceController::compute`]).
    pub fn dynamics(&self) -> &DynamicsWorkspace {
        &self.dynamics
    }

    /// The operational-space quantities of the last evaluation (W's condition, J_v, ...).
    pub fn operational_space(&self) -> &OperationalSpace {
        &self.opspace
    }

    /// Task-space vector of a world force along the task rows (planar: `(F_x, F_y, 0)`).
    fn task_force(&self, f: &Vector3<f64>) -> Vector6<f64> {
        match self.config.space {
            TaskSpace::Planar => Vector6::new(f.x, f.y, 0.0, 0.0, 0.0, 0.0),
            TaskSpace::Spatial => Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0),
        }
    }

    /// Desired task coordinates `x_d,f` (the relative plan composed with the target's motion)
    /// and `x_d,c`, with their first two derivatives, for the end-effector at `ee_position`.
    fn references(
        &mut self,
        m: &Measurement<'_>,
        ee_position: &Vector3<f64>,
    ) -> Result<[[Vector6<f64>; 3]; 2], ControlError> {
        let cfg = &self.config;
        cfg.plan
            .sample_into(m.t, &mut self.plan_x, &mut self.plan_v, &mut self.plan_a);
        self.update_frame(&m.target.attitude);
        let (positions, acc) = self.position_references(m, ee_position);
        let (free_att, contact_att) = self.attitude_references(&m.target.angular_velocity, &acc)?;
        let cfg = &self.config;
        let dim = cfg.space.dim();
        let planar = cfg.space == TaskSpace::Planar;
        let (att, na) = if planar { (2, 1) } else { (3, 3) };
        let mut free = [Vector6::zeros(); 3];
        let mut contact = [Vector6::zeros(); 3];
        for d in 0..3 {
            for k in 0..att {
                free[d][k] = positions[0][d][k];
                contact[d][k] = positions[1][d][k];
            }
            for k in 0..na {
                free[d][att + k] = free_att[d][k];
                contact[d][att + k] = contact_att[d][k];
            }
        }
        debug_assert_eq!(att + na, dim);
        Ok([free, contact])
    }

    /// The contact frame at the target's attitude `q` (recomputed only when the attitude, or
    /// the configured frames, change).
    fn update_frame(&mut self, q: &UnitQuaternion<f64>) {
        let cfg = &self.config;
        let frame = &mut self.frame;
        // (`config` is public: the key includes the frames it holds.)
        if frame.attitude != Some(*q)
            || frame.body != cfg.contact_frame_body
            || frame.reference != cfg.contact_frame
        {
            let rt = *q.to_rotation_matrix().matrix();
            let rn = rt * cfg.contact_frame_body;
            let r = cfg.contact_frame.transpose() * rn;
            *frame = TargetFrame {
                attitude: Some(*q),
                body: cfg.contact_frame_body,
                reference: cfg.contact_frame,
                rt,
                rn,
                planar_angle: r[(1, 0)].atan2(r[(0, 0)]),
            };
        }
    }

    /// The position references `[x_d,f; x_d,c]` (each position, velocity, acceleration; world),
    /// and the target's accelerations they were taken with: the target's under the measured
    /// force, acting where the end-effector's line of action meets the face (as in the plant).
    fn position_references(
        &self,
        m: &Measurement<'_>,
        ee_position: &Vector3<f64>,
    ) -> ([Kinematic3; 2], deorbit_contact::TargetAcceleration) {
        let cfg = &self.config;
        let ts = &m.target;
        let (rt, rn) = (self.frame.rt, self.frame.rn);
        let cos = cfg.push_cosine();
        let n = if cos == 1.0 {
            rn.column(0).into_owned()
        } else {
            rt * cfg.normal_body
        };
        let tp = ts.position + rt * cfg.target.contact_point;
        let app = ee_position + n * n.dot(&(tp - ee_position));
        let mut acc = cfg
            .target
            .acceleration_at(ts, &m.f_ext, &app, &cfg.target_reference);
        if let Some(frame) = &cfg.orbit {
            let r_ref = frame.reference_at(m.t);
            deorbit_contact::target_gravity(frame, &r_ref, &cfg.target, ts, &mut acc);
        }
        let (w, al) = (ts.angular_velocity, acc.angular);
        // The contact pose's origin, where the end-effector touches the face: l0 / cos(theta)
        // short of the target's point along the push direction (l0 along n when they agree). A
        // target-fixed point, so its velocity and acceleration are those of the rigid body there.
        let rc = tp - rn.column(0) * (cfg.natural_length / cos);
        let dim_pos = if cfg.space == TaskSpace::Planar { 2 } else { 3 };
        let rel = |p: &[f64; 6]| {
            let mut v = Vector3::zeros();
            for k in 0..dim_pos {
                v[k] = p[k];
            }
            rn * v
        };
        let (p, pd, pdd) = (rel(&self.plan_x), rel(&self.plan_v), rel(&self.plan_a));
        // A point `rc + p` moving by `pd`, `pdd` relative to the rotating frame.
        let point = |p: Vector3<f64>, pd: Vector3<f64>, pdd: Vector3<f64>| {
            let arm = rc - ts.position + p;
            [
                rc + p,
                ts.velocity + w.cross(&arm) + pd,
                acc.linear + al.cross(&arm) + w.cross(&w.cross(&arm)) + w.cross(&pd) * 2.0 + pdd,
            ]
        };
        let zero = Vector3::zeros();
        ([point(p, pd, pdd), point(zero, zero, zero)], acc)
    }

    /// The attitude references of `x_d,f` and `x_d,c` (task attitude coordinates, their rates
    /// and accelerations) for a target turning at `w` with the accelerations `acc`.
    fn attitude_references(
        &self,
        w: &Vector3<f64>,
        acc: &deorbit_contact::TargetAcceleration,
    ) -> Result<(Kinematic3, Kinematic3), ControlError> {
        let al = acc.angular;
        let (px, pv, pa) = (&self.plan_x, &self.plan_v, &self.plan_a);
        if self.config.space == TaskSpace::Planar {
            let th = self.frame.planar_angle;
            return Ok((
                [
                    Vector3::new(th + px[2], 0.0, 0.0),
                    Vector3::new(w.z + pv[2], 0.0, 0.0),
                    Vector3::new(al.z + pa[2], 0.0, 0.0),
                ],
                [
                    Vector3::new(th, 0.0, 0.0),
                    Vector3::new(w.z, 0.0, 0.0),
                    Vector3::new(al.z, 0.0, 0.0),
                ],
            ));
        }
        let rn = self.frame.rn;
        let reference = &self.config.contact_frame;
        let v3 = |p: &[f64; 6]| Vector3::new(p[3], p[4], p[5]);
        let (dp, dpd, dpdd) = (v3(px), v3(pv), v3(pa));
        // R_d = R_n R(delta_p): omega_d = omega_t + R_n E delta_p_dot, and its rate.
        let wp = rn * (euler_rate_matrix(&dp) * dpd);
        let rd = rn * rotation_from_euler(&dp).matrix();
        let ad = al
            + w.cross(&wp)
            + rn * (euler_rate_matrix(&dp) * dpdd + euler_rate_matrix_dot(&dp, &dpd) * dpd);
        Ok((
            attitude_task(reference, &rd, &(w + wp), &ad)?,
            attitude_task(reference, &rn, w, &al)?,
        ))
    }

    /// Evaluates the law at measurement `m`.
    pub fn compute(&mut self, m: &Measurement<'_>) -> Result<&ControlOutput, ControlError> {
        self.dynamics.update(&self.model, m.q, m.u)?;
        self.prepare(None, m.t)?;
        self.finish(m)
    }

    /// Evaluates the law with a dynamics workspace the caller owns, already updated (kinematics)
    /// at `m.q`, `m.u` **for the controller's own model** (e.g. the plant's workspace when the
    /// controller's model is the plant's). The mass matrix, its factor and the bias are computed
    /// into `dynamics`, so the caller can reuse them for the forward dynamics at that state
    /// ([`DynamicsWorkspace::solve_forward_dynamics`]); the result is the same as
    /// [`ImpedanceController::compute`]'s. The controller's own workspace is not touched.
    pub fn compute_with(
        &mut self,
        m: &Measurement<'_>,
        dynamics: &mut DynamicsWorkspace,
    ) -> Result<&ControlOutput, ControlError> {
        self.prepare(Some(dynamics), m.t)?;
        self.finish(m)
    }

    /// H, its factor, c, the operational-space quantities and `H^-1 c` at the updated state.
    fn prepare(
        &mut self,
        external: Option<&mut DynamicsWorkspace>,
        t: f64,
    ) -> Result<(), ControlError> {
        let model = &self.model;
        let dy = match external {
            Some(d) => d,
            None => &mut self.dynamics,
        };
        dy.compute_mass_matrix(model);
        dy.factorize(model)?;
        dy.compute_bias(model);
        let Some(frame) = &self.config.orbit else {
            // H^-1 c comes from the same solve as H^-1 J^T.
            self.opspace
                .compute(model, dy, &self.ee, &self.config.contact_frame)?;
            return Ok(());
        };
        // The law cancels c - Q_g; the workspace's c is restored after (the plant may reuse it).
        let r_ref = frame.reference_at(t).0;
        self.gravity.fill(0.0);
        dy.add_orbit_gravity(model, frame, &r_ref, &mut self.gravity);
        self.saved_bias.copy_from_slice(&dy.c);
        for (c, g) in dy.c.iter_mut().zip(&self.gravity) {
            *c -= g;
        }
        let done = self
            .opspace
            .compute(model, dy, &self.ee, &self.config.contact_frame);
        dy.c.copy_from_slice(&self.saved_bias);
        done?;
        Ok(())
    }

    /// The law from the prepared quantities.
    fn finish(&mut self, m: &Measurement<'_>) -> Result<&ControlOutput, ControlError> {
        let dim = self.config.space.dim();
        let (x, x_dot) = self.task_state(m)?;
        let drift = self.drift();
        let fmag = (m.f_ext.norm() - self.config.law.force_deadband).max(0.0);
        let blended = self.blended_references(m, fmag, &x)?;
        let [xd, xd_dot, xd_ddot] = blended.x_d;
        let e = x - xd;
        let e_dot = x_dot - xd_dot;
        // Eq. (45) along n, eq. (40).
        // The push direction at the measured target attitude (`references` updated the frame),
        // asked F_d / cos(theta) so that the force along the normal is F_d.
        let cfg = &self.config;
        let d = self.frame.rn.column(0).into_owned();
        let f_des = cfg.blend.desired_force(cfg.design.params.f_d, fmag);
        let f_des_task = self.task_force(&(d * (f_des / cfg.push_cosine())));
        let f_ext_task = self.task_force(&m.f_ext);
        let d = &cfg.design;
        // Eq. (24): F_act = F_ext + W^-1 [M^-1 (F_des - F_ext - B e_dot - K e) + x_d_ddot + J_r H^-1 c - J_r_dot z_dot].
        let mut y =
            (f_des_task - f_ext_task - e_dot * d.b_d - e * d.params.k_d) / d.m_d + xd_ddot + drift;
        for k in dim..6 {
            y[k] = 0.0;
        }
        self.opspace.apply_w_inverse(&mut y);
        let mut f_act = f_ext_task + y;
        if self.config.law.pad_moment {
            self.add_pad_moment(m, &mut f_act);
        }
        self.generalized_force(&f_act);
        if self.config.law.posture.is_some() {
            self.add_posture(m);
        }
        let cfg = &self.config;
        let saturated = saturate(
            &self.model,
            &cfg.law.limits,
            &mut self.out.generalized_force,
        );
        self.out.f_act = f_act;
        self.out.error = e;
        self.out.error_rate = e_dot;
        self.out.desired = xd;
        self.out.desired_rate = xd_dot;
        self.out.desired_acceleration = xd_ddot;
        self.out.f_des = f_des;
        self.out.weights = blended.weights;
        self.out.saturated = saturated;
        self.out.condition = self.opspace.condition;
        Ok(&self.out)
    }

    /// Adds the measured force's moment about the end-effector's point, acting at the pad
    /// ([`LawSettings::pad_moment`]), to the wrench rows of `f_act`.
    fn add_pad_moment(&self, m: &Measurement<'_>, f_act: &mut Vector6<f64>) {
        let cfg = &self.config;
        let ee = m.ee_pose.map_or(self.opspace.position, |(p, _)| p);
        let n = self.frame.rt * cfg.normal_body;
        let tp = m.target.position + self.frame.rt * cfg.target.contact_point;
        let moment = (n * n.dot(&(tp - ee))).cross(&m.f_ext);
        match cfg.space {
            TaskSpace::Planar => f_act[2] += moment.z,
            TaskSpace::Spatial => {
                for k in 0..3 {
                    f_act[3 + k] += moment[k];
                }
            }
        }
    }

    /// The task state `(x, x_dot)`: from the model, or from the measured pose and twist when
    /// the measurement gives them.
    fn task_state(
        &self,
        m: &Measurement<'_>,
    ) -> Result<(Vector6<f64>, Vector6<f64>), ControlError> {
        let os = &self.opspace;
        if m.ee_pose.is_none() && m.ee_twist.is_none() {
            return Ok((os.task.x, os.task.x_dot));
        }
        let (p, r) = m.ee_pose.unwrap_or((os.position, os.rotation));
        let tw = m.ee_twist.unwrap_or(os.twist);
        measured_task(self.config.space, &p, &r, &self.config.contact_frame, &tw)
    }

    /// `J_r H^-1 c - J_r_dot z_dot`.
    fn drift(&self) -> Vector6<f64> {
        let os = &self.opspace;
        let dim = self.config.space.dim();
        let mut drift = Vector6::zeros();
        for c in 0..self.model.nv() {
            let col = os.jr.col_as_slice(c);
            let hc = os.hinv_c[c];
            for r in 0..dim {
                drift[r] += col[r] * hc;
            }
        }
        for r in 0..dim {
            drift[r] -= os.task.bias[r];
        }
        drift
    }

    /// The blended reference `x_d` of eq. (44) with its rate and acceleration, at the blend's
    /// force magnitude `fmag`, for the task state `x`.
    fn blended_references(
        &mut self,
        m: &Measurement<'_>,
        fmag: f64,
        x: &Vector6<f64>,
    ) -> Result<Blended, ControlError> {
        let ee_position = m.ee_pose.map_or(self.opspace.position, |(p, _)| p);
        let [mut free, mut contact] = self.references(m, &ee_position)?;
        // Angles that wrap (the planar angle; roll and yaw) are taken within half a turn of the
        // measured ones, so a task attitude that turns through +-pi (a target held in LVLH
        // turns once per orbit) has a continuous error. A no-op for errors below pi.
        let wrapping: &[usize] = match self.config.space {
            TaskSpace::Planar => &[2],
            TaskSpace::Spatial => &[3, 5],
        };
        for &k in wrapping {
            free[0][k] = unwrap_near(free[0][k], x[k]);
            contact[0][k] = unwrap_near(contact[0][k], x[k]);
        }
        let cfg = &self.config;
        let (wf, wc) = cfg.blend.weights(fmag);
        let mut xd = free[0] * wf + contact[0] * wc;
        let mut xd_dot = free[1] * wf + contact[1] * wc;
        let mut xd_ddot = free[2] * wf + contact[2] * wc;
        if cfg.law.derivatives == BlendDerivatives::WithForceRate && fmag > 0.0 {
            let fdot = m.f_ext.dot(&m.f_ext_rate) / fmag;
            let wc_dot = cfg.blend.weight_slope(fmag) * fdot;
            xd_dot += (contact[0] - free[0]) * wc_dot;
            xd_ddot += (contact[1] - free[1]) * (2.0 * wc_dot);
        }
        for k in cfg.space.dim()..6 {
            xd[k] = 0.0;
            xd_dot[k] = 0.0;
            xd_ddot[k] = 0.0;
        }
        Ok(Blended {
            x_d: [xd, xd_dot, xd_ddot],
            weights: (wf, wc),
        })
    }

    /// Eq. (25) in the velocity form (J_q = I): `Q_act = J_v^T F_act`, into the output.
    fn generalized_force(&mut self, f_act: &Vector6<f64>) {
        let rows = self.config.space.twist_rows();
        let os = &self.opspace;
        let q_act = &mut self.out.generalized_force;
        for (c, q) in q_act.iter_mut().enumerate() {
            let col = os.jv.col_as_slice(c);
            let mut s = 0.0;
            for (a, &ra) in rows.iter().enumerate() {
                s += col[ra] * f_act[a];
            }
            *q = s;
        }
    }

    /// The null-space posture term: `Q_act += Q_0 - J^T Lambda (J H^-1 Q_0)`, with `Q_0` the
    /// base damping (towards the target's velocity) and the joints' springs and dampers.
    fn add_posture(&mut self, m: &Measurement<'_>) {
        let Some(p) = &self.config.law.posture else {
            return;
        };
        let model = &self.model;
        let (nv, dim) = (model.nv(), self.config.space.dim());
        let rows = self.config.space.twist_rows();
        let nb = model.root().base_dofs();
        let nbq = model.root().base_coords();
        let q0 = &mut self.posture_force;
        q0.fill(0.0);
        let lin = if nb == 6 { 3 } else { nb.min(2) };
        for k in 0..lin {
            q0[k] = p.base_velocity_damping * (m.target.velocity[k] - m.u[k]);
        }
        for k in lin..nb {
            q0[k] = -p.base_angular_damping * m.u[k];
        }
        for j in 0..model.num_joints() {
            let r = p.joint_reference.get(j).copied().unwrap_or(m.q[nbq + j]);
            q0[nb + j] =
                p.joint_stiffness[j] * (r - m.q[nbq + j]) - p.joint_damping[j] * m.u[nb + j];
        }
        let mut y = Vector6::zeros();
        for a in 0..dim {
            y[a] = (0..nv).map(|c| self.opspace.hinv_jt[(c, a)] * q0[c]).sum();
        }
        self.opspace.apply_lambda(&mut y);
        let os = &self.opspace;
        let q_act = &mut self.out.generalized_force;
        for c in 0..nv {
            let col = os.jv.col_as_slice(c);
            let mut s = q0[c];
            for (a, &ra) in rows.iter().enumerate() {
                s -= col[ra] * y[a];
            }
            q_act[c] += s;
        }
    }
}

/// The blended reference of eq. (44): `x_d`, its rate and acceleration, and the weights
/// `(w_f, w_c)`.
struct Blended {
    x_d: [Vector6<f64>; 3],
    weights: (f64, f64),
}

/// `angle` plus the whole turns that bring it within half a turn of `near` (itself when it is
/// already: `round` gives 0 and the sum is exact).
fn unwrap_near(angle: f64, near: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let turns = ((near - angle) / tau).round();
    if turns == 0.0 {
        angle
    } else {
        angle + turns * tau
    }
}

/// Task coordinates and rates from a measured pose and twist (no Jacobian needed).
fn measured_task(
    space: TaskSpace,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    reference: &Matrix3<f64>,
    twist: &Vector6<f64>,
) -> Result<(Vector6<f64>, Vector6<f64>), ControlError> {
    match space {
        TaskSpace::Planar => {
            let rel = reference.transpose() * r;
            let theta = rel[(1, 0)].atan2(rel[(0, 0)]);
            Ok((
                Vector6::new(p.x, p.y, theta, 0.0, 0.0, 0.0),
                Vector6::new(twist[0], twist[1], twist[5], 0.0, 0.0, 0.0),
            ))
        }
        TaskSpace::Spatial => {
            let rel = nalgebra::Rotation3::from_matrix_unchecked(reference.transpose() * r);
            let delta = deorbit_kinematics::euler::euler_from_rotation(&rel);
            let w = reference.transpose() * Vector3::new(twist[3], twist[4], twist[5]);
            let dd = deorbit_kinematics::euler::euler_rate_inverse(&delta, &w)?;
            Ok((
                Vector6::new(p.x, p.y, p.z, delta.x, delta.y, delta.z),
                Vector6::new(twist[0], twist[1], twist[2], dd.x, dd.y, dd.z),
            ))
        }
    }
}

/// Euler angles of attitude `r` relative to `reference`, with their rates for angular velocity
/// `w` and acceleration `a` (world): `delta_dot = E^-1 R_ref^T w`,
/// `delta_ddot = E^-1 (R_ref^T a - E_dot delta_dot)`.
fn attitude_task(
    reference: &Matrix3<f64>,
    r: &Matrix3<f64>,
    w: &Vector3<f64>,
    a: &Vector3<f64>,
) -> Result<[Vector3<f64>; 3], ControlError> {
    let d = euler_from_rotation(&Rotation3::from_matrix_unchecked(reference.transpose() * r));
    let dd = euler_rate_inverse(&d, &(reference.transpose() * w))?;
    let rhs = reference.transpose() * a - euler_rate_matrix_dot(&d, &dd) * dd;
    Ok([d, dd, euler_rate_inverse(&d, &rhs)?])
}

/// Clips `Q_act` to the actuator limits in place; returns whether anything was clipped.
pub fn saturate(model: &ChaserModel, limits: &ActuatorLimits, q_act: &mut [f64]) -> bool {
    let nb = model.root().base_dofs();
    let mut clipped = false;
    let mut clip = |v: &mut f64, lim: Option<f64>| {
        if let Some(l) = lim
            && v.abs() > l
        {
            *v = v.signum() * l;
            clipped = true;
        }
    };
    let (lin, ang): (&[usize], &[usize]) = match nb {
        6 => (&[0, 1, 2], &[3, 4, 5]),
        3 => (&[0, 1], &[2]),
        _ => (&[], &[]),
    };
    for &k in lin {
        clip(&mut q_act[k], limits.base_force);
    }
    for &k in ang {
        clip(&mut q_act[k], limits.base_torque);
    }
    for v in &mut q_act[nb..] {
        clip(v, limits.joint_torque);
    }
    clipped
}
