//! The sampled loop's stability at set-up (`docs/sampled-control.md`): under `controller.period`
//! the impedance law's command is held for a period while the contact force keeps acting, and a
//! period long against the contact frequency `sqrt(k_e / m_r)` (or against `1 / omega_nf` in
//! free space) makes the loop unstable, whatever the integrator does. [`SampledLoop`] measures the
//! chaser's end-effector mass along the contact normal at `q0` and the target's at the contact
//! point, and the spectral radius of the one-period map of each phase
//! ([`deorbit_control::HeldLoop`]).

use deorbit_contact::AttitudeMode;
use deorbit_control::{HeldLoop, ImpedanceDesign};
use deorbit_dynamics::DynamicsWorkspace;
use nalgebra::Vector3;

use crate::{Message, Scenario, Setting};

/// One phase of the sampled loop: its spectral radius per period at the scenario's period and
/// the longest period below which it is stable at every period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseStability {
    /// The held loop of this phase.
    pub held: HeldLoop,
    /// Spectral radius of the one-period map at `controller.period` (`None`: not assessed, a
    /// delay beyond [`deorbit_control::MAX_ASSESSED_DELAY`]).
    pub radius: Option<f64>,
    /// Every period below this is stable (s); `None` when stable up to 1000 times the phase's
    /// time scale, or not assessed.
    pub stable_below: Option<f64>,
}

impl PhaseStability {
    fn of(held: HeldLoop, period: f64) -> Self {
        Self {
            held,
            radius: held.radius(period),
            stable_below: held.stable_below(),
        }
    }

    /// Whether the loop is unstable at the scenario's period.
    pub fn unstable(&self) -> bool {
        self.radius.is_some_and(|r| r >= 1.0)
    }

    /// `spectral radius 0.9977 per period; stable at every period below 0.01577 s`.
    pub fn describe(&self) -> String {
        let radius = match self.radius {
            Some(r) => format!("spectral radius {r:.4} per period"),
            None => format!(
                "not assessed (a delay over {} periods)",
                deorbit_control::MAX_ASSESSED_DELAY
            ),
        };
        match self.stable_below {
            Some(t) => format!("{radius}; stable at every period below {} s", short(t)),
            None => radius,
        }
    }
}

/// The impedance loop under sampled control, assessed at one state: at set-up (`q0`), or at
/// contact onset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledLoop {
    /// `controller.period` (s).
    pub period: f64,
    /// `controller.delay_periods`.
    pub delay: usize,
    /// The contact onset time the masses were taken at; `None`: at set-up, from `q0` (an
    /// estimate for the contact phase).
    pub at_onset: Option<f64>,
    /// The end-effector's effective mass along the contact normal (kg).
    pub effective_mass: f64,
    /// The target's effective mass along the normal at its contact point (kg): its mass, less
    /// when it tumbles freely and the normal does not pass through its centre of mass.
    pub target_mass: f64,
    /// The free-space phase (`omega_nf`, `zeta_f`, no force within a hold).
    pub free: PhaseStability,
    /// The contact phase (`omega_nc`, `zeta_c`, the contact spring acting within a hold).
    pub contact: PhaseStability,
    /// With friction: the stuck pad's tangential loop (the law's `k_d` and the pad's `k_t`
    /// against `m_d`, the pad's spring acting within a hold), along the face's tangent axis
    /// where the chaser is lightest; `None` without friction.
    pub tangential: Option<PhaseStability>,
    /// Its reduced mass: the end-effector's and the target's along that axis (kg; 0 without
    /// friction).
    pub tangential_mass: f64,
}

impl SampledLoop {
    /// The assessment of `scenario`'s sampled loop with `design` at set-up (`q0` and the
    /// target's initial attitude); `None` under continuous control, or when the chaser's mass
    /// matrix cannot be factorized at `q0` (a set-up error the first step reports by its keys).
    pub fn of(scenario: &Scenario, design: &ImpedanceDesign) -> Option<Self> {
        Self::at(scenario, design, &scenario.q0, &scenario.target_state, None)
    }

