//! Parameterised planar contact cases around the paper's chaser, for property tests and sweeps:
//! any design, target mass, contact normal and target position, a short approach that starts at
//! rest a small gap before the contact pose, and a run just long enough for the undershoot and a
//! steady-state window.

use std::f64::consts::PI;

use deorbit_contact::{ContactLaw, TargetBody, TargetState};
use deorbit_control::{DesignParams, ImpedanceDesign};
use deorbit_kinematics::{
    IkOptions, RootJoint, TABLE1_EE_LINK, TaskSpace, planar_table1, solve_ik,
};
use deorbit_planner::PolynomialOrder;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::{
    ControllerOptions, IntegratorKind, Scenario, SimError, SteadyStateOptions, TraceOptions,
    TrajectoryOptions,
};

/// The relative tolerance of the cases' integrator (it multiplies the error scales).
const CASE_RTOL: f64 = 1e-9;

/// Default [`PlanarCase::step_tolerance`].
pub const DEFAULT_STEP_TOLERANCE: f64 = 1.5e-4;

/// The integrator a [`PlanarCase`] runs on, at the case's error scales.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CaseMethod {
    /// Dormand-Prince 5(4), the sweeps' method.
    #[default]
    Dopri5,
    /// Dormand-Prince 8(5,3): at a tenth of the default step tolerance, a converged reference
    /// for the sweep's own figures (`docs/performance.md`).
    Dop853,
}

impl CaseMethod {
    /// The method's name on the sweep's command line (`cargo xtask sweep --method`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Dopri5 => "dopri5",
            Self::Dop853 => "dop853",
        }
    }

    /// The method named `name` (`dopri5`, `dop853`).
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Dopri5, Self::Dop853]
            .into_iter()
            .find(|m| m.name() == name)
    }

    fn integrator(self) -> IntegratorKind {
        let (rtol, atol, max_step) = (CASE_RTOL, 1e-12, 0.5);
        match self {
            Self::Dopri5 => IntegratorKind::Dopri5 {
                rtol,
                atol,
                max_step,
            },
            Self::Dop853 => IntegratorKind::Dop853 {
                rtol,
                atol,
                max_step,
            },
        }
    }
}

/// One planar case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarCase {
    /// Gain design inputs.
    pub design: DesignParams,
    /// Target mass (kg); its inertia is 0.5 kg m^2 per kg.
    pub target_mass: f64,
    /// Angle of the contact normal from +x in the plane (rad).
    pub normal_angle: f64,
    /// Offset of the target from the paper's (2.5, 2.5) m.
    pub target_offset: [f64; 2],
    /// Distance the end-effector starts before the contact pose, along n (m); `None`:
    /// `v_imp T / 2`, a gentle approach from rest whose speed never exceeds the impact velocity
    /// (so integration errors in free space stay small against `v_d`; an approach from metres
    /// away at `v_d ~ 1e-8 m/s` would need tolerances far below the default).
    pub gap: Option<f64>,
    /// Approach time T (s).
    pub approach_time: f64,
    /// Impact velocity as a multiple of v_d (1 on design).
    pub impact_ratio: f64,
    /// Contact periods the steady-state window may wait for settling (at most).
    pub settle_periods: f64,
    /// Contact periods averaged for the steady state.
    pub average_periods: usize,
    /// Integration error per step as a fraction of e_ss ([`PlanarCase::error_scales`]).
    pub step_tolerance: f64,
    /// The integrator.
    pub method: CaseMethod,
}

impl PlanarCase {
    /// The paper's design and geometry with a short, gentle 5 s approach.
    pub fn paper() -> Self {
        Self {
            design: DesignParams::default(),
            target_mass: 100.0,
            normal_angle: 0.0,
            target_offset: [0.0, 0.0],
            gap: None,
            approach_time: 5.0,
            impact_ratio: 1.0,
            settle_periods: 20.0,
            average_periods: 10,
            step_tolerance: DEFAULT_STEP_TOLERANCE,
            method: CaseMethod::Dopri5,
        }
    }

