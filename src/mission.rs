//! The mission sizer of a scenario (`deorbit mission`): the push of a scenario in orbit sized
//! from Gauss's equations, without simulating it (`deorbit_orbit::size_mission`).
//!
//! From the scenario: the target's orbit (`[orbit]`), its mass and drag, the chaser's mass,
//! the thrusters' Isp, and the steady push force of the design, `F_ss = F_d k_e / (k_d + k_e)`
//! (the contact settles there, eq. 46, not at `F_d`). The push direction, the schedule and the
//! goal come from the request; the default goal is the scenario's own push, from the end of
//! the approach (`trajectory.duration`) to the end of the run.

use deorbit_orbit::{Goal, Mission, MissionResult, PushDirection, Schedule, size_mission};
use deorbit_sim::Scenario;

/// What to size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionRequest {
    /// Push direction.
    pub direction: PushDirection,
    /// Continuous, or an arc per orbit.
    pub schedule: Schedule,
    /// When to stop; `None`: the scenario's own push.
    pub goal: Option<Goal>,
    /// Longest time in orbit to try (s).
    pub max_time: f64,
}

impl Default for MissionRequest {
    fn default() -> Self {
        Self {
            direction: PushDirection::RetrogradeLvlh,
            schedule: Schedule::Continuous,
            goal: None,
            max_time: 30.0 * 86_400.0,
        }
    }
}

/// Why a scenario cannot be sized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MissionError {
    /// The scenario has no `[orbit]` table.
    #[error("scenario {0}: the mission sizer needs an [orbit] table")]
    NoOrbit(String),
    /// The push has no time: the run ends before the approach does.
    #[error(
        "scenario {name}: simulation.duration {duration} s ends before the approach (trajectory.duration {approach} s): give a goal"
    )]
    NoPush {
        /// Scenario name.
        name: String,
        /// Run duration.
        duration: f64,
        /// Approach duration.
        approach: f64,
    },
    /// The orbit layer refused an input.
    #[error("scenario {name}: {source}")]
    Orbit {
        /// Scenario name.
        name: String,
        /// The error.
        #[source]
        source: deorbit_orbit::OrbitError,
    },
}

/// The mission of `scenario` under `request` (module docs).
pub fn mission_for(scenario: &Scenario, request: &MissionRequest) -> Result<Mission, MissionError> {
    let name = scenario.name.clone();
    let orbit = scenario
        .orbit
        .as_ref()
        .ok_or_else(|| MissionError::NoOrbit(name.clone()))?;
    let d = &scenario.design;
    let force = d.f_d * d.k_e / (d.k_d + d.k_e);
    let goal = match request.goal {
        Some(g) => g,
        None => {
            let push = scenario.duration - scenario.trajectory.duration;
            if push.is_nan() || push <= 0.0 {
                return Err(MissionError::NoPush {
                    name,
                    duration: scenario.duration,
                    approach: scenario.trajectory.duration,
                });
            }
            Goal::Duration(push)
        }
    };
    Ok(Mission {
        earth: orbit.frame.earth,
        elements: orbit.elements,
        target_mass: scenario.target.mass,
        chaser_mass: scenario.chaser.total_mass(),
        force,
        direction: request.direction,
        schedule: request.schedule,
        goal,
        isp: orbit.isp,
        ballistic: orbit.ballistic,
        max_time: request.max_time,
        entry_altitude: orbit.entry_altitude,
    })
}

/// Sizes the mission of `scenario` (module docs).
pub fn size(
    scenario: &Scenario,
    request: &MissionRequest,
) -> Result<(Mission, MissionResult), MissionError> {
    let m = mission_for(scenario, request)?;
    let r = size_mission(&m).map_err(|source| MissionError::Orbit {
        name: scenario.name.clone(),
        source,
    })?;
    Ok((m, r))
}

/// The result as its JSON object (`docs/outputs.md`).
pub fn mission_json(m: &Mission, r: &MissionResult) -> serde_json::Value {
    let fig = |f: &[f64; 4]| {
        serde_json::json!({
            "semi_major_axis": f[0],
            "eccentricity": f[1],
            "perigee_altitude": f[2],
            "apogee_altitude": f[3],
        })
    };
    serde_json::json!({
        "push_force": m.force,
        "target_mass": m.target_mass,
        "chaser_mass": m.chaser_mass,
        "reached": r.reached,
        "stopped_by": r.stop.name(),
        "entry_altitude": m.entry_altitude,
        "push_time": r.push_time,
        "elapsed": r.elapsed,
        "delta_v": r.delta_v,
        "initial": fig(&r.initial),
        "final": fig(&r.last),
        "chaser_thrust": r.chaser_thrust,
        "propellant": r.propellant,
        "lifetime_before_years": r.lifetime_before,
        "lifetime_after_years": r.lifetime_after,
    })
}
