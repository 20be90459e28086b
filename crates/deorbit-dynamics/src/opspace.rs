//! The operational-space matrix `W = J_r H^-1 J_v^T` (eq. 20) and its inverse applied through the
//! Cholesky factor of the symmetric `Lambda^-1 = J_v H^-1 J_v^T` (`docs/conventions.md`: in 3-D W itself is not
//! symmetric, `W = T_E^-1 Lambda^-1`, so `W^-1 y = Lambda (T_E y)`). No explicit inverse is formed.

use deorbit_kinematics::euler::euler_rate_matrix;
use deorbit_kinematics::task::euler_task;
use deorbit_kinematics::{ChaserModel, EndEffector, TaskSpace, TaskState};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::cholesky::llt::solve::solve_in_place;
use faer::{Mat, MatMut, Par};
use nalgebra::{Matrix3, Vector3, Vector6};

use crate::{DynamicsError, DynamicsWorkspace};

/// Largest admissible condition estimate of `Lambda^-1` before it counts as a kinematic singularity.
pub const SINGULARITY_CONDITION: f64 = 1e12;

/// Operational-space quantities of one end-effector: `J_v`, `J_dot_u`, `J_r`, the task state,
/// `H^-1 J^T`, `Lambda^-1` and its Cholesky factor. Buffers sized once.
pub struct OperationalSpace {
    /// The task coordinates.
    pub space: TaskSpace,
    /// `J_v` (6 x nv).
    pub jv: Mat<f64>,
    /// `J_r` (dim x nv), eq. (17).
    pub jr: Mat<f64>,
    /// `J_dot_u` (classical acceleration bias).
    pub jdot_u: Vector6<f64>,
    /// End-effector twist `J_v u`.
    pub twist: Vector6<f64>,
    /// Task state `x`, `x_dot`, `J_r_dot z_dot`.
    pub task: TaskState,
    /// `H^-1 J^T` (nv x dim), J the task rows of `J_v`.
    pub hinv_jt: Mat<f64>,
    /// `H^-1 c` (nv), with the bias `c` the workspace held at [`OperationalSpace::compute`]
    /// (call [`DynamicsWorkspace::compute_bias`] first), from the same solve as `H^-1 J^T`.
    pub hinv_c: Vec<f64>,
    /// `[J^T, c]` solved in place (nv x (dim + 1)).
    rhs: Mat<f64>,
    /// `Lambda^-1 = J H^-1 J^T` (dim x dim).
    pub lambda_inv: Mat<f64>,
    /// Lower Cholesky factor of `Lambda^-1`.
    pub lambda_llt: Mat<f64>,
    /// Condition estimate of `Lambda^-1` (squared pivot ratio).
    pub condition: f64,
    /// `R_ref E(delta_E)`: maps Euler rates to world angular velocity (spatial tasks).
    pub euler_to_world: Matrix3<f64>,
    /// End-effector position (world).
    pub position: Vector3<f64>,
    /// End-effector rotation (world).
    pub rotation: Matrix3<f64>,
    mem: MemBuffer,
}

impl OperationalSpace {
    /// Buffers for `model` and task space `space`.
    pub fn new(model: &ChaserModel, space: TaskSpace) -> Self {
        let nv = model.nv();
        let m = space.dim();
        Self {
            space,
            jv: Mat::zeros(6, nv),
            jr: Mat::zeros(m, nv),
            jdot_u: Vector6::zeros(),
            twist: Vector6::zeros(),
            task: TaskState::default(),
            hinv_jt: Mat::zeros(nv, m),
            hinv_c: vec![0.0; nv],
            rhs: Mat::zeros(nv, m + 1),
            lambda_inv: Mat::zeros(m, m),
            lambda_llt: Mat::zeros(m, m),
            condition: 1.0,
            euler_to_world: Matrix3::identity(),
            position: Vector3::zeros(),
            rotation: Matrix3::identity(),
            mem: MemBuffer::new(cholesky_in_place_scratch::<f64>(
                m,
                Par::Seq,
                Default::default(),
            )),
        }
    }

