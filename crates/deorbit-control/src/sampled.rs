//! Stability of the impedance loop under sampled control (`docs/sampled-control.md`).
//!
//! Along the contact normal the law (24) cancels the plant's response to the measured contact
//! force and imposes `e'' + b e' + a e = 0` (`a = omega_n^2`, `b = 2 zeta omega_n`: the designed
//! free-space or contact response). Under sampled control the command is computed from the
//! sample at `t_k` (taken `d` periods earlier with a delay) and held for one period `T`, while the
//! contact force keeps acting: within a hold the relative motion of the end-effector and the
//! target is a free oscillator at `w = sqrt(k_e / m_r)`, `m_r` the reduced mass of the
//! end-effector's effective mass along the normal and the target's (`w = 0` in free space). Over
//! one period, with `c = cos wT`, `g1 = (1 - c) / w^2`, `g2 = sin(wT) / w`,
//!
//! `x_{k+1} = Phi x_k + Gamma u_k`, `Phi = [c, g2; -w^2 g2, c]`, `Gamma = [g1; g2]`,
//! `u_k = (w^2 - a) e_{k-d} - b e'_{k-d}`,
//!
//! whose characteristic polynomial is `z^d (z^2 - 2 c z + 1) - b1 z - b0` with
//! `b1 = k1 g1 + k2 g2`, `b0 = k1 g1 - k2 g2`, `k1 = w^2 - a`, `k2 = -b`. A damper within the
//! hold (`e'' = u - w^2 e - gamma e'`, a stuck pad's tangential damping over the reduced mass,
//! which the law cancels as measured: `k2 = gamma - b`) makes `Phi` and `Gamma` the damped
//! oscillator's, from the exponential of `[[0, 1, 0], [-w^2, -gamma, 1], [0, 0, 0]] T`, and the
//! polynomial `z^d (z^2 - tr(Phi) z + det(Phi)) - b1 z - b0` with `b1 = k1 G1 + k2 G2`,
//! `b0 = k1 (P12 G2 - P22 G1) + k2 (P21 G1 - P11 G2)`. The loop is stable when
//! every root is inside the unit circle: the spectral radius below 1, found here by the
//! Schur-Cohn test on the polynomial scaled to circles of radius `r`, bisected.

/// The longest measurement delay (in periods) whose loop is assessed: the polynomial has degree
/// `delay + 2`, and the Schur-Cohn recursion costs its square.
pub const MAX_ASSESSED_DELAY: usize = 200;

/// One phase of the impedance loop along the contact normal, under a zero-order hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldLoop {
    /// The designed natural frequency of the error (rad/s): `omega_nf` or `omega_nc`.
    pub omega_n: f64,
    /// The designed damping ratio: `zeta_f` or `zeta_c`.
    pub zeta: f64,
    /// The plant's own frequency within a hold, `sqrt(k_e / m_r)` (rad/s); 0 in free space.
    pub hold_frequency: f64,
    /// The plant's own damping rate within a hold, `c / m_r` (1/s): 0 for the wrist's spring;
    /// a stuck pad's tangential damper over the reduced mass (the law cancels it as measured).
    pub hold_damping: f64,
    /// The measurement delay, in periods.
    pub delay: usize,
}

impl HeldLoop {
    /// The free-space phase of `design` (no contact force within a hold).
    pub fn free_space(design: &crate::ImpedanceDesign, delay: usize) -> Self {
        Self {
            omega_n: design.params.omega_nf,
            zeta: design.params.zeta_f,
            hold_frequency: 0.0,
            hold_damping: 0.0,
            delay,
        }
    }

    /// The contact phase of `design` with `reduced_mass` (kg): the end-effector's effective
    /// mass along the normal and the target's, `m_e m_t / (m_e + m_t)`.
    pub fn contact(design: &crate::ImpedanceDesign, reduced_mass: f64, delay: usize) -> Self {
        Self {
            omega_n: design.omega_nc,
            zeta: design.zeta_c,
            hold_frequency: (design.params.k_e / reduced_mass).sqrt(),
            hold_damping: 0.0,
            delay,
        }
    }

    /// The characteristic polynomial of the one-period map at `period` (coefficients of
    /// `z^0, z^1, ...`).
    pub fn polynomial(&self, period: f64) -> Vec<f64> {
        if self.hold_damping != 0.0 {
            return self.damped_polynomial(period);
        }
        let w = self.hold_frequency;
        let (g1, g2, c) = if w > 0.0 {
            let half = (0.5 * w * period).sin() / w;
            (
                2.0 * half * half,
                (w * period).sin() / w,
                (w * period).cos(),
            )
        } else {
            (0.5 * period * period, period, 1.0)
        };
        let a = self.omega_n * self.omega_n;
        let b = 2.0 * self.zeta * self.omega_n;
        let (k1, k2) = (w * w - a, -b);
        let (b1, b0) = (k1 * g1 + k2 * g2, k1 * g1 - k2 * g2);
        let d = self.delay;
        let mut p = vec![0.0; d + 3];
        p[d + 2] += 1.0;
        p[d + 1] -= 2.0 * c;
        p[d] += 1.0;
        p[1] -= b1;
        p[0] -= b0;
        p
    }

