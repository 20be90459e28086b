//! Inverse kinematics for a pose of the end-effector (contact) frame: damped least squares on `J_v`,
//! with the base held or free.

use faer::Mat;
use nalgebra::{Isometry3, Matrix6, Rotation3, Vector6};

use crate::KinematicsError;
use crate::kinematics::{KinematicsWorkspace, check_configuration, integrate_configuration};
use crate::model::{ChaserModel, EndEffector};
use crate::spatial::rotation_log;
use crate::task::TaskSpace;

/// Options of [`solve_ik`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Let the base coordinates move (`true`) or hold them (`false`).
    pub move_base: bool,
    /// Position tolerance (m).
    pub position_tolerance: f64,
    /// Orientation tolerance (rad).
    pub orientation_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Damping of the least-squares step.
    pub damping: f64,
    /// Largest step norm per iteration.
    pub max_step: f64,
    /// Task coordinates to match (planar matches x, y and the angle about z only).
    pub space: TaskSpace,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            move_base: false,
            position_tolerance: 1e-12,
            orientation_tolerance: 1e-12,
            max_iterations: 500,
            damping: 1e-6,
            max_step: 0.3,
            space: TaskSpace::Spatial,
        }
    }
}

/// Result of a successful [`solve_ik`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// The configuration reached.
    pub q: Vec<f64>,
    /// Final position residual (m).
    pub position_residual: f64,
    /// Final orientation residual (rad).
    pub orientation_residual: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// Finds `q` near `q0` that puts `ee` at `target` (world), or [`KinematicsError::Unreachable`] with
/// the residual reached.
///
/// Levenberg-Marquardt: a damped least-squares step, accepted when it lowers the error (then the
/// damping shrinks), rejected otherwise (then it grows). Robust near singular postures.
pub fn solve_ik(
    model: &ChaserModel,
    ee: &EndEffector,
    target: &Isometry3<f64>,
    q0: &[f64],
    opts: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    check_configuration(model, q0)?;
    let nv = model.nv();
    let first = if opts.move_base {
        0
    } else {
        model.root().base_dofs()
    };
    let rows = opts.space.twist_rows();
    let mut ws = KinematicsWorkspace::new(model);
    let mut jac = Mat::<f64>::zeros(6, nv);
    let mut q = q0.to_vec();
    let mut q_next = q.clone();
    let mut step = vec![0.0; nv];
    let problem = IkProblem {
        model,
        ee,
        target,
        target_rot: target.rotation.to_rotation_matrix(),
        opts,
        rows,
        first,
    };
    let mut lambda2 = opts.damping * opts.damping;
    let (mut err6, mut ep, mut er) = problem.residual(&mut ws, &q);
    for it in 0..=opts.max_iterations {
        if ep <= opts.position_tolerance && er <= opts.orientation_tolerance {
            return Ok(IkSolution {
                q,
                position_residual: ep,
                orientation_residual: er,
                iterations: it,
            });
        }
        if it == opts.max_iterations {
            break;
        }
        ws.update_configuration(model, &q);
        ws.ee_jacobian(model, ee, jac.as_mut());
        let (jjt, scale) = problem.normal_matrix(&jac);
        let e = problem.task_rows(&err6);
        let cost = e.norm_squared();
        let mut accepted = false;
        for _ in 0..30 {
            problem.damped_step(&jac, (&jjt, scale, lambda2), &e, &mut step);
            integrate_configuration(model, &q, &step, &mut q_next);
            let (e6, p2, r2) = problem.residual(&mut ws, &q_next);
            if problem.task_rows(&e6).norm_squared() < cost {
                std::mem::swap(&mut q, &mut q_next);
                (err6, ep, er) = (e6, p2, r2);
                lambda2 = (lambda2 * 0.1).max(opts.damping * opts.damping);
                accepted = true;
                break;
            }
            lambda2 = (lambda2 * 10.0).max(1e-12);
        }
        if !accepted {
            break;
        }
    }
    Err(KinematicsError::Unreachable {
        position_residual: ep,
        orientation_residual: er,
        iterations: opts.max_iterations,
    })
}

