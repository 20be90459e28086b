//! Gain design from a desired free-space response and the contact-phase response it implies
//! (sections IV-V): eqs. (29)-(30), (46), (49)-(57), and the contact-retention envelope.

use std::f64::consts::PI;

use crate::ControlError;

/// The designer's inputs: the free-space response and the contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignParams {
    /// Free-space damping ratio `zeta_f`.
    pub zeta_f: f64,
    /// Free-space natural frequency `omega_n,f` (rad/s).
    pub omega_nf: f64,
    /// Impedance stiffness `k_d` (N/m).
    pub k_d: f64,
    /// Contact stiffness `k_e` (N/m).
    pub k_e: f64,
    /// Desired contact force `F_d` (N).
    pub f_d: f64,
}

impl Default for DesignParams {
    /// The paper's example: zeta_f = 1, omega_nf = 0.6 rad/s, k_d = 100 N/m, k_e = 10 kN/m,
    /// F_d = 0.1 N.
    fn default() -> Self {
        Self {
            zeta_f: 1.0,
            omega_nf: 0.6,
            k_d: 100.0,
            k_e: 1e4,
            f_d: 0.1,
        }
    }
}

/// A figure of the gain design by name: an input of [`DesignParams`] or a figure derived from
/// them. A design error names one ([`ControlError::InvalidDesign`]), and a caller maps it to
/// its own names (the scenario file's keys) by matching the variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DesignFigure {
    /// The input `zeta_f`.
    ZetaF,
    /// The input `omega_n,f`.
    OmegaNf,
    /// The input `k_d`.
    Kd,
    /// The input `k_e`.
    Ke,
    /// The input `F_d`.
    Fd,
    /// The derived `m_d`.
    Md,
    /// The derived `b_d`.
    Bd,
    /// The derived `zeta_c`.
    ZetaC,
    /// The derived `omega_n,c`.
    OmegaNc,
    /// The derived `e_ss`.
    Ess,
    /// The derived `v_d`.
    Vd,
}

impl DesignFigure {
    /// The figure's symbol, as the paper and the messages write it.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::ZetaF => "zeta_f",
            Self::OmegaNf => "omega_nf",
            Self::Kd => "k_d",
            Self::Ke => "k_e",
            Self::Fd => "F_d",
            Self::Md => "m_d",
            Self::Bd => "b_d",
            Self::ZetaC => "zeta_c",
            Self::OmegaNc => "omega_nc",
            Self::Ess => "e_ss",
            Self::Vd => "v_d",
        }
    }
}

impl std::fmt::Display for DesignFigure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The designed impedance and its contact-phase characteristics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceDesign {
    /// The inputs.
    pub params: DesignParams,
    /// Desired inertia `m_d = k_d / omega_nf^2`, eq. (29).
    pub m_d: f64,
    /// Desired damping `b_d = 2 zeta_f omega_nf m_d`, eq. (30).
    pub b_d: f64,
    /// Contact damping ratio `zeta_c = zeta_f sqrt(k_d / (k_d + k_e))`, eq. (49).
    pub zeta_c: f64,
    /// Contact natural frequency `omega_n,c = omega_nf sqrt((k_d + k_e) / k_d)`, eq. (50).
    pub omega_nc: f64,
    /// Steady-state contact error `e_ss = F_d / (k_d + k_e)`, eq. (46).
    pub e_ss: f64,
    /// Impact velocity of minimum oscillation amplitude, eq. (55).
    pub v_d: f64,
}

fn check(figure: DesignFigure, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidDesign {
            figure,
            value,
            reason: "must be positive and finite",
        })
    }
}

/// The tangential-to-normal force ratio a push at an angle to the face's normal asks of a stuck
/// pad ([`ImpedanceDesign::friction_demand`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionDemand {
    /// In steady state.
    pub steady: f64,
    /// The normal force at the first undershoot over `F_ss`, `e_u / e_ss` (1 without one).
    pub normal_dip: f64,
    /// At the first undershoot, where the normal force dips: the peak the push asks.
    pub at_undershoot: f64,
}

