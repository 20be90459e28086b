//! Dormand-Prince 5(4): adaptive steps with first-same-as-last and its fourth-order dense output
//! (Hairer, Norsett & Wanner, DOPRI5).

use super::{Integrator, RateFn, Trial};
use crate::SimError;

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

/// Dormand-Prince 5(4) with its step-size control.
pub struct Dopri5 {
    n: usize,
    max_step: f64,
    k: [Vec<f64>; 7],
    xi: Vec<f64>,
    end: Vec<f64>,
    dense: [Vec<f64>; 5],
    fsal: Vec<f64>,
    have_fsal: bool,
    h: f64,
    last_error: f64,
}

impl Dopri5 {
    /// Buffers for tangent dimension `n`; steps no longer than `max_step`. The tolerances enter
    /// through the error scales the run supplies (`atol + rtol |y|`).
    pub fn new(n: usize, max_step: f64) -> Self {
        let v = || vec![0.0; n];
        Self {
            n,
            max_step,
            k: [v(), v(), v(), v(), v(), v(), v()],
            xi: v(),
            end: v(),
            dense: [v(), v(), v(), v(), v()],
            fsal: v(),
            have_fsal: false,
            h: 1e-3f64.min(max_step),
            last_error: 0.0,
        }
    }

    /// Stages 2-7 and the end offset, given the first stage in `k[0]`; returns the scaled error
    /// norm when `scale` is given.
    fn stages(
        &mut self,
        t: f64,
        h: f64,
        scale: Option<&[f64]>,
        f: &mut RateFn<'_>,
    ) -> Result<f64, SimError> {
        let n = self.n;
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
            // Components with an infinite scale (bookkeeping) do not enter the norm.
            if let Some(scale) = scale
                && scale[i].is_finite()
            {
                let r = h * e / scale[i];
                sum += r * r;
                counted += 1;
            }
        }
        Ok((sum / counted.max(1) as f64).sqrt())
    }
}

impl Integrator for Dopri5 {
    fn next_step(&self) -> f64 {
        self.h.min(self.max_step)
    }

    fn attempt(
        &mut self,
        t: f64,
        h: f64,
        scale: &[f64],
        f: &mut RateFn<'_>,
    ) -> Result<Trial, SimError> {
        self.xi.fill(0.0);
        if self.have_fsal {
            self.k[0].copy_from_slice(&self.fsal);
        } else {
            let k = &mut self.k[0];
            f(t, &self.xi, k)?;
        }
        let err = self.stages(t, h, Some(scale), f)?;
        if !err.is_finite() {
            return Err(SimError::NonFinite {
                time: t,
                what: "the integrator's error estimate",
            });
        }
        if err > 1.0 {
            if !self.have_fsal {
                self.fsal.copy_from_slice(&self.k[0]);
                self.have_fsal = true;
            }
            self.h = h * (0.9 * err.powf(-0.2)).max(0.2);
            if self.h < 1e-12 * (1.0 + t) {
                return Err(SimError::StepSizeUnderflow {
                    time: t,
                    step: self.h,
                });
            }
            return Ok(Trial::Rejected);
        }
        self.last_error = err;
        Ok(Trial::Accepted)
    }

    fn shorten(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        self.stages(t, h, None, f).map(|_| ())
    }

    fn end_offset(&self) -> &[f64] {
        &self.end
    }

    fn first_rate(&self) -> &[f64] {
        &self.k[0]
    }

    fn prepare_dense(&mut self, _t: f64, h: f64, _f: &mut RateFn<'_>) -> Result<(), SimError> {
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
        Ok(())
    }

    fn dense_offset(&self, theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        for i in 0..self.n {
            let d = &self.dense;
            out[i] =
                d[0][i] + theta * (d[1][i] + t1 * (d[2][i] + theta * (d[3][i] + t1 * d[4][i])));
        }
    }

    fn accept(&mut self, h: f64, event: bool, end_rate: &[f64]) {
        self.h = h * (0.9 * self.last_error.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
        if event {
            self.h = self.h.max(1e-6);
            self.have_fsal = false;
        } else {
            self.fsal.copy_from_slice(end_rate);
            self.have_fsal = true;
        }
    }

    fn restart(&mut self) {
        self.have_fsal = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifth_order_and_dense_output_fourth() {
        let run = |h: f64| super::super::tests::errors(&mut Dopri5::new(2, 1.0), h, 10.0);
        let (g1, d1) = run(0.1);
        let (g2, d2) = run(0.05);
        assert!(
            g1 < 2e-8 && (25.0..40.0).contains(&(g1 / g2)),
            "global order: ratio {}",
            g1 / g2
        );
        // The continuous extension is 4th order locally: error ratio >= 2^4 under halving.
        assert!(d1 < 1e-7 && d1 / d2 > 14.0, "dense order: {d1:e} -> {d2:e}");
    }

    #[test]
    fn rejects_a_step_too_large_and_shrinks_it() {
        let mut m = Dopri5::new(2, 10.0);
        let mut f = super::super::tests::oscillator([0.0, 1.0]);
        let tight = [1e-10, 1e-10];
        assert_eq!(
            m.attempt(0.0, 1.0, &tight, &mut f).unwrap(),
            Trial::Rejected
        );
        assert!(m.next_step() < 1.0 && m.next_step() >= 0.2);
        // Accepted at a small enough step, which then grows by at most 5x.
        let h = 1e-3;
        assert_eq!(m.attempt(0.0, h, &tight, &mut f).unwrap(), Trial::Accepted);
        m.accept(h, false, &[1.0, 0.0]);
        assert!(m.next_step() <= 5.0 * h && m.next_step() > h);
    }
}
