//! Explicit Runge-Kutta steps on the plant's manifold, behind one [`Integrator`] trait: each
//! method owns its step control and its dense output, so the run loop never asks which one runs.
//!
//! Stages are taken in the tangent space at the step's start (Runge-Kutta Munthe-Kaas): the state
//! is `y0 (+) xi` and the rotation parts of `xi` evolve with `dexp^-1`, so quaternions stay unit and
//! the order of the scheme is kept. The caller supplies the tangent rate `f(t, xi) -> xi_dot`.
//!
//! Adding a method: a new file with a type implementing [`Integrator`] and its settings
//! implementing [`IntegratorMethod`], handed to a run as `IntegratorKind::Custom`, and its name
//! in the scenario parser; nothing in the engine changes (a test drives the paper's example with
//! a method defined in the test file alone). RK4 and Dormand-Prince are built in as variants so
//! that scenarios compare and print by value.

mod dop853;
mod dopri5;
mod rk4;

pub use dop853::Dop853;
pub use dopri5::Dopri5;
pub use rk4::Rk4;

use crate::SimError;

/// The tangent rate the integrators call: `f(t, xi, xi_dot)`.
pub type RateFn<'a> = dyn FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError> + 'a;

/// The settings of an integration method defined outside this crate: how to build it, and what
/// the engine needs to know of it.
pub trait IntegratorMethod: std::fmt::Debug + Send + Sync {
    /// The method's name (for messages and comparison).
    fn name(&self) -> &str;
    /// The integrator for a tangent space of dimension `dim`.
    fn build(&self, dim: usize) -> Box<dyn Integrator>;
    /// The largest step it takes (s).
    fn largest_step(&self) -> f64;
    /// Its settings by scenario key, each of which must be finite and positive.
    fn settings(&self) -> Vec<(&'static str, f64)>;
    /// `(rtol, atol)` when the error scales follow the state (`atol + rtol |y|`), `None` for a
    /// fixed-step method.
    fn tolerances(&self) -> Option<(f64, f64)> {
        None
    }
}

/// Which integrator a run uses, with its settings.
#[derive(Clone, Debug)]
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
    /// Dormand-Prince 8(5,3), adaptive, with dense output: far smaller errors than
    /// [`IntegratorKind::Dopri5`] at the same tolerances, for 10-35% more evaluations on the
    /// examples.
    Dop853 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step (s).
        max_step: f64,
    },
    /// A method defined elsewhere.
    Custom(std::sync::Arc<dyn IntegratorMethod>),
}

impl PartialEq for IntegratorKind {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (IntegratorKind::Rk4 { dt: a }, IntegratorKind::Rk4 { dt: b }) => a == b,
            (
                IntegratorKind::Dopri5 {
                    rtol: a,
                    atol: b,
                    max_step: c,
                },
                IntegratorKind::Dopri5 {
                    rtol: x,
                    atol: y,
                    max_step: z,
                },
            ) => (a, b, c) == (x, y, z),
            (
                IntegratorKind::Dop853 {
                    rtol: a,
                    atol: b,
                    max_step: c,
                },
                IntegratorKind::Dop853 {
                    rtol: x,
                    atol: y,
                    max_step: z,
                },
            ) => (a, b, c) == (x, y, z),
            (IntegratorKind::Custom(a), IntegratorKind::Custom(b)) => {
                a.name() == b.name() && a.settings() == b.settings()
            }
            _ => false,
        }
    }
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

impl IntegratorKind {
    /// The integrator for a tangent space of dimension `dim`.
    pub fn build(&self, dim: usize) -> Box<dyn Integrator> {
        match *self {
            IntegratorKind::Rk4 { dt } => Box::new(Rk4::new(dim, dt)),
            IntegratorKind::Dopri5 { max_step, .. } => Box::new(Dopri5::new(dim, max_step)),
            IntegratorKind::Dop853 { max_step, .. } => Box::new(Dop853::new(dim, max_step)),
            IntegratorKind::Custom(ref m) => m.build(dim),
        }
    }

    /// `(rtol, atol)` of an adaptive method (its error scales follow the state unless the
    /// scenario gives physical ones), `None` for a fixed step.
    pub fn tolerances(&self) -> Option<(f64, f64)> {
        match *self {
            IntegratorKind::Rk4 { .. } => None,
            IntegratorKind::Dopri5 { rtol, atol, .. }
            | IntegratorKind::Dop853 { rtol, atol, .. } => Some((rtol, atol)),
            IntegratorKind::Custom(ref m) => m.tolerances(),
        }
    }

    /// The largest step the method takes (s): a bound on the number of steps a run needs.
    pub fn largest_step(&self) -> f64 {
        match *self {
            IntegratorKind::Rk4 { dt } => dt,
            IntegratorKind::Dopri5 { max_step, .. } | IntegratorKind::Dop853 { max_step, .. } => {
                max_step
            }
            IntegratorKind::Custom(ref m) => m.largest_step(),
        }
    }

