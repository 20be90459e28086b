//! The uncertainty set file (`docs/robust.md`): the nominal scenario, what is uncertain and by how
//! much, the design variables' bounds, the requirements, the search's budget and the
//! certificate's sample. Checked like a scenario: every error names the file and the key.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::RobustError;
use crate::scenario::{ScenarioFile, read_text_bounded};

/// How one uncertain quantity spreads.
#[derive(Clone, Debug, PartialEq)]
pub enum Spread {
    /// Between two values in the key's own units (`range = [lo, hi]`); integers for an integer
    /// key (`controller.delay_periods`).
    Range {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Whether the key takes integers.
        integer: bool,
    },
    /// Between two multiples of the scenario's value (`scale = [lo, hi]`); a list's every
    /// element is scaled (`target.inertia_diag`).
    Scale {
        /// Lower factor.
        lo: f64,
        /// Upper factor.
        hi: f64,
        /// The scenario's value.
        nominal: toml::Value,
    },
    /// The impact velocity the approach achieves: `ratio` times the planned one plus an absolute
    /// error of up to `error` either way; the approach may end up to `gap` short of the face,
    /// closed at that velocity (contact `gap / v0` late).
    ImpactVelocity {
        /// Lower and upper ratio.
        ratio: (f64, f64),
        /// Absolute error (m/s).
        error: f64,
        /// The approach's shortfall (m).
        gap: f64,
    },
}

/// One uncertain quantity: a scenario key (or `impact_velocity`) and its spread. A point of the
/// set gives each a coordinate `u` in [0, 1], its lower end at 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertain {
    /// The scenario key, or `impact_velocity`.
    pub key: String,
    /// Its spread.
    pub spread: Spread,
}

impl Uncertain {
    /// The value at coordinate `u` of a scalar key (a scaled list: its factor).
    pub fn value(&self, u: f64) -> f64 {
        let lerp = |lo: f64, hi: f64| lo + u * (hi - lo);
        match &self.spread {
            Spread::Range { lo, hi, integer } => {
                let v = lerp(*lo, *hi);
                if *integer { v.round() } else { v }
            }
            Spread::Scale { lo, hi, nominal } => match nominal.as_float() {
                Some(n) => n * lerp(*lo, *hi),
                None => lerp(*lo, *hi),
            },
            Spread::ImpactVelocity { ratio, .. } => lerp(ratio.0, ratio.1),
        }
    }

    /// The achieved impact velocity at `u` for a planned `v` (only for `impact_velocity`).
    pub fn achieved(&self, u: f64, v: f64) -> Option<f64> {
        match &self.spread {
            Spread::ImpactVelocity { ratio, error, .. } => {
                let (lo, hi) = (v * ratio.0 - error, v * ratio.1 + error);
                Some(lo + u * (hi - lo))
            }
            _ => None,
        }
    }

    /// How late contact comes at achieved impact velocity `v0` (s): the gap closed at `v0`.
    pub fn lateness(&self, v0: f64) -> f64 {
        match self.spread {
            Spread::ImpactVelocity { gap, .. } if gap > 0.0 => gap / v0,
            _ => 0.0,
        }
    }

    /// The TOML value the key takes at `u` (not for `impact_velocity`).
    pub fn toml_value(&self, u: f64) -> toml::Value {
        match &self.spread {
            Spread::Range { integer: true, .. } => toml::Value::Integer(self.value(u) as i64),
            Spread::Scale {
                nominal: toml::Value::Array(a),
                lo,
                hi,
            } => {
                let f = lo + u * (hi - lo);
                toml::Value::Array(
                    a.iter()
                        .map(|x| toml::Value::Float(number_of(x).unwrap_or(0.0) * f))
                        .collect(),
                )
            }
            _ => toml::Value::Float(self.value(u)),
        }
    }
}

