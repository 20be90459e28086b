//! # deorbit-orbit
//!
//! The orbit the push is for: two-body orbits (classical elements and Cartesian states, Kepler
//! propagation), the gravity a body feels relative to a point on a Keplerian reference orbit
//! (Encke's differential gravity, J2), the gravity-gradient torque, the local orbital frame
//! (LVLH), the orbiting simulation frame the bodies are integrated in (`OrbitFrame`, Encke's
//! method), Gauss's variational equations for a push, a static exponential atmosphere with an
//! orbital-lifetime estimate, and the mission sizer built on them.
//!
//! It depends on no other deorbit crate: vectors are in an Earth-centred inertial frame (ECI,
//! z along Earth's pole, the J2 axis) unless a function says otherwise; SI units throughout
//! (metres, seconds, radians).
//!
//! **LVLH** (the Hill or RSW frame): `x` radial, away from Earth; `z` along the orbit's angular
//! momentum `r x v`; `y = z x x`, along-track, in the direction of motion (along the velocity
//! for a circular orbit). A push "retrograde in LVLH" is along `-y`.
//!
//! ```
//! use deorbit_orbit::{Earth, Elements};
//! // A circular 800 km orbit goes round in about 100.9 minutes.
//! let earth = Earth::WGS84;
//! let orbit = Elements { a: earth.radius + 800e3, e: 0.0, i: 98.6f64.to_radians(), raan: 0.0, argp: 0.0, nu: 0.0 };
//! let minutes = orbit.period(earth.mu) / 60.0;
//! assert!((minutes - 100.9).abs() < 0.1);
//! ```

mod atmosphere;
mod elements;
mod frame;
mod gauss;
mod gravity;
mod kepler;
mod lvlh;
mod mission;

pub use atmosphere::{
    Atmosphere, LIFETIME_HORIZON_YEARS, Lifetime, REENTRY_PERIGEE_ALTITUDE, SECONDS_PER_YEAR,
    lifetime,
};
pub use elements::{Elements, mean_elements_j2};
pub use frame::OrbitFrame;
pub use gauss::{InPlaneState, PushDirection, in_plane_rates};
pub use gravity::{differential_gravity, gravity_gradient_torque, j2_acceleration, point_gravity};
pub use kepler::KeplerOrbit;
pub use lvlh::{lvlh_angular_acceleration, lvlh_angular_velocity, lvlh_rotation};
pub use mission::{Goal, Mission, MissionResult, Schedule, Stop, size_mission, years};

/// Standard gravity for specific impulse (m/s^2).
pub const G0: f64 = 9.806_65;

/// A parameter of the orbit layer, by name: what an [`OrbitError`] names, and what a caller maps
/// to its own names (the scenario file's keys) by matching the variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OrbitParam {
    /// An orbit's semi-major axis.
    SemiMajorAxis,
    /// An orbit's eccentricity.
    Eccentricity,
    /// An orbit's inclination.
    Inclination,
    /// An orbit's right ascension of the ascending node.
    Raan,
    /// An orbit's argument of perigee.
    ArgPerigee,
    /// An orbit's true anomaly.
    TrueAnomaly,
    /// The central body's gravitational parameter.
    Mu,
    /// The central body's equatorial radius.
    Radius,
    /// The central body's J2.
    J2,
    /// A body's inverse ballistic coefficient `C_D A / m`.
    Ballistic,
    /// The mission's target mass.
    TargetMass,
    /// The mission's chaser mass.
    ChaserMass,
    /// The mission's push force.
    PushForce,
    /// The mission's thruster specific impulse.
    Isp,
    /// The mission's longest duration.
    MaxTime,
    /// The width of the mission's push arc.
    ArcWidth,
    /// The mission's goal: a perigee altitude.
    GoalPerigeeAltitude,
    /// The mission's goal: a lifetime.
    GoalLifetime,
    /// The mission's goal: a duration.
    GoalDuration,
    /// The altitude below which the mission's target enters.
    EntryAltitude,
}

impl std::fmt::Display for OrbitParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::SemiMajorAxis => "semi-major axis",
            Self::Eccentricity => "eccentricity",
            Self::Inclination => "inclination",
            Self::Raan => "raan",
            Self::ArgPerigee => "arg_perigee",
            Self::TrueAnomaly => "true_anomaly",
            Self::Mu => "mu",
            Self::Radius => "radius",
            Self::J2 => "j2",
            Self::Ballistic => "ballistic coefficient C_D A / m",
            Self::TargetMass => "target mass",
            Self::ChaserMass => "chaser mass",
            Self::PushForce => "push force",
            Self::Isp => "isp",
            Self::MaxTime => "max_time",
            Self::ArcWidth => "arc width",
            Self::GoalPerigeeAltitude => "goal perigee altitude",
            Self::GoalLifetime => "goal lifetime",
            Self::GoalDuration => "goal duration",
            Self::EntryAltitude => "entry altitude",
        })
    }
}

/// Errors of the orbit layer: a value out of its physical range, named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OrbitError {
    /// A parameter is out of its range.
    #[error("invalid {param} = {value:?}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: OrbitParam,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// A state that is not a bound orbit (hyperbolic, radial or inside the Earth).
    #[error("the state is not a bound orbit: {0}")]
    NotBound(String),
}

pub(crate) fn invalid(param: OrbitParam, value: f64, reason: impl Into<String>) -> OrbitError {
    OrbitError::InvalidParameter {
        param,
        value,
        reason: reason.into(),
    }
}

/// The central body: gravitational parameter, equatorial radius, J2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Earth {
    /// Gravitational parameter mu (m^3/s^2).
    pub mu: f64,
    /// Equatorial radius (m).
    pub radius: f64,
    /// Second zonal harmonic J2 (unnormalised).
    pub j2: f64,
}

impl Earth {
    /// WGS-84 (NIMA TR8350.2): mu = 3.986004418e14 m^3/s^2, a = 6378137 m, and the EGM96 J2 =
    /// 1.08262668e-3 (from its normalised C20 = -4.84166774985e-4, J2 = -sqrt(5) C20).
    pub const WGS84: Earth = Earth {
        mu: 3.986_004_418e14,
        radius: 6_378_137.0,
        j2: 1.082_626_68e-3,
    };

    /// Checks the constants.
    pub fn validate(&self) -> Result<(), OrbitError> {
        for (param, v) in [(OrbitParam::Mu, self.mu), (OrbitParam::Radius, self.radius)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(param, v, "must be positive and finite"));
            }
        }
        if !(self.j2.is_finite() && self.j2.abs() < 0.1) {
            return Err(invalid(
                OrbitParam::J2,
                self.j2,
                "must be finite and below 0.1",
            ));
        }
        Ok(())
    }
}