    /// The assessment at the chaser's configuration `q` and the target's state `target`, taken
    /// at contact onset `at_onset` (or at set-up, `None`).
    pub fn at(
        scenario: &Scenario,
        design: &ImpedanceDesign,
        q: &[f64],
        target: &deorbit_contact::TargetState,
        at_onset: Option<f64>,
    ) -> Option<Self> {
        let period = scenario.controller.period?;
        let chaser = &scenario.chaser;
        let mut dy = DynamicsWorkspace::new(chaser);
        dy.update_configuration(chaser, q);
        dy.compute_mass_matrix(chaser);
        dy.factorize(chaser).ok()?;
        let n = target.attitude * scenario.normal_body.normalize();
        let effective_mass = deorbit_dynamics::effective_mass(chaser, &mut dy, &scenario.ee, &n);
        let target_mass = target_effective_mass(scenario, target, &n);
        let reduced = effective_mass * target_mass / (effective_mass + target_mass);
        if !(reduced.is_finite() && reduced > 0.0) {
            return None;
        }
        let delay = scenario.controller.delay_periods;
        let (tangential, tangential_mass) =
            match tangential_loop(scenario, design, &mut dy, target, delay) {
                Some((held, m)) => (Some(PhaseStability::of(held, period)), m),
                None => (None, 0.0),
            };
        Some(Self {
            period,
            delay,
            at_onset,
            effective_mass,
            target_mass,
            free: PhaseStability::of(HeldLoop::free_space(design, delay), period),
            contact: PhaseStability::of(HeldLoop::contact(design, reduced, delay), period),
            tangential,
            tangential_mass,
        })
    }

    /// The reduced mass of the contact (kg).
    pub fn reduced_mass(&self) -> f64 {
        self.effective_mass * self.target_mass / (self.effective_mass + self.target_mass)
    }

    /// Whether either phase is unstable at the scenario's period.
    pub fn unstable(&self) -> bool {
        self.free.unstable() || self.contact.unstable()
    }

    /// The warning for an unstable loop, naming the keys: the period, and the delay when set.
    pub fn warning(&self) -> Option<Message> {
        if !self.unstable() {
            return None;
        }
        let mut m = crate::message![
            Setting::ControllerPeriod,
            format!(
                " = {} s makes the sampled impedance loop unstable",
                self.period
            ),
        ];
        if self.delay > 0 {
            m.0.push(" with ".into());
            m.0.push(Setting::DelayPeriods.into());
            m.0.push(format!(" = {}", self.delay).into());
        }
        let mut phases = Vec::new();
        if self.free.unstable() {
            phases.push(self.phase_sentence(&self.free, "in free space", String::new()));
        }
        if self.contact.unstable() {
            let when = match self.at_onset {
                Some(t) => format!("at contact onset, t = {t:.4} s"),
                None => "estimated at q0".to_string(),
            };
            let why = format!(
                ", against the contact frequency sqrt(k_e / m_r) = {:.4} rad/s, m_r = {:.4} kg \
                 {when}",
                self.contact.held.hold_frequency,
                self.reduced_mass()
            );
            phases.push(self.phase_sentence(&self.contact, "in contact", why));
        }
        m.0.push(format!(" {}", phases.join(" and ")).into());
        m.0.push(": the hold is too long for the designed response, whatever the step".into());
        Some(m)
    }

    /// The warning for a stuck pad's tangential loop that is unstable under the sampled law
    /// (with friction): the pad cannot stay stuck, and slips where the friction's limit bounds
    /// the growing oscillation.
    pub fn slip_warning(&self) -> Option<Message> {
        let t = self.tangential.as_ref().filter(|t| t.unstable())?;
        let mut m = crate::message![Setting::ControllerPeriod, format!(" = {} s", self.period),];
        if self.delay > 0 {
            m.0.push(" with ".into());
            m.0.push(Setting::DelayPeriods.into());
            m.0.push(format!(" = {}", self.delay).into());
        }
        m.0.push(
            format!(
                " makes the stuck pad's tangential loop unstable ({}, against sqrt(k_t / m_r) = \
                 {:.4} rad/s along the face, m_r = {:.4} kg): the pad cannot stay stuck and \
                 slips; a softer ",
                t.describe(),
                t.held.hold_frequency,
                self.tangential_mass
            )
            .into(),
        );
        m.0.push(Setting::TangentialStiffness.into());
        m.0.push(", a shorter period or less delay keeps it".into());
        Some(m)
    }