    /// Error scales tied to the design (`ErrorScales`) so that each step's error is about
    /// `step_tolerance` of e_ss at rtol 1e-9: translations on `e_ss`, velocities on the contact
    /// error's decay rate `zeta_c omega_nc`, angles through the Table I arm's 5 m reach.
    ///
    /// Measured on the default 5,000-case sweep against the default scaling (1 m, 1 m/s and
    /// joint rates relative to themselves, whose tolerance collapses to `atol` at rest and whose
    /// 1 m scale is far too tight for designs with e_ss ~ 1e-2 m): at the default 1.5e-4 the
    /// worst undershoot and steady-state deviations are 8.6e-4 and 1.0e-3 e_ss (default scaling:
    /// 2.0e-3 and 1.1e-3) with 40% fewer evaluations; at 3e-4, 1.7e-3 and 2.2e-3 e_ss and another
    /// 20% fewer. The steady-state deviation of the longest cases grows with the tolerance (it
    /// accumulates over up to 30 contact periods).
    pub fn error_scales(&self, design: &ImpedanceDesign) -> crate::ErrorScales {
        crate::ErrorScales::for_design(design, self.step_tolerance, CASE_RTOL, 5.0)
    }

    /// The scenario of this case.
    pub fn scenario(&self) -> Result<Scenario, SimError> {
        let design = ImpedanceDesign::new(self.design)?;
        let chaser = planar_table1().build(RootJoint::Planar)?;
        let ee = chaser.end_effector(TABLE1_EE_LINK, Isometry3::identity())?;
        let n = Vector3::new(self.normal_angle.cos(), self.normal_angle.sin(), 0.0);
        let target_pos = Vector3::new(
            2.5 + self.target_offset[0],
            2.5 + self.target_offset[1],
            0.0,
        );
        let l0 = 0.1;
        let v_imp = self.impact_ratio * design.v_d;
        let gap = self.gap.unwrap_or(0.5 * v_imp * self.approach_time);
        let start = target_pos - n * (l0 + gap);
        let attitude = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.normal_angle);
        let pose = Isometry3::from_parts(Translation3::from(start), attitude);
        // The elbow branch of the paper's initial posture (joint 2 < 0 at the far contact pose).
        let guess = [-2.0, 0.05, 0.0, 0.6, -1.2, 0.6 + self.normal_angle];
        let opts = IkOptions {
            space: TaskSpace::Planar,
            ..IkOptions::default()
        };
        let q0 = solve_ik(&chaser, &ee, &pose, &guess, &opts)?.q;
        let nv = chaser.nv();
        let target = TargetBody::new(
            self.target_mass,
            Matrix3::from_diagonal_element(0.5 * self.target_mass),
        )?;
        let contact = ContactLaw::spring(self.design.k_e, l0)?;
        let p = 2.0 * PI / design.damped_frequency().unwrap_or(design.omega_nc);
        let settle = (5.0 / (design.zeta_c * design.omega_nc)).min(self.settle_periods * p);
        let duration = self.approach_time + settle + (self.average_periods as f64 + 0.5) * p;
        Ok(Scenario {
            name: "planar_case".into(),
            chaser,
            ee,
            q0,
            u0: vec![0.0; nv],
            space: TaskSpace::Planar,
            target,
            target_state: TargetState::at_rest(target_pos),
            normal_body: n,
            contact,
            design: self.design,
            trajectory: TrajectoryOptions {
                duration: self.approach_time,
                order: PolynomialOrder::Quintic,
                impact_velocity: Some(v_imp),
            },
            contact_attitude: *attitude.to_rotation_matrix().matrix(),
            controller: ControllerOptions::default(),
            // The accuracy is set by `error_scales` (with rtol multiplying them).
            integrator: self.method.integrator(),
            duration,
            trace: TraceOptions::default(),
            limits: crate::RunLimits::default(),
            accuracy: crate::Accuracy::Scales(self.error_scales(&design)),
            orbit: None,
            steady_state: Some(SteadyStateOptions {
                max_settle_periods: self.settle_periods,
                periods: self.average_periods,
            }),
        })
    }
}

/// The design space of the property sweeps, the robustness campaigns and the property tests,
/// defined once (the reasons for each bound are in `xtask/src/sweep.rs`). Intervals are
/// `(lo, hi)`; the log-uniform ones are drawn uniformly in `ln`.
#[derive(Clone, Copy, Debug)]
pub struct DesignSpace;

