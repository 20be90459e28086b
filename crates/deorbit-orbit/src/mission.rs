//! The mission sizer: how long a push of a given force must last, and what it gives, from
//! Gauss's equations (no multibody simulation).
//!
//! The target is a point mass pushed with a constant force `F` (the contact's steady force) in
//! the orbit plane, continuously or on an arc of each orbit centred on its apogee (on the
//! starting point while the orbit is circular: pushing there lowers the opposite side). The
//! in-plane elements (module `gauss`) are integrated by classical RK4 with 2000 steps per
//! orbit, the last step cut where the goal is met (linear interpolation within it for a
//! perigee goal, bisection for a lifetime goal). The chaser pushes with its thrusters and keeps
//! up with the target: its thrust is `F (1 + m_c / m_t)`, its propellant `F (1 + m_c / m_t) t /
//! (Isp g0)` (mass changes neglected: the propellant is small against the chaser's mass).
//! Drag and J2 are left out during the push (minutes to hours: their effect on `a` over that
//! time is far below the push's).
//!
//! The push stops at its goal, or earlier when the perigee falls to the entry altitude (the
//! target then enters within this orbit, and pushing on is pointless: [`Stop::Entry`], located
//! like a perigee goal), or at the longest time to try ([`Stop::Horizon`]).

use crate::gauss::{InPlaneState, PushDirection, in_plane_rates};
use crate::{Earth, Elements, G0, OrbitError, OrbitParam, SECONDS_PER_YEAR, invalid, lifetime};

/// When the push acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Schedule {
    /// All the time.
    Continuous,
    /// On an arc of this width (rad) per orbit, centred on the apogee.
    Arc {
        /// Arc width (rad), in (0, 2 pi].
        width: f64,
    },
}

/// When the push stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// Perigee altitude at or below this (m).
    PerigeeAltitude(f64),
    /// Lifetime estimate at or below this (years).
    Lifetime(f64),
    /// Push time (s, the time the force acts).
    Duration(f64),
}

/// Why the push stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The goal was met.
    Goal,
    /// The perigee fell to [`Mission::entry_altitude`] before the goal: the target enters within
    /// this orbit.
    Entry,
    /// [`Mission::max_time`] passed before either.
    Horizon,
}

impl Stop {
    /// The name `deorbit mission --json` writes (`goal`, `entry`, `horizon`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Goal => "goal",
            Self::Entry => "entry",
            Self::Horizon => "horizon",
        }
    }
}

/// The inputs of [`size_mission`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mission {
    /// Central body.
    pub earth: Earth,
    /// The target's orbit when the push starts.
    pub elements: Elements,
    /// Target mass (kg).
    pub target_mass: f64,
    /// Chaser mass (kg).
    pub chaser_mass: f64,
    /// Push force on the target (N).
    pub force: f64,
    /// Push direction.
    pub direction: PushDirection,
    /// When it acts.
    pub schedule: Schedule,
    /// When it stops.
    pub goal: Goal,
    /// Chaser thruster specific impulse (s).
    pub isp: f64,
    /// Target `C_D A / m` (m^2/kg), for the lifetime.
    pub ballistic: f64,
    /// Longest time in orbit to try (s).
    pub max_time: f64,
    /// The push stops when the perigee falls to this altitude (m): the target enters within
    /// the orbit.
    pub entry_altitude: f64,
}

/// What [`size_mission`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionResult {
    /// Whether the goal was met within [`Mission::max_time`] (`stop == Stop::Goal`).
    pub reached: bool,
    /// Why the push stopped.
    pub stop: Stop,
    /// Time the force acted (s).
    pub push_time: f64,
    /// Time in orbit from the first push to the last (s).
    pub elapsed: f64,
    /// Velocity change given to the target, `F t / m_t` (m/s).
    pub delta_v: f64,
    /// The orbit at the start: semi-major axis, eccentricity, perigee and apogee altitude (m).
    pub initial: [f64; 4],
    /// The orbit at the end, the same figures.
    pub last: [f64; 4],
    /// Chaser thrust while pushing (N).
    pub chaser_thrust: f64,
    /// Chaser propellant (kg).
    pub propellant: f64,
    /// Lifetime estimate before the push (years).
    pub lifetime_before: f64,
    /// After the push (years; the horizon if it does not decay within it).
    pub lifetime_after: f64,
}

