//! The run's [`Summary`], and each of its fields declared once: its `summary.json` key, unit,
//! meaning, its row in the printed table and how its value is read ([`summary_figures`],
//! [`RUN_FIELDS`], ...). The JSON writer, the printed table, the Python package's dict (the
//! JSON's) and the test of `docs/outputs.md` read these lists; a new figure is a field of
//! [`Summary`], its entry here, and the observer that measures it.

use deorbit_control::ImpedanceDesign;

use crate::{Message, OrbitFigures, OrbitOutcome, Setting, TRACE_SCHEMA_VERSION};

/// What a run measured (the summary.json keys, and more).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The design the controller used.
    pub design: ImpedanceDesign,
    /// Upper end of the contact-retention envelope (`None`: unbounded).
    pub v_max: Option<f64>,
    /// The impact velocity the approach was planned for.
    pub planned_impact_velocity: f64,
    /// Whether contact was made.
    pub contact_made: bool,
    /// First contact onset time.
    pub contact_onset_time: Option<f64>,
    /// Relative velocity along n at onset.
    pub impact_velocity: Option<f64>,
    /// e at its first local minimum after onset, and when.
    pub first_undershoot: Option<(f64, f64)>,
    /// Smallest e after the first maximum following onset, until contact is first lost (the
    /// depth of the deepest undershoot; the onset itself, where e = 0, is excluded).
    pub min_contact_error: Option<f64>,
    /// Whether contact was lost after onset.
    pub contact_lost: bool,
    /// Number of losses.
    pub contact_losses: usize,
    /// Times of losses.
    pub loss_times: Vec<f64>,
    /// Why each loss happened: "separated along the normal, t = ..." or, on a finite face,
    /// "slid off the face at edge +y, t = ...".
    pub loss_reasons: Vec<String>,
    /// Mean e over whole contact periods from onset + 5/(zeta_c omega_nc) to the end.
    pub steady_state_error: Option<f64>,
    /// Mean F_ext over the same window.
    pub steady_state_force: Option<f64>,
    /// Peak |tau_i|.
    pub peak_joint_torques: Vec<f64>,
    /// Peak |base force| per world axis.
    pub peak_base_force: [f64; 3],
    /// Peak |base torque| per world axis.
    pub peak_base_torque: [f64; 3],
    /// Target CoM velocity at the end.
    pub target_final_velocity: [f64; 3],
    /// Largest norm of the position part of the task error before contact.
    pub max_free_space_tracking_error: f64,
    /// Largest rotation of the target away from the attitude it would have without contact (its
    /// own held, PD or free motion from the initial state), in rad, at step ends. For a target at
    /// rest this is the rotation from its initial attitude.
    pub target_attitude_disturbance: f64,
    /// Largest condition estimate of Lambda^-1 seen.
    pub max_w_condition: f64,
    /// Whether an actuator limit clipped the command.
    pub saturated: bool,
    /// Change of the total (chaser + target) momentum over the run: linear (3) and angular about
    /// the world origin (3).
    pub momentum_change: [f64; 6],
    /// Impulse of the external wrench over the run: thrusters, wheel torque, the target's
    /// attitude control and, in orbit, gravity.
    pub actuator_impulse: [f64; 6],
    /// `|momentum_change - actuator_impulse| / max(|actuator_impulse|, |momentum_change|)`: zero
    /// up to integration error, since contact forces are internal to chaser + target. In orbit
    /// the impulse includes gravity's (force and moment on every body).
    pub momentum_bookkeeping_error: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// End time reached.
    pub end_time: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// In orbit: the push's outcome (`None` without an orbit, or when the target's orbit at the
    /// end is not bound; then a warning says so).
    pub orbit: Option<crate::OrbitOutcome>,
    /// Why the orbit outcome is missing, for a run in orbit.
    pub orbit_error: Option<String>,
    /// With friction: the pad's sticking and slipping (`None` on a frictionless contact).
    pub friction: Option<FrictionFigures>,
    /// The settings that made the closed loop differ from the designed one
    /// ([`crate::RunModel::loop_changes`]): what a warning names as a likely cause.
    pub loop_changes: Vec<Setting>,
    /// The sampled loop's assessment ([`crate::Simulation::assessed_loop`]: at the first
    /// contact onset, or at set-up when there was none): its warning leads the summary's when a
    /// phase is unstable.
    pub sampled_loop: Option<crate::SampledLoop>,
}