    /// Computes everything at the state of `dynamics` (updated, with H factorized), with the
    /// end-effector attitude measured relative to `reference`.
    pub fn compute(
        &mut self,
        model: &ChaserModel,
        dynamics: &mut DynamicsWorkspace,
        ee: &EndEffector,
        reference: &Matrix3<f64>,
    ) -> Result<(), DynamicsError> {
        let kin = &dynamics.kin;
        kin.ee_jacobian(model, ee, self.jv.as_mut());
        self.jdot_u = kin.ee_bias_acceleration(ee);
        self.twist = kin.ee_twist(ee);
        let (p, r) = kin.ee_position_rotation(ee);
        self.position = p;
        self.rotation = r;
        self.task = euler_task(
            self.space,
            &p,
            &r,
            reference,
            &self.twist,
            self.jv.as_ref(),
            &self.jdot_u,
            self.jr.as_mut(),
        )?;
        if self.space == TaskSpace::Spatial {
            let delta = Vector3::new(self.task.x[3], self.task.x[4], self.task.x[5]);
            self.euler_to_world = reference * euler_rate_matrix(&delta);
        }
        self.solve_inverse_inertia(model, dynamics);
        self.factorize_lambda_inv()
    }

    /// `H^-1 J^T` and `H^-1 c` (one solve), and `Lambda^-1 = J (H^-1 J^T)`, made exactly
    /// symmetric.
    fn solve_inverse_inertia(&mut self, model: &ChaserModel, dynamics: &mut DynamicsWorkspace) {
        let rows = self.space.twist_rows();
        let nv = model.nv();
        let m = rows.len();
        // Columns of J^T, then c, solved together.
        for (a, &ra) in rows.iter().enumerate() {
            let col = self.rhs.col_as_slice_mut(a);
            for c in 0..nv {
                col[c] = self.jv[(ra, c)];
            }
        }
        self.rhs.col_as_slice_mut(m).copy_from_slice(&dynamics.c);
        dynamics.solve_in_place(self.rhs.as_mut());
        // Lambda^-1 = J (H^-1 J^T), and H^-1 J^T kept.
        let mut li = [[0.0f64; 6]; 6];
        for (b, lb) in li.iter_mut().enumerate().take(m) {
            let x = self.rhs.col_as_slice(b);
            for c in 0..nv {
                let jcol = self.jv.col_as_slice(c);
                for (a, &ra) in rows.iter().enumerate() {
                    lb[a] += jcol[ra] * x[c];
                }
            }
        }
        for (b, lb) in li.iter().enumerate().take(m) {
            for a in 0..m {
                self.lambda_inv[(a, b)] = lb[a];
            }
        }
        for a in 0..m {
            self.hinv_jt
                .col_as_slice_mut(a)
                .copy_from_slice(self.rhs.col_as_slice(a));
        }
        self.hinv_c.copy_from_slice(self.rhs.col_as_slice(m));
        // Exact symmetry before factorizing.
        for a in 0..m {
            for b in 0..a {
                let v = 0.5 * (self.lambda_inv[(a, b)] + self.lambda_inv[(b, a)]);
                self.lambda_inv[(a, b)] = v;
                self.lambda_inv[(b, a)] = v;
            }
        }
    }

