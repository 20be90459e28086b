//! A static exponential atmosphere and an orbital-lifetime estimate from it.
//!
//! **Atmosphere.** Density `rho(z) = rho_0 exp(-(z - z_0) / H)` between tabulated base altitudes
//! `z_0`, with the base densities and scale heights of the exponential model in Vallado,
//! *Fundamentals of Astrodynamics and Applications* (4th ed., Table 8-4: CIRA-72 below 25 km
//! the U.S. Standard Atmosphere 1976), 0 to 1000 km. It has no solar cycle, no day-night bulge
//! and no rotation: it is a mean atmosphere. Real lifetimes at 500-800 km vary by a factor of
//! about 3 to 10 with solar activity (shorter at solar maximum).
//!
//! **Lifetime.** Drag acts against the velocity relative to a non-rotating atmosphere, with
//! acceleration `1/2 rho v^2 B`, `B = C_D A / m` (the inverse ballistic coefficient, m^2/kg).
//! Gauss's equations for `a` and `e` are averaged over one orbit (64-point trapezoid in the
//! eccentric anomaly, weighted by `dM = (1 - e cos E) dE`) and integrated in time by the midpoint
//! rule, with steps that change the perigee altitude by at most 0.5%, until the perigee falls
//! below [`REENTRY_PERIGEE_ALTITUDE`] (the last hours to the ground are not counted), or the
//! time passes [`LIFETIME_HORIZON_YEARS`].

use crate::{Earth, OrbitError, OrbitParam, invalid};

/// Seconds in a Julian year.
pub const SECONDS_PER_YEAR: f64 = 365.25 * 86_400.0;
/// Perigee altitude taken as re-entry (m).
pub const REENTRY_PERIGEE_ALTITUDE: f64 = 100e3;
/// The estimate stops after this many years.
pub const LIFETIME_HORIZON_YEARS: f64 = 500.0;

/// `(base altitude km, base density kg/m^3, scale height km)`, Vallado Table 8-4.
const TABLE: [(f64, f64, f64); 28] = [
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
];

/// The exponential atmosphere (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Atmosphere;

impl Atmosphere {
    /// Density at geometric altitude `z` (m); above 1000 km the last layer continues, below 0
    /// the first.
    pub fn density(&self, z: f64) -> f64 {
        let km = z / 1e3;
        let layer = TABLE
            .iter()
            .rev()
            .find(|(z0, _, _)| km >= *z0)
            .unwrap_or(&TABLE[0]);
        let (z0, rho0, h) = *layer;
        rho0 * (-(km - z0) / h).exp()
    }
}

/// An orbital-lifetime estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lifetime {
    /// Years until the perigee falls below [`REENTRY_PERIGEE_ALTITUDE`]; the horizon if it has
    /// not by then.
    pub years: f64,
    /// Whether the orbit decays within [`LIFETIME_HORIZON_YEARS`].
    pub decays: bool,
    /// Integration steps taken.
    pub steps: usize,
}

/// Orbit-averaged `(da/dt, de/dt)` from drag.
fn drag_rates(earth: &Earth, atm: &Atmosphere, b: f64, a: f64, e: f64) -> (f64, f64) {
    let mu = earth.mu;
    let p = a * (1.0 - e * e);
    let hh = (mu * p).sqrt();
    let n_pts = 64;
    let (mut da, mut de) = (0.0, 0.0);
    for j in 0..n_pts {
        let big_e = std::f64::consts::TAU * j as f64 / n_pts as f64;
        let (se, ce) = big_e.sin_cos();
        let r = a * (1.0 - e * ce);
        let cnu = (ce - e) / (1.0 - e * ce);
        let snu = (1.0 - e * e).sqrt() * se / (1.0 - e * ce);
        let vr = mu / hh * e * snu;
        let vt = hh / r;
        let v = vr.hypot(vt);
        let d = 0.5 * atm.density(r - earth.radius) * v * v * b;
        let (fr, ft) = (-d * vr / v, -d * vt / v);
        let w = 1.0 - e * ce;
        da += w * 2.0 * a * a / hh * (e * snu * fr + p / r * ft);
        de += w * (p * snu * fr + ((p + r) * cnu + r * e) * ft) / hh;
    }
    (da / n_pts as f64, de / n_pts as f64)
}

/// The lifetime of the orbit `(a, e)` for a body of inverse ballistic coefficient `b = C_D A /
/// m` (module docs).
pub fn lifetime(earth: &Earth, a: f64, e: f64, b: f64) -> Result<Lifetime, OrbitError> {
    if !(b.is_finite() && b > 0.0) {
        return Err(invalid(
            OrbitParam::Ballistic,
            b,
            "must be positive and finite (m^2/kg)",
        ));
    }
    if !(a.is_finite() && e.is_finite() && (0.0..1.0).contains(&e) && a * (1.0 - e) > 0.0) {
        return Err(invalid(OrbitParam::SemiMajorAxis, a, "not a bound orbit"));
    }
    let atm = Atmosphere;
    let horizon = LIFETIME_HORIZON_YEARS * SECONDS_PER_YEAR;
    let (mut a, mut e, mut t) = (a, e, 0.0);
    let mut steps = 0;
    let perigee = |a: f64, e: f64| a * (1.0 - e) - earth.radius;
    while perigee(a, e) > REENTRY_PERIGEE_ALTITUDE {
        if t >= horizon {
            return Ok(Lifetime {
                years: LIFETIME_HORIZON_YEARS,
                decays: false,
                steps,
            });
        }
        let (da, de) = drag_rates(earth, &atm, b, a, e);
        let hp = perigee(a, e);
        let rate = (da * (1.0 - e) - a * de).abs();
        let dt = (0.005 * hp / rate.max(1e-300)).min(horizon - t).max(1.0);
        let (am, em) = (a + 0.5 * dt * da, (e + 0.5 * dt * de).max(0.0));
        let (da, de) = drag_rates(earth, &atm, b, am, em);
        a += dt * da;
        e = (e + dt * de).clamp(0.0, 0.999);
        t += dt;
        steps += 1;
    }
    Ok(Lifetime {
        years: t / SECONDS_PER_YEAR,
        decays: true,
        steps,
    })
}
