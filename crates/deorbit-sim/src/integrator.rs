//! Explicit Runge-Kutta steps on the plant's manifold: fixed-step RK4 and adaptive Dormand-Prince
//! 5(4) with its fourth-order dense output.
//!
//! Stages are taken in the tangent space at the step's start (Runge-Kutta Munthe-Kaas): the state
//! is `y0 (+) xi` and the rotation parts of `xi` evolve with `dexp^-1`, so quaternions stay unit and
//! the order of the scheme is kept. The caller supplies the tangent rate `f(t, xi) -> xi_dot`.

/// Which integrator a run uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegratorKind {
    /// Classical RK4 with a fixed step (s).
    Rk4 {
        /// Step size (s).
        dt: f64,
    },
    /// Dormand-Prince 5(4), adaptive, with dense output.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step (s).
        max_step: f64,
    },
}

impl Default for IntegratorKind {
    fn default() -> Self {
        // Tight enough that the paper example's figures do not move when it is tightened further
        // (first undershoot within 4e-4 e_ss of eq. 57 at 1e-7 ... 1e-10), loose enough to run
        // the 130 s example in ~5,700 right-hand-side evaluations.
        IntegratorKind::Dopri5 {
            rtol: 1e-8,
            atol: 1e-11,
            max_step: 0.5,
        }
    }
}

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
// Dense-output coefficients (Hairer, Norsett & Wanner, DOPRI5 continuous extension).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Stage buffers of a Runge-Kutta step in a tangent space of dimension `n`.
pub struct RkStepper {
    n: usize,
    k: [Vec<f64>; 7],
    xi: Vec<f64>,
    /// Tangent offset of the step's end from its start.
    pub end: Vec<f64>,
    err: Vec<f64>,
    dense: [Vec<f64>; 5],
}