/// The friction's figures of a run with friction (`summary.json`'s `friction` object).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionFigures {
    /// When the pad first slipped (s); `None`: it never did.
    pub first_slip_time: Option<f64>,
    /// Stick-to-slip switches.
    pub slips: usize,
    /// Slip-to-stick switches.
    pub sticks: usize,
    /// The distance the pad slipped over the face (m).
    pub slip_distance: f64,
    /// Time in contact with the pad stuck (s).
    pub time_stuck: f64,
    /// Time in contact with the pad slipping (s).
    pub time_slipping: f64,
    /// The largest tangential-to-normal force ratio at a step's end in contact.
    pub peak_force_ratio: f64,
    /// What the design predicts the push asks ([`deorbit_control::FrictionDemand`]): in
    /// steady state, and at its peak (the first undershoot's dip of the normal force).
    pub demand_steady: f64,
    /// The predicted peak.
    pub demand_peak: f64,
    /// The normal force at the first undershoot over `F_ss`, predicted.
    pub normal_dip: f64,
    /// The scenario's `mu_s` (for the warning; not in `summary.json`).
    pub mu_s: f64,
    /// The friction's work on chaser and target together (J).
    pub work: f64,
}

impl FrictionFigures {
    /// The warning when `mu_s` is under [`deorbit_control::FRICTION_MARGIN`] times the peak
    /// ratio the push asks.
    pub fn warning(&self) -> Option<Message> {
        let margin = deorbit_control::FRICTION_MARGIN;
        (self.mu_s < margin * self.demand_peak).then(|| {
            crate::message![
                Setting::StaticFriction,
                format!(
                    " = {} is under {margin} times the tangential-to-normal force ratio the push \
                     asks ({:.4} in steady state, {:.4} at the first undershoot, where the normal \
                     force dips to {:.3} of F_ss): the pad may slip",
                    self.mu_s, self.demand_steady, self.demand_peak, self.normal_dip
                ),
            ]
        })
    }
}

/// How far the measured impact velocity may be from the planned one before the run warns.
pub const IMPACT_VELOCITY_WARNING: f64 = 0.1;

/// How far the steady-state force may be from the designed `F_ss = F_d k_e / (k_d + k_e)`
/// before the run warns.
pub const STEADY_FORCE_WARNING: f64 = 0.1;

impl Summary {
    /// The summary of a run of `design` before anything is measured: no contact, every peak
    /// zero, no figure of an observer yet. The engine and the observers fill it in.
    pub fn of_design(design: ImpedanceDesign) -> Self {
        Self {
            design,
            v_max: design.envelope_max(),
            planned_impact_velocity: design.v_d,
            contact_made: false,
            contact_onset_time: None,
            impact_velocity: None,
            first_undershoot: None,
            min_contact_error: None,
            contact_lost: false,
            contact_losses: 0,
            loss_times: Vec::new(),
            loss_reasons: Vec::new(),
            steady_state_error: None,
            steady_state_force: None,
            peak_joint_torques: Vec::new(),
            peak_base_force: [0.0; 3],
            peak_base_torque: [0.0; 3],
            target_final_velocity: [0.0; 3],
            max_free_space_tracking_error: 0.0,
            target_attitude_disturbance: 0.0,
            max_w_condition: 0.0,
            saturated: false,
            momentum_change: [0.0; 6],
            actuator_impulse: [0.0; 6],
            momentum_bookkeeping_error: 0.0,
            steps: 0,
            rejected_steps: 0,
            rhs_evaluations: 0,
            friction: None,
            end_time: 0.0,
            wall_time_s: 0.0,
            orbit: None,
            orbit_error: None,
            loop_changes: Vec::new(),
            sampled_loop: None,
        }
    }

    /// What a reader of the run should not miss, one sentence each: an impact velocity more
    /// than 10% from the planned one, or outside the contact-retention envelope `(0, v_max]`
    /// (where eq. 57's guarantee of no undershoot below zero does not hold), or a planned impact
    /// velocity outside it; first, a sampled loop assessed unstable at set-up. Empty for a run
    /// that went as planned.
    pub fn warnings(&self) -> Vec<Message> {
        let mut out: Vec<Message> = self
            .sampled_loop
            .and_then(|l| l.warning())
            .into_iter()
            .collect();
        let planned = self.planned_impact_velocity;
        let envelope = match self.v_max {
            Some(v) => format!("(0, {v:.4e}] m/s"),
            None => "(0, inf)".to_string(),
        };
        let outside = |v: f64| v <= 0.0 || self.v_max.is_some_and(|m| v > m);
        if outside(planned) {
            out.push(crate::message![
                format!(
                    "the planned impact velocity {planned:.4e} m/s is outside the contact-retention envelope {envelope}: contact may be lost ("
                ),
                Setting::ImpactVelocity,
                ")",
            ]);
        }
        if let Some(v) = self.impact_velocity {
            let off = (v - planned).abs() / planned.abs();
            if off > IMPACT_VELOCITY_WARNING {
                out.push(format!(
                    "the impact velocity {v:.4e} m/s is {:.1}% from the planned {planned:.4e} m/s: the approach did not go as planned (a moving target, model errors, limits or tolerances)",
                    100.0 * off
                ).into());
            }
            if outside(v) && !outside(planned) {
                out.push(format!(
                    "the impact velocity {v:.4e} m/s is outside the contact-retention envelope {envelope}: the first undershoot is not bounded by eq. (57)"
                ).into());
            }
        }
        if let Some(f) = self.steady_state_force {
            let designed = self.design.steady_force();
            let off = (f - designed).abs() / designed;
            if off > STEADY_FORCE_WARNING {
                let mut m = crate::message![format!(
                    "the steady-state force {f:.4e} N is {:.1}% from the designed {designed:.4e} N \
                     (F_d k_e / (k_d + k_e)): ",
                    100.0 * off
                )];
                if self.loop_changes.is_empty() {
                    m.0.push(
                        "a moving or spinning target, or the posture task, loads the contact"
                            .into(),
                    );
                } else {
                    m.0.push("these settings make the loop differ from the designed one: ".into());
                    m.push_settings(&self.loop_changes);
                }
                out.push(m);
            }
        }
        if let Some(w) = self.sampled_loop.as_ref().and_then(|l| l.slip_warning()) {
            out.push(w);
        }
        if let Some(w) = self.friction.as_ref().and_then(FrictionFigures::warning) {
            out.push(w);
        }
        if let Some(e) = &self.orbit_error {
            out.push(format!("no orbit outcome: {e}").into());
        }
        self.non_finite_warnings(&mut out);
        out
    }