fn number_of(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// What the design must do everywhere in the set. A margin is 1 at the best a requirement can
/// be, 0 at its limit and negative beyond it (`docs/robust.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct Requirements {
    /// The first minimum of the contact error stays above this fraction of its steady value
    /// (0: contact is never lost).
    pub min_undershoot: f64,
    /// Contact is made by this time (s).
    pub contact_by: f64,
    /// When the approach is planned to touch: the scenario's `trajectory.duration` (s); the
    /// deadline's margin is the share of the slack after it left.
    pub planned_contact: f64,
    /// The steady contact force within this fraction of the mission's force.
    pub force_band: f64,
    /// The mission's force: the scenario's `design.f_d` (N).
    pub mission_force: f64,
    /// The contact error settles within `settling_band` of its steady value by this time after
    /// onset (s).
    pub settling_time: Option<f64>,
    /// The band of `settling_time` (a fraction).
    pub settling_band: f64,
    /// The contact force never exceeds this (N).
    pub peak_force: Option<f64>,
    /// No thruster force component exceeds this (N).
    pub peak_base_force: Option<f64>,
    /// No joint torque exceeds this (N m).
    pub peak_joint_torque: Option<f64>,
}

/// A design variable's bounds, or `None`: fixed at the scenario's value.
pub type Bounds = Option<(f64, f64)>;

/// The design variables the search may move, each within its bounds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesignBounds {
    /// `design.zeta_f`.
    pub zeta_f: Bounds,
    /// `design.omega_nf` (rad/s).
    pub omega_nf: Bounds,
    /// `design.k_d` (N/m).
    pub k_d: Bounds,
    /// `design.f_d` (N): the band the mission allows the commanded force.
    pub f_d: Bounds,
    /// The planned impact velocity (m/s); fixed: the scenario's, or the design's `v_d`.
    pub impact_velocity: Bounds,
}

/// What the search maximises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Objective {
    /// The smallest margin of any requirement at its worst point of the set (default).
    #[default]
    Margin,
    /// The worst `A_c,min / A_c` (eqs. 52, 56) over the set, among designs that meet every
    /// requirement.
    Amplitude,
}

/// The search's budget and objective.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOptions {
    /// What it maximises.
    pub objective: Objective,
    /// Simulations it may run.
    pub evaluations: usize,
    /// Wall time it may take (s).
    pub wall_seconds: f64,
}

/// The certificate's sample.
#[derive(Clone, Debug, PartialEq)]
pub struct CertificateOptions {
    /// Space-filling points besides the corners.
    pub samples: usize,
    /// The seed they are drawn from.
    pub seed: u64,
    /// Noise seeds per point (with noise in the scenario).
    pub noise_seeds: u32,
}

/// The fewest space-filling points a certificate is called one with.
pub const CERTIFICATE_SAMPLES: usize = 1000;

