//! # deorbit-planner
//!
//! The free-space desired trajectory of eq. (28), `x_d,f(t) = x_in + s(t) (x_c - x_in)`, one
//! polynomial per task component (quintic by default, cubic as the paper allows), planned so the
//! end-effector reaches the contact pose at time `T` moving at the impact velocity `v_d` of
//! eq. (55) along the normal and at rest relative to the target in every other component.
//!
//! Plans are **relative to the target**: each component is a coordinate of the end-effector's pose
//! relative to the contact pose (position in the contact frame {n}, attitude as Euler angles
//! relative to it), and {n} is fixed to the target: a target that drifts and rotates is handled by
//! composing the plan with the target's motion, position and attitude (done by the controller,
//! which differentiates the composition with the target's measured velocities and its model's
//! accelerations). For `t >= T` the reference keeps advancing along
//! `n` at the impact velocity until contact is made (`docs/paper-notes.md`), and holds the other components.
//!
//! Each component is written directly as a polynomial `p(t)`; the paper's arc-length form follows as
//! `s(t) = (p(t) - p(0)) / (p(T) - p(0))` ([`ComponentPlan::arc_length`]).
//!
//! This crate depends on nothing else in deorbit and never allocates after planning.
//!
//! ```
//! use deorbit_planner::{ComponentPlan, PolynomialOrder};
//! // Along the normal: from 0.2 m short of contact, at rest, to contact at T = 100 s moving at v_d.
//! let v_d = 5.9406e-6;
//! let s = ComponentPlan::new(PolynomialOrder::Quintic, 100.0, (-0.2, 0.0), (0.0, v_d));
//! let (x, v, _) = s.sample(100.0);
//! assert!(x.abs() < 1e-12 && (v - v_d).abs() < 1e-15);
//! ```

/// Errors of the planner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlannerError {
    /// The duration is not positive and finite.
    #[error("approach duration T = {0} s must be positive and finite")]
    Duration(f64),
    /// A boundary value is not finite.
    #[error("boundary condition {what} of component {component} is not finite")]
    NonFinite {
        /// Which boundary value.
        what: &'static str,
        /// Component index.
        component: usize,
    },
    /// Mismatched component counts.
    #[error("{what} has {got} components, expected {expected}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
}

/// Order of the polynomial s(t) (`trajectory.order = "quintic"` or `"cubic"` in a scenario file).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum PolynomialOrder {
    /// Position and velocity at both ends.
    Cubic,
    /// Position, velocity and zero acceleration at both ends (default).
    #[default]
    Quintic,
}

/// One component's polynomial `p(t) = sum_k c_k t^k` on `[0, T]`, continued linearly after `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComponentPlan {
    /// Coefficients `c_0 .. c_5` (cubic: `c_4 = c_5 = 0`).
    pub coefficients: [f64; 6],
    /// Duration T.
    pub duration: f64,
    /// Value at T.
    pub end_value: f64,
    /// Velocity at T (kept after T).
    pub end_velocity: f64,
}

impl ComponentPlan {
    /// Solves the boundary-value problem for one component.
    pub fn new(order: PolynomialOrder, duration: f64, start: (f64, f64), end: (f64, f64)) -> Self {
        let (p0, v0) = start;
        let (p1, v1) = end;
        let t = duration;
        let mut c = [0.0; 6];
        c[0] = p0;
        c[1] = v0;
        match order {
            PolynomialOrder::Cubic => {
                let d = p1 - p0 - v0 * t;
                let dv = v1 - v0;
                c[2] = (3.0 * d - dv * t) / (t * t);
                c[3] = (dv * t - 2.0 * d) / (t * t * t);
            }
            PolynomialOrder::Quintic => {
                // Zero acceleration at both ends.
                let d = p1 - p0 - v0 * t;
                let dv = v1 - v0;
                let (t3, t4, t5) = (t * t * t, t * t * t * t, t * t * t * t * t);
                c[3] = (10.0 * d - 4.0 * dv * t) / t3;
                c[4] = (-15.0 * d + 7.0 * dv * t) / t4;
                c[5] = (6.0 * d - 3.0 * dv * t) / t5;
            }
        }
        Self {
            coefficients: c,
            duration,
            end_value: p1,
            end_velocity: v1,
        }
    }

    /// Value, velocity and acceleration at `t` (clamped to `t >= 0`; linear in `t` after T).
    #[inline]
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        let t = t.max(0.0);
        if t >= self.duration {
            return (
                self.end_value + self.end_velocity * (t - self.duration),
                self.end_velocity,
                0.0,
            );
        }
        self.polynomial(t)
    }

    /// The polynomial itself (no continuation past T): value, velocity, acceleration.
    #[inline]
    pub fn polynomial(&self, t: f64) -> (f64, f64, f64) {
        let c = &self.coefficients;
        let p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        (p, v, a)
    }

    /// The paper's arc length `s(t)` of eq. (28), or `None` when the component does not move.
    pub fn arc_length(&self, t: f64) -> Option<f64> {
        let d = self.end_value - self.coefficients[0];
        (d.abs() > 0.0).then(|| (self.sample(t.min(self.duration)).0 - self.coefficients[0]) / d)
    }
}

/// The approach: one [`ComponentPlan`] per task coordinate (3 planar: `x_n, y_n, theta`; 6
/// spatial: position in {n} then Euler angles relative to {n}). Component 0 is along `n`.
#[derive(Clone, Debug, PartialEq)]
pub struct ApproachPlan {
    /// The component polynomials.
    pub components: Vec<ComponentPlan>,
    /// Duration T (s).
    pub duration: f64,
    /// Impact velocity along n (m/s).
    pub impact_velocity: f64,
    /// Polynomial order.
    pub order: PolynomialOrder,
}

