//! The TOML scenario schema: everything the simulator takes, in a file a user can write, one
//! module per table (`chaser`, `target` with `contact`, `design` with `trajectory`,
//! `controller`, `simulation`, `orbit`). Units are SI except where the key says otherwise (`*_deg`).
//! Unknown keys and unknown enum values are errors naming the key, the line and the allowed
//! values; every value error names its key path (`docs/scenario.md`). URDF paths are relative to
//! the scenario file.
//!
//! The paper's example is [`PAPER_PLANAR_TOML`] (`examples/paper_planar.toml`), the embedded
//! default of `deorbit simulate`.

mod chaser;
mod common;
mod controller;
mod design;
mod keys;
mod orbit;
mod probe;
mod simulation;
mod target;

use std::path::Path;

use deorbit_control::ControlError;
use deorbit_sim::{RunModel, Scenario};
use serde::{Deserialize, Serialize};

use common::Keys;
pub use common::{BUILTIN_MODELS, ScenarioError, builtin_model, number};
use keys::design_key;
pub use keys::{explain, key, render};
pub use probe::first_step;

pub use chaser::{ArmFile, BaseFile, ChaserFile, InitialFile, PoseFile, RootFile};
pub use controller::{ControllerFile, PostureFile, TargetAttitudeModelFile};
pub use design::{DesignFile, TrajectoryFile};
pub use orbit::{ConstantsFile, OrbitFile};
pub use simulation::{IntegratorFile, SimulationFile};
pub use target::{AttitudeFile, CONTACT_AXIS_TOLERANCE_RAD, ContactFile, FrictionKind, TargetFile};

/// The paper's planar example as a scenario file (`examples/paper_planar.toml`).
pub const PAPER_PLANAR_TOML: &str = include_str!("../../examples/paper_planar.toml");

/// The key path (`table.key`) written on 1-based `line` of a TOML text, if the line holds one.
fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim();
        if i + 1 == line {
            let (key, _) = l.split_once('=')?;
            let key = key.trim().trim_matches('"');
            return Some(if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            });
        }
        if l.starts_with('[') && !l.starts_with("[[") {
            table = l
                .trim_start_matches('[')
                .split(']')
                .next()?
                .trim()
                .to_string();
        }
    }
    None
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name.
    pub name: String,
    /// Chaser.
    pub chaser: ChaserFile,
    /// Target.
    pub target: TargetFile,
    /// Contact.
    pub contact: ContactFile,
    /// Design.
    pub design: DesignFile,
    /// Trajectory.
    pub trajectory: TrajectoryFile,
    /// Controller.
    #[serde(default)]
    pub controller: ControllerFile,
    /// Simulation.
    pub simulation: SimulationFile,
    /// The orbit (absent: an inertial void, as in the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orbit: Option<OrbitFile>,
}

impl ScenarioFile {
    /// Parses TOML text; `path` names the file in messages.
    pub fn parse(text: &str, path: &str) -> Result<Self, ScenarioError> {
        let input = toml::from_str::<toml::Value>(text);
        // No key of the format is an array of tables: `[[target]]` would otherwise be refused
        // as "invalid type: map, expected f64", naming no key.
        if let Some(key) = input.as_ref().ok().and_then(|v| array_of_tables(v, "")) {
            return Err(ScenarioError::Invalid {
                path: path.to_string(),
                key: key.clone(),
                message: format!("is a table: write [{key}], not [[{key}]] (an array of tables)"),
            });
        }
        let file = Self::parse_text(text, path)?;
        // serde reads a struct from a sequence by position: `design = [1, 0.6, 100, ...]` or
        // `[[target]]` would be taken field by field. A table is written as a table.
        if let (Ok(input), Ok(shape)) = (input, toml::Value::try_from(&file))
            && let Some(key) = table_written_otherwise(&input, &shape, "")
        {
            return Err(ScenarioError::Invalid {
                path: path.to_string(),
                key,
                message: "is a table: write it as [table] or { key = value }, not as an array"
                    .into(),
            });
        }
        Ok(file)
    }