impl DesignSpace {
    /// `zeta_f` in `(0, 1]`.
    pub const ZETA_F: (f64, f64) = (0.0, 1.0);
    /// `omega_nf` (rad/s), log-uniform.
    pub const OMEGA_NF: (f64, f64) = (0.05, 5.0);
    /// `k_d` (N/m), log-uniform.
    pub const K_D: (f64, f64) = (1.0, 1e4);
    /// `k_e` (N/m), log-uniform.
    pub const K_E: (f64, f64) = (1.0, 1e6);
    /// `F_d` (N), log-uniform.
    pub const F_D: (f64, f64) = (1e-3, 100.0);
    /// Smallest `zeta_f omega_nf` (1/s): the free-space response settles within the approach.
    pub const MIN_DECAY_RATE: f64 = 0.05;
    /// `e_ss = F_d / (k_d + k_e)` (m).
    pub const E_SS: (f64, f64) = (1e-7, 1e-2);
    /// Target mass (kg), log-uniform.
    pub const TARGET_MASS: (f64, f64) = (10.0, 1000.0);
    /// Contact normal's angle from +x (deg).
    pub const NORMAL_ANGLE_DEG: (f64, f64) = (-20.0, 20.0);
    /// Target offset per axis (m).
    pub const TARGET_OFFSET: (f64, f64) = (-0.2, 0.2);
    /// Impact velocity of the off-design cases, as a multiple of v_d, log-uniform.
    pub const OFF_DESIGN_IMPACT_RATIO: (f64, f64) = (0.1, 30.0);

    /// Whether a design is in the space.
    pub fn admits(d: &DesignParams) -> bool {
        let e_ss = d.f_d / (d.k_d + d.k_e);
        d.zeta_f * d.omega_nf >= Self::MIN_DECAY_RATE
            && (Self::E_SS.0..=Self::E_SS.1).contains(&e_ss)
    }

    /// Case `id` of `seed`: a design drawn (by rejection) from the space, a target and
    /// geometry; three cases in four are on design (`v0 = v_d`), the fourth off design.
    pub fn draw(seed: u64, id: u64) -> DrawnCase {
        let mut r = crate::SplitMix64::keyed(seed, id);
        let design = loop {
            let zeta_f = Self::ZETA_F.1 - r.next_f64(); // (0, 1]
            let omega_nf = r.log_uniform(Self::OMEGA_NF.0, Self::OMEGA_NF.1);
            let k_d = r.log_uniform(Self::K_D.0, Self::K_D.1);
            let k_e = r.log_uniform(Self::K_E.0, Self::K_E.1);
            let f_d = r.log_uniform(Self::F_D.0, Self::F_D.1);
            let d = DesignParams {
                zeta_f,
                omega_nf,
                k_d,
                k_e,
                f_d,
            };
            if Self::admits(&d) {
                break d;
            }
        };
        let target_mass = r.log_uniform(Self::TARGET_MASS.0, Self::TARGET_MASS.1);
        let normal_angle = r
            .uniform(Self::NORMAL_ANGLE_DEG.0, Self::NORMAL_ANGLE_DEG.1)
            .to_radians();
        let (o0, o1) = Self::TARGET_OFFSET;
        let target_offset = [r.uniform(o0, o1), r.uniform(o0, o1)];
        let on_design = id % 4 != 3;
        let impact_ratio = if on_design {
            1.0
        } else {
            r.log_uniform(
                Self::OFF_DESIGN_IMPACT_RATIO.0,
                Self::OFF_DESIGN_IMPACT_RATIO.1,
            )
        };
        DrawnCase {
            id,
            case: PlanarCase {
                design,
                target_mass,
                normal_angle,
                target_offset,
                impact_ratio,
                ..PlanarCase::paper()
            },
            on_design,
        }
    }
}

/// A case drawn from the [`DesignSpace`].
#[derive(Clone, Copy, Debug)]
pub struct DrawnCase {
    /// Case id.
    pub id: u64,
    /// The case.
    pub case: PlanarCase,
    /// Whether it is on design (`v0 = v_d`).
    pub on_design: bool,
}
