//! The chaser's equations of motion in the H-tilde form (eq. 3, `docs/conventions.md`):
//! `H(q) u_dot + c(q, u) = Q`, by world-frame CRBA and RNEA, with the Cholesky factor of H from
//! faer. Everything after [`DynamicsWorkspace::new`] is allocation-free.

use deorbit_kinematics::{
    ChaserModel, EndEffector, Force, KinematicsWorkspace, Motion, RootJoint, WorldInertia,
    check_configuration, check_velocity,
};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::cholesky::llt::solve::solve_in_place;
use faer::{Mat, MatMut, Par};
use nalgebra::Vector3;

use crate::DynamicsError;

/// Smallest admissible Cholesky pivot of H, relative to H's largest diagonal entry.
pub const H_PIVOT_TOLERANCE: f64 = 1e-13;

/// Names of the base velocity coordinates of a root kind, for messages.
pub fn coordinate_name(model: &ChaserModel, index: usize) -> String {
    let nb = model.root().base_dofs();
    if index < nb {
        let names: &[&str] = match model.root() {
            RootJoint::Free => &[
                "base x", "base y", "base z", "base wx", "base wy", "base wz",
            ],
            RootJoint::Planar => &["base x", "base y", "base theta"],
            RootJoint::Fixed => &[],
        };
        names[index].to_string()
    } else {
        model.bodies()[index - nb + 1]
            .joint
            .as_ref()
            .map(|j| format!("joint '{}'", j.name))
            .unwrap_or_default()
    }
}

/// Buffers for the dynamics of one model: kinematics, world inertias, H and its Cholesky factor,
/// c, and faer's scratch memory. Sized once; no call below allocates.
pub struct DynamicsWorkspace {
    /// Kinematics buffers (poses, subspaces, velocities).
    pub kin: KinematicsWorkspace,
    /// World spatial inertia of each body.
    pub inertia: Vec<WorldInertia>,
    composite: Vec<WorldInertia>,
    acc: Vec<Motion>,
    force: Vec<Force>,
    pub(crate) ext: Vec<Force>,
    /// The inertia matrix H (after [`DynamicsWorkspace::compute_mass_matrix`]).
    pub h: Mat<f64>,
    /// Lower Cholesky factor of H (after [`DynamicsWorkspace::factorize`]).
    pub llt: Mat<f64>,
    /// The Coriolis/centrifugal (and gravity) vector c (after [`DynamicsWorkspace::compute_bias`]).
    pub c: Vec<f64>,
    /// Gravity (world, m/s^2); `None` in orbit.
    pub gravity: Option<Vector3<f64>>,
    mem: MemBuffer,
    nv: usize,
}

impl DynamicsWorkspace {
    /// Buffers for `model`, without gravity.
    pub fn new(model: &ChaserModel) -> Self {
        let nv = model.nv();
        let nb = model.bodies().len();
        let scratch = cholesky_in_place_scratch::<f64>(nv.max(6), Par::Seq, Default::default());
        Self {
            kin: KinematicsWorkspace::new(model),
            inertia: vec![WorldInertia::ZERO; nb],
            composite: vec![WorldInertia::ZERO; nb],
            acc: vec![Motion::ZERO; nb],
            force: vec![Force::ZERO; nb],
            ext: vec![Force::ZERO; nb],
            h: Mat::zeros(nv, nv),
            llt: Mat::zeros(nv, nv),
            c: vec![0.0; nv],
            gravity: None,
            mem: MemBuffer::new(scratch),
            nv,
        }
    }

    /// faer scratch memory sized for Cholesky factorizations up to `max(nv, 6)`.
    pub fn stack(&mut self) -> &mut MemStack {
        MemStack::new(&mut self.mem)
    }

    /// Validates `q` and `u` and updates kinematics and world inertias.
    pub fn update(
        &mut self,
        model: &ChaserModel,
        q: &[f64],
        u: &[f64],
    ) -> Result<(), DynamicsError> {
        check_configuration(model, q)?;
        check_velocity(model, u, "velocity u")?;
        self.update_unchecked(model, q, u);
        Ok(())
    }

    /// [`DynamicsWorkspace::update`] without validation (for the integrator's inner loop, whose
    /// inputs are checked once per step).
    pub fn update_unchecked(&mut self, model: &ChaserModel, q: &[f64], u: &[f64]) {
        self.update_configuration(model, q);
        self.kin.update_velocity(model, u);
    }

    /// Kinematics and world inertias at `q` only (enough for H; no velocities). Unchecked.
    pub fn update_configuration(&mut self, model: &ChaserModel, q: &[f64]) {
        self.kin.update_configuration(model, q);
        for (i, b) in model.bodies().iter().enumerate() {
            self.inertia[i] =
                WorldInertia::from_body(&b.inertia, &self.kin.rot[i], &self.kin.pos[i]);
        }
    }