/// What one inverse-kinematics solve holds fixed.
struct IkProblem<'a> {
    model: &'a ChaserModel,
    ee: &'a EndEffector,
    target: &'a Isometry3<f64>,
    target_rot: Rotation3<f64>,
    opts: &'a IkOptions,
    /// The task's twist rows.
    rows: &'a [usize],
    /// The first velocity coordinate that may move (past the base's unless it moves).
    first: usize,
}

impl IkProblem<'_> {
    /// The pose error at `q`: its twist-shaped 6-vector and its position and orientation norms
    /// in the task space.
    fn residual(&self, ws: &mut KinematicsWorkspace, q: &[f64]) -> (Vector6<f64>, f64, f64) {
        ws.update_configuration(self.model, q);
        let (p, r) = ws.ee_position_rotation(self.ee);
        let dp = self.target.translation.vector - p;
        let dr = rotation_log(&(self.target_rot * Rotation3::from_matrix_unchecked(r).inverse()));
        let err6 = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        let (ep, er) = match self.opts.space {
            TaskSpace::Planar => (dp.xy().norm(), dr.z.abs()),
            TaskSpace::Spatial => (dp.norm(), dr.norm()),
        };
        (err6, ep, er)
    }

    /// The task rows of a twist-shaped error.
    fn task_rows(&self, err6: &Vector6<f64>) -> Vector6<f64> {
        let mut e = Vector6::zeros();
        for (a, &r) in self.rows.iter().enumerate() {
            e[a] = err6[r];
        }
        e
    }

    /// `J J^T` over the task rows and the moving coordinates, and its largest diagonal entry.
    fn normal_matrix(&self, jac: &Mat<f64>) -> (Matrix6<f64>, f64) {
        let (m, nv, rows) = (self.rows.len(), self.model.nv(), self.rows);
        let mut jjt = Matrix6::<f64>::zeros();
        for a in 0..m {
            for b in 0..m {
                jjt[(a, b)] = (self.first..nv)
                    .map(|c| jac[(rows[a], c)] * jac[(rows[b], c)])
                    .sum();
            }
        }
        let scale = (0..m).map(|a| jjt[(a, a)]).fold(0.0, f64::max).max(1e-300);
        (jjt, scale)
    }

    /// The damped least-squares step `J^T (J J^T + lambda^2 s I)^-1 e` into `step`, no longer
    /// than `max_step`.
    fn damped_step(
        &self,
        jac: &Mat<f64>,
        (jjt, scale, lambda2): (&Matrix6<f64>, f64, f64),
        e: &Vector6<f64>,
        step: &mut [f64],
    ) {
        let (m, rows, first) = (self.rows.len(), self.rows, self.first);
        let mut damped = *jjt;
        for a in 0..6 {
            damped[(a, a)] += if a < m { lambda2 * scale } else { 1.0 };
        }
        let y = damped
            .cholesky()
            .map(|c| c.solve(e))
            .unwrap_or_else(Vector6::zeros);
        let mut norm2 = 0.0;
        for (c, s) in step.iter_mut().enumerate() {
            *s = if c < first {
                0.0
            } else {
                (0..m).map(|a| jac[(rows[a], c)] * y[a]).sum()
            };
            norm2 += *s * *s;
        }
        let n = norm2.sqrt();
        if n > self.opts.max_step {
            step.iter_mut().for_each(|s| *s *= self.opts.max_step / n);
        }
    }
}

/// The world pose of the end-effector at `q` (a convenience that allocates a workspace).
pub fn ee_pose_at(
    model: &ChaserModel,
    ee: &EndEffector,
    q: &[f64],
) -> Result<Isometry3<f64>, KinematicsError> {
    check_configuration(model, q)?;
    let mut ws = KinematicsWorkspace::new(model);
    ws.update_configuration(model, q);
    Ok(ws.ee_pose(ee))
}
