//! Gauss's variational equations for an in-plane push, in elements without the circular-orbit
//! singularity: `a`, the eccentricity vector in the orbit plane `(k, h) = e (cos w, sin w)`
//! (`w` the argument of perigee from the node, or from any fixed in-plane axis) and the
//! argument of latitude `u = w + nu`. For accelerations `f_r` (radial, LVLH x) and `f_t`
//! (transverse, LVLH y), with `p = a (1 - e^2)`, `H = sqrt(mu p)` and
//! `r = p / (1 + k cos u + h sin u)`:
//!
//! ```text
//! da/dt = 2 a^2 / H (e sin nu f_r + p / r f_t),   e sin nu = k sin u - h cos u
//! dk/dt = (p sin u f_r + ((p + r) cos u + r k) f_t) / H
//! dh/dt = (-p cos u f_r + ((p + r) sin u + r h) f_t) / H
//! du/dt = H / r^2
//! ```
//!
//! (from the classical forms of `da/dt`, `de/dt` and `dw/dt` with no out-of-plane force; the
//! inclination and node do not change).

/// The in-plane elements of Gauss's equations (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InPlaneState {
    /// Semi-major axis (m).
    pub a: f64,
    /// `e cos w`.
    pub k: f64,
    /// `e sin w`.
    pub h: f64,
    /// Argument of latitude (rad), continuous.
    pub u: f64,
}

impl InPlaneState {
    /// The in-plane state of the orbit `el` (the argument of latitude at its true anomaly).
    pub fn of(el: &crate::Elements) -> Self {
        Self {
            a: el.a,
            k: el.e * el.argp.cos(),
            h: el.e * el.argp.sin(),
            u: el.argp + el.nu,
        }
    }

    /// Eccentricity.
    pub fn eccentricity(&self) -> f64 {
        self.k.hypot(self.h)
    }

    /// Orbit radius.
    pub fn radius(&self) -> f64 {
        let p = self.a * (1.0 - self.k * self.k - self.h * self.h);
        p / (1.0 + self.k * self.u.cos() + self.h * self.u.sin())
    }

    /// Radial and transverse velocity `(mu/H) e sin nu`, `H / r`.
    pub fn velocity(&self, mu: f64) -> (f64, f64) {
        let p = self.a * (1.0 - self.k * self.k - self.h * self.h);
        let hh = (mu * p).sqrt();
        let (s, c) = self.u.sin_cos();
        (mu / hh * (self.k * s - self.h * c), hh / self.radius())
    }
}

/// How the push is directed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PushDirection {
    /// Along LVLH `-y` (the target held in LVLH, pushed on a face normal to its along-track
    /// axis): all transverse.
    RetrogradeLvlh,
    /// Against the velocity.
    AntiVelocity,
}

impl PushDirection {
    /// The radial and transverse components of a push of magnitude `f` (per unit mass).
    pub fn components(&self, state: &InPlaneState, mu: f64, f: f64) -> (f64, f64) {
        match self {
            PushDirection::RetrogradeLvlh => (0.0, -f),
            PushDirection::AntiVelocity => {
                let (vr, vt) = state.velocity(mu);
                let v = vr.hypot(vt);
                (-f * vr / v, -f * vt / v)
            }
        }
    }
}

/// The rates `(da, dk, dh, du)/dt` under accelerations `f_r`, `f_t` (module docs).
pub fn in_plane_rates(mu: f64, s: &InPlaneState, f_r: f64, f_t: f64) -> [f64; 4] {
    let p = s.a * (1.0 - s.k * s.k - s.h * s.h);
    let hh = (mu * p).sqrt();
    let (su, cu) = s.u.sin_cos();
    let r = p / (1.0 + s.k * cu + s.h * su);
    let e_sin_nu = s.k * su - s.h * cu;
    [
        2.0 * s.a * s.a / hh * (e_sin_nu * f_r + p / r * f_t),
        (p * su * f_r + ((p + r) * cu + r * s.k) * f_t) / hh,
        (-p * cu * f_r + ((p + r) * su + r * s.h) * f_t) / hh,
        hh / (r * r),
    ]
}