    /// [`HeldLoop::polynomial`] with a damper within the hold (module docs).
    fn damped_polynomial(&self, period: f64) -> Vec<f64> {
        let (w, g) = (self.hold_frequency, self.hold_damping);
        let m = nalgebra::Matrix3::new(0.0, 1.0, 0.0, -w * w, -g, 1.0, 0.0, 0.0, 0.0) * period;
        let e = m.exp();
        let (p11, p12, p21, p22) = (e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]);
        let (g1, g2) = (e[(0, 2)], e[(1, 2)]);
        let a = self.omega_n * self.omega_n;
        let b = 2.0 * self.zeta * self.omega_n;
        let (k1, k2) = (w * w - a, g - b);
        let b1 = k1 * g1 + k2 * g2;
        let b0 = k1 * (p12 * g2 - p22 * g1) + k2 * (p21 * g1 - p11 * g2);
        let d = self.delay;
        let mut p = vec![0.0; d + 3];
        p[d + 2] += 1.0;
        p[d + 1] -= p11 + p22;
        p[d] += p11 * p22 - p12 * p21;
        p[1] -= b1;
        p[0] -= b0;
        p
    }

    /// The spectral radius of the one-period map at `period` (below 1: stable); `None` when the
    /// delay is longer than [`MAX_ASSESSED_DELAY`] or the inputs are not finite.
    pub fn radius(&self, period: f64) -> Option<f64> {
        if self.delay > MAX_ASSESSED_DELAY {
            return None;
        }
        let p = self.polynomial(period);
        if p.iter().any(|c| !c.is_finite()) {
            return None;
        }
        // Every root is within the Cauchy bound.
        let lead = p[p.len() - 1];
        let mut hi = 1.0 + p.iter().map(|c| (c / lead).abs()).fold(0.0, f64::max);
        let mut lo = 0.0;
        let mut scaled = vec![0.0; p.len()];
        for _ in 0..200 {
            let r = 0.5 * (lo + hi);
            if hi - lo <= 1e-13 * hi {
                break;
            }
            let mut ri = 1.0;
            for (s, c) in scaled.iter_mut().zip(&p) {
                *s = c * ri;
                ri *= r;
            }
            if inside_unit_circle(&scaled) {
                hi = r;
            } else {
                lo = r;
            }
        }
        Some(hi)
    }

    /// The longest period below which the loop is stable at every period: the first period,
    /// scanning up from `0.001 / f` (`f` the larger of `omega_n` and the hold frequency) in steps
    /// of 2%, at which the spectral radius reaches 1, refined by bisection. `None` when the loop
    /// is stable up to `1000 / f` or cannot be assessed.
    pub fn stable_below(&self) -> Option<f64> {
        let f = self.omega_n.max(self.hold_frequency);
        if !(f.is_finite() && f > 0.0) {
            return None;
        }
        let unstable = |t: f64| self.radius(t).map(|r| r >= 1.0);
        let mut lo = 1e-3 / f;
        if unstable(lo)? {
            return Some(0.0);
        }
        while lo < 1e3 / f {
            let hi = lo * 1.02;
            if unstable(hi)? {
                let (mut a, mut b) = (lo, hi);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if unstable(m)? {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                return Some(a);
            }
            lo = hi;
        }
        None
    }
}

/// Whether every root of the real polynomial `p` (coefficients of `z^0, z^1, ...`, the last
/// non-zero) is strictly inside the unit circle: the Schur-Cohn recursion, which replaces `p` by
/// `(p_n p(z) - p_0 p*(z)) / z` (degree one less, as many roots inside when `|p_0| < |p_n|`),
/// rescaled to a largest coefficient of 1 at each step.
fn inside_unit_circle(p: &[f64]) -> bool {
    let mut cur = p.to_vec();
    let mut next = Vec::with_capacity(p.len());
    while cur.len() > 1 {
        let n = cur.len() - 1;
        let (p0, pn) = (cur[0], cur[n]);
        // (NaN coefficients fail too.)
        if pn.is_nan() || p0.is_nan() || pn.abs() <= p0.abs() {
            return false;
        }
        next.clear();
        next.extend((0..n).map(|j| pn * cur[j + 1] - p0 * cur[n - j - 1]));
        let largest = next.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if !(largest.is_finite() && largest > 0.0) {
            return false;
        }
        next.iter_mut().for_each(|c| *c /= largest);
        std::mem::swap(&mut cur, &mut next);
    }
    true
}
