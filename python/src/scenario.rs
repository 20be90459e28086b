//! `Scenario` (a scenario file, compiled once and shared by its runs) and `design`.

use std::path::{Path, PathBuf};

use deorbit::control::{DesignParams, ImpedanceDesign};
use deorbit::scenario::ScenarioFile;
use deorbit::sim::RunModel;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;

use crate::chaser::Chaser;
use crate::convert::{json_to_py, py_to_toml, toml_to_py};
use crate::errors::{ScenarioError, scenario_err};

/// `deorbit design --json` as a dict.
#[pyfunction]
#[pyo3(signature = (zeta_f = 1.0, omega_nf = 0.6, k_d = 100.0, k_e = 1e4, f_d = 0.1))]
pub(crate) fn design(
    py: Python<'_>,
    zeta_f: f64,
    omega_nf: f64,
    k_d: f64,
    k_e: f64,
    f_d: f64,
) -> PyResult<Py<PyAny>> {
    let d = ImpedanceDesign::new(DesignParams {
        zeta_f,
        omega_nf,
        k_d,
        k_e,
        f_d,
    })
    .map_err(scenario_err)?;
    json_to_py(py, &deorbit::output::design_json(&d))
}

/// A scenario: its TOML file and the folder its relative paths resolve against.
#[pyclass(module = "deorbit._deorbit")]
#[derive(Clone)]
pub(crate) struct Scenario {
    pub(crate) file: ScenarioFile,
    pub(crate) base_dir: PathBuf,
    pub(crate) label: String,
    /// The file compiled (shared by every run of it).
    pub(crate) model: RunModel,
}

impl Scenario {
    pub(crate) fn checked(file: ScenarioFile, base_dir: PathBuf, label: String) -> PyResult<Self> {
        let model = file.build(&base_dir, &label).map_err(scenario_err)?;
        Ok(Self {
            file,
            base_dir,
            label,
            model,
        })
    }
}

#[pymethods]
impl Scenario {
    /// Loads and checks a scenario file (every check of `deorbit check`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let label = path.display().to_string();
        let text = deorbit::scenario::read_text_bounded(
            &path,
            deorbit::scenario::SCENARIO_LIMIT,
            "a scenario file",
        )
        .map_err(|e| ScenarioError::new_err(format!("{label}: {e}")))?;
        let file = ScenarioFile::parse(&text, &label).map_err(scenario_err)?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::checked(file, base, label)
    }

    /// A scenario from TOML text; relative URDF paths resolve against `base_dir` (default the
    /// current folder).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let file = ScenarioFile::parse(text, "<toml>").map_err(scenario_err)?;
        Self::checked(
            file,
            base_dir.unwrap_or_else(|| PathBuf::from(".")),
            "<toml>".into(),
        )
    }

    /// The paper's planar example (the embedded default of `deorbit simulate`).
    #[staticmethod]
    fn paper_planar() -> PyResult<Self> {
        let file = ScenarioFile::parse(
            deorbit::scenario::PAPER_PLANAR_TOML,
            "examples/paper_planar.toml",
        )
        .map_err(scenario_err)?;
        Self::checked(file, PathBuf::from("."), "paper_planar".into())
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> String {
        self.file.to_toml()
    }

    /// Sets a key (`"design.k_d"`) to a value (`None` removes it) and checks the whole scenario
    /// as `deorbit check` does; on an error the scenario is unchanged.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = if value.is_none() {
            None
        } else {
            Some(py_to_toml(value, key)?)
        };
        let mut file = self.file.clone();
        file.set(key, v).map_err(scenario_err)?;
        *self = Self::checked(file, self.base_dir.clone(), self.label.clone())?;
        Ok(())
    }

    /// The value of a key (`KeyError` if the file does not set it).
    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        match self.file.get(key) {
            Some(v) => toml_to_py(py, &v),
            None => Err(PyKeyError::new_err(key.to_string())),
        }
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.file.name.clone()
    }

    /// The scenario's chaser (with its end-effector frame).
    fn chaser(&self) -> PyResult<Chaser> {
        let s = self.model.scenario();
        Ok(Chaser::new(s.chaser.clone(), Some(s.ee.clone())))
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?} from {})", self.file.name, self.label)
    }
}