    /// H by the composite-rigid-body algorithm in world coordinates: composite inertias add
    /// without transforms, and `H_kl = S_k . (I^c_l S_l)` for every ancestor coordinate k of l.
    pub fn compute_mass_matrix(&mut self, model: &ChaserModel) {
        let nbody = model.bodies().len();
        self.composite.copy_from_slice(&self.inertia);
        for i in (1..nbody).rev() {
            let p = model.bodies()[i]
                .parent
                .expect("non-base body has a parent");
            let ci = self.composite[i];
            self.composite[p].add_assign(&ci);
        }
        let dof_body = model.dof_body();
        // H_kl = S_k . (I^c_l S_l) for the ancestors k <= l, written to both triangles.
        // The base's rows of every column come straight from `f`: its axes are the world axes
        // (translations) and rotations about the base CoM `r`, so `S_k . f` is a component of
        // `f.force` or of the moment about r, `f.moment - r x f.force` (r relative to the
        // kinematic origin, which is the base CoM itself for a floating base).
        let nv = self.nv;
        let nb = model.root().base_dofs();
        let r = self.kin.base_com - self.kin.origin;
        // Coordinates on different branches do not couple: start from zero and write each
        // ancestor entry to both triangles.
        self.h.fill(0.0);
        let mut base = [0.0f64; 6];
        for l in 0..nv {
            let f = self.composite[dof_body[l]].mul_motion(&self.kin.subspace[l]);
            for &kk in model.dof_support(l) {
                if kk < nb {
                    break;
                }
                let v = self.kin.subspace[kk].dot(&f);
                self.h[(kk, l)] = v;
                self.h[(l, kk)] = v;
            }
            let nbase = match model.root() {
                RootJoint::Free => {
                    let m = f.moment - r.cross(&f.force);
                    base = [f.force.x, f.force.y, f.force.z, m.x, m.y, m.z];
                    6
                }
                RootJoint::Planar => {
                    base[0] = f.force.x;
                    base[1] = f.force.y;
                    base[2] = f.moment.z - (r.x * f.force.y - r.y * f.force.x);
                    3
                }
                RootJoint::Fixed => 0,
            };
            for (kk, &v) in base[..nbase].iter().enumerate() {
                self.h[(kk, l)] = v;
                self.h[(l, kk)] = v;
            }
        }
    }

    /// Recursive Newton-Euler: writes `Q = H u_dot + c` (with gravity if set) into `out`.
    /// `u_dot = None` gives c itself.
    pub fn inverse_dynamics(
        &mut self,
        model: &ChaserModel,
        u_dot: Option<&[f64]>,
        out: &mut [f64],
    ) {
        debug_assert_eq!(out.len(), self.nv);
        let nbv = model.root().base_dofs();
        let g = self
            .gravity
            .map(|g| Motion::new(Vector3::zeros(), -g))
            .unwrap_or(Motion::ZERO);
        let mut a0 = self.kin.joint_bias[0] + g;
        if let Some(ud) = u_dot {
            for k in 0..nbv {
                a0 = a0.add_scaled(&self.kin.subspace[k], ud[k]);
            }
        }
        self.acc[0] = a0;
        for (i, b) in model.bodies().iter().enumerate() {
            if i > 0 {
                let p = b.parent.expect("non-base body has a parent");
                let d = nbv + i - 1;
                // Velocity-product part from the kinematics pass, plus S u_dot down the chain.
                let mut a = self.acc[p] + self.kin.joint_bias[i];
                if let Some(ud) = u_dot {
                    a = a.add_scaled(&self.kin.subspace[d], ud[d]);
                }
                self.acc[i] = a;
            }
            let v = &self.kin.vel[i];
            let iv = self.inertia[i].mul_motion(v);
            self.force[i] = self.inertia[i].mul_motion(&self.acc[i]) + v.cross_force(&iv);
        }
        for i in (1..model.bodies().len()).rev() {
            let p = model.bodies()[i]
                .parent
                .expect("non-base body has a parent");
            let fi = self.force[i];
            self.force[p] += fi;
            out[nbv + i - 1] = self.kin.subspace[nbv + i - 1].dot(&fi);
        }
        for k in 0..nbv {
            out[k] = self.kin.subspace[k].dot(&self.force[0]);
        }
    }

    /// c(q, u) into `self.c` (RNEA at zero `u_dot`).
    pub fn compute_bias(&mut self, model: &ChaserModel) {
        let mut c = std::mem::take(&mut self.c);
        self.inverse_dynamics(model, None, &mut c);
        self.c = c;
    }

