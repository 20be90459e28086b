//! The gravity of the orbiting simulation frame ([`OrbitFrame`], `deorbit-orbit`) on the
//! chaser's bodies: each body's differential gravity (and J2) at its CoM and, with the
//! gravity-gradient torque on, `3 mu / |r|^5 (r x I_c r)` about it, as generalised forces.

use deorbit_kinematics::ChaserModel;
use deorbit_kinematics::spatial::Force;
use deorbit_orbit::OrbitFrame;
use nalgebra::{Matrix3, Vector3};

use crate::DynamicsWorkspace;

impl DynamicsWorkspace {
    /// Adds the generalized forces of the frame's gravity on every body (after
    /// [`DynamicsWorkspace::update_configuration`]) to `out`, with the origin at ECI `r_ref`;
    /// returns the gravity's total force and moment about the world origin (for the momentum
    /// bookkeeping).
    pub fn add_orbit_gravity(
        &mut self,
        model: &ChaserModel,
        frame: &OrbitFrame,
        r_ref: &Vector3<f64>,
        out: &mut [f64],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let o = self.kin.origin;
        let (mut total_f, mut total_m) = (Vector3::zeros(), Vector3::zeros());
        for (i, wi) in self.inertia.iter().enumerate() {
            if wi.mass <= 0.0 {
                self.ext[i] = Force::ZERO;
                continue;
            }
            let c = wi.h / wi.mass;
            let f = frame.acceleration(r_ref, &(o + c)) * wi.mass;
            // Inertia about the CoM from the one about the kinematic origin.
            let i_c = wi.inertia_o
                - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * wi.mass;
            let tau = frame.torque(r_ref, &(o + c), &i_c);
            self.ext[i] = Force {
                moment: c.cross(&f) + tau,
                force: f,
            };
            total_f += f;
            total_m += (o + c).cross(&f) + tau;
        }
        self.add_body_wrenches(model, out);
        (total_f, total_m)
    }

    /// `out += sum_i J_i^T W_i` for the wrenches `W_i` in `self.ext` (about the kinematic
    /// origin), by one pass from the leaves to the root.
    fn add_body_wrenches(&mut self, model: &ChaserModel, out: &mut [f64]) {
        let nbv = model.root().base_dofs();
        for i in (1..model.bodies().len()).rev() {
            let p = model.bodies()[i]
                .parent
                .expect("non-base body has a parent");
            let fi = self.ext[i];
            out[nbv + i - 1] += self.kin.subspace[nbv + i - 1].dot(&fi);
            self.ext[p] += fi;
        }
        for k in 0..nbv {
            out[k] += self.kin.subspace[k].dot(&self.ext[0]);
        }
    }
}
