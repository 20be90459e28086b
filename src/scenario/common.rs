//! What every table's module shares: the scenario error, the keyed value errors, the angle
//! convention and the built-in chasers. It imports none of its sibling modules (`keys` holds the
//! table from the engine's settings and the lower crates' parameters to key paths).

use deorbit_kinematics::{ChaserModel, RootJoint, catalog};
use nalgebra::UnitQuaternion;

/// Errors loading a scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax, an unknown or missing key, or a wrong type.
    #[error("{path}: line {line}: {message}")]
    Toml {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// The parser's message (names the key).
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{path}: {key}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// `v` as a message shows it: plainly between 1e-3 and 1e6 (and 0), else in exponent form
/// (`1e-300`, not three hundred digits).
pub fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Makes value errors of one file: `path: key: message`.
pub(crate) struct Keys<'a> {
    /// The file, as messages name it.
    pub(crate) path: &'a str,
}

impl Keys<'_> {
    /// An invalid value at `key`.
    pub(crate) fn invalid(&self, key: &str, message: String) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_string(),
            key: key.to_string(),
            message,
        }
    }
}

/// Roll, pitch, yaw in degrees as a rotation.
pub(crate) fn rpy_deg(r: &[f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(r[0].to_radians(), r[1].to_radians(), r[2].to_radians())
}

/// The built-in chasers, by name.
pub const BUILTIN_MODELS: [&str; 3] = ["planar_table1", "ur5_on_base", "kinova_on_base"];

/// The built-in chaser `name` with root joint `root` (an unknown name lists the known ones).
pub fn builtin_model(name: &str, root: RootJoint) -> Result<ChaserModel, String> {
    match name {
        "planar_table1" => catalog::planar_table1_model(root),
        "ur5_on_base" => catalog::ur5_on_base(root),
        "kinova_on_base" => catalog::kinova_on_base(root),
        other => {
            return Err(format!(
                "unknown built-in model '{other}' (one of {})",
                BUILTIN_MODELS.join(", ")
            ));
        }
    }
    .map_err(|e| e.to_string())
}

/// Fixed-length arrays that refuse extra or missing elements: serde's own `[f64; N]` reads the
/// first `N` entries of a longer TOML array and drops the rest without a word.
pub(crate) mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    fn check<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let len = v.len();
        v.try_into()
            .map_err(|_| E::custom(format!("{len} entries, expected exactly {N}")))
    }

    /// `[f64; N]`, exactly.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        check(Vec::<f64>::deserialize(d)?)
    }

    /// `Option<[f64; N]>`, exactly.
    pub fn option<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?.map(check).transpose()
    }

    /// `Option<[[f64; 3]; 3]>`, exactly 3 rows of 3.
    pub fn matrix<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[[f64; 3]; 3]>, D::Error> {
        let Some(rows) = Option::<Vec<Vec<f64>>>::deserialize(d)? else {
            return Ok(None);
        };
        let len = rows.len();
        let rows: Vec<[f64; 3]> = rows.into_iter().map(check).collect::<Result<_, _>>()?;
        rows.try_into()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("{len} rows, expected exactly 3")))
    }
}
