//! Classical orbital elements and their Cartesian states.

use nalgebra::{Rotation3, Vector3};

use crate::{Earth, OrbitError, OrbitParam, invalid, j2_acceleration, point_gravity};

/// Classical (osculating two-body) elements of a bound orbit. Angles in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elements {
    /// Semi-major axis (m).
    pub a: f64,
    /// Eccentricity, in [0, 1).
    pub e: f64,
    /// Inclination, in [0, pi].
    pub i: f64,
    /// Right ascension of the ascending node.
    pub raan: f64,
    /// Argument of perigee.
    pub argp: f64,
    /// True anomaly.
    pub nu: f64,
}

/// Below this eccentricity (or sin i) the perigee (or node) is undefined and set to 0, the angle
/// then carried by the next one (argument of latitude, true longitude).
const DEGENERATE: f64 = 1e-11;

impl Elements {
    /// Checks the elements of a bound orbit whose perigee is above the surface of `earth`.
    pub fn validate(&self, earth: &Earth) -> Result<(), OrbitError> {
        let finite = [self.a, self.e, self.i, self.raan, self.argp, self.nu];
        let params = [
            OrbitParam::SemiMajorAxis,
            OrbitParam::Eccentricity,
            OrbitParam::Inclination,
            OrbitParam::Raan,
            OrbitParam::ArgPerigee,
            OrbitParam::TrueAnomaly,
        ];
        for (v, param) in finite.iter().zip(params) {
            if !v.is_finite() {
                return Err(invalid(param, *v, "must be finite"));
            }
        }
        if !(0.0..1.0).contains(&self.e) {
            return Err(invalid(
                OrbitParam::Eccentricity,
                self.e,
                "must be in [0, 1) (a bound orbit)",
            ));
        }
        if !(0.0..=std::f64::consts::PI).contains(&self.i) {
            return Err(invalid(
                OrbitParam::Inclination,
                self.i,
                "must be in [0, 180] deg",
            ));
        }
        let rp = self.perigee_radius();
        if !(self.a > 0.0 && rp > earth.radius) {
            return Err(invalid(
                OrbitParam::SemiMajorAxis,
                self.a,
                format!(
                    "the perigee radius a (1 - e) = {rp:.6e} m is inside the Earth (radius {:.6e} m)",
                    earth.radius
                ),
            ));
        }
        Ok(())
    }

    /// Perigee radius `a (1 - e)`.
    pub fn perigee_radius(&self) -> f64 {
        self.a * (1.0 - self.e)
    }

    /// Apogee radius `a (1 + e)`.
    pub fn apogee_radius(&self) -> f64 {
        self.a * (1.0 + self.e)
    }

    /// Period `2 pi sqrt(a^3 / mu)`.
    pub fn period(&self, mu: f64) -> f64 {
        std::f64::consts::TAU * (self.a.powi(3) / mu).sqrt()
    }

    /// Semi-latus rectum `a (1 - e^2)`.
    pub fn semi_latus_rectum(&self) -> f64 {
        self.a * (1.0 - self.e * self.e)
    }

