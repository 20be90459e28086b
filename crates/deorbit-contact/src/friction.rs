//! Coulomb friction at the pad, over a tangential spring and damper: the stuck pad's stretch
//! `delta` (its offset from the anchor, the face point where it stuck) loads it with
//! `k_t delta + c_t v_s`; once that reaches `mu_s F_n` it slips and feels `mu_k F_n` along that
//! force, which turns onto the slip velocity `v_s` within `c_t / k_t`, while the anchor is
//! dragged behind it. The pad sticks again when the trial force falls back to `mu_k F_n` (the
//! slip velocity reversing along its direction). Tangential vectors are coordinates along the
//! face's tangent axes (one for a planar chaser, two in space), body frame of the target.

use nalgebra::Vector2;

use crate::{ContactError, ContactParam};

/// The friction law between the pad and the face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Static coefficient `mu_s` (>= `mu_k`).
    pub mu_s: f64,
    /// Kinetic coefficient `mu_k` (>= 0).
    pub mu_k: f64,
    /// Tangential stiffness `k_t` (N/m, > 0): a stuck pad's deflection is `f_t / k_t`.
    pub stiffness: f64,
    /// Tangential damping `c_t` (N s/m, > 0): a slipping pad's stretch relaxes in `c_t / k_t`.
    pub damping: f64,
}

/// Whether the pad sticks or slips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FrictionMode {
    /// Stuck at its anchor.
    #[default]
    Stuck,
    /// Slipping over the face.
    Slipping,
}

/// The friction law's outputs at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionForce {
    /// The tangential force on the target (the pad feels its opposite), tangent coordinates (N).
    pub force: Vector2<f64>,
    /// The stretch's rate (m/s).
    pub stretch_rate: Vector2<f64>,
    /// The trial force `k_t delta + c_t v_s` (N).
    pub trial: Vector2<f64>,
    /// The mode's distance from its switch (N): `mu_s F_n - |trial|` stuck, `|trial| - mu_k
    /// F_n` slipping; the mode changes where it crosses zero.
    pub indicator: f64,
}

impl Friction {
    /// Checks `mu_s >= mu_k >= 0` (finite) and positive, finite `k_t` and `c_t`.
    pub fn validate(&self) -> Result<(), ContactError> {
        let bad = |param, value, reason| {
            Err(ContactError::InvalidParameter {
                param,
                value,
                reason,
            })
        };
        if !(self.mu_k.is_finite() && self.mu_k >= 0.0) {
            return bad(
                ContactParam::KineticFriction,
                self.mu_k,
                "must be finite and non-negative",
            );
        }
        if !(self.mu_s.is_finite() && self.mu_s >= self.mu_k) {
            return bad(
                ContactParam::StaticFriction,
                self.mu_s,
                "must be finite and at least the kinetic coefficient mu_k",
            );
        }
        for (param, v) in [
            (ContactParam::TangentialStiffness, self.stiffness),
            (ContactParam::TangentialDamping, self.damping),
        ] {
            crate::positive(param, v)?;
        }
        Ok(())
    }

    /// The law for stretch `delta`, slip velocity `v_s` (the pad's velocity over the face) and
    /// normal force `f_n` in `mode`. Without a normal force there is no friction and the stretch
    /// is held.
    pub fn evaluate(
        &self,
        mode: FrictionMode,
        delta: &Vector2<f64>,
        v_s: &Vector2<f64>,
        f_n: f64,
    ) -> FrictionForce {
        let trial = delta * self.stiffness + v_s * self.damping;
        let size = trial.norm();
        if f_n <= 0.0 {
            return FrictionForce {
                trial,
                indicator: match mode {
                    FrictionMode::Stuck => -size,
                    FrictionMode::Slipping => size,
                },
                ..FrictionForce::default()
            };
        }
        match mode {
            FrictionMode::Stuck => FrictionForce {
                force: trial,
                stretch_rate: *v_s,
                trial,
                indicator: self.mu_s * f_n - size,
            },
            FrictionMode::Slipping => {
                let force = if size > 0.0 {
                    trial * (self.mu_k * f_n / size)
                } else {
                    Vector2::zeros()
                };
                FrictionForce {
                    force,
                    stretch_rate: (force - delta * self.stiffness) / self.damping,
                    trial,
                    indicator: size - self.mu_k * f_n,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> Friction {
        Friction {
            mu_s: 0.4,
            mu_k: 0.3,
            stiffness: 1e4,
            damping: 100.0,
        }
    }

    #[test]
    fn stuck_is_the_spring_and_slipping_is_mu_k_f_n_with_the_damper_law_holding() {
        let f = law();
        let (d, v) = (Vector2::new(1e-4, -2e-4), Vector2::new(1e-3, 0.0));
        let stuck = f.evaluate(FrictionMode::Stuck, &d, &v, 10.0);
        assert_eq!(stuck.force, d * 1e4 + v * 100.0);
        assert_eq!(stuck.stretch_rate, v);
        assert!((stuck.indicator - (4.0 - stuck.force.norm())).abs() < 1e-15);
        let slip = f.evaluate(FrictionMode::Slipping, &d, &v, 10.0);
        assert!((slip.force.norm() - 3.0).abs() < 1e-14);
        assert!((slip.force.normalize() - stuck.force.normalize()).norm() < 1e-15);
        // The spring and damper of the stretch give the slipping force exactly.
        let sd = d * 1e4 + slip.stretch_rate * 100.0;
        assert!((sd - slip.force).norm() < 1e-12, "{sd:?} {:?}", slip.force);
        let none = f.evaluate(FrictionMode::Slipping, &d, &v, 0.0);
        assert_eq!(none.force, Vector2::zeros());
        assert_eq!(none.stretch_rate, Vector2::zeros());
    }

    #[test]
    fn coefficients_out_of_order_are_errors() {
        assert!(law().validate().is_ok());
        for bad in [
            Friction { mu_s: 0.2, ..law() },
            Friction {
                mu_k: -0.1,
                ..law()
            },
            Friction {
                stiffness: 0.0,
                ..law()
            },
            Friction {
                damping: f64::NAN,
                ..law()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