    fn parse_text(text: &str, path: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| {
            let start = e.span().map(|s| s.start.min(text.len())).unwrap_or(0);
            let mut line = text[..start].matches('\n').count() + 1;
            let message = e.message().replace('\n', " ").trim().to_string();
            // serde reports an unknown key at its table; point at the key's own line.
            if let Some(key) = message
                .strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
            {
                for (offset, l) in (line..).zip(text[start..].lines()) {
                    let l = l.trim_start();
                    if l.strip_prefix(key)
                        .is_some_and(|rest| rest.trim_start().starts_with('='))
                    {
                        line = offset;
                        break;
                    }
                }
            }
            // Name the key (table and key of the line) unless the message does already.
            let message = match key_at_line(text, line) {
                Some(key)
                    if !message
                        .contains(&format!("`{}`", key.rsplit('.').next().unwrap_or(&key))) =>
                {
                    format!("{key}: {message}")
                }
                _ => message,
            };
            ScenarioError::Toml {
                path: path.to_string(),
                line,
                message: shorten_quoted(&message),
            }
        })
    }

    /// The first NaN or infinite number in the file, by key path (`a.b[2]`): no key takes one
    /// (NaN would otherwise pass every `x > 0` test by failing it silently, or mean "off").
    fn first_non_finite(&self) -> Option<(String, f64)> {
        fn walk(v: &toml::Value, at: &str) -> Option<(String, f64)> {
            match v {
                toml::Value::Float(f) if !f.is_finite() => Some((at.to_string(), *f)),
                toml::Value::Array(a) => a
                    .iter()
                    .enumerate()
                    .find_map(|(i, v)| walk(v, &format!("{at}[{i}]"))),
                toml::Value::Table(t) => t.iter().find_map(|(k, v)| walk(v, &join_key(at, k))),
                _ => None,
            }
        }
        walk(&toml::Value::try_from(self).ok()?, "")
    }

    /// Sets the key path `key` (`"design.k_d"`, `"controller.posture.enabled"`) to `value`, or
    /// removes it (`None`), creating tables on the way; the result is parsed again with every
    /// check of [`ScenarioFile::parse`], so a wrong type or an unknown key is refused by name and
    /// the scenario is left as it was.
    pub fn set(&mut self, key: &str, value: Option<toml::Value>) -> Result<(), ScenarioError> {
        let invalid = |m: String| ScenarioError::Invalid {
            path: "scenario".into(),
            key: key.to_string(),
            message: m,
        };
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(invalid("a key path is names joined by '.'".into()));
        }
        let mut root = toml::Value::try_from(&*self)
            .map_err(|e| invalid(format!("the scenario does not serialise: {e}")))?;
        let (last, tables) = parts.split_last().expect("split gives one part at least");
        let mut t = root.as_table_mut().expect("a scenario is a table");
        for (i, p) in tables.iter().enumerate() {
            t = t
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| {
                    invalid(format!("{} is a value, not a table", parts[..=i].join(".")))
                })?;
        }
        match value {
            Some(v) => {
                t.insert(last.to_string(), v);
            }
            None => {
                t.remove(*last);
            }
        }
        let text = toml::to_string(&root).map_err(|e| invalid(e.to_string()))?;
        *self = Self::parse(&text, "scenario")?;
        Ok(())
    }

    /// The value at the key path `key`, if the file sets it.
    pub fn get(&self, key: &str) -> Option<toml::Value> {
        let root = toml::Value::try_from(self).ok()?;
        key.split('.').try_fold(root, |v, k| v.get(k).cloned())
    }

    /// The same file with its relative paths (URDFs) made absolute against `base_dir`, so it
    /// builds from anywhere: the copy `deorbit simulate` keeps beside a run's outputs.
    pub fn resolved(&self, base_dir: &Path) -> ScenarioFile {
        let absolute = |p: &std::path::PathBuf| {
            let joined = base_dir.join(p);
            std::fs::canonicalize(&joined).unwrap_or(joined)
        };
        let mut f = self.clone();
        if let Some(u) = &f.chaser.urdf {
            f.chaser.urdf = Some(absolute(u));
        }
        if let Some(arm) = f.chaser.arm.as_mut() {
            arm.urdf = absolute(&arm.urdf);
        }
        if let Some(dirs) = f.chaser.mesh_path.as_mut() {
            for d in dirs.iter_mut() {
                *d = absolute(d);
            }
        }
        f
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario file serialises")
    }

    /// Builds the simulator's scenario and compiles it ([`RunModel::compile`]); relative paths
    /// resolve against `base_dir`. Every check the simulator runs before it steps is made here
    /// once, each error under its key.
    pub fn build(&self, base_dir: &Path, path: &str) -> Result<RunModel, ScenarioError> {
        let scenario = self.scenario(base_dir, path)?;
        compile(scenario, path)
    }

    /// The simulator's scenario, with the checks of the file's own (types, finiteness, paths,
    /// tables that go together), not compiled: for a caller that changes it before it runs.
    pub fn scenario(&self, base_dir: &Path, path: &str) -> Result<Scenario, ScenarioError> {
        let k = Keys { path };
        if let Some((key, v)) = self.first_non_finite() {
            return Err(k.invalid(
                &key,
                format!("{v} is not allowed: every number in a scenario must be finite"),
            ));
        }
        if self.orbit.is_some() && self.chaser.root == chaser::RootFile::Fixed {
            return Err(k.invalid(
                "chaser.root",
                "a fixed base cannot fly in orbit (it would be held at the reference point): \
                 use \"free\" or \"planar\" with [orbit]"
                    .into(),
            ));
        }
        let chaser = self.chaser.build(base_dir, &k)?;
        let (mut target, mut target_state) = self.target.build(&k)?;
        let orbit = match &self.orbit {
            Some(o) => Some(o.build(&target, &mut target_state, &k)?),
            None if target.attitude_mode == deorbit_contact::AttitudeMode::Lvlh => {
                return Err(k.invalid(
                    "target.attitude",
                    "\"lvlh\" holds the target in the local orbital frame: it needs an [orbit] table"
                        .into(),
                ));
            }
            None => None,
        };
        let design = self.design.build(self.design_stiffness(&k)?);
        let omega_nc = {
            let d = &design.design;
            d.omega_nf * ((d.k_d + d.k_e) / d.k_d).sqrt()
        };
        let contact = self.contact.build(&k, omega_nc)?;
        let (normal, contact_attitude) =
            target::contact_geometry(self.target.normal, &self.trajectory, &target_state.attitude)
                .map_err(|(key, m)| k.invalid(key, m))?;
        if let Some(face) = &self.contact.face {
            target.face = Some(
                target::contact_face(face, &normal, &self.target)
                    .map_err(|(key, m)| k.invalid(key, m))?,
            );
        }
        let controller = self.controller.build(
            &chaser.model,
            (&chaser.q0, chaser.space),
            &target,
            &design,
            &k,
        )?;
        let (integrator, trace) = self.simulation.integrator_and_trace(&k)?;
        let accuracy = self.simulation.accuracy(&integrator, &k)?;
        let scenario = Scenario {
            name: self.name.clone(),
            chaser: chaser.model,
            ee: chaser.ee,
            q0: chaser.q0,
            u0: chaser.u0,
            space: chaser.space,
            target,
            target_state,
            normal_body: normal,
            contact,
            design: design.design,
            trajectory: self.trajectory.options(),
            contact_attitude,
            controller,
            integrator,
            duration: self.simulation.duration,
            trace,
            steady_state: None,
            limits: self.simulation.limits(),
            accuracy,
            orbit,
        };
        Ok(scenario)
    }
}

