//! Fixed-step RK4 of the chaser alone for given generalized forces `Q(t, q, u)`: the integrator
//! of the invariant tests (the closed loop's integrators are `deorbit-sim`'s).
//!
//! The configuration lives on a manifold (the free base's quaternion). The step is Runge-Kutta
//! Munthe-Kaas: stages are taken in the tangent space at the step's start, `q = q0 (+) xi`, with
//! `xi_dot = dexp^-1(xi) u` for the attitude, so the scheme keeps fourth order and the quaternion
//! never leaves unit norm (it is renormalised only against rounding).

use deorbit_kinematics::{
    ChaserModel, RootJoint, check_configuration, check_velocity, dexp_inv, integrate_configuration,
};
use nalgebra::Vector3;

use deorbit_dynamics::{DynamicsError, DynamicsWorkspace};

/// Buffers of the RK4 step, sized once.
pub struct Rk4 {
    xi: Vec<f64>,
    q_stage: Vec<f64>,
    u_stage: Vec<f64>,
    xi_rate: [Vec<f64>; 4],
    u_rate: [Vec<f64>; 4],
    force: Vec<f64>,
}

impl Rk4 {
    /// Buffers for `model`.
    pub fn new(model: &ChaserModel) -> Self {
        let nv = model.nv();
        let v = || vec![0.0; nv];
        Self {
            xi: v(),
            q_stage: vec![0.0; model.nq()],
            u_stage: v(),
            xi_rate: [v(), v(), v(), v()],
            u_rate: [v(), v(), v(), v()],
            force: v(),
        }
    }

    /// Advances `(q, u)` from `t` by `dt`. `generalized_force(t, q, u, dynamics, Q)` writes Q with
    /// the dynamics workspace already updated at `(q, u)` (kinematics available).
    pub fn step<F>(
        &mut self,
        model: &ChaserModel,
        dynamics: &mut DynamicsWorkspace,
        t: f64,
        dt: f64,
        q: &mut [f64],
        u: &mut [f64],
        mut generalized_force: F,
    ) -> Result<(), DynamicsError>
    where
        F: FnMut(f64, &[f64], &[f64], &DynamicsWorkspace, &mut [f64]),
    {
        check_configuration(model, q)?;
        check_velocity(model, u, "velocity u")?;
        let nv = model.nv();
        let offsets = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            // Stage point: xi = c dt * rate of the previous stage.
            for k in 0..nv {
                if s == 0 {
                    self.xi[k] = 0.0;
                    self.u_stage[k] = u[k];
                } else {
                    self.xi[k] = offsets[s] * dt * self.xi_rate[s - 1][k];
                    self.u_stage[k] = u[k] + offsets[s] * dt * self.u_rate[s - 1][k];
                }
            }
            integrate_configuration(model, q, &self.xi, &mut self.q_stage);
            dynamics.update_unchecked(model, &self.q_stage, &self.u_stage);
            self.force.fill(0.0);
            generalized_force(
                t + offsets[s] * dt,
                &self.q_stage,
                &self.u_stage,
                dynamics,
                &mut self.force,
            );
            dynamics.forward_dynamics(model, &self.force, &mut self.u_rate[s])?;
            tangent_rate(model, &self.xi, &self.u_stage, &mut self.xi_rate[s]);
        }
        for k in 0..nv {
            let r = &self.xi_rate;
            let a = &self.u_rate;
            self.xi[k] = dt / 6.0 * (r[0][k] + 2.0 * r[1][k] + 2.0 * r[2][k] + r[3][k]);
            u[k] += dt / 6.0 * (a[0][k] + 2.0 * a[1][k] + 2.0 * a[2][k] + a[3][k]);
        }
        integrate_configuration(model, q, &self.xi, &mut self.q_stage);
        q.copy_from_slice(&self.q_stage);
        if let Some(i) = q.iter().chain(u.iter()).position(|v| !v.is_finite()) {
            return Err(DynamicsError::Diverged {
                time: t + dt,
                what: format!("state entry {i}"),
            });
        }
        Ok(())
    }
}

/// `xi_dot` for velocity `u` at tangent offset `xi`: `u`, except the free base's attitude part,
/// `dexp^-1(xi_rot) omega`.
fn tangent_rate(model: &ChaserModel, xi: &[f64], u: &[f64], out: &mut [f64]) {
    out.copy_from_slice(u);
    if model.root() == RootJoint::Free {
        let theta = Vector3::new(xi[3], xi[4], xi[5]);
        let omega = Vector3::new(u[3], u[4], u[5]);
        let r = dexp_inv(&theta, &omega);
        out[3] = r.x;
        out[4] = r.y;
        out[5] = r.z;
    }
}
