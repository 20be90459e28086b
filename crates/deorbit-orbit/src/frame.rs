//! The simulation frame in orbit (Encke's method): a non-rotating frame whose origin moves on a
//! Keplerian reference orbit, and the gravity a body feels in it.
//!
//! **Frame.** The world axes are the target's LVLH axes at t = 0 (x radial, y along-track, z
//! orbit normal; they do not turn afterwards). The origin is the point the target's world
//! position is measured from: at t = 0 it is at `r_t - p_t` (ECI) with velocity `v_t - v_t,w`,
//! `(r_t, v_t)` the target's orbit state and `(p_t, v_t,w)` its world position and velocity,
//! and it then moves on the Keplerian orbit through that state. A body at world position `p`
//! is at `r_ref(t) + R p` in ECI (`R` the world axes in ECI). When the bodies drift far from
//! the origin, the simulation moves it onto the target ([`OrbitFrame::recentre`]), so world
//! coordinates stay small and keep their resolution.
//!
//! **Gravity.** The frame falls with `g(r_ref)`, so a body feels `g(r_ref + R p) - g(r_ref)`,
//! taken in Battin's form ([`differential_gravity`]) that stays exact far from
//! the reference; with J2 on, also the whole J2 acceleration at its position (the reference is
//! Keplerian, so J2 is not in the frame's own fall). With the gravity-gradient torque on, each
//! body feels `3 mu / |r|^5 (r x I_c r)` about its centre of mass.

use nalgebra::{Matrix3, Vector3};

use crate::{
    Earth, Elements, KeplerOrbit, OrbitError, differential_gravity, gravity_gradient_torque,
    j2_acceleration, lvlh_rotation,
};

/// The orbiting simulation frame and its gravity model (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitFrame {
    /// Central body.
    pub earth: Earth,
    /// The origin's Keplerian orbit (ECI).
    pub reference: KeplerOrbit,
    /// The world axes in ECI (columns): the target's LVLH axes at t = 0.
    pub world_to_eci: Matrix3<f64>,
    /// Whether J2 acts.
    pub j2: bool,
    /// Whether the gravity-gradient torque acts.
    pub gravity_gradient: bool,
    /// The time the reference orbit's epoch state holds (0, or the last re-centring).
    pub epoch: f64,
}

impl OrbitFrame {
    /// The frame for a target on `orbit` at t = 0 at world position `position` with world
    /// velocity `velocity`.
    pub fn new(
        earth: Earth,
        orbit: &Elements,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        j2: bool,
        gravity_gradient: bool,
    ) -> Result<Self, OrbitError> {
        earth.validate()?;
        orbit.validate(&earth)?;
        let (r, v) = orbit.to_state(earth.mu);
        let axes = lvlh_rotation(&r, &v);
        let reference = KeplerOrbit::new(r - axes * position, v - axes * velocity, earth.mu)?;
        Ok(Self {
            earth,
            reference,
            world_to_eci: axes,
            j2,
            gravity_gradient,
            epoch: 0.0,
        })
    }

    /// Moves the origin at time `t` to the point at world position `p` moving at world velocity
    /// `v` (the reference becomes that point's Keplerian orbit; the axes stay): what a body at
    /// `p` was, it is now at 0. A frame of a different knowledge (the controller's) moves by the
    /// same `p`, `v`, keeping its own error.
    pub fn recentre(
        &mut self,
        t: f64,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Result<(), OrbitError> {
        let reference = self.reference_at(t);
        let (r, w) = self.absolute(&reference, p, v);
        self.reference = KeplerOrbit::new(r, w, self.earth.mu)?;
        self.epoch = t;
        Ok(())
    }

    /// The origin's ECI position and velocity at `t`.
    pub fn reference_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        self.reference.state_at(t - self.epoch)
    }

    /// ECI position and velocity of a point at world position `p` moving at world velocity
    /// `v`, with the origin at `reference` (from [`OrbitFrame::reference_at`]).
    pub fn absolute(
        &self,
        reference: &(Vector3<f64>, Vector3<f64>),
        p: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        (
            reference.0 + self.world_to_eci * p,
            reference.1 + self.world_to_eci * v,
        )
    }

    /// The acceleration (world) a point mass at world position `p` feels in the frame, with the
    /// origin at ECI `r_ref`.
    pub fn acceleration(&self, r_ref: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
        let rho = self.world_to_eci * p;
        let mut a = differential_gravity(self.earth.mu, r_ref, &rho);
        if self.j2 {
            a += j2_acceleration(&self.earth, &(r_ref + rho));
        }
        self.world_to_eci.transpose() * a
    }

    /// The gravity-gradient torque (world) on a body at world position `p` with inertia
    /// `inertia` about its CoM (world axes); zero when it is off.
    pub fn torque(
        &self,
        r_ref: &Vector3<f64>,
        p: &Vector3<f64>,
        inertia: &Matrix3<f64>,
    ) -> Vector3<f64> {
        if !self.gravity_gradient {
            return Vector3::zeros();
        }
        let r = r_ref + self.world_to_eci * p;
        let i_eci = self.world_to_eci * inertia * self.world_to_eci.transpose();
        self.world_to_eci.transpose() * gravity_gradient_torque(self.earth.mu, &r, &i_eci)
    }
}