    /// The settings by scenario key (`simulation.<key>`), for validation messages.
    pub fn settings(&self) -> Vec<(&'static str, f64)> {
        match *self {
            IntegratorKind::Rk4 { dt } => vec![("dt", dt)],
            IntegratorKind::Dopri5 {
                rtol,
                atol,
                max_step,
            }
            | IntegratorKind::Dop853 {
                rtol,
                atol,
                max_step,
            } => vec![("rtol", rtol), ("atol", atol), ("max_step", max_step)],
            IntegratorKind::Custom(ref m) => m.settings(),
        }
    }
}

/// The cubic Hermite offset at fraction `theta` of a step of size `h` from offset 0 with slope
/// `start_rate` to offset `end` with slope `end_rate` (the dense output of RK4-like methods).
pub fn hermite_offset(
    theta: f64,
    h: f64,
    start_rate: &[f64],
    end: &[f64],
    end_rate: &[f64],
    out: &mut [f64],
) {
    let (t2, t3) = (theta * theta, theta * theta * theta);
    let h10 = t3 - 2.0 * t2 + theta;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    for i in 0..out.len() {
        out[i] = h10 * h * start_rate[i] + h01 * end[i] + h11 * h * end_rate[i];
    }
}

/// What an attempted step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trial {
    /// The step is within tolerance; its end offset is [`Integrator::end_offset`].
    Accepted,
    /// The step was rejected; the next attempt uses a smaller step.
    Rejected,
}

/// One explicit method with its own step control and dense output.
///
/// A run calls, per accepted step: [`Integrator::attempt`] (until accepted), optionally
/// [`Integrator::shorten`] (event location: the same step over a shorter size, reusing its first
/// stage), [`Integrator::prepare_dense`] once on the final size, then [`Integrator::accept`].
pub trait Integrator: Send {
    /// The step size to try next, before it is cut at the next stop (control sample, end).
    fn next_step(&self) -> f64;
    /// Attempts a step of size `h` from `t`. `scale[i]` is the error scale of component `i`
    /// (`atol + rtol |y_i|`, infinite for components that do not enter the error norm).
    fn attempt(
        &mut self,
        t: f64,
        h: f64,
        scale: &[f64],
        f: &mut RateFn<'_>,
    ) -> Result<Trial, SimError>;
    /// Re-takes the last attempted step from `t` over `h` (shorter), reusing its first stage.
    fn shorten(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError>;
    /// Tangent offset of the last step's end from its start.
    fn end_offset(&self) -> &[f64];
    /// The tangent rate at the last step's start.
    fn first_rate(&self) -> &[f64];
    /// Prepares the dense output of the last step, of size `h` (RK4 evaluates the rate at the
    /// step's end here, once).
    fn prepare_dense(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError>;
    /// Tangent offset at fraction `theta` in [0, 1] of the last step (after `prepare_dense`).
    fn dense_offset(&self, theta: f64, out: &mut [f64]);
    /// The last step, of size `h`, is accepted. `end_rate` is the untangled rate at its end (the
    /// next step's first stage, if `restart` is false); `restart` says the next step must
    /// evaluate its first stage anew (a contact event, or a new control command).
    fn accept(&mut self, h: f64, restart: bool, end_rate: &[f64]);
    /// The next step must evaluate its first stage anew (the command changed).
    fn restart(&mut self);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// y'' = -y from y(0) = 0, y'(0) = 1 in offset form from `y0`: y = sin t.
    pub fn oscillator(y0: [f64; 2]) -> impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError> {
        move |_t, xi, out| {
            out[0] = y0[1] + xi[1];
            out[1] = -(y0[0] + xi[0]);
            Ok(())
        }
    }

    /// Global error at t_end and the worst dense-output error of `m` on the oscillator, every
    /// step accepted at size `h`.
    pub fn errors(m: &mut dyn Integrator, h: f64, t_end: f64) -> (f64, f64) {
        let mut y = [0.0, 1.0];
        let mut t = 0.0;
        let mut worst_dense = 0.0f64;
        let steps = (t_end / h).round() as usize;
        let loose = [1.0, 1.0];
        for _ in 0..steps {
            let y0 = y;
            let mut f = oscillator(y0);
            assert_eq!(m.attempt(t, h, &loose, &mut f).unwrap(), Trial::Accepted);
            m.prepare_dense(t, h, &mut f).unwrap();
            let mut o = [0.0; 2];
            for k in 1..10 {
                let th = k as f64 / 10.0;
                m.dense_offset(th, &mut o);
                worst_dense = worst_dense.max((y0[0] + o[0] - (t + th * h).sin()).abs());
            }
            let e = m.end_offset();
            y = [y0[0] + e[0], y0[1] + e[1]];
            // The offset form starts from the new state: the next step evaluates its first stage.
            m.accept(h, true, &[0.0, 0.0]);
            t += h;
        }
        ((y[0] - t.sin()).abs(), worst_dense)
    }
}