    /// One rule for `null` in `summary.json`: a figure the docs give as a number that is not
    /// finite (an overflow) is written as `null` and said here, by its key.
    fn non_finite_warnings(&self, out: &mut Vec<Message>) {
        let mut say = |key: &str, v: f64| {
            out.push(format!("{key} is not a finite number ({v}): summary.json writes null").into())
        };
        for f in RUN_FIELDS.iter().filter(|f| f.key != "warnings") {
            if let Figure::Number(v) = (f.value)(self)
                && !v.is_finite()
            {
                say(f.key, v);
            }
        }
        if let Some(fr) = &self.friction {
            for f in FRICTION_FIELDS {
                if let Figure::Number(v) = (f.value)(fr)
                    && !v.is_finite()
                {
                    say(&format!("friction.{}", f.key), v);
                }
            }
        }
        if let Some(o) = &self.orbit {
            for f in ORBIT_FIELDS {
                if let Figure::Number(v) = (f.value)(o)
                    && !v.is_finite()
                {
                    say(&format!("orbit.{}", f.key), v);
                }
            }
        }
    }
}

/// The `summary.json` schema version (`docs/outputs.md`). 2: `trace_schema_version` added;
/// 3: `warnings` added.
pub const SUMMARY_SCHEMA_VERSION: u32 = 3;

/// One field's value, by kind: how the JSON and the table write it.
#[derive(Clone, Debug, PartialEq)]
pub enum Figure<'a> {
    /// A schema version.
    Version(u32),
    /// A number (`null` in JSON when not finite).
    Number(f64),
    /// A number that may be missing (`null`).
    Maybe(Option<f64>),
    /// A count.
    Count(usize),
    /// Yes or no.
    Flag(bool),
    /// A list of numbers (per joint, per axis, per event).
    Numbers(&'a [f64]),
    /// Sentences naming settings (rendered by the caller's key names).
    Sentences(Vec<Message>),
    /// The push's outcome in orbit (the key is left out when there is none).
    Orbit(Option<&'a OrbitOutcome>),
    /// An orbit's figures (`null` when there are none).
    Elements(Option<&'a OrbitFigures>),
    /// The friction's figures (the key is left out on a frictionless contact).
    Friction(Option<&'a FrictionFigures>),
}

/// One field of a figure list: what the docs say of it and how its value is read from a `T`.
pub struct Field<T: 'static> {
    /// The `summary.json` key.
    pub key: &'static str,
    /// Its unit as `docs/outputs.md` writes it ("-" for none).
    pub unit: &'static str,
    /// What it means, as `docs/outputs.md`'s row says.
    pub meaning: &'static str,
    /// Its row in the printed table (`None`: not printed there).
    pub label: Option<&'static str>,
    /// Its value.
    pub value: for<'a> fn(&'a T) -> Figure<'a>,
}

/// A field with its value: what [`summary_figures`] yields.
pub struct Entry<'a> {
    /// The field's key.
    pub key: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its row in the printed table.
    pub label: Option<&'static str>,
    /// Its value.
    pub figure: Figure<'a>,
}

impl<T> Field<T> {
    fn entry<'a>(&self, of: &'a T) -> Entry<'a> {
        Entry {
            key: self.key,
            unit: self.unit,
            label: self.label,
            figure: (self.value)(of),
        }
    }
}

/// A summary's fields in `summary.json`'s order, with their values: the versions, the design's
/// [`DESIGN_FIELDS`], then the run's [`RUN_FIELDS`] (the `orbit` entry is there for every run;
/// its figure is `Orbit(None)` without an orbit).
pub fn summary_figures(s: &Summary) -> impl Iterator<Item = Entry<'_>> {
    VERSION_FIELDS
        .iter()
        .map(move |f| f.entry(s))
        .chain(DESIGN_FIELDS.iter().map(move |f| f.entry(&s.design)))
        .chain(RUN_FIELDS.iter().map(move |f| f.entry(s)))
}