    /// The Cholesky factor of `Lambda^-1` and its condition estimate; a singular posture (the
    /// estimate above [`SINGULARITY_CONDITION`]) is an error.
    fn factorize_lambda_inv(&mut self) -> Result<(), DynamicsError> {
        let m = self.space.twist_rows().len();
        self.lambda_llt.copy_from(&self.lambda_inv);
        let stack = MemStack::new(&mut self.mem);
        let ok = cholesky_in_place(
            self.lambda_llt.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .is_ok();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for a in 0..m {
            let d = self.lambda_llt[(a, a)];
            lo = lo.min(d * d);
            hi = hi.max(d * d);
        }
        self.condition = if ok && lo > 0.0 {
            hi / lo
        } else {
            f64::INFINITY
        };
        if self.condition.is_nan() || self.condition > SINGULARITY_CONDITION {
            return Err(DynamicsError::Singular {
                condition: self.condition,
            });
        }
        Ok(())
    }

    /// `W^-1 y = Lambda (T_E y)` in place on the first `dim` entries of `y`.
    pub fn apply_w_inverse(&mut self, y: &mut Vector6<f64>) {
        if self.space == TaskSpace::Spatial {
            let ang = self.euler_to_world * Vector3::new(y[3], y[4], y[5]);
            y[3] = ang.x;
            y[4] = ang.y;
            y[5] = ang.z;
        }
        self.apply_lambda(y);
    }

    /// `Lambda y` (the solve with the factor of `Lambda^-1`) in place on the first `dim` entries.
    pub fn apply_lambda(&mut self, y: &mut Vector6<f64>) {
        let m = self.space.dim();
        let col = MatMut::from_column_major_slice_mut(&mut y.as_mut_slice()[..m], m, 1);
        let stack = MemStack::new(&mut self.mem);
        solve_in_place(self.lambda_llt.as_ref(), col, Par::Seq, stack);
    }

    /// `W = J_r H^-1 J_v^T` (eq. 20) as an explicit `dim x dim` matrix, for reporting and tests
    /// (allocates).
    pub fn w_matrix(&self) -> Mat<f64> {
        let m = self.space.dim();
        let mut w = self.lambda_inv.clone();
        if self.space == TaskSpace::Spatial {
            let t_inv = self
                .euler_to_world
                .try_inverse()
                .unwrap_or_else(Matrix3::zeros);
            for c in 0..m {
                let v = t_inv
                    * Vector3::new(
                        self.lambda_inv[(3, c)],
                        self.lambda_inv[(4, c)],
                        self.lambda_inv[(5, c)],
                    );
                for r in 0..3 {
                    w[(3 + r, c)] = v[r];
                }
            }
        }
        w
    }
}

/// The mass a force along `direction` (world; normalised here) at the end-effector point feels,
/// with no moment: `1 / (n^T J_p H^-1 J_p^T n)`, `J_p` the linear rows of `J_v`, at the state of
/// `dynamics` (configuration updated, H computed and factorized). For a free-floating chaser it
/// includes the base's recoil. Allocates one column.
pub fn effective_mass(
    model: &ChaserModel,
    dynamics: &mut DynamicsWorkspace,
    ee: &EndEffector,
    direction: &Vector3<f64>,
) -> f64 {
    effective_mass_at(model, dynamics, ee, direction, &Vector3::zeros())
}

/// The mass a force along `direction` (world; normalised here) at the point `offset` (world)
/// from the end-effector point feels: its wrench there is `[n; offset x n]`, and the mass
/// `1 / (w^T J_v H^-1 J_v^T w)` includes the end-effector's turning about its point (a pad
/// ahead of the wrist is lighter sideways than the wrist). [`effective_mass`] at zero offset.
pub fn effective_mass_at(
    model: &ChaserModel,
    dynamics: &mut DynamicsWorkspace,
    ee: &EndEffector,
    direction: &Vector3<f64>,
    offset: &Vector3<f64>,
) -> f64 {
    let n = direction.normalize();
    let m = offset.cross(&n);
    let nv = model.nv();
    let mut jv = Mat::<f64>::zeros(6, nv);
    dynamics.kin.ee_jacobian(model, ee, jv.as_mut());
    // v = J_v^T w, solved in place to H^-1 v.
    let v: Vec<f64> = (0..nv)
        .map(|c| {
            let f = n.x * jv[(0, c)] + n.y * jv[(1, c)] + n.z * jv[(2, c)];
            if m == Vector3::zeros() {
                f
            } else {
                f + m.x * jv[(3, c)] + m.y * jv[(4, c)] + m.z * jv[(5, c)]
            }
        })
        .collect();
    let mut x = Mat::<f64>::from_fn(nv, 1, |r, _| v[r]);
    dynamics.solve_in_place(x.as_mut());
    let inverse: f64 = (0..nv).map(|r| v[r] * x[(r, 0)]).sum();
    1.0 / inverse
}