/// An uncertainty set over a nominal scenario.
#[derive(Clone, Debug)]
pub struct RobustSet {
    /// The set file, as messages name it.
    pub path: String,
    /// Its text.
    pub text: String,
    /// The nominal scenario.
    pub scenario: ScenarioFile,
    /// The folder its relative paths resolve in.
    pub scenario_dir: PathBuf,
    /// What is uncertain, in the file's order.
    pub uncertain: Vec<Uncertain>,
    /// The design variables.
    pub design: DesignBounds,
    /// The requirements.
    pub requirements: Requirements,
    /// The search.
    pub search: SearchOptions,
    /// The certificate.
    pub certificate: CertificateOptions,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    scenario: PathBuf,
    #[serde(default)]
    uncertain: toml::Table,
    #[serde(default)]
    design: DesignFile,
    #[serde(default)]
    requirements: RequirementsFile,
    #[serde(default)]
    search: SearchFile,
    #[serde(default)]
    certificate: CertificateFile,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DesignFile {
    zeta_f: Option<[f64; 2]>,
    omega_nf: Option<[f64; 2]>,
    k_d: Option<[f64; 2]>,
    f_d: Option<[f64; 2]>,
    impact_velocity: Option<[f64; 2]>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RequirementsFile {
    min_undershoot: Option<f64>,
    contact_by: Option<f64>,
    force_band: Option<f64>,
    settling_time: Option<f64>,
    settling_band: Option<f64>,
    peak_force: Option<f64>,
    peak_base_force: Option<f64>,
    peak_joint_torque: Option<f64>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SearchFile {
    objective: Option<String>,
    evaluations: Option<usize>,
    wall_seconds: Option<f64>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CertificateFile {
    samples: Option<usize>,
    seed: Option<u64>,
    noise_seeds: Option<u32>,
}

/// The largest set file read (bytes).
const SET_LIMIT: u64 = 1 << 20;

/// The most uncertain quantities a set may have.
pub const MAX_UNCERTAIN: usize = 32;

impl RobustSet {
    /// Reads a set file and its scenario (relative to the set file's folder).
    pub fn load(path: &Path) -> Result<Self, RobustError> {
        let name = path.display().to_string();
        let text = read_text_bounded(path, SET_LIMIT, "an uncertainty set").map_err(|e| {
            RobustError::Invalid {
                path: name.clone(),
                key: "file".into(),
                message: e.to_string(),
            }
        })?;
        Self::parse(&text, &name, path.parent().unwrap_or(Path::new(".")))
    }

    /// Parses a set file's text; `dir` is the folder its scenario path is relative to.
    pub fn parse(text: &str, path: &str, dir: &Path) -> Result<Self, RobustError> {
        let file: SetFile = toml::from_str(text).map_err(|e| RobustError::Invalid {
            path: path.into(),
            key: "toml".into(),
            message: e.message().replace('\n', " ").trim().to_string(),
        })?;
        let scenario_path = dir.join(&file.scenario);
        let (scenario, scenario_name, scenario_dir) = crate::scenario::read_file(&scenario_path)?;
        // The nominal scenario must build as it is.
        scenario.build(scenario_dir, &scenario_name)?;
        let scenario_dir = scenario_dir.to_path_buf();
        let k = SetKeys { path };
        let uncertain = k.uncertain(&file.uncertain, &scenario)?;
        let design = k.design(&file.design)?;
        let requirements = k.requirements(&file.requirements, &scenario)?;
        let search = k.search(&file.search)?;
        let certificate = CertificateOptions {
            samples: file.certificate.samples.unwrap_or(CERTIFICATE_SAMPLES),
            seed: file.certificate.seed.unwrap_or(1),
            noise_seeds: file.certificate.noise_seeds.unwrap_or(1).max(1),
        };
        if certificate.samples > 1_000_000 {
            return Err(k.invalid("certificate.samples", "at most 1,000,000".into()));
        }
        let set = RobustSet {
            path: path.into(),
            text: text.into(),
            scenario,
            scenario_dir,
            uncertain,
            design,
            requirements,
            search,
            certificate,
        };
        set.check_corners()?;
        Ok(set)
    }

    /// The uncertain quantity `key`, if the set has it.
    pub fn find(&self, key: &str) -> Option<&Uncertain> {
        self.uncertain.iter().find(|u| u.key == key)
    }

    /// Every uncertain key at both ends builds (alone, the rest nominal), so a wrong range is
    /// refused now, by its key, not in the middle of a campaign.
    fn check_corners(&self) -> Result<(), RobustError> {
        for p in &self.uncertain {
            if matches!(p.spread, Spread::ImpactVelocity { .. }) {
                continue;
            }
            for u in [0.0, 1.0] {
                let mut file = self.scenario.clone();
                let at = format!("uncertain.\"{}\"", p.key);
                file.set(&p.key, Some(p.toml_value(u)))
                    .map_err(|e| self.invalid(&at, e.to_string()))?;
                file.build(&self.scenario_dir, &self.path)
                    .map_err(|e| self.invalid(&at, format!("at its {} end: {e}", end(u))))?;
            }
        }
        Ok(())
    }

    /// An error at `key` of this set's file.
    pub(crate) fn invalid(&self, key: &str, message: String) -> RobustError {
        RobustError::Invalid {
            path: self.path.clone(),
            key: key.into(),
            message,
        }
    }
}

fn end(u: f64) -> &'static str {
    if u == 0.0 { "lower" } else { "upper" }
}

struct SetKeys<'a> {
    path: &'a str,
}

/// The keys whose uncertainty the closed forms and the engine know how to apply; any other
/// numeric key of the scenario is applied as it is written.
const IMPACT: &str = "impact_velocity";

impl SetKeys<'_> {
    fn invalid(&self, key: &str, message: String) -> RobustError {
        RobustError::Invalid {
            path: self.path.into(),
            key: key.into(),
            message,
        }
    }

    fn pair(&self, key: &str, v: [f64; 2], positive: bool) -> Result<(f64, f64), RobustError> {
        let [lo, hi] = v;
        if !(lo.is_finite() && hi.is_finite()) || lo > hi {
            return Err(self.invalid(key, format!("[{lo}, {hi}] is not a range [lo, hi]")));
        }
        if positive && lo <= 0.0 {
            return Err(self.invalid(key, format!("[{lo}, {hi}]: both ends must be positive")));
        }
        Ok((lo, hi))
    }

    fn uncertain(
        &self,
        table: &toml::Table,
        scenario: &ScenarioFile,
    ) -> Result<Vec<Uncertain>, RobustError> {
        let mut out = Vec::new();
        flatten(self.path, table, "", &mut |key, spec| {
            out.push(self.one_uncertain(key, spec, scenario)?);
            Ok(())
        })?;
        if out.len() > MAX_UNCERTAIN {
            return Err(self.invalid(
                "uncertain",
                format!("{} quantities: at most {MAX_UNCERTAIN}", out.len()),
            ));
        }
        Ok(out)
    }

    fn one_uncertain(
        &self,
        key: &str,
        spec: &toml::Table,
        scenario: &ScenarioFile,
    ) -> Result<Uncertain, RobustError> {
        let at = format!("uncertain.\"{key}\"");
        let num = |name: &str| -> Result<Option<[f64; 2]>, RobustError> {
            spec.get(name)
                .map(|v| {
                    v.clone().try_into::<[f64; 2]>().map_err(|_| {
                        self.invalid(&format!("{at}.{name}"), "must be [lo, hi]".into())
                    })
                })
                .transpose()
        };
        let allowed: &[&str] = if key == IMPACT {
            &["ratio", "error", "gap"]
        } else {
            &["range", "scale"]
        };
        if let Some(other) = spec.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(self.invalid(
                &format!("{at}.{other}"),
                format!("unknown: give {}", allowed.join(" or ")),
            ));
        }
        if key == IMPACT {
            let ratio = num("ratio")?.map_or(Ok((1.0, 1.0)), |r| self.pair(&at, r, true))?;
            let non_negative = |name: &str, unit: &str| match spec.get(name) {
                None => Ok(0.0),
                Some(v) => number_of(v)
                    .filter(|e| e.is_finite() && *e >= 0.0)
                    .ok_or_else(|| {
                        self.invalid(&format!("{at}.{name}"), format!("must be >= 0 ({unit})"))
                    }),
            };
            let error = non_negative("error", "m/s")?;
            let gap = non_negative("gap", "m")?;
            let spread = Spread::ImpactVelocity { ratio, error, gap };
            return Ok(Uncertain {
                key: key.into(),
                spread,
            });
        }
        let nominal = scenario.get(key);
        let spread = match (num("range")?, num("scale")?) {
            (Some(r), None) => {
                let (lo, hi) = self.pair(&at, r, false)?;
                let integer = matches!(nominal, Some(toml::Value::Integer(_)))
                    || key == "controller.delay_periods";
                Spread::Range { lo, hi, integer }
            }
            (None, Some(s)) => {
                let (lo, hi) = self.pair(&at, s, true)?;
                let nominal = nominal.filter(is_numeric).ok_or_else(|| {
                    self.invalid(
                        &at,
                        "`scale` multiplies the scenario's value, and the scenario sets none \
                         (or not a number): give `range`"
                            .into(),
                    )
                })?;
                Spread::Scale { lo, hi, nominal }
            }
            _ => return Err(self.invalid(&at, "give exactly one of `range` or `scale`".into())),
        };
        Ok(Uncertain {
            key: key.into(),
            spread,
        })
    }