/// The `orbit` object's fields with their values ([`ORBIT_FIELDS`]).
pub fn orbit_figures(o: &OrbitOutcome) -> impl Iterator<Item = Entry<'_>> {
    ORBIT_FIELDS.iter().map(move |f| f.entry(o))
}

/// What `deorbit design --json` writes: [`DESIGN_FIELDS`], then [`DESIGN_BOUNDS`].
pub fn design_figures(d: &ImpedanceDesign) -> impl Iterator<Item = Entry<'_>> {
    DESIGN_FIELDS
        .iter()
        .chain(DESIGN_BOUNDS)
        .map(move |f| f.entry(d))
}

/// The key, unit and meaning of every field of `summary.json` (the `orbit` object's own keys
/// aside), in file order: for the docs' test.
pub fn documented_fields() -> impl Iterator<Item = (&'static str, &'static str, &'static str)> {
    VERSION_FIELDS
        .iter()
        .map(doc)
        .chain(DESIGN_FIELDS.iter().map(doc))
        .chain(RUN_FIELDS.iter().map(doc))
}

/// The `friction` object's fields with their values ([`FRICTION_FIELDS`]).
pub fn friction_figures(f: &FrictionFigures) -> impl Iterator<Item = Entry<'_>> {
    FRICTION_FIELDS.iter().map(move |x| x.entry(f))
}

/// The key, unit and meaning of the `friction` object's fields, in file order.
pub fn documented_friction_fields()
-> impl Iterator<Item = (&'static str, &'static str, &'static str)> {
    FRICTION_FIELDS.iter().map(doc)
}

