//! The first step of a run, taken before the run: what `check` and `simulate` run so that a
//! scenario `check` accepts never fails at t = 0 (the set-up, the initial state's mass matrix
//! and bias, the controller's first command, the plan and one accepted integration step), and,
//! when it fails, the keys whose values cause it.

use std::path::Path;

use deorbit_sim::{RunModel, SimError, Simulation};

use super::{ScenarioError, ScenarioFile, explain};

/// Takes the first accepted step of a run of `model`, on a run thrown away afterwards.
pub fn first_step(model: &RunModel) -> Result<(), SimError> {
    let mut sim = Simulation::new(model)?;
    sim.step().map(|_| ())
}

impl ScenarioFile {
    /// Checks that `model`, built from this file, takes its first step ([`first_step`]). On
    /// failure the error is under the keys that cause it: each key the file sets that, removed
    /// alone (its default then applies), lets the first step run; `scenario` when no one key
    /// does. Relative paths resolve against `base_dir`.
    pub fn first_step(
        &self,
        model: &RunModel,
        base_dir: &Path,
        path: &str,
    ) -> Result<(), ScenarioError> {
        let Err(e) = first_step(model) else {
            return Ok(());
        };
        let causes: Vec<String> = self
            .leaf_keys()
            .into_iter()
            .filter(|k| self.runs_without(k, base_dir))
            .collect();
        let (key, because) = match causes.len() {
            0 => ("scenario".to_string(), ""),
            1 => (causes.join(""), " (at its default it can)"),
            _ => (
                causes.join(", "),
                " (with any one of these at its default it can)",
            ),
        };
        Err(ScenarioError::Invalid {
            path: path.to_string(),
            key,
            message: format!(
                "the run cannot take its first step{because}: {}",
                explain(&e)
            ),
        })
    }

    /// Whether the file without `key` builds and takes its first step.
    fn runs_without(&self, key: &str, base_dir: &Path) -> bool {
        let mut f = self.clone();
        f.set(key, None).is_ok()
            && f.build(base_dir, "scenario")
                .is_ok_and(|m| first_step(&m).is_ok())
    }

    /// The key paths of the values the file sets (tables walked, arrays whole).
    fn leaf_keys(&self) -> Vec<String> {
        fn walk(v: &toml::Value, at: &str, out: &mut Vec<String>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, x) in t {
                        let key = super::join_key(at, k);
                        walk(x, &key, out);
                    }
                }
                _ => out.push(at.to_string()),
            }
        }
        let mut out = Vec::new();
        if let Ok(v) = toml::Value::try_from(self) {
            walk(&v, "", &mut out);
        }
        out
    }
}