impl RkStepper {
    /// Buffers for tangent dimension `n`.
    pub fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            n,
            k: [v(), v(), v(), v(), v(), v(), v()],
            xi: v(),
            end: v(),
            err: v(),
            dense: [v(), v(), v(), v(), v()],
        }
    }

    /// One RK4 step of size `h` from `t`; `f(t, xi, rate)` is the tangent rate at offset `xi`.
    /// The end offset is left in `self.end`.
    pub fn rk4<E2>(
        &mut self,
        t: f64,
        h: f64,
        mut f: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E2>,
    ) -> Result<(), E2> {
        let n = self.n;
        let cs = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            for i in 0..n {
                self.xi[i] = if s == 0 {
                    0.0
                } else {
                    cs[s] * h * self.k[s - 1][i]
                };
            }
            let (xi, k) = (&self.xi, &mut self.k[s]);
            f(t + cs[s] * h, xi, k)?;
        }
        for i in 0..n {
            self.end[i] =
                h / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        Ok(())
    }

    /// One step of RK4 (`fixed`, error estimate 0) or of Dormand-Prince 5(4) (returns its scaled
    /// error estimate).
    pub fn step<E2>(
        &mut self,
        fixed: bool,
        t: f64,
        h: f64,
        first_rate: Option<&[f64]>,
        scale: &[f64],
        f: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E2>,
    ) -> Result<f64, E2> {
        if fixed {
            self.rk4(t, h, f).map(|()| 0.0)
        } else {
            self.dopri5(t, h, first_rate, scale, f)
        }
    }

    /// One Dormand-Prince step of size `h` from `t`. Returns the scaled error norm (accept when
    /// <= 1) given per-component scales `scale[i] = atol + rtol |y_i|`. `first_rate`, when given,
    /// is the tangent rate at the step's start (first-same-as-last: the caller keeps the untangled
    /// rate of the previous step's last stage, which is evaluated exactly at this step's start).
    pub fn dopri5<E2>(
        &mut self,
        t: f64,
        h: f64,
        first_rate: Option<&[f64]>,
        scale: &[f64],
        mut f: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E2>,
    ) -> Result<f64, E2> {
        let n = self.n;
        self.xi.fill(0.0);
        match first_rate {
            Some(k1) => self.k[0].copy_from_slice(k1),
            None => {
                let k = &mut self.k[0];
                f(t, &self.xi, k)?;
            }
        }
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += A[s][j] * self.k[j][i];
                }
                self.xi[i] = h * acc;
            }
            let (xi, k) = (&self.xi, &mut self.k[s]);
            f(t + C[s] * h, xi, k)?;
        }
        let mut sum = 0.0;
        let mut counted = 0usize;
        for i in 0..n {
            let mut y = 0.0;
            let mut e = 0.0;
            for s in 0..7 {
                y += B[s] * self.k[s][i];
                e += E[s] * self.k[s][i];
            }
            self.end[i] = h * y;
            self.err[i] = h * e;
            // Components with an infinite scale (bookkeeping) do not enter the norm.
            if scale[i].is_finite() {
                let r = self.err[i] / scale[i];
                sum += r * r;
                counted += 1;
            }
        }
        Ok((sum / counted.max(1) as f64).sqrt())
    }

    /// The first stage's rate of the last step (the tangent rate at the step's start).
    pub fn first_rate(&self) -> &[f64] {
        &self.k[0]
    }

    /// Prepares the dense output of the last accepted Dormand-Prince step of size `h`.
    pub fn prepare_dense(&mut self, h: f64) {
        for i in 0..self.n {
            let ydiff = self.end[i];
            let bspl = h * self.k[0][i] - ydiff;
            self.dense[0][i] = 0.0;
            self.dense[1][i] = ydiff;
            self.dense[2][i] = bspl;
            self.dense[3][i] = ydiff - h * self.k[6][i] - bspl;
            let mut d = 0.0;
            for s in 0..7 {
                d += D[s] * self.k[s][i];
            }
            self.dense[4][i] = h * d;
        }
    }

    /// Tangent offset at fraction `theta` in [0, 1] of the last accepted Dormand-Prince step
    /// (after [`RkStepper::prepare_dense`]).
    pub fn dense_offset(&self, theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        for i in 0..self.n {
            let d = &self.dense;
            out[i] =
                d[0][i] + theta * (d[1][i] + t1 * (d[2][i] + theta * (d[3][i] + t1 * d[4][i])));
        }
    }

    /// Tangent offset at fraction `theta` of the last RK4 step: cubic Hermite from the end offset
    /// and the first and last stage rates.
    pub fn hermite_offset(&self, theta: f64, h: f64, end_rate: &[f64], out: &mut [f64]) {
        let (t2, t3) = (theta * theta, theta * theta * theta);
        let h10 = t3 - 2.0 * t2 + theta;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        for i in 0..self.n {
            out[i] = h10 * h * self.k[0][i] + h01 * self.end[i] + h11 * h * end_rate[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y'' = -y from y = 0, y' = 1: y = sin t.
    fn osc(_t: f64, xi: &[f64], out: &mut [f64], y0: [f64; 2]) -> Result<(), ()> {
        out[0] = y0[1] + xi[1];
        out[1] = -(y0[0] + xi[0]);
        Ok(())
    }

    /// Global error at t = 10 and worst dense-output error, fixed steps of size h.
    fn dopri5_errors(h: f64) -> (f64, f64) {
        let mut s = RkStepper::new(2);
        let mut y = [0.0, 1.0];
        let mut t = 0.0;
        let mut worst_dense = 0.0f64;
        let steps = (10.0 / h).round() as usize;
        for _ in 0..steps {
            let y0 = y;
            let err = s
                .dopri5(t, h, None, &[1e-8, 1e-8], |tt, xi, out| {
                    osc(tt, xi, out, y0)
                })
                .unwrap();
            assert!(err.is_finite());
            s.prepare_dense(h);
            let mut o = [0.0; 2];
            for k in 1..10 {
                let th = k as f64 / 10.0;
                s.dense_offset(th, &mut o);
                worst_dense = worst_dense.max((y0[0] + o[0] - (t + th * h).sin()).abs());
            }
            y = [y0[0] + s.end[0], y0[1] + s.end[1]];
            t += h;
        }
        ((y[0] - t.sin()).abs(), worst_dense)
    }

    #[test]
    fn dopri5_is_fifth_order_and_dense_output_fourth() {
        let (g1, d1) = dopri5_errors(0.1);
        let (g2, d2) = dopri5_errors(0.05);
        println!("DP5 global error {g1:.2e} -> {g2:.2e}, dense {d1:.2e} -> {d2:.2e}");
        assert!(
            g1 < 2e-8 && (25.0..40.0).contains(&(g1 / g2)),
            "global order: ratio {}",
            g1 / g2
        );
        // The continuous extension is 4th order locally: error ratio >= 2^4 under halving.
        assert!(d1 < 1e-7 && d1 / d2 > 14.0, "dense order: {d1:e} -> {d2:e}");
    }

    #[test]
    fn rk4_is_fourth_order() {
        let run = |h: f64| {
            let mut s = RkStepper::new(2);
            let mut y = [0.0, 1.0];
            let steps = (1.0 / h).round() as usize;
            for i in 0..steps {
                let y0 = y;
                s.rk4(i as f64 * h, h, |tt, xi, out| osc(tt, xi, out, y0))
                    .unwrap();
                y = [y0[0] + s.end[0], y0[1] + s.end[1]];
            }
            (y[0] - 1f64.sin()).abs()
        };
        let ratio = run(0.02) / run(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }
}