fn figures(earth: &Earth, s: &InPlaneState) -> [f64; 4] {
    let e = s.eccentricity();
    [
        s.a,
        e,
        s.a * (1.0 - e) - earth.radius,
        s.a * (1.0 + e) - earth.radius,
    ]
}

impl Mission {
    /// Checks the inputs, naming them.
    pub fn validate(&self) -> Result<(), OrbitError> {
        self.earth.validate()?;
        self.elements.validate(&self.earth)?;
        let positive = [
            (OrbitParam::TargetMass, self.target_mass),
            (OrbitParam::ChaserMass, self.chaser_mass),
            (OrbitParam::PushForce, self.force),
            (OrbitParam::Isp, self.isp),
            (OrbitParam::Ballistic, self.ballistic),
            (OrbitParam::MaxTime, self.max_time),
        ];
        for (param, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(param, v, "must be positive and finite"));
            }
        }
        if let Schedule::Arc { width } = self.schedule
            && !(width > 0.0 && width <= std::f64::consts::TAU)
        {
            return Err(invalid(
                OrbitParam::ArcWidth,
                width,
                "must be in (0, 360] deg",
            ));
        }
        let (param, v) = match self.goal {
            Goal::PerigeeAltitude(v) => (OrbitParam::GoalPerigeeAltitude, v),
            Goal::Lifetime(v) => (OrbitParam::GoalLifetime, v),
            Goal::Duration(v) => (OrbitParam::GoalDuration, v),
        };
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(param, v, "must be positive and finite"));
        }
        let entry = self.entry_altitude;
        if !(entry.is_finite() && entry >= 0.0) {
            return Err(invalid(
                OrbitParam::EntryAltitude,
                entry,
                "must be finite and not negative",
            ));
        }
        let perigee = self.elements.a * (1.0 - self.elements.e) - self.earth.radius;
        if perigee <= entry {
            return Err(invalid(
                OrbitParam::EntryAltitude,
                entry,
                "must be below the initial perigee altitude",
            ));
        }
        Ok(())
    }
}

struct Integration<'a> {
    m: &'a Mission,
    accel: f64,
    centre_circular: f64,
}