    /// Cholesky of H into `self.llt` (faer, in place, sequential). A pivot below
    /// [`H_PIVOT_TOLERANCE`] times H's largest diagonal entry is an error naming its coordinate.
    pub fn factorize(&mut self, model: &ChaserModel) -> Result<(), DynamicsError> {
        let n = self.nv;
        let mut scale = 0.0f64;
        for j in 0..n {
            scale = scale.max(self.h[(j, j)].abs());
        }
        self.llt.copy_from(&self.h);
        let stack = MemStack::new(&mut self.mem);
        let res = cholesky_in_place(
            self.llt.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        let mut worst = (usize::MAX, f64::INFINITY);
        if res.is_ok() {
            for j in 0..n {
                let p = self.llt[(j, j)] * self.llt[(j, j)];
                if p < worst.1 {
                    worst = (j, p);
                }
            }
            if worst.1 > H_PIVOT_TOLERANCE * scale {
                return Ok(());
            }
        } else {
            worst = first_bad_pivot(&self.h, &mut self.llt);
        }
        Err(DynamicsError::NotPositiveDefinite {
            index: worst.0,
            coordinate: coordinate_name(model, worst.0),
            pivot: worst.1 / scale.max(f64::MIN_POSITIVE),
        })
    }

    /// Solves `H X = B` in place with the factor of [`DynamicsWorkspace::factorize`].
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        let stack = MemStack::new(&mut self.mem);
        solve_in_place(self.llt.as_ref(), rhs, Par::Seq, stack);
    }

    /// Forward dynamics `u_dot = H^-1 (Q - c)` at the state of the last update: computes H, c and
    /// the factor, and writes `u_dot`.
    pub fn forward_dynamics(
        &mut self,
        model: &ChaserModel,
        generalized_force: &[f64],
        u_dot: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if generalized_force.len() != self.nv {
            return Err(DynamicsError::Dimension {
                what: "generalized force Q".into(),
                expected: self.nv,
                got: generalized_force.len(),
            });
        }
        self.compute_mass_matrix(model);
        self.factorize(model)?;
        self.compute_bias(model);
        for k in 0..self.nv {
            u_dot[k] = generalized_force[k] - self.c[k];
        }
        let col = faer::MatMut::from_column_major_slice_mut(u_dot, self.nv, 1);
        self.solve_in_place(col);
        Ok(())
    }

    /// Forward dynamics with H already factored and c already computed at the current state
    /// (after [`DynamicsWorkspace::compute_mass_matrix`], [`DynamicsWorkspace::factorize`] and
    /// [`DynamicsWorkspace::compute_bias`], e.g. by a controller sharing this workspace):
    /// `u_dot = H^-1 (Q - c)`.
    pub fn solve_forward_dynamics(
        &mut self,
        generalized_force: &[f64],
        u_dot: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if generalized_force.len() != self.nv || u_dot.len() != self.nv {
            return Err(DynamicsError::Dimension {
                what: "generalized force Q".into(),
                expected: self.nv,
                got: generalized_force.len(),
            });
        }
        for k in 0..self.nv {
            u_dot[k] = generalized_force[k] - self.c[k];
        }
        let col = faer::MatMut::from_column_major_slice_mut(u_dot, self.nv, 1);
        self.solve_in_place(col);
        Ok(())
    }

    /// Adds `J_v^T F` for a wrench `F = [force; moment]` applied at the end-effector origin.
    pub fn add_ee_wrench(
        &self,
        model: &ChaserModel,
        ee: &EndEffector,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let f = Force::at_point(*force, self.kin.ee_point(ee));
        let wrench = Force {
            moment: f.moment + moment,
            force: f.force,
        };
        let mut k = model.body_last_dof(ee.body);
        while let Some(d) = k {
            out[d] += self.kin.subspace[d].dot(&wrench);
            k = model.dof_parent()[d];
        }
    }
}

/// Scalar Cholesky into `work` to locate the first non-positive pivot (error path only).
fn first_bad_pivot(h: &Mat<f64>, work: &mut Mat<f64>) -> (usize, f64) {
    let n = h.nrows();
    work.copy_from(h);
    for j in 0..n {
        let mut d = work[(j, j)];
        for k in 0..j {
            d -= work[(j, k)] * work[(j, k)];
        }
        if d <= 0.0 || !d.is_finite() {
            return (j, d);
        }
        let s = d.sqrt();
        work[(j, j)] = s;
        for i in j + 1..n {
            let mut v = work[(i, j)];
            for k in 0..j {
                v -= work[(i, k)] * work[(j, k)];
            }
            work[(i, j)] = v / s;
        }
    }
    (n.saturating_sub(1), 0.0)
}