impl FrictionDemand {
    /// The peak ratio the push asks: the larger of the two.
    pub fn peak(&self) -> f64 {
        self.steady.max(self.at_undershoot)
    }
}

/// The margin `mu_s` should have over [`FrictionDemand::peak`]: under it, `check` and the
/// summary warn that the pad may slip.
pub const FRICTION_MARGIN: f64 = 1.5;

impl ImpedanceDesign {
    /// Designs the gains; every input must be positive and finite (`k_e > 0`: a contact spring).
    pub fn new(params: DesignParams) -> Result<Self, ControlError> {
        check(DesignFigure::ZetaF, params.zeta_f)?;
        check(DesignFigure::OmegaNf, params.omega_nf)?;
        check(DesignFigure::Kd, params.k_d)?;
        check(DesignFigure::Ke, params.k_e)?;
        check(DesignFigure::Fd, params.f_d)?;
        let DesignParams {
            zeta_f,
            omega_nf,
            k_d,
            k_e,
            f_d,
        } = params;
        let m_d = k_d / (omega_nf * omega_nf);
        let b_d = 2.0 * zeta_f * omega_nf * m_d;
        let k = k_d + k_e;
        let zeta_c = zeta_f * (k_d / k).sqrt();
        let omega_nc = omega_nf * (k / k_d).sqrt();
        let e_ss = f_d / k;
        let v_d = f_d * zeta_c / (m_d * omega_nc);
        // Inputs each finite and positive can still give derived figures that overflow or
        // underflow (omega_nf = 1e-200 makes m_d infinite and v_d zero): such a design has no
        // impact velocity to plan for.
        for (figure, value) in [
            (DesignFigure::Md, m_d),
            (DesignFigure::Bd, b_d),
            (DesignFigure::ZetaC, zeta_c),
            (DesignFigure::OmegaNc, omega_nc),
            (DesignFigure::Ess, e_ss),
            (DesignFigure::Vd, v_d),
        ] {
            if !value.is_normal() || value < 0.0 {
                return Err(ControlError::InvalidDesign {
                    figure,
                    value,
                    reason: "the design's derived figure overflows or underflows: the inputs \
                             (zeta_f, omega_nf, k_d, k_e, F_d) are too far apart in scale",
                });
            }
        }
        Ok(Self {
            params,
            m_d,
            b_d,
            zeta_c,
            omega_nc,
            e_ss,
            v_d,
        })
    }

    /// The steady contact force `k_e e_ss = F_d k_e / (k_d + k_e)` (N).
    pub fn steady_force(&self) -> f64 {
        self.params.k_e * self.e_ss
    }

    /// `k_d + k_e`.
    pub fn contact_stiffness(&self) -> f64 {
        self.params.k_d + self.params.k_e
    }

    /// Damped contact frequency `omega_d = omega_nc sqrt(1 - zeta_c^2)` (`None` if `zeta_c >= 1`).
    pub fn damped_frequency(&self) -> Option<f64> {
        (self.zeta_c < 1.0).then(|| self.omega_nc * (1.0 - self.zeta_c * self.zeta_c).sqrt())
    }

    /// Oscillation amplitude `A_c(v0)` of eq. (52) (`None` if `zeta_c >= 1`).
    pub fn amplitude(&self, v0: f64) -> Option<f64> {
        if self.zeta_c >= 1.0 {
            return None;
        }
        let (m, w, z, f, k) = (
            self.m_d,
            self.omega_nc,
            self.zeta_c,
            self.params.f_d,
            self.contact_stiffness(),
        );
        Some(
            ((m * m * w * w * v0 * v0 - 2.0 * f * m * w * z * v0 + f * f)
                / (k * k * (1.0 - z * z)))
                .sqrt(),
        )
    }

    /// `A_c,min = F_d / (k_d + k_e)`, eq. (56).
    pub fn amplitude_min(&self) -> f64 {
        self.e_ss
    }

