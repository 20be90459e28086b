//! Classical RK4 with a fixed step, first-same-as-last, and a cubic Hermite dense output from
//! the rates at both ends of the step.

use super::{Integrator, RateFn, Trial};
use crate::SimError;

/// Classical RK4.
pub struct Rk4 {
    n: usize,
    dt: f64,
    k: [Vec<f64>; 4],
    xi: Vec<f64>,
    end: Vec<f64>,
    end_rate: Vec<f64>,
    dense_h: f64,
    fsal: Vec<f64>,
    have_fsal: bool,
}

const CS: [f64; 4] = [0.0, 0.5, 0.5, 1.0];

impl Rk4 {
    /// Buffers for tangent dimension `n`, step `dt`.
    pub fn new(n: usize, dt: f64) -> Self {
        let v = || vec![0.0; n];
        Self {
            n,
            dt,
            k: [v(), v(), v(), v()],
            xi: v(),
            end: v(),
            end_rate: v(),
            dense_h: dt,
            fsal: v(),
            have_fsal: false,
        }
    }

    /// Stages 2-4 and the end offset, given the first stage in `k[0]`.
    fn stages(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        let n = self.n;
        for s in 1..4 {
            for i in 0..n {
                self.xi[i] = CS[s] * h * self.k[s - 1][i];
            }
            let (xi, k) = (&self.xi, &mut self.k[s]);
            f(t + CS[s] * h, xi, k)?;
        }
        for i in 0..n {
            self.end[i] =
                h / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        Ok(())
    }
}

impl Integrator for Rk4 {
    fn next_step(&self) -> f64 {
        self.dt
    }

    fn attempt(
        &mut self,
        t: f64,
        h: f64,
        _scale: &[f64],
        f: &mut RateFn<'_>,
    ) -> Result<Trial, SimError> {
        if self.have_fsal {
            self.k[0].copy_from_slice(&self.fsal);
        } else {
            self.xi.fill(0.0);
            let k = &mut self.k[0];
            f(t, &self.xi, k)?;
        }
        self.stages(t, h, f)?;
        Ok(Trial::Accepted)
    }

    fn shorten(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        self.stages(t, h, f)
    }

    fn end_offset(&self) -> &[f64] {
        &self.end
    }

    fn first_rate(&self) -> &[f64] {
        &self.k[0]
    }

    /// Evaluates the tangent rate at the step's end (the Hermite's end slope; the run passes the
    /// untangled rate of this evaluation back to [`Integrator::accept`] as the next first stage).
    fn prepare_dense(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        let (end, rate) = (&self.end, &mut self.end_rate);
        f(t + h, end, rate)?;
        self.dense_h = h;
        Ok(())
    }

    fn dense_offset(&self, theta: f64, out: &mut [f64]) {
        super::hermite_offset(
            theta,
            self.dense_h,
            &self.k[0],
            &self.end,
            &self.end_rate,
            out,
        );
    }

    fn accept(&mut self, _h: f64, event: bool, end_rate: &[f64]) {
        if event {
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
    fn fourth_order_and_hermite_dense_output_third_locally() {
        let run = |h: f64| super::super::tests::errors(&mut Rk4::new(2, h), h, 1.0);
        let (g1, d1) = run(0.02);
        let (g2, d2) = run(0.01);
        assert!((g1 / g2 - 16.0).abs() < 1.0, "error ratio {}", g1 / g2);
        // Cubic Hermite: local error O(h^4), so halving the step divides it by about 16.
        assert!(d1 < 1e-7 && d1 / d2 > 12.0, "dense: {d1:e} -> {d2:e}");
    }
}
