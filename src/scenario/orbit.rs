//! `[orbit]`: the target's orbit at t = 0, the gravity model, the controller's knowledge of it,
//! and the figures of the outcome (thruster Isp, the target's drag).

use deorbit_contact::{AttitudeMode, TargetBody, TargetState};
use deorbit_dynamics::OrbitFrame;
use deorbit_orbit::{Earth, Elements, lvlh_angular_velocity};
use deorbit_sim::OrbitOptions;
use serde::{Deserialize, Serialize};

use super::common::{Keys, ScenarioError, number};
use super::keys::orbit_key;

/// `orbit.constants`: the central body's constant set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstantsFile {
    /// WGS-84 mu and radius, EGM96 J2 (`deorbit_orbit::Earth::WGS84`).
    #[default]
    Wgs84,
}

fn yes() -> bool {
    true
}
fn default_isp() -> f64 {
    220.0
}
fn default_cd() -> f64 {
    2.2
}
fn default_recentre() -> f64 {
    1000.0
}

/// The specific impulses a thruster key accepts (s).
pub const ISP_RANGE: (f64, f64) = (10.0, 1e5);
/// The drag areas accepted (m^2).
pub const DRAG_AREA_RANGE: (f64, f64) = (1e-4, 1e4);
/// The drag coefficients accepted.
pub const DRAG_COEFFICIENT_RANGE: (f64, f64) = (0.1, 10.0);

fn default_entry() -> f64 {
    deorbit_orbit::REENTRY_PERIGEE_ALTITUDE
}

/// The `[orbit]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitFile {
    /// Mean altitude `a - R` (m); or `semi_major_axis`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<f64>,
    /// Semi-major axis (m); or `altitude`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub semi_major_axis: Option<f64>,
    /// Eccentricity, in [0, 1).
    #[serde(default)]
    pub eccentricity: f64,
    /// Inclination (deg).
    #[serde(default)]
    pub inclination_deg: f64,
    /// Right ascension of the ascending node (deg).
    #[serde(default)]
    pub raan_deg: f64,
    /// Argument of perigee (deg).
    #[serde(default)]
    pub arg_perigee_deg: f64,
    /// True anomaly at t = 0 (deg).
    #[serde(default)]
    pub true_anomaly_deg: f64,
    /// Constant set.
    #[serde(default)]
    pub constants: ConstantsFile,
    /// Whether J2 acts (true).
    #[serde(default = "yes")]
    pub j2: bool,
    /// Whether the gravity-gradient torque acts on every body (true).
    #[serde(default = "yes")]
    pub gravity_gradient_torque: bool,
    /// Whether the controller models the orbit's gravity in its chaser and target models (true).
    #[serde(default = "yes")]
    pub controller_gravity: bool,
    /// The controller's error in the semi-major axis it believes (m, 0).
    #[serde(default)]
    pub controller_altitude_error: f64,
    /// Chaser thruster specific impulse (s, 220: hydrazine).
    #[serde(default = "default_isp")]
    pub thruster_isp: f64,
    /// The target's drag area (m^2), for its lifetime.
    pub target_drag_area: f64,
    /// Its drag coefficient (2.2).
    #[serde(default = "default_cd")]
    pub target_drag_coefficient: f64,
    /// The world origin moves onto the target when it drifts farther (m, 1000).
    #[serde(default = "default_recentre")]
    pub recentre_distance: f64,
    /// The run ends when the target falls below this altitude (m, 100 km: the lifetime model's
    /// re-entry perigee).
    #[serde(default = "default_entry")]
    pub entry_altitude: f64,
}

impl OrbitFile {
    /// The target's elements at t = 0.
    pub(crate) fn elements(&self, earth: &Earth, k: &Keys) -> Result<Elements, ScenarioError> {
        let a = match (self.altitude, self.semi_major_axis) {
            (Some(h), None) => earth.radius + h,
            (None, Some(a)) => a,
            (Some(_), Some(_)) => {
                return Err(k.invalid(
                    "orbit.altitude",
                    "give orbit.altitude or orbit.semi_major_axis, not both".into(),
                ));
            }
            (None, None) => {
                return Err(k.invalid(
                    "orbit.altitude",
                    "required: the mean altitude a - R (m), or orbit.semi_major_axis".into(),
                ));
            }
        };
        let el = Elements {
            a,
            e: self.eccentricity,
            i: self.inclination_deg.to_radians(),
            raan: self.raan_deg.to_radians(),
            argp: self.arg_perigee_deg.to_radians(),
            nu: self.true_anomaly_deg.to_radians(),
        };
        el.validate(earth)
            .map_err(|e| k.invalid(orbit_key(&e, self.altitude.is_some()), e.to_string()))?;
        Ok(el)
    }