    /// What a push at `push_angle` (rad) from the face's normal asks of the friction at a pad of
    /// tangential stiffness `k_t` (N/m), stuck (`docs/friction.md`). The law asks
    /// `F_d tan(theta)` along the face; the law's `k_d` and the pad's `k_t` share it, so the
    /// friction holds `F_d tan(theta) k_t / (k_d + k_t)` against the normal force `F_ss`. At the
    /// first undershoot (eq. 57, `v0 = v_d`) the normal force dips to `k_e e_u` while the
    /// tangential one, settled by then, stays: the ratio grows by `e_ss / e_u`.
    pub fn friction_demand(&self, push_angle: f64, k_t: f64) -> FrictionDemand {
        let (k_d, k_e) = (self.params.k_d, self.params.k_e);
        let steady = push_angle.tan().abs() * (k_t / (k_d + k_t)) * ((k_d + k_e) / k_e);
        let normal_dip = self.undershoot().map_or(1.0, |(e_u, _)| e_u / self.e_ss);
        FrictionDemand {
            steady,
            normal_dip,
            at_undershoot: if normal_dip > 0.0 {
                steady / normal_dip
            } else {
                f64::INFINITY
            },
        }
    }

    /// The undershoot of eq. (57) at `v0 = v_d` and its time
    /// `t_u = (2 pi - asin(zeta_c)) / omega_d` (`docs/paper-notes.md`), or `None` if `zeta_c >= 1`.
    pub fn undershoot(&self) -> Option<(f64, f64)> {
        let wd = self.damped_frequency()?;
        let t_u = (2.0 * PI - self.zeta_c.asin()) / wd;
        let e = self.e_ss
            * (1.0 + (-self.zeta_c * self.omega_nc * t_u).exp() * (wd * t_u - PI / 2.0).sin());
        Some((e, t_u))
    }

    /// The contact error of (41) with `e(0) = 0`, `e_dot(0) = v0` and `F_des = F_d`: eq. (51) in
    /// the underdamped case, and the critically and overdamped solutions otherwise.
    pub fn contact_error(&self, t: f64, v0: f64) -> f64 {
        let (z, w, ess) = (self.zeta_c, self.omega_nc, self.e_ss);
        let s = z * w;
        if z < 1.0 {
            let wd = w * (1.0 - z * z).sqrt();
            let b = (v0 - s * ess) / wd;
            ess + (-s * t).exp() * (-ess * (wd * t).cos() + b * (wd * t).sin())
        } else if z == 1.0 {
            ess + (-w * t).exp() * (-ess + (v0 - w * ess) * t)
        } else {
            let r = w * (z * z - 1.0).sqrt();
            let (r1, r2) = (-s + r, -s - r);
            // e = ess + c1 e^{r1 t} + c2 e^{r2 t}, c1 + c2 = -ess, r1 c1 + r2 c2 = v0.
            let c1 = (v0 + r2 * ess) / (r1 - r2);
            let c2 = -ess - c1;
            ess + c1 * (r1 * t).exp() + c2 * (r2 * t).exp()
        }
    }

    /// The first local minimum of the contact error after onset for impact velocity `v0 > 0`: its
    /// value and time. `None` when there is none (`zeta_c >= 1`).
    pub fn first_minimum(&self, v0: f64) -> Option<(f64, f64)> {
        let wd = self.damped_frequency()?;
        let (z, ess) = (self.zeta_c, self.e_ss);
        let s = z * self.omega_nc;
        // e - ess = R e^{-s t} sin(wd t + psi), e_dot = R w e^{-s t} cos(wd t + psi + phi).
        let b = (v0 - s * ess) / wd;
        let psi = (-ess).atan2(b);
        let phi = z.asin();
        let theta0 = psi + phi;
        // Extrema where wd t + psi + phi = pi/2 + k pi; the first after t = 0 is a maximum
        // (e_dot(0) = v0 > 0), the next the minimum.
        let k = ((theta0 - PI / 2.0) / PI).floor() + 1.0;
        let theta_min = PI / 2.0 + (k + 1.0) * PI;
        let t = (theta_min - theta0) / wd;
        Some((self.contact_error(t, v0), t))
    }