    fn phase_sentence(&self, p: &PhaseStability, phase: &str, why: String) -> String {
        format!("{phase} ({}{why})", p.describe())
    }
}

/// With friction: the stuck pad's tangential held loop and its reduced mass, along the face's
/// tangent axis where the chaser's pad (its end-effector's body at the face) is lightest. The tangential impedance is the
/// law's (`m_d`, `b_d`, `k_d`) with the pad's spring `k_t` and damper `c_t` in contact.
fn tangential_loop(
    scenario: &Scenario,
    design: &ImpedanceDesign,
    dy: &mut DynamicsWorkspace,
    target: &deorbit_contact::TargetState,
    delay: usize,
) -> Option<(HeldLoop, f64)> {
    let law = scenario.contact.friction.as_ref()?;
    let params = deorbit_control::DesignParams {
        k_e: law.stiffness,
        ..design.params
    };
    let stuck = ImpedanceDesign::new(params).ok()?;
    let n = scenario.normal_body.normalize();
    let (axes, dims) = crate::model::friction_axes(scenario, &n);
    let axes = &axes[..dims];
    // The pad: the end-effector point's place on the face along n, carried by its body.
    let nw = target.attitude * n;
    let (p, _) = dy.kin.ee_position_rotation(&scenario.ee);
    let tp = scenario.target.contact_point_world(target);
    let pad = nw * nw.dot(&(tp - p));
    let reduced = axes
        .iter()
        .map(|t| {
            let tw = target.attitude * t;
            let m =
                deorbit_dynamics::effective_mass_at(&scenario.chaser, dy, &scenario.ee, &tw, &pad);
            let mt = target_effective_mass(scenario, target, &tw);
            m * mt / (m + mt)
        })
        .fold(f64::INFINITY, f64::min);
    if !(reduced.is_finite() && reduced > 0.0) {
        return None;
    }
    // The law answers the measured spring and damper: `m_d e'' + (b_d + c_t) e' + (k_d + k_t) e
    // = 0`; within a hold they act on the reduced mass.
    let omega_n = stuck.omega_nc;
    let held = HeldLoop {
        omega_n,
        zeta: (design.b_d + law.damping) / (2.0 * design.m_d * omega_n),
        hold_frequency: (law.stiffness / reduced).sqrt(),
        hold_damping: law.damping / reduced,
        delay,
    };
    Some((held, reduced))
}

/// The target's effective mass along `n` at its contact point: `1 / (1/m + (r x n)^T I^-1 (r x n))`
/// for a freely tumbling target, its mass when its attitude is held or controlled (the
/// contact's moment then turns it little within a hold).
fn target_effective_mass(
    scenario: &Scenario,
    state: &deorbit_contact::TargetState,
    n: &Vector3<f64>,
) -> f64 {
    let t = &scenario.target;
    if !matches!(t.attitude_mode, AttitudeMode::Free) {
        return t.mass;
    }
    let rot = state.attitude.to_rotation_matrix();
    let r = rot * t.contact_point;
    let arm = r.cross(n);
    let inertia = rot.matrix() * t.inertia * rot.matrix().transpose();
    let turn = inertia
        .try_inverse()
        .map_or(0.0, |inv| arm.dot(&(inv * arm)));
    1.0 / (1.0 / t.mass + turn)
}

/// A time for a sentence, to four significant digits: plain from 1 ms to 10,000 s, scientific
/// beyond.
fn short(t: f64) -> String {
    if (1e-3..1e4).contains(&t) {
        let decimals = (3.0 - t.log10().floor()).max(0.0) as usize;
        format!("{t:.decimals$}")
    } else {
        format!("{t:.3e}")
    }
}
