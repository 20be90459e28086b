//! The run's [`Summary`] and the figures computed from the end state.

use deorbit_control::ImpedanceDesign;

use crate::plant::{Plant, PlantState};
use crate::{Message, Setting};

/// What a run measured (the summary.json keys, and more).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The design the controller used.
    pub design: ImpedanceDesign,
    /// Upper end of the contact-retention envelope (`None`: unbounded).
    pub v_max: Option<f64>,
    /// The impact velocity the approach was planned for.
    pub planned_impact_velocity: f64,
    /// Whether contact was made.
    pub contact_made: bool,
    /// First contact onset time.
    pub contact_onset_time: Option<f64>,
    /// Relative velocity along n at onset.
    pub impact_velocity: Option<f64>,
    /// e at its first local minimum after onset, and when.
    pub first_undershoot: Option<(f64, f64)>,
    /// Smallest e after the first maximum following onset, until contact is first lost (the
    /// depth of the deepest undershoot; the onset itself, where e = 0, is excluded).
    pub min_contact_error: Option<f64>,
    /// Whether contact was lost after onset.
    pub contact_lost: bool,
    /// Number of losses.
    pub contact_losses: usize,
    /// Times of losses.
    pub loss_times: Vec<f64>,
    /// Mean e over whole contact periods from onset + 5/(zeta_c omega_nc) to the end.
    pub steady_state_error: Option<f64>,
    /// Mean F_ext over the same window.
    pub steady_state_force: Option<f64>,
    /// Peak |tau_i|.
    pub peak_joint_torques: Vec<f64>,
    /// Peak |base force| per world axis.
    pub peak_base_force: [f64; 3],
    /// Peak |base torque| per world axis.
    pub peak_base_torque: [f64; 3],
    /// Target CoM velocity at the end.
    pub target_final_velocity: [f64; 3],
    /// Largest norm of the position part of the task error before contact.
    pub max_free_space_tracking_error: f64,
    /// Largest rotation of the target away from the attitude it would have without contact (its
    /// own held, PD or free motion from the initial state), in rad, at step ends. For a target at
    /// rest this is the rotation from its initial attitude.
    pub target_attitude_disturbance: f64,
    /// Largest condition estimate of Lambda^-1 seen.
    pub max_w_condition: f64,
    /// Whether an actuator limit clipped the command.
    pub saturated: bool,
    /// Change of the total (chaser + target) momentum over the run: linear (3) and angular about
    /// the world origin (3).
    pub momentum_change: [f64; 6],
    /// Impulse of the external wrench over the run: thrusters, wheel torque, the target's
    /// attitude control and, in orbit, gravity.
    pub actuator_impulse: [f64; 6],
    /// `|momentum_change - actuator_impulse| / max(|actuator_impulse|, |momentum_change|)`: zero
    /// up to integration error, since contact forces are internal to chaser + target. In orbit
    /// the impulse includes gravity's (force and moment on every body).
    pub momentum_bookkeeping_error: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// End time reached.
    pub end_time: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// In orbit: the push's outcome (`None` without an orbit, or when the target's orbit at the
    /// end is not bound; then a warning says so).
    pub orbit: Option<crate::OrbitOutcome>,
    /// Why the orbit outcome is missing, for a run in orbit.
    pub orbit_error: Option<String>,
}

/// How far the measured impact velocity may be from the planned one before the run warns.
pub const IMPACT_VELOCITY_WARNING: f64 = 0.1;

impl Summary {
    /// The summary of a run of `design` before anything is measured: no contact, every peak
    /// zero, no figure of an observer yet. The engine and the observers fill it in.
    pub fn of_design(design: ImpedanceDesign) -> Self {
        Self {
            design,
            v_max: design.envelope_max(),
            planned_impact_velocity: design.v_d,
            contact_made: false,
            contact_onset_time: None,
            impact_velocity: None,
            first_undershoot: None,
            min_contact_error: None,
            contact_lost: false,
            contact_losses: 0,
            loss_times: Vec::new(),
            steady_state_error: None,
            steady_state_force: None,
            peak_joint_torques: Vec::new(),
            peak_base_force: [0.0; 3],
            peak_base_torque: [0.0; 3],
            target_final_velocity: [0.0; 3],
            max_free_space_tracking_error: 0.0,
            target_attitude_disturbance: 0.0,
            max_w_condition: 0.0,
            saturated: false,
            momentum_change: [0.0; 6],
            actuator_impulse: [0.0; 6],
            momentum_bookkeeping_error: 0.0,
            steps: 0,
            rejected_steps: 0,
            rhs_evaluations: 0,
            end_time: 0.0,
            wall_time_s: 0.0,
            orbit: None,
            orbit_error: None,
        }
    }

    /// What a reader of the run should not miss, one sentence each: an impact velocity more
    /// than 10% from the planned one, or outside the contact-retention envelope `(0, v_max]`
    /// (where eq. 57's guarantee of no undershoot below zero does not hold), or a planned impact
    /// velocity outside it. Empty for a run that went as planned.
    pub fn warnings(&self) -> Vec<Message> {
        let mut out = Vec::new();
        let planned = self.planned_impact_velocity;
        let envelope = match self.v_max {
            Some(v) => format!("(0, {v:.4e}] m/s"),
            None => "(0, inf)".to_string(),
        };
        let outside = |v: f64| v <= 0.0 || self.v_max.is_some_and(|m| v > m);
        if outside(planned) {
            out.push(crate::message![
                format!(
                    "the planned impact velocity {planned:.4e} m/s is outside the contact-retention envelope {envelope}: contact may be lost ("
                ),
                Setting::ImpactVelocity,
                ")",
            ]);
        }
        if let Some(v) = self.impact_velocity {
            let off = (v - planned).abs() / planned.abs();
            if off > IMPACT_VELOCITY_WARNING {
                out.push(format!(
                    "the impact velocity {v:.4e} m/s is {:.1}% from the planned {planned:.4e} m/s: the approach did not go as planned (a moving target, model errors, limits or tolerances)",
                    100.0 * off
                ).into());
            }
            if outside(v) && !outside(planned) {
                out.push(format!(
                    "the impact velocity {v:.4e} m/s is outside the contact-retention envelope {envelope}: the first undershoot is not bounded by eq. (57)"
                ).into());
            }
        }
        if let Some(e) = &self.orbit_error {
            out.push(format!("no orbit outcome: {e}").into());
        }
        out
    }
}

/// Total momentum of chaser + target: linear and angular about the world origin.
pub(crate) fn total_momentum(plant: &mut Plant, state: &PlantState) -> [f64; 6] {
    plant
        .dynamics
        .update_unchecked(&plant.model, &state.q, &state.u);
    let m = plant.dynamics.momentum(&plant.model);
    let (pt, lt) = plant.target.momentum(&state.target);
    let p = m.linear + pt;
    let l = m.angular + m.com.cross(&m.linear) + lt;
    [p.x, p.y, p.z, l.x, l.y, l.z]
}