impl Integration<'_> {
    fn pushing(&self, s: &InPlaneState) -> bool {
        match self.m.schedule {
            Schedule::Continuous => true,
            Schedule::Arc { width } => {
                let e = s.eccentricity();
                let centre = if e > 1e-4 {
                    s.h.atan2(s.k) + std::f64::consts::PI
                } else {
                    self.centre_circular
                };
                let d = (s.u - centre + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                d.abs() <= 0.5 * width
            }
        }
    }

    fn rates(&self, s: &InPlaneState, on: bool) -> [f64; 4] {
        let mu = self.m.earth.mu;
        let f = if on { self.accel } else { 0.0 };
        let (fr, ft) = self.m.direction.components(s, mu, f);
        in_plane_rates(mu, s, fr, ft)
    }

    /// One RK4 step of `dt`, the push on or off for the whole step.
    fn step(&self, s: &InPlaneState, dt: f64, on: bool) -> InPlaneState {
        let add = |s: &InPlaneState, k: &[f64; 4], h: f64| InPlaneState {
            a: s.a + h * k[0],
            k: s.k + h * k[1],
            h: s.h + h * k[2],
            u: s.u + h * k[3],
        };
        let k1 = self.rates(s, on);
        let k2 = self.rates(&add(s, &k1, dt / 2.0), on);
        let k3 = self.rates(&add(s, &k2, dt / 2.0), on);
        let k4 = self.rates(&add(s, &k3, dt), on);
        let k: [f64; 4] =
            std::array::from_fn(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
        add(s, &k, dt)
    }

    /// Bisects the push time since the checkpoint `s0` (pushing all the way: the checks are
    /// 1/20 orbit apart, inside one arc or a continuous push) for the first at which `reached`
    /// holds, within `span`: that state and its push time.
    fn bisect_push(
        &self,
        s0: InPlaneState,
        span: f64,
        dt: f64,
        reached: impl Fn(&InPlaneState) -> Result<bool, OrbitError>,
    ) -> Result<(InPlaneState, f64), OrbitError> {
        let run = |span: f64| {
            let n = (span / dt).ceil().max(1.0);
            let mut x = s0;
            for _ in 0..n as usize {
                x = self.step(&x, span / n, true);
            }
            x
        };
        let (mut lo, mut hi) = (0.0, span);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if reached(&run(mid))? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok((run(hi), hi))
    }
}

/// Sizes the push of `mission` (module docs).
pub fn size_mission(mission: &Mission) -> Result<MissionResult, OrbitError> {
    mission.validate()?;
    let earth = &mission.earth;
    let el = &mission.elements;
    let start = InPlaneState::of(el);
    let integ = Integration {
        m: mission,
        accel: mission.force / mission.target_mass,
        centre_circular: start.u,
    };
    let period = el.period(earth.mu);
    let dt = period / 2000.0;
    let lifetime_of = |s: &InPlaneState| {
        lifetime(earth, s.a, s.eccentricity(), mission.ballistic).map(|l| l.years)
    };
    let lifetime_before = lifetime_of(&start)?;
    let perigee = |s: &InPlaneState| s.a * (1.0 - s.eccentricity()) - earth.radius;
    let (mut s, mut t, mut on_time) = (start, 0.0, 0.0);
    let mut stop = Stop::Horizon;
    // Lifetime goal: checked each 1/20 orbit of push time, then bisected.
    let check_every = period / 20.0;
    let mut next_check = check_every;
    let mut checkpoint = (s, t, on_time);
    while t < mission.max_time {
        let on = integ.pushing(&s);
        let mut h = dt.min(mission.max_time - t);
        if let (Goal::Duration(d), true) = (mission.goal, on) {
            h = h.min(d - on_time);
        }
        let next = integ.step(&s, h, on);
        let next_on = on_time + if on { h } else { 0.0 };
        match mission.goal {
            Goal::Duration(d) if next_on >= d => {
                (s, t, on_time, stop) = (next, t + h, next_on, Stop::Goal);
                break;
            }
            _ => {}
        }
        // A perigee goal, or the entry altitude: whichever the perigee reaches first.
        let floor = match mission.goal {
            Goal::PerigeeAltitude(z) if z >= mission.entry_altitude => (z, Stop::Goal),
            _ => (mission.entry_altitude, Stop::Entry),
        };
        if on && perigee(&next) <= floor.0 {
            // Linear interpolation within the step, then that partial step.
            let (p0, p1) = (perigee(&s), perigee(&next));
            let frac = ((p0 - floor.0) / (p0 - p1)).clamp(0.0, 1.0);
            let part = integ.step(&s, h * frac, true);
            (s, t, on_time, stop) = (part, t + h * frac, on_time + h * frac, floor.1);
            break;
        }
        (s, t, on_time) = (next, t + h, next_on);
        if let Goal::Lifetime(years) = mission.goal
            && on_time >= next_check
        {
            next_check += check_every;
            if lifetime_of(&s)? <= years {
                let (s0, t0, on0) = checkpoint;
                let (end, hi) =
                    integ.bisect_push(s0, on_time - on0, dt, |x| Ok(lifetime_of(x)? <= years))?;
                s = end;
                t = t0 + hi + (t - t0 - (on_time - on0)).max(0.0);
                on_time = on0 + hi;
                stop = Stop::Goal;
                break;
            }
            checkpoint = (s, t, on_time);
        }
    }
    let lifetimes = [lifetime_before, lifetime_of(&s)?];
    Ok(result_of(
        mission,
        [&start, &s],
        (t, on_time, stop),
        lifetimes,
    ))
}

/// The result of a push from `start` to `end` after `elapsed` seconds, `push_time` of them
/// pushing, with the lifetimes before and after.
fn result_of(
    mission: &Mission,
    [start, end]: [&InPlaneState; 2],
    (elapsed, push_time, stop): (f64, f64, Stop),
    [lifetime_before, lifetime_after]: [f64; 2],
) -> MissionResult {
    let thrust = mission.force * (1.0 + mission.chaser_mass / mission.target_mass);
    MissionResult {
        reached: stop == Stop::Goal,
        stop,
        push_time,
        elapsed,
        delta_v: mission.force * push_time / mission.target_mass,
        initial: figures(&mission.earth, start),
        last: figures(&mission.earth, end),
        chaser_thrust: thrust,
        propellant: thrust * push_time / (mission.isp * G0),
        lifetime_before,
        lifetime_after,
    }
}

/// Years to seconds.
pub fn years(y: f64) -> f64 {
    y * SECONDS_PER_YEAR
}