impl ScenarioFile {
    /// The contact stiffness the design assumes: `design.k_e`, positive, or `contact.k_e`.
    fn design_stiffness(&self, k: &Keys<'_>) -> Result<f64, ScenarioError> {
        match self.design.k_e {
            Some(k_e) if k_e <= 0.0 => Err(k.invalid(
                "design.k_e",
                format!("{k_e} N/m: the stiffness the design assumes must be positive"),
            )),
            Some(k_e) => Ok(k_e),
            None => Ok(self.contact.k_e),
        }
    }
}

/// Compiles `scenario` ([`RunModel::compile`]), the simulator's errors under the keys of the
/// scenario file `path`.
pub fn compile(scenario: Scenario, path: &str) -> Result<RunModel, ScenarioError> {
    let k = Keys { path };
    RunModel::compile(scenario).map_err(|e| match e {
        deorbit_sim::SimError::Invalid { setting, message } => {
            k.invalid(&key(setting), render(&message))
        }
        deorbit_sim::SimError::Control(e @ ControlError::InvalidDesign { figure, .. }) => {
            k.invalid(design_key(figure), e.to_string())
        }
        e @ deorbit_sim::SimError::TooLarge { what, .. } => {
            k.invalid(&key(what.cap()), explain(&e))
        }
        other => k.invalid("scenario", explain(&other)),
    })
}

