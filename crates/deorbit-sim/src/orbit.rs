//! The outcome of a push in orbit: what the target gained and what the chaser spent
//! ([`OrbitOutcome`], in the summary), measured by the [`OrbitObserver`] as the run goes.
//!
//! Integrals over the run, per accepted step: the contact force's impulse on the target (in
//! its LVLH frame at each instant) and its work `F . v` (inertial velocity) by Simpson's rule
//! on the step's dense output; the thrusters' `|F|` and the wheel torque by the trapezoid rule
//! on the command at the step ends (the command is not part of the dense output).

use deorbit_dynamics::OrbitFrame;
use deorbit_kinematics::RootJoint;
use deorbit_orbit::{Elements, G0, lifetime, lvlh_rotation, mean_elements_j2};
use nalgebra::Vector3;

use crate::observers::{Observer, RunEnd, StepView};
use crate::plant::{ContactState, PlantState};
use crate::{OrbitOptions, SimError, Summary};

/// Semi-major axis, eccentricity, perigee and apogee altitude (m) of a two-body orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitFigures {
    /// Semi-major axis (m).
    pub semi_major_axis: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Perigee altitude above the equatorial radius (m).
    pub perigee_altitude: f64,
    /// Apogee altitude (m).
    pub apogee_altitude: f64,
}

impl OrbitFigures {
    /// The figures of `el` around a body of radius `radius`.
    pub fn of(el: &Elements, radius: f64) -> Self {
        Self {
            semi_major_axis: el.a,
            eccentricity: el.e,
            perigee_altitude: el.perigee_radius() - radius,
            apogee_altitude: el.apogee_radius() - radius,
        }
    }
}

/// The outcome of a run in orbit (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitOutcome {
    /// Orbits flown (run time over the initial period).
    pub orbits: f64,
    /// The target's velocity change from the contact, `integral F_c dt / m_t`, in LVLH (radial,
    /// along-track, normal), m/s.
    pub delta_v_lvlh: [f64; 3],
    /// Its magnitude (m/s).
    pub delta_v: f64,
    /// Work of the contact force on the target per unit mass, `integral F_c . v dt / m_t`
    /// (J/kg, inertial velocity).
    pub contact_work: f64,
    /// The target's two-body specific orbital energy change (J/kg).
    pub energy_change: f64,
    /// The target's orbit at t = 0.
    pub initial: OrbitFigures,
    /// Its osculating (two-body) orbit at the end.
    pub last: OrbitFigures,
    /// Inclination at the end (rad).
    pub inclination: f64,
    /// Mean orbit at the end (J2 on; numerically averaged over one orbit), else `None`.
    pub mean: Option<OrbitFigures>,
    /// Mean orbit at t = 0 (J2 on), else `None`: with J2 the osculating semi-major axis swings
    /// by kilometres over an orbit, so changes are read between the two mean orbits.
    pub initial_mean: Option<OrbitFigures>,
    /// Impulse of the chaser's thrusters, `integral |F| dt` (N s).
    pub thrust_impulse: f64,
    /// Propellant `thrust_impulse / (Isp g0)` (kg).
    pub propellant: f64,
    /// The reaction wheels' stored momentum at the end, `-integral tau_w dt` (N m s, world).
    pub wheel_momentum: [f64; 3],
    /// Its largest magnitude over the run (N m s).
    pub peak_wheel_momentum: f64,
    /// The target's lifetime estimate from its initial orbit (years).
    pub lifetime_before: f64,
    /// From its orbit at the end (mean orbit when J2 is on), years.
    pub lifetime_after: f64,
    /// Whether it decays within the model's horizon after the push.
    pub decays: bool,
    /// How many times the world origin was moved onto the target.
    pub recentrings: usize,
    /// The entry altitude (m): the run ends when the target falls below it.
    pub entry_altitude: f64,
    /// When the target fell below it, ending the run (s); `None` if it did not.
    pub entered_at: Option<f64>,
    /// Whether the orbit at the end has its perigee below the entry altitude: the target
    /// enters within this orbit (its lifetime is then under one orbit).
    pub enters_within_this_orbit: bool,
}

/// Measures the [`OrbitOutcome`] (module docs).
pub struct OrbitObserver {
    options: OrbitOptions,
    root: RootJoint,
    target_mass: f64,
    last: Option<(f64, f64, Vector3<f64>)>,
    delta_v: Vector3<f64>,
    work: f64,
    thrust_impulse: f64,
    wheel: Vector3<f64>,
    peak_wheel: f64,
}

impl OrbitObserver {
    /// For a run with `options`, a chaser with `root`, a target of `target_mass`.
    pub fn new(options: OrbitOptions, root: RootJoint, target_mass: f64) -> Self {
        Self {
            options,
            root,
            target_mass,
            last: None,
            delta_v: Vector3::zeros(),
            work: 0.0,
            thrust_impulse: 0.0,
            wheel: Vector3::zeros(),
            peak_wheel: 0.0,
        }
    }

