//! Momentum, centre of mass, kinetic energy and the generalized Jacobian of the free-floating arm.

use deorbit_kinematics::{ChaserModel, EndEffector, Force, RootJoint};
use faer::Mat;
use nalgebra::Vector3;

use crate::DynamicsWorkspace;

/// Momentum figures of the chaser at the state of the last update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentumState {
    /// System centre of mass (world).
    pub com: Vector3<f64>,
    /// Total linear momentum (world).
    pub linear: Vector3<f64>,
    /// Total angular momentum about the system centre of mass (world).
    pub angular: Vector3<f64>,
    /// Kinetic energy `u^T H u / 2`.
    pub kinetic_energy: f64,
    /// The momentum scale `sum_i m_i |v_i|` (v_i the body CoM speeds), for relative tolerances.
    pub scale: f64,
}

impl DynamicsWorkspace {
    /// Momentum, CoM and kinetic energy (after an update).
    pub fn momentum(&self, model: &ChaserModel) -> MomentumState {
        let mut total = Force::ZERO;
        let mut mass = 0.0;
        let mut first = Vector3::zeros();
        let mut energy = 0.0;
        let mut scale = 0.0;
        for i in 0..model.bodies().len() {
            let v = &self.kin.vel[i];
            let hv = self.inertia[i].mul_motion(v);
            total += hv;
            energy += 0.5 * v.dot(&hv);
            mass += self.inertia[i].mass;
            first += self.inertia[i].h;
            if self.inertia[i].mass > 0.0 {
                let c = self.inertia[i].h / self.inertia[i].mass;
                scale += self.inertia[i].mass * v.point_velocity(&c).norm();
            }
        }
        // First moments are about the kinematic origin.
        let com_rel = if mass > 0.0 {
            first / mass
        } else {
            Vector3::zeros()
        };
        MomentumState {
            com: com_rel + self.kin.origin,
            linear: total.force,
            angular: total.moment - com_rel.cross(&total.force),
            kinetic_energy: energy,
            scale,
        }
    }

    /// The generalized Jacobian (Umetani-Yoshida) of the end-effector, `6 x N`: the end-effector
    /// twist of a joint motion `q_dot` when the base moves so that the total momentum stays zero,
    /// `J* = J_m - J_b H_bb^-1 H_bm`. For a fixed root it is the joint part of `J_v`. Needs H
    /// (after [`DynamicsWorkspace::compute_mass_matrix`]). Allocates (a convenience, not a per-step
    /// call).
    pub fn generalized_jacobian(&self, model: &ChaserModel, ee: &EndEffector) -> Mat<f64> {
        let nv = model.nv();
        let nb = model.root().base_dofs();
        let n = nv - nb;
        let mut jv = Mat::<f64>::zeros(6, nv);
        self.kin.ee_jacobian(model, ee, jv.as_mut());
        let jm = jv.subcols(nb, n).to_owned();
        if model.root() == RootJoint::Fixed {
            return jm;
        }
        let hbb = self.h.submatrix(0, 0, nb, nb).to_owned();
        let hbm = self.h.submatrix(0, nb, nb, n).to_owned();
        let x = hbb
            .llt(faer::Side::Lower)
            .map(|l| faer::linalg::solvers::Solve::solve(&l, &hbm))
            .unwrap_or_else(|_| Mat::zeros(nb, n));
        let jb = jv.subcols(0, nb);
        &jm - jb * &x
    }
}