/// The key path `k` in the table at `at` (`at.k`, or `k` at the top).
pub(crate) fn join_key(at: &str, k: &str) -> String {
    if at.is_empty() {
        k.to_string()
    } else {
        format!("{at}.{k}")
    }
}

/// The first key of `v` whose value is an array of tables, by key path.
fn array_of_tables(v: &toml::Value, at: &str) -> Option<String> {
    let toml::Value::Table(t) = v else {
        return None;
    };
    t.iter().find_map(|(k, x)| {
        let key = join_key(at, k);
        match x {
            toml::Value::Array(a) if !a.is_empty() && a.iter().all(toml::Value::is_table) => {
                Some(key)
            }
            toml::Value::Table(_) => array_of_tables(x, &key),
            _ => None,
        }
    })
}

/// The first key whose value in `input` is not a table where the parsed file has one
/// (`shape`, the file serialised), by key path.
fn table_written_otherwise(input: &toml::Value, shape: &toml::Value, at: &str) -> Option<String> {
    let (toml::Value::Table(i), toml::Value::Table(s)) = (input, shape) else {
        return None;
    };
    i.iter().find_map(|(k, v)| {
        let key = join_key(at, k);
        match s.get(k) {
            Some(toml::Value::Table(_)) if !v.is_table() => Some(key),
            Some(t @ toml::Value::Table(_)) => table_written_otherwise(v, t, &key),
            _ => None,
        }
    })
}

/// `message` with every `quoted` span (a key or value the parser echoes) longer than 64 bytes
/// cut to its first 48 and the count of the rest.
fn shorten_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(1024));
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        if i % 2 == 1 && part.len() > 64 {
            let head = (0..=48)
                .rev()
                .find(|&j| part.is_char_boundary(j))
                .unwrap_or(0);
            out.push_str(&format!("{}... ({} bytes)", &part[..head], part.len()));
        } else {
            out.push_str(part);
        }
    }
    out
}

/// The largest scenario file read (bytes): 16 MiB (the examples are 2-5 KiB).
pub const SCENARIO_LIMIT: u64 = 16 << 20;

/// The text of `path`, at most `limit` bytes ([`deorbit_kinematics::read_text_bounded`]).
pub fn read_text_bounded(path: &Path, limit: u64, what: &str) -> std::io::Result<String> {
    deorbit_kinematics::read_text_bounded(path, limit, what)
}

/// Reads and parses a scenario file: the file, its name and its folder.
pub(crate) fn read_file(path: &Path) -> Result<(ScenarioFile, String, &Path), ScenarioError> {
    let name = path.display().to_string();
    let text = read_text_bounded(path, SCENARIO_LIMIT, "a scenario file").map_err(|e| {
        ScenarioError::Io {
            path: name.clone(),
            message: e.to_string(),
        }
    })?;
    let file = ScenarioFile::parse(&text, &name)?;
    Ok((file, name, path.parent().unwrap_or(Path::new("."))))
}

/// Loads and builds a scenario file, and gives its resolved copy ([`ScenarioFile::resolved`]:
/// what a run keeps beside its outputs, and builds from anywhere).
pub fn load_with_copy(path: &Path) -> Result<(RunModel, ScenarioFile), ScenarioError> {
    let (file, name, dir) = read_file(path)?;
    let scenario = file.build(dir, &name)?;
    Ok((scenario, file.resolved(dir)))
}

/// Loads, builds and compiles a scenario file.
pub fn load(path: &Path) -> Result<RunModel, ScenarioError> {
    let (file, name, dir) = read_file(path)?;
    file.build(dir, &name)
}

/// The embedded paper example, compiled.
pub fn paper_planar() -> Result<RunModel, ScenarioError> {
    Ok(paper_planar_with_file()?.0)
}

/// The embedded paper example, compiled, and its file.
pub fn paper_planar_with_file() -> Result<(RunModel, ScenarioFile), ScenarioError> {
    let name = "examples/paper_planar.toml";
    let file = ScenarioFile::parse(PAPER_PLANAR_TOML, name)?;
    Ok((file.build(Path::new("."), name)?, file))
}