    fn design(&self, d: &DesignFile) -> Result<DesignBounds, RobustError> {
        let b = |name: &str, v: Option<[f64; 2]>| {
            v.map(|v| self.pair(&format!("design.{name}"), v, true))
                .transpose()
        };
        Ok(DesignBounds {
            zeta_f: b("zeta_f", d.zeta_f)?,
            omega_nf: b("omega_nf", d.omega_nf)?,
            k_d: b("k_d", d.k_d)?,
            f_d: b("f_d", d.f_d)?,
            impact_velocity: b("impact_velocity", d.impact_velocity)?,
        })
    }

    fn requirements(
        &self,
        r: &RequirementsFile,
        scenario: &ScenarioFile,
    ) -> Result<Requirements, RobustError> {
        let positive = |name: &str, v: Option<f64>| -> Result<Option<f64>, RobustError> {
            match v {
                Some(x) if !(x.is_finite() && x > 0.0) => Err(self.invalid(
                    &format!("requirements.{name}"),
                    format!("{x}: must be positive"),
                )),
                _ => Ok(v),
            }
        };
        let min_undershoot = r.min_undershoot.unwrap_or(0.0);
        if !(0.0..1.0).contains(&min_undershoot) {
            return Err(self.invalid(
                "requirements.min_undershoot",
                format!("{min_undershoot}: a fraction of e_ss in [0, 1)"),
            ));
        }
        let limits = &scenario.controller;
        let planned_contact = scenario.trajectory.duration;
        let contact_by =
            positive("contact_by", r.contact_by)?.unwrap_or(scenario.simulation.duration);
        if contact_by <= planned_contact {
            return Err(self.invalid(
                "requirements.contact_by",
                format!(
                    "{contact_by} s: the approach is planned to touch at {planned_contact} s \
                     (trajectory.duration); the deadline must be after it"
                ),
            ));
        }
        Ok(Requirements {
            min_undershoot,
            contact_by,
            planned_contact,
            force_band: positive("force_band", r.force_band)?.unwrap_or(0.1),
            mission_force: scenario.design.f_d,
            settling_time: positive("settling_time", r.settling_time)?,
            settling_band: positive("settling_band", r.settling_band)?.unwrap_or(0.05),
            peak_force: positive("peak_force", r.peak_force)?,
            peak_base_force: positive("peak_base_force", r.peak_base_force)?
                .or(limits.base_force_limit),
            peak_joint_torque: positive("peak_joint_torque", r.peak_joint_torque)?
                .or(limits.joint_torque_limit),
        })
    }

