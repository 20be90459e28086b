//! Kepler propagation of a two-body orbit, by Lagrange's f and g in the eccentric anomaly.

use nalgebra::Vector3;

use crate::{Elements, OrbitError};

/// A Keplerian orbit from an epoch state: the position and velocity at any time, exact up to
/// round-off (Kepler's equation solved by safeguarded Newton iterations to machine precision).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerOrbit {
    r0: Vector3<f64>,
    v0: Vector3<f64>,
    mu: f64,
    a: f64,
    n: f64,
    e: f64,
    e0: f64,
    m0: f64,
    r0n: f64,
}

impl KeplerOrbit {
    /// The orbit through `(r0, v0)` at t = 0; an error unless it is bound.
    pub fn new(r0: Vector3<f64>, v0: Vector3<f64>, mu: f64) -> Result<Self, OrbitError> {
        let el = Elements::from_state(&r0, &v0, mu)?;
        let r0n = r0.norm();
        let a = el.a;
        // e cos E0 = 1 - r0/a, e sin E0 = r0 . v0 / sqrt(mu a).
        let ec = 1.0 - r0n / a;
        let es = r0.dot(&v0) / (mu * a).sqrt();
        let e0 = es.atan2(ec);
        Ok(Self {
            r0,
            v0,
            mu,
            a,
            n: (mu / a.powi(3)).sqrt(),
            e: (ec * ec + es * es).sqrt(),
            e0,
            m0: e0 - es,
            r0n,
        })
    }

    /// The orbit of `elements` at t = 0.
    pub fn from_elements(elements: &Elements, mu: f64) -> Result<Self, OrbitError> {
        let (r, v) = elements.to_state(mu);
        Self::new(r, v, mu)
    }

    /// Gravitational parameter.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Semi-major axis.
    pub fn semi_major_axis(&self) -> f64 {
        self.a
    }

    /// Mean motion `sqrt(mu / a^3)`.
    pub fn mean_motion(&self) -> f64 {
        self.n
    }

    /// Period.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.n
    }

    /// The state at t = 0.
    pub fn epoch_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.r0, self.v0)
    }

    /// Position and velocity at time `t` (s from the epoch; any sign).
    pub fn state_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        // Whole periods are exact: reduce the time to within one period.
        let period = self.period();
        let dt = t - period * (t / period).floor();
        let m = self.m0 + self.n * dt;
        let big_e = solve_kepler(m, self.e);
        let de = big_e - self.e0;
        let (sd, cd) = de.sin_cos();
        let a = self.a;
        let sigma = self.r0.dot(&self.v0) / self.mu.sqrt();
        let r = a + (self.r0n - a) * cd + sigma * a.sqrt() * sd;
        let f = 1.0 - a / self.r0n * (1.0 - cd);
        let g = dt - (de - sd) / self.n;
        let fdot = -(self.mu * a).sqrt() / (r * self.r0n) * sd;
        let gdot = 1.0 - a / r * (1.0 - cd);
        (self.r0 * f + self.v0 * g, self.r0 * fdot + self.v0 * gdot)
    }
}

/// `E` with `E - e sin E = M` (e < 1), continuous in `M` (not reduced to [0, 2 pi)).
fn solve_kepler(m: f64, e: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let turns = (m / tau).floor();
    let mr = m - turns * tau;
    // Bracket [0, 2 pi]: the function E - e sin E - M is increasing.
    let (mut lo, mut hi) = (0.0, tau);
    let mut x = if e < 0.8 { mr } else { std::f64::consts::PI };
    for _ in 0..60 {
        let (s, c) = x.sin_cos();
        let f = x - e * s - mr;
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let step = f / (1.0 - e * c);
        let mut next = x - step;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 4.0 * f64::EPSILON * (1.0 + x.abs()) {
            x = next;
            break;
        }
        x = next;
    }
    x + turns * tau
}