/// The key, unit and meaning of the `orbit` object's fields, in file order.
pub fn documented_orbit_fields() -> impl Iterator<Item = (&'static str, &'static str, &'static str)>
{
    ORBIT_FIELDS.iter().map(doc)
}

/// The key, unit and meaning of the rows of `deorbit design --json` past the design's own
/// fields.
pub fn documented_design_bounds() -> impl Iterator<Item = (&'static str, &'static str, &'static str)>
{
    DESIGN_BOUNDS.iter().map(doc)
}

fn doc<T>(f: &Field<T>) -> (&'static str, &'static str, &'static str) {
    (f.key, f.unit, f.meaning)
}

const VERSION_FIELDS: &[Field<Summary>] = &[
    Field {
        key: "schema_version",
        unit: "-",
        meaning: "3 (version 2 had no `warnings`, version 1 no `trace_schema_version`)",
        label: None,
        value: |_| Figure::Version(SUMMARY_SCHEMA_VERSION),
    },
    Field {
        key: "trace_schema_version",
        unit: "-",
        meaning: "version of the `traces.csv` columns beside it (1, below)",
        label: None,
        value: |_| Figure::Version(TRACE_SCHEMA_VERSION),
    },
];

/// The gain design's figures, in `summary.json` and `deorbit design --json` alike.
pub const DESIGN_FIELDS: &[Field<ImpedanceDesign>] = &[
    Field {
        key: "m_d",
        unit: "kg",
        meaning: "desired mass, eq. (29)",
        label: Some("m_d (eq. 29)"),
        value: |d| Figure::Number(d.m_d),
    },
    Field {
        key: "b_d",
        unit: "N s/m",
        meaning: "desired damping, eq. (30)",
        label: Some("b_d (eq. 30)"),
        value: |d| Figure::Number(d.b_d),
    },
    Field {
        key: "k_d",
        unit: "N/m",
        meaning: "desired stiffness (an input)",
        label: Some("k_d"),
        value: |d| Figure::Number(d.params.k_d),
    },
    Field {
        key: "zeta_c",
        unit: "-",
        meaning: "contact-phase damping ratio, eq. (47)",
        label: Some("zeta_c (eq. 47)"),
        value: |d| Figure::Number(d.zeta_c),
    },
    Field {
        key: "omega_nc",
        unit: "rad/s",
        meaning: "contact-phase natural frequency, eq. (48)",
        label: Some("omega_nc (eq. 48)"),
        value: |d| Figure::Number(d.omega_nc),
    },
    Field {
        key: "v_d",
        unit: "m/s",
        meaning: "the impact velocity of eq. (55)",
        label: Some("v_d (eq. 55)"),
        value: |d| Figure::Number(d.v_d),
    },
    Field {
        key: "e_ss",
        unit: "m",
        meaning: "steady-state contact error of eq. (46), `F_d / (k_d + k_e)`",
        label: Some("e_ss (eq. 46)"),
        value: |d| Figure::Number(d.e_ss),
    },
];

/// The design's bounds that `deorbit design --json` adds to [`DESIGN_FIELDS`].
pub const DESIGN_BOUNDS: &[Field<ImpedanceDesign>] = &[
    Field {
        key: "a_c_min",
        unit: "m",
        meaning: "`A_c,min = F_d / (k_d + k_e)` of eq. (56), the smallest amplitude of the contact oscillation (reached at `v0 = v_d`)",
        label: None,
        value: |d| Figure::Number(d.amplitude_min()),
    },
    Field {
        key: "undershoot",
        unit: "m",
        meaning: "`e_u,c` of (57) at `v0 = v_d`; `null` when `zeta_c >= 1`",
        label: None,
        value: |d| Figure::Maybe(d.undershoot().map(|u| u.0)),
    },
    Field {
        key: "v_max",
        unit: "m/s",
        meaning: "upper end of the safe impact velocities; `null` when `zeta_c >= 1`",
        label: None,
        value: |d| Figure::Maybe(d.envelope_max()),
    },
];

/// The run's figures, in `summary.json`'s order after the design's.
pub const RUN_FIELDS: &[Field<Summary>] = &[
    Field {
        key: "v_max",
        unit: "m/s",
        meaning: "upper end of the safe impact velocities `(0, v_max]`; `null` when `zeta_c >= 1` (no undershoot, no bound)",
        label: Some("v_max (envelope)"),
        value: |s| Figure::Maybe(s.v_max),
    },
    Field {
        key: "contact_made",
        unit: "bool",
        meaning: "whether contact was made",
        label: Some("contact made"),
        value: |s| Figure::Flag(s.contact_made),
    },
    Field {
        key: "contact_onset_time",
        unit: "s",
        meaning: "first contact onset; `null` without contact",
        label: Some("contact onset"),
        value: |s| Figure::Maybe(s.contact_onset_time),
    },
    Field {
        key: "impact_velocity",
        unit: "m/s",
        meaning: "relative velocity along n at onset (the contact error's rate); `null` without contact",
        label: Some("impact velocity"),
        value: |s| Figure::Maybe(s.impact_velocity),
    },
    Field {
        key: "first_undershoot",
        unit: "m",
        meaning: "contact error at its first local minimum after onset (the paper's `e_u,c`, Fig. 3); `null` if not reached",
        label: Some("first undershoot"),
        value: |s| Figure::Maybe(s.first_undershoot.map(|u| u.0)),
    },
    Field {
        key: "contact_lost",
        unit: "bool",
        meaning: "whether contact was lost after onset",
        label: Some("contact lost"),
        value: |s| Figure::Flag(s.contact_lost),
    },
    Field {
        key: "contact_losses",
        unit: "-",
        meaning: "number of losses",
        label: Some("contact losses"),
        value: |s| Figure::Count(s.contact_losses),
    },
    Field {
        key: "steady_state_error",
        unit: "m",
        meaning: "mean contact error over whole contact periods from `onset + 5 / (zeta_c omega_nc)` to the end (the dense output integrated over the window by four-point Gauss-Legendre quadrature on each step's part of it, a piece at most an eighth of a period); `null` if the run ends before one period",
        label: Some("steady-state error"),
        value: |s| Figure::Maybe(s.steady_state_error),
    },
    Field {
        key: "steady_state_force",
        unit: "N",
        meaning: "mean contact force over the same window; `null` likewise",
        label: Some("steady-state force"),
        value: |s| Figure::Maybe(s.steady_state_force),
    },
    Field {
        key: "peak_joint_torques",
        unit: "N m (N)",
        meaning: "largest absolute joint effort per joint (N entries)",
        label: Some("peak joint torques"),
        value: |s| Figure::Numbers(&s.peak_joint_torques),
    },
    Field {
        key: "peak_base_force",
        unit: "N",
        meaning: "largest absolute base (thruster) force per world axis (3; planar runs fill z with 0)",
        label: Some("peak base force"),
        value: |s| Figure::Numbers(&s.peak_base_force),
    },
    Field {
        key: "peak_base_torque",
        unit: "N m",
        meaning: "largest absolute base torque per world axis (3)",
        label: Some("peak base torque"),
        value: |s| Figure::Numbers(&s.peak_base_torque),
    },
    Field {
        key: "target_final_velocity",
        unit: "m/s",
        meaning: "the target CoM's velocity at the end (3, world)",
        label: Some("target final velocity"),
        value: |s| Figure::Numbers(&s.target_final_velocity),
    },
    Field {
        key: "wall_time_s",
        unit: "s",
        meaning: "wall time of the run",
        label: Some("wall time"),
        value: |s| Figure::Number(s.wall_time_s),
    },
    Field {
        key: "first_undershoot_time",
        unit: "s",
        meaning: "when the first undershoot occurs; `null` with it",
        label: Some("first undershoot at"),
        value: |s| Figure::Maybe(s.first_undershoot.map(|u| u.1)),
    },
    Field {
        key: "undershoot_eq57",
        unit: "m",
        meaning: "the closed-form undershoot of eq. (57) at `v0 = v_d`; `null` when `zeta_c >= 1`",
        label: Some("undershoot of eq. (57)"),
        value: |s| Figure::Maybe(s.design.undershoot().map(|u| u.0)),
    },
    Field {
        key: "planned_impact_velocity",
        unit: "m/s",
        meaning: "the impact velocity the approach was planned for",
        label: Some("planned impact velocity"),
        value: |s| Figure::Number(s.planned_impact_velocity),
    },
    Field {
        key: "min_contact_error",
        unit: "m",
        meaning: "smallest contact error after the first maximum following onset, until contact is first lost; `null` if not reached",
        label: Some("min contact error"),
        value: |s| Figure::Maybe(s.min_contact_error),
    },
    Field {
        key: "loss_times",
        unit: "s",
        meaning: "times of the contact losses (array)",
        label: Some("loss times"),
        value: |s| Figure::Numbers(&s.loss_times),
    },
    Field {
        key: "loss_reasons",
        unit: "-",
        meaning: "why each loss happened, in order: `separated along the normal` or, on a finite face (`contact.face`), `slid off the face at edge +y` (the body axis and side), with its time (array)",
        label: Some("loss reasons"),
        value: |s| {
            Figure::Sentences(
                s.loss_reasons
                    .iter()
                    .map(|r| Message(vec![r.clone().into()]))
                    .collect(),
            )
        },
    },
    Field {
        key: "max_free_space_tracking_error",
        unit: "m",
        meaning: "largest norm of the position part of the task error before contact",
        label: Some("max free-space tracking error"),
        value: |s| Figure::Number(s.max_free_space_tracking_error),
    },
    Field {
        key: "max_w_condition",
        unit: "-",
        meaning: "largest condition estimate of `Lambda^-1 = J_v H^-1 J_v^T` seen",
        label: Some("worst W condition"),
        value: |s| Figure::Number(s.max_w_condition),
    },
    Field {
        key: "target_attitude_disturbance",
        unit: "rad",
        meaning: "largest rotation of the target away from the attitude it would have without contact",
        label: Some("target attitude disturbance"),
        value: |s| Figure::Number(s.target_attitude_disturbance),
    },
    Field {
        key: "saturated",
        unit: "bool",
        meaning: "whether an actuator limit clipped the command",
        label: Some("saturated"),
        value: |s| Figure::Flag(s.saturated),
    },
    Field {
        key: "momentum_change",
        unit: "N s, N m s",
        meaning: "change of chaser + target momentum: linear (3), angular about the world origin (3)",
        label: None,
        value: |s| Figure::Numbers(&s.momentum_change),
    },
    Field {
        key: "actuator_impulse",
        unit: "N s, N m s",
        meaning: "impulse of the actuators' external wrench (thrusters, wheels, the target's attitude control), same layout",
        label: None,
        value: |s| Figure::Numbers(&s.actuator_impulse),
    },
    Field {
        key: "momentum_bookkeeping_error",
        unit: "-",
        meaning: "`|momentum_change - actuator_impulse| / max(|actuator_impulse|, |momentum_change|)`: zero up to integration error",
        label: Some("momentum bookkeeping error"),
        value: |s| Figure::Number(s.momentum_bookkeeping_error),
    },
    Field {
        key: "steps",
        unit: "-",
        meaning: "accepted integrator steps",
        label: Some("steps"),
        value: |s| Figure::Count(s.steps),
    },
    Field {
        key: "rejected_steps",
        unit: "-",
        meaning: "rejected steps",
        label: Some("rejected steps"),
        value: |s| Figure::Count(s.rejected_steps),
    },
    Field {
        key: "rhs_evaluations",
        unit: "-",
        meaning: "right-hand-side evaluations",
        label: Some("RHS evaluations"),
        value: |s| Figure::Count(s.rhs_evaluations),
    },
    Field {
        key: "end_time",
        unit: "s",
        meaning: "the time the run reached",
        label: Some("end time"),
        value: |s| Figure::Number(s.end_time),
    },
    Field {
        key: "warnings",
        unit: "-",
        meaning: "sentences a reader should not miss (empty when the run went as planned): an impact velocity more than 10% from `planned_impact_velocity`, or outside the contact-retention envelope `(0, v_max]`, or a planned impact velocity outside it; a `steady_state_force` more than 10% from the designed `F_d k_e / (k_d + k_e)`, with the settings that make the loop differ from the designed one; a missing orbit outcome; any figure given as a number that is not finite (written `null`), by its key; `deorbit simulate` prints them under its table",
        label: None,
        value: |s| Figure::Sentences(s.warnings()),
    },
    Field {
        key: "orbit",
        unit: "-",
        meaning: "runs in orbit only: the push's outcome, an object with the keys below",
        label: None,
        value: |s| Figure::Orbit(s.orbit.as_ref()),
    },
    Field {
        key: "friction",
        unit: "-",
        meaning: "runs with friction only: the pad's sticking and slipping, an object with the keys below",
        label: None,
        value: |s| Figure::Friction(s.friction.as_ref()),
    },
];

/// The `friction` object's fields (runs with friction), in file order; the printed table
/// writes them in rows of their own.
pub const FRICTION_FIELDS: &[Field<FrictionFigures>] = &[
    Field {
        key: "first_slip_time",
        unit: "s",
        meaning: "when the pad first slipped (a stick-to-slip switch, located as an event); `null`: it never did",
        label: Some("first slip"),
        value: |f| Figure::Maybe(f.first_slip_time),
    },
    Field {
        key: "slips",
        unit: "-",
        meaning: "stick-to-slip switches: the trial force `k_t delta + c_t v_s` reaching `mu_s F_n`",
        label: Some("slips"),
        value: |f| Figure::Count(f.slips),
    },
    Field {
        key: "sticks",
        unit: "-",
        meaning: "slip-to-stick switches: the trial force falling back to `mu_k F_n` (the slip velocity reversing along its direction)",
        label: Some("sticks"),
        value: |f| Figure::Count(f.sticks),
    },
    Field {
        key: "slip_distance",
        unit: "m",
        meaning: "the distance the pad slipped over the face, `integral |v_s| dt` while slipping",
        label: Some("slip distance"),
        value: |f| Figure::Number(f.slip_distance),
    },
    Field {
        key: "time_stuck",
        unit: "s",
        meaning: "time in contact with the pad stuck",
        label: Some("time stuck"),
        value: |f| Figure::Number(f.time_stuck),
    },
    Field {
        key: "time_slipping",
        unit: "s",
        meaning: "time in contact with the pad slipping",
        label: Some("time slipping"),
        value: |f| Figure::Number(f.time_slipping),
    },
    Field {
        key: "peak_force_ratio",
        unit: "-",
        meaning: "the largest `|f_t| / F_n` at a step's end in contact: what the push asked of the friction, against `mu_s` (it includes the impact: a pad that touches down sliding slips, at `mu_k`)",
        label: Some("peak |f_t| / F_n"),
        value: |f| Figure::Number(f.peak_force_ratio),
    },
    Field {
        key: "demand_steady",
        unit: "-",
        meaning: "the design's prediction of `|f_t| / F_n` in steady state: `tan(theta) (k_t / (k_d + k_t)) ((k_d + k_e) / k_e)` (`docs/friction.md`)",
        label: Some("demand, steady"),
        value: |f| Figure::Number(f.demand_steady),
    },
    Field {
        key: "demand_peak",
        unit: "-",
        meaning: "its prediction at the first undershoot (eq. 57), where the normal force dips to `e_u / e_ss` of `F_ss`: the peak the push asks; under `1.5 demand_peak` of `mu_s` the summary warns",
        label: Some("demand, peak"),
        value: |f| Figure::Number(f.demand_peak),
    },
    Field {
        key: "work",
        unit: "J",
        meaning: "the friction's work on the chaser and the target together, `-integral f_t . v_s dt` (negative: dissipated, less what the stuck pad's spring holds)",
        label: Some("friction work"),
        value: |f| Figure::Number(f.work),
    },
];

/// The `orbit` object's fields (runs in orbit), in file order. The printed table writes the
/// orbit's figures in rows of its own (altitudes in km, lifetimes with the disposal rules).
pub const ORBIT_FIELDS: &[Field<OrbitOutcome>] = &[
    Field {
        key: "orbits",
        unit: "-",
        meaning: "orbits flown (run time over the initial period)",
        label: None,
        value: |o| Figure::Number(o.orbits),
    },
    Field {
        key: "delta_v",
        unit: "m/s",
        meaning: "the target's velocity change from the contact, `|integral F_c dt| / m_t`",
        label: None,
        value: |o| Figure::Number(o.delta_v),
    },
    Field {
        key: "delta_v_lvlh",
        unit: "m/s",
        meaning: "the same as a vector in the target's LVLH frame at each instant (radial, along-track, normal)",
        label: None,
        value: |o| Figure::Numbers(&o.delta_v_lvlh),
    },
    Field {
        key: "contact_work",
        unit: "J/kg",
        meaning: "work of the contact force on the target per unit mass, `integral F_c . v dt / m_t` (inertial velocity)",
        label: None,
        value: |o| Figure::Number(o.contact_work),
    },
    Field {
        key: "energy_change",
        unit: "J/kg",
        meaning: "change of the target's two-body specific orbital energy (equals `contact_work` without J2)",
        label: None,
        value: |o| Figure::Number(o.energy_change),
    },
    Field {
        key: "initial",
        unit: "m",
        meaning: "the target's orbit at t = 0",
        label: None,
        value: |o| Figure::Elements(Some(&o.initial)),
    },
    Field {
        key: "final",
        unit: "m",
        meaning: "its osculating two-body orbit at the end",
        label: None,
        value: |o| Figure::Elements(Some(&o.last)),
    },
    Field {
        key: "initial_mean",
        unit: "m",
        meaning: "its mean orbit at t = 0 with J2 on (one orbit of two-body + J2 propagation, averaged); `null` without J2",
        label: None,
        value: |o| Figure::Elements(o.initial_mean.as_ref()),
    },
    Field {
        key: "final_mean",
        unit: "m",
        meaning: "the same at the end; changes of the semi-major axis are read between the two mean orbits (J2's short-period terms swing the osculating one by kilometres)",
        label: None,
        value: |o| Figure::Elements(o.mean.as_ref()),
    },
    Field {
        key: "inclination_deg",
        unit: "deg",
        meaning: "the target's inclination at the end",
        label: None,
        value: |o| Figure::Number(o.inclination.to_degrees()),
    },
    Field {
        key: "thrust_impulse",
        unit: "N s",
        meaning: "`integral |F_thrusters| dt`",
        label: None,
        value: |o| Figure::Number(o.thrust_impulse),
    },
    Field {
        key: "propellant",
        unit: "kg",
        meaning: "`thrust_impulse / (Isp g0)`",
        label: None,
        value: |o| Figure::Number(o.propellant),
    },
    Field {
        key: "wheel_momentum",
        unit: "N m s",
        meaning: "the reaction wheels' stored momentum at the end, `-integral tau_w dt` (3, world)",
        label: None,
        value: |o| Figure::Numbers(&o.wheel_momentum),
    },
    Field {
        key: "peak_wheel_momentum",
        unit: "N m s",
        meaning: "its largest magnitude over the run",
        label: None,
        value: |o| Figure::Number(o.peak_wheel_momentum),
    },
    Field {
        key: "lifetime_before_years",
        unit: "years",
        meaning: "the target's orbital lifetime from its initial orbit (static exponential atmosphere, `C_D A / m` from `[orbit]`)",
        label: None,
        value: |o| Figure::Number(o.lifetime_before),
    },
    Field {
        key: "lifetime_after_years",
        unit: "years",
        meaning: "from its orbit at the end (mean orbit with J2); the 500-year horizon when it does not decay",
        label: None,
        value: |o| Figure::Number(o.lifetime_after),
    },
    Field {
        key: "decays",
        unit: "bool",
        meaning: "whether it decays within the horizon",
        label: None,
        value: |o| Figure::Flag(o.decays),
    },
    Field {
        key: "within_25_years",
        unit: "bool",
        meaning: "the 25-year disposal guideline is met",
        label: None,
        value: |o| Figure::Flag(o.decays && o.lifetime_after <= 25.0),
    },
    Field {
        key: "within_5_years",
        unit: "bool",
        meaning: "the 5-year guideline is met",
        label: None,
        value: |o| Figure::Flag(o.decays && o.lifetime_after <= 5.0),
    },
    Field {
        key: "recentrings",
        unit: "-",
        meaning: "how many times the world origin was moved onto the target (when it drifted farther than the orbit options' recentring distance)",
        label: None,
        value: |o| Figure::Count(o.recentrings),
    },
    Field {
        key: "entry_altitude",
        unit: "m",
        meaning: "the run ends when the target falls below this altitude (above the equatorial radius)",
        label: None,
        value: |o| Figure::Number(o.entry_altitude),
    },
    Field {
        key: "entered_at",
        unit: "s",
        meaning: "when the target fell below the entry altitude, ending the run; `null` if it did not",
        label: None,
        value: |o| Figure::Maybe(o.entered_at),
    },
    Field {
        key: "enters_within_this_orbit",
        unit: "bool",
        meaning: "the orbit at the end has its perigee below the entry altitude",
        label: None,
        value: |o| Figure::Flag(o.enters_within_this_orbit),
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use deorbit_control::DesignParams;

    fn paper() -> Summary {
        let design = ImpedanceDesign::new(DesignParams {
            zeta_f: 1.0,
            omega_nf: 0.6,
            k_d: 100.0,
            k_e: 10_000.0,
            f_d: 0.1,
        })
        .unwrap();
        Summary::of_design(design)
    }

    fn texts(s: &Summary) -> Vec<String> {
        s.warnings().iter().map(|m| m.to_string()).collect()
    }

    #[test]
    fn a_figure_that_is_not_finite_is_said_by_its_key() {
        let mut s = paper();
        assert!(texts(&s).is_empty(), "{:?}", texts(&s));
        s.momentum_bookkeeping_error = f64::NAN;
        assert_eq!(
            texts(&s),
            ["momentum_bookkeeping_error is not a finite number (NaN): summary.json writes null"]
        );
    }

    #[test]
    fn a_steady_state_force_far_from_the_design_names_the_loop_changes() {
        let mut s = paper();
        let designed = s.design.steady_force();
        // 9% off: quiet; 11% off: a warning naming the cause.
        s.steady_state_force = Some(designed * 0.91);
        assert!(texts(&s).is_empty());
        s.steady_state_force = Some(designed * 0.29);
        s.loop_changes = vec![Setting::TargetMassEstimate];
        let w = texts(&s);
        assert_eq!(w.len(), 1);
        assert!(
            w[0].starts_with(
                "the steady-state force 2.8713e-2 N is 71.0% from the designed 9.9010e-2 N"
            ),
            "{w:?}"
        );
        assert!(
            w[0].ends_with("designed one: scenario.controller.target_mass_estimate"),
            "{w:?}"
        );
    }
}