    /// The physical ranges of the keys whose figures could otherwise not be finite (an Isp of
    /// 1e-300 s, a drag area of 1e-30 m^2), and the entry altitude's.
    fn check_ranges(&self, k: &Keys) -> Result<(), ScenarioError> {
        // Physical ranges: outside them the propellant or the lifetime is not a finite number
        // worth reporting (an Isp of 1e-300 s, a drag area of 1e-30 m^2).
        for (key, v, (lo, hi), unit, what) in [
            (
                "orbit.thruster_isp",
                self.thruster_isp,
                ISP_RANGE,
                "s",
                "cold gas to electric propulsion",
            ),
            (
                "orbit.target_drag_area",
                self.target_drag_area,
                DRAG_AREA_RANGE,
                "m^2",
                "a cubesat face to a space station",
            ),
            (
                "orbit.target_drag_coefficient",
                self.target_drag_coefficient,
                DRAG_COEFFICIENT_RANGE,
                "-",
                "free-molecular flow gives 2 to 4",
            ),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(k.invalid(
                    key,
                    format!(
                        "{} {unit} is outside [{}, {}] {unit} ({what})",
                        number(v),
                        number(lo),
                        number(hi)
                    ),
                ));
            }
        }
        if !(0.0..1e7).contains(&self.entry_altitude) {
            return Err(k.invalid(
                "orbit.entry_altitude",
                format!(
                    "{} m is invalid: it must be in [0, 1e7) m",
                    self.entry_altitude
                ),
            ));
        }
        Ok(())
    }

    /// The run's orbit options for a target `target` starting in `state` (its angular velocity
    /// set to the frame's when it is held in LVLH).
    pub(crate) fn build(
        &self,
        target: &TargetBody,
        state: &mut TargetState,
        k: &Keys,
    ) -> Result<OrbitOptions, ScenarioError> {
        let earth = match self.constants {
            ConstantsFile::Wgs84 => Earth::WGS84,
        };
        let el = self.elements(&earth, k)?;
        for (key, v) in [
            ("orbit.thruster_isp", self.thruster_isp),
            ("orbit.target_drag_area", self.target_drag_area),
            (
                "orbit.target_drag_coefficient",
                self.target_drag_coefficient,
            ),
            ("orbit.recentre_distance", self.recentre_distance),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(k.invalid(key, format!("{v} is invalid: it must be positive")));
            }
        }
        self.check_ranges(k)?;
        let frame_of = |el: &Elements, key: &str| {
            OrbitFrame::new(
                earth,
                el,
                &state.position,
                &state.velocity,
                self.j2,
                self.gravity_gradient_torque,
            )
            .map_err(|e| k.invalid(key, e.to_string()))
        };
        let frame = frame_of(&el, "orbit")?;
        let believed = Elements {
            a: el.a + self.controller_altitude_error,
            ..el
        };
        let controller_frame = if self.controller_gravity {
            Some(frame_of(&believed, "orbit.controller_altitude_error")?)
        } else {
            None
        };
        if target.attitude_mode == AttitudeMode::Lvlh {
            if state.angular_velocity != nalgebra::Vector3::zeros() {
                return Err(k.invalid(
                    "target.angular_velocity",
                    "a target held in LVLH turns with the frame: leave its angular velocity out"
                        .into(),
                ));
            }
            let (r, v) = el.to_state(earth.mu);
            state.angular_velocity = frame.world_to_eci.transpose() * lvlh_angular_velocity(&r, &v);
        }
        Ok(OrbitOptions {
            elements: el,
            frame,
            controller_frame,
            isp: self.thruster_isp,
            ballistic: self.target_drag_coefficient * self.target_drag_area / target.mass,
            recentre_distance: self.recentre_distance,
            entry_altitude: self.entry_altitude,
        })
    }
}
