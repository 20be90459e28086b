//! `Chaser`: a chaser model's kinematics and dynamics at given states.

use std::path::PathBuf;

use deorbit::dynamics::DynamicsWorkspace;
use deorbit::kinematics::{ChaserModel, EndEffector};
use faer::Mat;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, matrix, parse_root, vec1};
use crate::errors::{ModelError, model_err};

/// A chaser model with a dynamics workspace: kinematics and dynamics at given states.
#[pyclass(module = "deorbit._deorbit")]
pub(crate) struct Chaser {
    pub(crate) model: ChaserModel,
    pub(crate) ee: Option<EndEffector>,
    pub(crate) dy: DynamicsWorkspace,
}

impl Chaser {
    pub(crate) fn new(model: ChaserModel, ee: Option<EndEffector>) -> Self {
        let dy = DynamicsWorkspace::new(&model);
        Self { model, ee, dy }
    }

    pub(crate) fn ee(&self) -> PyResult<&EndEffector> {
        self.ee.as_ref().ok_or_else(|| {
            ModelError::new_err("this chaser has no end-effector frame: give ee= when loading it")
        })
    }

    /// Validates and loads `q` (and `u`) into the workspace.
    pub(crate) fn load(
        &mut self,
        q: &Bound<'_, PyAny>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let q = vec1(q, "q", self.model.nq())?;
        let u = match u {
            Some(u) => vec1(u, "u", self.model.nv())?,
            None => vec![0.0; self.model.nv()],
        };
        self.dy.update(&self.model, &q, &u).map_err(model_err)
    }
}

/// `values`, the figure `what`, or the error `deorbit inspect --state` gives where it is not
/// finite (a state with values too large).
fn finite<'a>(what: &str, values: &'a [f64]) -> PyResult<&'a [f64]> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(values)
    } else {
        Err(ModelError::new_err(format!(
            "{what} is not finite at this state (values too large)"
        )))
    }
}

/// [`finite`] for a matrix.
fn finite_matrix<'a>(what: &str, m: &'a Mat<f64>) -> PyResult<&'a Mat<f64>> {
    let all = (0..m.ncols()).all(|c| (0..m.nrows()).all(|r| m[(r, c)].is_finite()));
    finite(what, if all { &[] } else { &[f64::NAN] }).map(|_| m)
}

pub(crate) fn with_ee(model: ChaserModel, ee: Option<&str>) -> PyResult<Chaser> {
    let ee = match ee {
        Some(link) => Some(
            model
                .end_effector(link, nalgebra::Isometry3::identity())
                .map_err(model_err)?,
        ),
        None => None,
    };
    Ok(Chaser::new(model, ee))
}

#[pymethods]
impl Chaser {
    /// A chaser from a URDF file with a root joint (`"fixed"`, `"planar"` or `"free"`) and an
    /// optional end-effector link (its own frame).
    #[staticmethod]
    #[pyo3(signature = (path, root = "free", ee = None))]
    fn from_urdf(path: PathBuf, root: &str, ee: Option<&str>) -> PyResult<Self> {
        let m = ChaserModel::from_urdf_file(&path, parse_root(root)?)
            .map_err(|e| ModelError::new_err(format!("{}: {e}", path.display())))?;
        with_ee(m, ee)
    }

    /// A built-in chaser: `planar_table1`, `ur5_on_base` or `kinova_on_base`.
    #[staticmethod]
    #[pyo3(signature = (name, root = "free", ee = None))]
    fn builtin(name: &str, root: &str, ee: Option<&str>) -> PyResult<Self> {
        let m = deorbit::scenario::builtin_model(name, parse_root(root)?)
            .map_err(|m| ModelError::new_err(format!("{name}: {m}")))?;
        with_ee(m, ee)
    }

    /// Configuration size (a free base's attitude is a quaternion, wxyz).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Velocity size.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Joint names, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Link names.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.link_names().to_vec()
    }

    /// Total mass (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// The joint-space inertia matrix H(q), nv x nv.
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, None)?;
        self.dy.compute_mass_matrix(&self.model);
        Ok(matrix(py, finite_matrix("H", &self.dy.h)?))
    }

    /// The bias force c(q, u) (Coriolis and centrifugal; no gravity), nv.
    fn bias<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, Some(u))?;
        self.dy.compute_bias(&self.model);
        Ok(array(py, finite("c", &self.dy.c)?))
    }

    /// The end-effector Jacobian J_v(q), 6 x nv (linear rows first, world).
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, None)?;
        let mut j = Mat::<f64>::zeros(6, self.model.nv());
        let ee = self.ee()?.clone();
        self.dy.kin.ee_jacobian(&self.model, &ee, j.as_mut());
        Ok(matrix(py, finite_matrix("J_v", &j)?))
    }

    /// J_dot(q, u) u, 6 (linear first, world).
    fn jacobian_dot_times_u<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.load(q, Some(u))?;
        let ee = self.ee()?.clone();
        let jdot_u = self.dy.kin.ee_bias_acceleration(&ee);
        Ok(array(py, finite("J_dot_u", jdot_u.as_slice())?))
    }

    /// u_dot from H u_dot + c = [base_wrench; tau] (`deorbit inspect --state`'s convention:
    /// `tau` the joint torques, `base_wrench` the root's forces and moments, default zero).
    #[pyo3(signature = (q, u, tau = None, base_wrench = None))]
    fn forward_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
        base_wrench: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let nv = self.model.nv();
        let nb = self.model.root().base_dofs();
        let mut force = vec![0.0; nv];
        if let Some(t) = tau {
            force[nb..].copy_from_slice(&vec1(t, "tau", nv - nb)?);
        }
        if let Some(w) = base_wrench {
            force[..nb].copy_from_slice(&vec1(w, "base_wrench", nb)?);
        }
        if force.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err("tau and base_wrench must be finite"));
        }
        self.load(q, Some(u))?;
        let mut u_dot = vec![0.0; nv];
        self.dy
            .forward_dynamics(&self.model, &force, &mut u_dot)
            .map_err(model_err)?;
        Ok(array(py, finite("u_dot", &u_dot)?))
    }

    /// The end-effector pose at q: (position (3,), quaternion wxyz (4,)), world.
    fn ee_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        self.load(q, None)?;
        let pose = self.dy.kin.ee_pose(self.ee()?);
        let r = pose.rotation;
        Ok((
            array(
                py,
                finite("ee_position", pose.translation.vector.as_slice())?,
            ),
            array(py, finite("ee_quaternion_wxyz", &[r.w, r.i, r.j, r.k])?),
        ))
    }

    /// Centre of mass, linear momentum, angular momentum about the centre of mass, kinetic
    /// energy, as a dict.
    fn momentum<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.load(q, Some(u))?;
        let m = self.dy.momentum(&self.model);
        let d = PyDict::new(py);
        d.set_item("com", array(py, finite("com", m.com.as_slice())?))?;
        let linear = finite("linear_momentum", m.linear.as_slice())?;
        d.set_item("linear_momentum", array(py, linear))?;
        let angular = finite("angular_momentum", m.angular.as_slice())?;
        d.set_item("angular_momentum", array(py, angular))?;
        let energy = finite("kinetic_energy", &[m.kinetic_energy])?[0];
        d.set_item("kinetic_energy", energy)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Chaser({} root, {} joints, nq = {}, nv = {})",
            self.model.root().name(),
            self.model.num_joints(),
            self.model.nq(),
            self.model.nv()
        )
    }
}