    /// The first local maximum of the contact error after onset for impact velocity `v0 > 0`: its
    /// value and time (the peak contact force is `k_e` times it). `None` when there is none
    /// (`zeta_c >= 1`).
    pub fn first_maximum(&self, v0: f64) -> Option<(f64, f64)> {
        let wd = self.damped_frequency()?;
        let theta0 = self.phase(v0, wd);
        let k = ((theta0 - PI / 2.0) / PI).floor() + 1.0;
        let t = (PI / 2.0 + k * PI - theta0) / wd;
        Some((self.contact_error(t, v0), t))
    }

    /// `wd t + psi + phi` at `t = 0`: the phase of `e_dot` in the underdamped response.
    fn phase(&self, v0: f64, wd: f64) -> f64 {
        let s = self.zeta_c * self.omega_nc;
        let b = (v0 - s * self.e_ss) / wd;
        (-self.e_ss).atan2(b) + self.zeta_c.asin()
    }

    /// The settling time of the contact error of (41) for impact velocity `v0`: the last time
    /// after onset at which `|e - e_ss|` exceeds `band * e_ss` (s). Underdamped: the extrema
    /// decay by `exp(-zeta_c omega_nc pi / omega_d)` each, so the last one outside the band is
    /// found in closed form and the crossing after it by bisection; otherwise by a scan and
    /// bisection of the monotone tail.
    pub fn settling_time(&self, v0: f64, band: f64) -> f64 {
        let b = band * self.e_ss;
        let dev = |t: f64| (self.contact_error(t, v0) - self.e_ss).abs() - b;
        if dev(0.0) <= 0.0 {
            return 0.0;
        }
        let cross = |mut lo: f64, mut hi: f64| {
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if dev(mid) > 0.0 { lo = mid } else { hi = mid }
            }
            hi
        };
        let s = self.zeta_c * self.omega_nc;
        match (self.damped_frequency(), self.first_maximum(v0)) {
            (Some(wd), Some((_, t0))) => {
                let half = PI / wd;
                let d0 = dev(t0) + b;
                // |e - e_ss| at the k-th extremum is d0 exp(-s k half).
                let k = if d0 <= b {
                    0.0
                } else {
                    ((d0 / b).ln() / (s * half)).floor() + 1.0
                };
                let lo = if k == 0.0 { 0.0 } else { t0 + (k - 1.0) * half };
                cross(lo, t0 + k * half)
            }
            _ => {
                // The slowest rate of the overdamped or critical response.
                let z = self.zeta_c;
                let slow = self.omega_nc * (z - (z * z - 1.0).max(0.0).sqrt());
                let (n, end) = (4000, 60.0 / slow);
                let h = end / n as f64;
                let last = (0..=n)
                    .rev()
                    .find(|&i| dev(i as f64 * h) > 0.0)
                    .unwrap_or(0);
                cross(last as f64 * h, (last + 1) as f64 * h)
            }
        }
    }

    /// The upper end `v_max` of the contact-retention envelope `(0, v_max]`: impact velocities up to
    /// it keep `e > 0` over the whole response, faster ones make the first minimum reach zero.
    /// `None` (no bound) when `zeta_c >= 1`. Found by bisection to full precision.
    pub fn envelope_max(&self) -> Option<f64> {
        self.damped_frequency()?;
        let e_min = |v: f64| {
            self.first_minimum(v)
                .map(|(e, _)| e)
                .unwrap_or(f64::INFINITY)
        };
        let (mut lo, mut hi) = (self.v_d, 2.0 * self.v_d);
        // At most the doublings that reach the largest f64 from the smallest normal one.
        let mut doublings = 0;
        while e_min(hi) > 0.0 {
            lo = hi;
            hi *= 2.0;
            doublings += 1;
            if !hi.is_finite() || doublings > 2100 {
                return None;
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if e_min(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }

    /// `v_max / v_d`, the envelope's margin over the design velocity.
    pub fn envelope_ratio(&self) -> Option<f64> {
        self.envelope_max().map(|v| v / self.v_d)
    }
}