    fn search(&self, s: &SearchFile) -> Result<SearchOptions, RobustError> {
        let objective = match s.objective.as_deref() {
            None | Some("margin") => Objective::Margin,
            Some("amplitude") => Objective::Amplitude,
            Some(o) => {
                return Err(self.invalid(
                    "search.objective",
                    format!("'{o}': \"margin\" or \"amplitude\""),
                ));
            }
        };
        let wall_seconds = s.wall_seconds.unwrap_or(600.0);
        if !(wall_seconds.is_finite() && wall_seconds > 0.0) {
            return Err(self.invalid("search.wall_seconds", "must be positive".into()));
        }
        Ok(SearchOptions {
            objective,
            evaluations: s.evaluations.unwrap_or(2000),
            wall_seconds,
        })
    }
}

fn is_numeric(v: &toml::Value) -> bool {
    match v {
        toml::Value::Float(_) | toml::Value::Integer(_) => true,
        toml::Value::Array(a) => !a.is_empty() && a.iter().all(|x| number_of(x).is_some()),
        _ => false,
    }
}

/// Calls `leaf` on every `[uncertain]` entry by its dotted key: a table holding `range`,
/// `scale`, `ratio` or `error` is an entry, any other table a level of the key
/// (`contact.k_e = { ... }` and `"contact.k_e" = { ... }` are the same entry).
fn flatten(
    path: &str,
    table: &toml::Table,
    at: &str,
    leaf: &mut dyn FnMut(&str, &toml::Table) -> Result<(), RobustError>,
) -> Result<(), RobustError> {
    for (k, v) in table {
        let key = if at.is_empty() {
            k.clone()
        } else {
            format!("{at}.{k}")
        };
        let Some(t) = v.as_table() else {
            return Err(RobustError::Invalid {
                path: path.into(),
                key: format!("uncertain.{key}"),
                message: "must be a table such as { range = [lo, hi] } or { scale = [lo, hi] }"
                    .into(),
            });
        };
        if ["range", "scale", "ratio", "error"]
            .iter()
            .any(|n| t.contains_key(*n))
        {
            leaf(&key, t)?;
        } else if let Some(other) = t.iter().find(|(_, v)| !v.is_table()).map(|(k, _)| k) {
            return Err(RobustError::Invalid {
                path: path.into(),
                key: format!("uncertain.\"{key}\""),
                message: format!(
                    "`{other}` is not a spread: give `range = [lo, hi]` or `scale = [lo, hi]` \
                     (`ratio`, `error` and `gap` for impact_velocity)"
                ),
            });
        } else {
            flatten(path, t, &key, leaf)?;
        }
    }
    Ok(())
}