    /// The contact force's impulse rate (LVLH) and power at a state.
    fn rates(frame: &OrbitFrame, t: f64, s: &PlantState, c: &ContactState) -> (Vector3<f64>, f64) {
        let reference = frame.reference_at(t);
        let (r, v) = frame.absolute(&reference, &s.target.position, &s.target.velocity);
        let f = frame.world_to_eci * c.force_vector();
        (lvlh_rotation(&r, &v).transpose() * f, f.dot(&v))
    }

    /// The outcome so far, with the run's state at `run.t` in `frame` (the run's current one)
    /// as the end.
    pub fn outcome(&self, frame: &OrbitFrame, run: &RunEnd<'_>) -> Result<OrbitOutcome, SimError> {
        let (t, end) = (run.t, run.state);
        let o = &self.options;
        let earth = o.frame.earth;
        let orbit_error = |e: deorbit_orbit::OrbitError| SimError::Diverged {
            time: t,
            what: format!("the target's orbit at the end: {e}").into(),
        };
        let (r, v) = frame.absolute(
            &frame.reference_at(t),
            &end.target.position,
            &end.target.velocity,
        );
        let last = Elements::from_state(&r, &v, earth.mu).map_err(orbit_error)?;
        let mean = if o.frame.j2 {
            Some(mean_elements_j2(&earth, &r, &v).map_err(orbit_error)?)
        } else {
            None
        };
        let (r0, v0) = o.elements.to_state(earth.mu);
        let initial_mean = if o.frame.j2 {
            Some(mean_elements_j2(&earth, &r0, &v0).map_err(orbit_error)?)
        } else {
            None
        };
        let energy =
            |r: &Vector3<f64>, v: &Vector3<f64>| 0.5 * v.norm_squared() - earth.mu / r.norm();
        let before =
            lifetime(&earth, o.elements.a, o.elements.e, o.ballistic).map_err(orbit_error)?;
        let after_el = mean.unwrap_or(last);
        let after = lifetime(&earth, after_el.a, after_el.e, o.ballistic).map_err(orbit_error)?;
        let dv = self.delta_v / self.target_mass;
        Ok(OrbitOutcome {
            orbits: t / o.elements.period(earth.mu),
            delta_v_lvlh: [dv.x, dv.y, dv.z],
            delta_v: dv.norm(),
            contact_work: self.work / self.target_mass,
            energy_change: energy(&r, &v) - energy(&r0, &v0),
            initial: OrbitFigures::of(&o.elements, earth.radius),
            last: OrbitFigures::of(&last, earth.radius),
            inclination: last.i,
            mean: mean.map(|m| OrbitFigures::of(&m, earth.radius)),
            initial_mean: initial_mean.map(|m| OrbitFigures::of(&m, earth.radius)),
            thrust_impulse: self.thrust_impulse,
            propellant: self.thrust_impulse / (o.isp * G0),
            wheel_momentum: [-self.wheel.x, -self.wheel.y, -self.wheel.z],
            peak_wheel_momentum: self.peak_wheel,
            lifetime_before: before.years,
            lifetime_after: after.years,
            decays: after.decays,
            recentrings: run.recentrings,
            entry_altitude: o.entry_altitude,
            entered_at: run.entered,
            enters_within_this_orbit: last.perigee_radius() - earth.radius < o.entry_altitude,
        })
    }
}

impl Observer for OrbitObserver {
    fn summarize(&self, run: &RunEnd<'_>, summary: &mut Summary) {
        let Some(frame) = run.orbit else {
            return;
        };
        match self.outcome(frame, run) {
            Ok(o) => summary.orbit = Some(o),
            Err(e) => summary.orbit_error = Some(e.to_string()),
        }
    }

    fn on_step(&mut self, s: &mut StepView<'_>) -> Result<(), SimError> {
        let (t0, t1) = (s.t0, s.t1);
        let h = t1 - t0;
        let (fs, ns) = self.root.base_wrench(s.end_command);
        let thrust = fs.norm();
        let (t_prev, thrust_prev, ns_prev) = self.last.unwrap_or((t0, thrust, ns));
        debug_assert!((t_prev - t0).abs() <= 1e-9 * (1.0 + t0.abs()));
        self.thrust_impulse += 0.5 * h * (thrust_prev + thrust);
        self.wheel += (ns_prev + ns) * (0.5 * h);
        self.peak_wheel = self.peak_wheel.max(self.wheel.norm());
        self.last = Some((t1, thrust, ns));
        // Simpson on the dense output, for the contact force (zero out of contact).
        let Some(frame) = s.dense.plant.orbit else {
            return Ok(());
        };
        if s.contact || s.end_contact.error > 0.0 || s.start_error.0 > 0.0 {
            let mut acc = [(Vector3::zeros(), 0.0); 3];
            for (k, theta) in [0.0, 0.5, 1.0].into_iter().enumerate() {
                let t = t0 + theta * h;
                let c = s.dense.contact_at(t);
                acc[k] = Self::rates(&frame, t, s.dense.state(), &c);
            }
            let w = [1.0, 4.0, 1.0];
            for k in 0..3 {
                self.delta_v += acc[k].0 * (w[k] * h / 6.0);
                self.work += acc[k].1 * (w[k] * h / 6.0);
            }
        }
        Ok(())
    }
}