impl ApproachPlan {
    /// Plans from the end-effector's initial pose and velocity relative to the contact pose
    /// (`start`, `start_velocity`, task coordinates in {n}) to the contact pose (all zeros) at `T`,
    /// arriving with `impact_velocity` along n and zero relative velocity otherwise.
    pub fn new(
        order: PolynomialOrder,
        duration: f64,
        start: &[f64],
        start_velocity: &[f64],
        impact_velocity: f64,
    ) -> Result<Self, PlannerError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PlannerError::Duration(duration));
        }
        if start_velocity.len() != start.len() {
            return Err(PlannerError::Dimension {
                what: "start velocity",
                expected: start.len(),
                got: start_velocity.len(),
            });
        }
        let mut components = Vec::with_capacity(start.len());
        for (i, (&p0, &v0)) in start.iter().zip(start_velocity).enumerate() {
            if !p0.is_finite() {
                return Err(PlannerError::NonFinite {
                    what: "start position",
                    component: i,
                });
            }
            if !v0.is_finite() {
                return Err(PlannerError::NonFinite {
                    what: "start velocity",
                    component: i,
                });
            }
            let v1 = if i == 0 { impact_velocity } else { 0.0 };
            if !v1.is_finite() {
                return Err(PlannerError::NonFinite {
                    what: "impact velocity",
                    component: i,
                });
            }
            components.push(ComponentPlan::new(order, duration, (p0, v0), (0.0, v1)));
        }
        Ok(Self {
            components,
            duration,
            impact_velocity,
            order,
        })
    }

    /// Samples every component at `t` into `x`, `x_dot`, `x_ddot` (allocation-free).
    pub fn sample_into(&self, t: f64, x: &mut [f64], x_dot: &mut [f64], x_ddot: &mut [f64]) {
        for (i, c) in self.components.iter().enumerate() {
            let (p, v, a) = c.sample(t);
            x[i] = p;
            x_dot[i] = v;
            x_ddot[i] = a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_conditions_hold_to_1e_12() {
        let start = [-2.3, 0.4, std::f64::consts::FRAC_PI_3];
        let t_end = 100.0;
        let v_imp = 5.94e-6;
        for order in [PolynomialOrder::Cubic, PolynomialOrder::Quintic] {
            let plan = ApproachPlan::new(order, t_end, &start, &[0.0, 0.0, 0.0], v_imp).unwrap();
            let mut worst = 0.0f64;
            for (i, c) in plan.components.iter().enumerate() {
                let (p0, v0, a0) = c.polynomial(0.0);
                let (p1, v1, a1) = c.polynomial(t_end);
                let vend = if i == 0 { v_imp } else { 0.0 };
                // Scales: the component's travel, its mean speed and mean acceleration.
                let (sp, sv, sa) = (
                    start[i].abs(),
                    start[i].abs() / t_end,
                    start[i].abs() / (t_end * t_end),
                );
                worst = worst.max((p0 - start[i]).abs() / sp).max(p1.abs() / sp);
                worst = worst
                    .max(v0.abs() / sv)
                    .max((v1 - vend).abs() / (sv + vend));
                if order == PolynomialOrder::Quintic {
                    worst = worst.max(a0.abs() / sa).max(a1.abs() / sa);
                }
                assert_eq!(c.sample(t_end), (0.0, vend, 0.0));
            }
            assert!(worst < 1e-12, "{order:?}: {worst:e}");
        }
    }

    #[test]
    fn after_t_the_reference_advances_along_n_only() {
        let plan = ApproachPlan::new(
            PolynomialOrder::Quintic,
            10.0,
            &[-1.0, 0.5],
            &[0.0, 0.0],
            1e-3,
        )
        .unwrap();
        let (mut x, mut v, mut a) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        plan.sample_into(12.0, &mut x, &mut v, &mut a);
        assert!((x[0] - 2e-3).abs() < 1e-15 && x[1] == 0.0);
        assert_eq!((v[0], v[1], a[0]), (1e-3, 0.0, 0.0));
    }

    #[test]
    fn arc_length_runs_from_zero_to_one() {
        let c = ComponentPlan::new(PolynomialOrder::Quintic, 5.0, (2.0, 0.0), (0.0, 0.0));
        assert_eq!(c.arc_length(0.0), Some(0.0));
        assert!((c.arc_length(5.0).unwrap() - 1.0).abs() < 1e-14);
        assert!((c.arc_length(2.5).unwrap() - 0.5).abs() < 1e-14);
        let still = ComponentPlan::new(PolynomialOrder::Quintic, 5.0, (0.0, 0.0), (0.0, 0.0));
        assert_eq!(still.arc_length(1.0), None);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert_eq!(
            ApproachPlan::new(PolynomialOrder::Quintic, 0.0, &[1.0], &[0.0], 1.0),
            Err(PlannerError::Duration(0.0))
        );
        assert!(matches!(
            ApproachPlan::new(PolynomialOrder::Quintic, 1.0, &[f64::NAN], &[0.0], 1.0),
            Err(PlannerError::NonFinite { .. })
        ));
        assert!(matches!(
            ApproachPlan::new(PolynomialOrder::Quintic, 1.0, &[1.0], &[0.0, 1.0], 1.0),
            Err(PlannerError::Dimension { .. })
        ));
        assert!(matches!(
            ApproachPlan::new(PolynomialOrder::Cubic, 1.0, &[1.0], &[0.0], f64::INFINITY),
            Err(PlannerError::NonFinite { .. })
        ));
    }
}