    /// Position and velocity (ECI).
    pub fn to_state(&self, mu: f64) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.semi_latus_rectum();
        let (sn, cn) = self.nu.sin_cos();
        let r = p / (1.0 + self.e * cn);
        let k = (mu / p).sqrt();
        let r_pf = Vector3::new(r * cn, r * sn, 0.0);
        let v_pf = Vector3::new(-k * sn, k * (self.e + cn), 0.0);
        let rot = self.perifocal_rotation();
        (rot * r_pf, rot * v_pf)
    }

    /// The rotation from the perifocal frame (perigee, in-plane 90 deg ahead, normal) to ECI:
    /// `Rz(raan) Rx(i) Rz(argp)`.
    pub fn perifocal_rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.raan)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.i)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), self.argp)
    }

    /// The elements of the state `(r, v)`; an error for a state that is not bound (energy not
    /// negative) or radial (no angular momentum).
    pub fn from_state(r: &Vector3<f64>, v: &Vector3<f64>, mu: f64) -> Result<Self, OrbitError> {
        let rn = r.norm();
        let h = r.cross(v);
        let hn = h.norm();
        if !(rn > 0.0 && hn > 1e-12 * rn * v.norm().max(1.0) && hn.is_finite()) {
            return Err(OrbitError::NotBound(format!(
                "no angular momentum (|r| = {rn:.6e} m, |r x v| = {hn:.6e} m^2/s)"
            )));
        }
        let energy = 0.5 * v.norm_squared() - mu / rn;
        if energy.is_nan() || energy >= 0.0 {
            return Err(OrbitError::NotBound(format!(
                "specific energy {energy:.6e} J/kg is not negative"
            )));
        }
        let a = -mu / (2.0 * energy);
        let e_vec = v.cross(&h) / mu - r / rn;
        let e = e_vec.norm();
        let i = (h.z / hn).clamp(-1.0, 1.0).acos();
        let node = Vector3::z().cross(&h);
        let nn = node.norm();
        let (raan, node_dir) = if nn > DEGENERATE * hn {
            (
                node.y.atan2(node.x).rem_euclid(std::f64::consts::TAU),
                node / nn,
            )
        } else {
            (0.0, Vector3::x())
        };
        let in_plane = h.cross(&node_dir) / hn;
        let angle = |w: &Vector3<f64>| {
            w.dot(&in_plane)
                .atan2(w.dot(&node_dir))
                .rem_euclid(std::f64::consts::TAU)
        };
        let (argp, nu) = if e > DEGENERATE {
            let argp = angle(&e_vec);
            (argp, (angle(r) - argp).rem_euclid(std::f64::consts::TAU))
        } else {
            (0.0, angle(r))
        };
        Ok(Self {
            a,
            e,
            i,
            raan,
            argp,
            nu,
        })
    }
}

/// Mean semi-major axis and eccentricity under J2, by averaging: the state is propagated over
/// one orbit (two-body plus J2, classical RK4 with 2000 steps) and the osculating `a` and
/// eccentricity vector are averaged over time (Simpson's rule). This removes J2's short-period
/// terms (their amplitude in `a` is about `J2 R^2 / a` times `a`, some kilometres in low orbit)
/// to first order; the long-period and secular terms stay.
pub fn mean_elements_j2(
    earth: &Earth,
    r: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Result<Elements, OrbitError> {
    let start = Elements::from_state(r, v, earth.mu)?;
    let steps = 2000;
    let h = start.period(earth.mu) / steps as f64;
    let acc = |r: &Vector3<f64>| point_gravity(earth.mu, r) + j2_acceleration(earth, r);
    let (mut r, mut v) = (*r, *v);
    let mut sum_a = 0.0;
    let mut sum_e = Vector3::zeros();
    for k in 0..=steps {
        let el = Elements::from_state(&r, &v, earth.mu)?;
        let w = if k == 0 || k == steps {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let hv = r.cross(&v);
        let e_vec = v.cross(&hv) / earth.mu - r / r.norm();
        sum_a += w * el.a;
        sum_e += e_vec * w;
        if k == steps {
            break;
        }
        let (k1r, k1v) = (v, acc(&r));
        let (k2r, k2v) = (v + k1v * (h / 2.0), acc(&(r + k1r * (h / 2.0))));
        let (k3r, k3v) = (v + k2v * (h / 2.0), acc(&(r + k2r * (h / 2.0))));
        let (k4r, k4v) = (v + k3v * h, acc(&(r + k3r * h)));
        r += (k1r + k2r * 2.0 + k3r * 2.0 + k4r) * (h / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
    let norm = 3.0 * steps as f64;
    Ok(Elements {
        a: sum_a / norm,
        e: (sum_e / norm).norm(),
        ..start
    })
}
