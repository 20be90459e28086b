//! The search: the design variables that maximise the worst margin over the set.
//!
//! First on the closed forms alone, over the set's stiffness and impact-velocity extremes
//! (exact where they hold: eqs. 46, 51-57 of the designed impedance against the true wrist), by
//! cyclic line searches in the logarithm of each free variable (a scan of 17 points, then a
//! golden section to full precision). Where the closed forms do not cover the set (any other
//! uncertain quantity, the actuators' peaks required, or a scenario whose loop is not (41):
//! sampled, delayed, noisy, limited, on a wrong model, with friction, in orbit), each candidate
//! is run at the set's corners and its margins are the runs'; the design variables then move by a
//! compass search (factors 2, 1.41, ... down to 1.01 in each, the planned impact velocity
//! re-chosen on the closed forms after each other move), within the budget.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::certificate::{corners, run_points};
use super::margins::{DesignPoint, Requirement, closed_form, margins};
use super::set::{Objective, RobustSet, Spread};
use super::{Point, RobustError, describe};

/// A requirement's worst margin over the points evaluated, and where.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// The requirement.
    pub requirement: Requirement,
    /// Its margin there (1 best, 0 at the limit, negative beyond).
    pub margin: f64,
    /// The value it is measured on (`docs/robust.md`).
    #[serde(deserialize_with = "super::margins::nan_if_null")]
    pub value: f64,
    /// The point of the set.
    pub at: Point,
    /// Whether a run gave it (else the closed forms).
    pub simulated: bool,
}

/// A design's worst case over the points evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The design.
    pub design: DesignPoint,
    /// Each requirement's worst.
    pub worst: Vec<Worst>,
    /// The worst `A_c,min / A_c` of the closed forms.
    pub amplitude: f64,
    /// Where it is.
    pub amplitude_at: Point,
    /// Runs made for it.
    pub runs: usize,
}

impl Evaluation {
    /// The requirement with the smallest margin.
    pub fn binding(&self) -> &Worst {
        self.worst
            .iter()
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
            .expect("every evaluation has the contact requirements")
    }

    /// The smallest margin.
    pub fn min_margin(&self) -> f64 {
        self.binding().margin
    }

    /// What the search maximises: the smallest margin, or (objective `amplitude`) the worst
    /// `A_c,min / A_c` once every margin is at least 0 (below every feasible design otherwise).
    pub fn score(&self, objective: Objective) -> f64 {
        let m = self.min_margin();
        match objective {
            Objective::Margin => m,
            Objective::Amplitude if m >= 0.0 => self.amplitude,
            Objective::Amplitude => m - 1.0,
        }
    }

    fn merge(&mut self, req: Requirement, margin: f64, value: f64, at: &Point, simulated: bool) {
        keep_worst(&mut self.worst, (req, margin, value), at, simulated);
    }
}

/// Keeps in `worst` the smaller of its entry for the requirement and this margin (a NaN margin
/// counts as -1, a failure).
pub(crate) fn keep_worst(
    worst: &mut Vec<Worst>,
    (requirement, margin, value): (Requirement, f64, f64),
    at: &Point,
    simulated: bool,
) {
    let margin = if margin.is_nan() { -1.0 } else { margin };
    let new = || Worst {
        requirement,
        margin,
        value,
        at: at.clone(),
        simulated,
    };
    match worst.iter_mut().find(|w| w.requirement == requirement) {
        Some(w) if w.margin <= margin => {}
        Some(w) => *w = new(),
        None => worst.push(new()),
    }
}

/// The set's extremes the closed forms are evaluated at: `contact.k_e` at both ends and three
/// points between (its nominal value if it is certain), the achieved impact velocity at both
/// ends (the planned one if it is certain); every other quantity nominal.
pub(crate) fn closed_form_points(set: &RobustSet) -> Vec<Point> {
    let n = set.uncertain.len();
    let k = set.uncertain.iter().position(|p| p.key == "contact.k_e");
    let v = set
        .uncertain
        .iter()
        .position(|p| matches!(p.spread, Spread::ImpactVelocity { .. }));
    let ks: Vec<Option<f64>> = match k {
        Some(_) => [0.0, 1.0, 0.25, 0.5, 0.75].map(Some).to_vec(),
        None => vec![None],
    };
    let vs: Vec<Option<f64>> = match v {
        Some(_) => vec![Some(0.0), Some(1.0)],
        None => vec![None],
    };
    let mut out = Vec::new();
    for &ku in &ks {
        for &vu in &vs {
            let mut p: Point = vec![None; n];
            if let Some(i) = k {
                p[i] = ku;
            }
            if let Some(i) = v {
                p[i] = vu;
            }
            out.push(p);
        }
    }
    out
}

/// The closed forms' worst case of `d` over the set's extremes.
pub fn evaluate_closed_form(set: &RobustSet, d: &DesignPoint) -> Evaluation {
    let mut e = Evaluation {
        design: *d,
        worst: Vec::new(),
        amplitude: f64::INFINITY,
        amplitude_at: Vec::new(),
        runs: 0,
    };
    let t_c = set.scenario.trajectory.duration;
    for point in closed_form_points(set) {
        let mut k_e = set.scenario.contact.k_e;
        let (mut v0, mut late) = (d.impact_velocity, 0.0);
        for (p, u) in set.uncertain.iter().zip(&point) {
            let Some(u) = *u else { continue };
            match p.achieved(u, d.impact_velocity) {
                Some(v) => (v0, late) = (v, p.lateness(v)),
                None => k_e = p.value(u),
            }
        }
        match closed_form(d, k_e, v0, t_c + late, set.requirements.settling_band) {
            Ok(o) => {
                for (req, m, value) in margins(&o, &set.requirements) {
                    e.merge(req, m, value, &point, false);
                }
                let a = o.amplitude.unwrap_or(0.0);
                if a < e.amplitude {
                    e.amplitude = a;
                    e.amplitude_at = point.clone();
                }
            }
            Err(_) => {
                // Gains that give no design (a derived figure out of range) fail everything.
                e.merge(Requirement::ContactKept, -1e9, f64::NAN, &point, false);
                e.amplitude = 0.0;
            }
        }
    }
    e
}

/// A design variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    ZetaF,
    OmegaNf,
    Kd,
    Fd,
    Velocity,
}

impl Var {
    const ALL: [Var; 5] = [Var::ZetaF, Var::OmegaNf, Var::Kd, Var::Fd, Var::Velocity];

    fn name(self) -> &'static str {
        match self {
            Var::ZetaF => "zeta_f",
            Var::OmegaNf => "omega_nf",
            Var::Kd => "k_d",
            Var::Fd => "f_d",
            Var::Velocity => "impact_velocity",
        }
    }

    fn get(self, d: &DesignPoint) -> f64 {
        match self {
            Var::ZetaF => d.zeta_f,
            Var::OmegaNf => d.omega_nf,
            Var::Kd => d.k_d,
            Var::Fd => d.f_d,
            Var::Velocity => d.impact_velocity,
        }
    }

    fn slot(self, d: &mut DesignPoint) -> &mut f64 {
        match self {
            Var::ZetaF => &mut d.zeta_f,
            Var::OmegaNf => &mut d.omega_nf,
            Var::Kd => &mut d.k_d,
            Var::Fd => &mut d.f_d,
            Var::Velocity => &mut d.impact_velocity,
        }
    }

    fn bounds(self, set: &RobustSet) -> Option<(f64, f64)> {
        let b = &set.design;
        match self {
            Var::ZetaF => b.zeta_f,
            Var::OmegaNf => b.omega_nf,
            Var::Kd => b.k_d,
            Var::Fd => b.f_d,
            Var::Velocity => b.impact_velocity,
        }
    }
}

/// `d` with `var` at `value`; a planned impact velocity that is not a design variable follows
/// the gains (`v_d` of eq. 55) unless the scenario fixes it.
fn with(set: &RobustSet, d: &DesignPoint, var: Var, value: f64) -> DesignPoint {
    let mut out = *d;
    *var.slot(&mut out) = value;
    if set.design.impact_velocity.is_none() && set.scenario.trajectory.impact_velocity.is_none() {
        out.impact_velocity = set.recipe_velocity(&out);
    }
    out
}

/// The starting design: the scenario's, each free variable clamped into its bounds.
fn start(set: &RobustSet) -> DesignPoint {
    let mut d = set.nominal_design();
    for var in Var::ALL {
        if let Some((lo, hi)) = var.bounds(set) {
            d = with(set, &d, var, var.get(&d).clamp(lo, hi));
        }
    }
    d
}

/// Cyclic line searches of `score` over `vars` (each in the logarithm of its value, within its
/// bounds) from `d`: the best of 17 points, then a golden section between its neighbours, until
/// a cycle improves nothing (at most 30 cycles). Counts the evaluations in `count`.
fn line_searches(
    set: &RobustSet,
    mut d: DesignPoint,
    vars: &[Var],
    score: &dyn Fn(&DesignPoint) -> f64,
    count: &mut usize,
) -> DesignPoint {
    let mut best = score(&d);
    *count += 1;
    for _ in 0..30 {
        let mut improved = false;
        for &var in vars {
            let Some((lo, hi)) = var.bounds(set) else {
                continue;
            };
            let (a, b) = (lo.ln(), hi.ln());
            let at = |x: f64| with(set, &d, var, x.exp().clamp(lo, hi));
            let mut f = |x: f64| {
                *count += 1;
                score(&at(x))
            };
            let n = 16;
            let xs: Vec<f64> = (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect();
            let fs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
            let i = (0..=n)
                .max_by(|&i, &j| fs[i].total_cmp(&fs[j]))
                .unwrap_or(0);
            let (mut l, mut r) = (xs[i.saturating_sub(1)], xs[(i + 1).min(n)]);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let (mut x1, mut x2) = (r - g * (r - l), l + g * (r - l));
            let (mut f1, mut f2) = (f(x1), f(x2));
            for _ in 0..90 {
                if f1 >= f2 {
                    r = x2;
                    (x2, f2) = (x1, f1);
                    x1 = r - g * (r - l);
                    f1 = f(x1);
                } else {
                    l = x1;
                    (x1, f1) = (x2, f2);
                    x2 = l + g * (r - l);
                    f2 = f(x2);
                }
            }
            let (x, fx) = [(xs[i], fs[i]), (x1, f1), (x2, f2)]
                .into_iter()
                .max_by(|p, q| p.1.total_cmp(&q.1))
                .expect("three candidates");
            if fx > best + 1e-15 * best.abs().max(1e-300) {
                best = fx;
                d = at(x);
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    d
}

/// Where the compass search stands: the best design, its evaluation, and the runs and
/// closed-form evaluations so far.
struct Compass {
    design: DesignPoint,
    best: Evaluation,
    runs: usize,
    count: usize,
}

type Evaluate<'a> = dyn Fn(&DesignPoint, &mut usize) -> Result<Evaluation, RobustError> + 'a;

/// The compass search over the free design variables (factors 2, 1.41, ... down to 1.01), the
/// planned impact velocity re-chosen on the closed forms after each other move, until the step
/// is that small or the budget (`per_trial` runs a trial) runs out: then says which ran out.
fn compass(
    set: &RobustSet,
    (clock, per_trial): (&Instant, usize),
    state: &mut Compass,
    evaluate: &Evaluate<'_>,
    closed: &dyn Fn(&DesignPoint) -> f64,
    progress: &dyn Fn(&str),
) -> Result<Option<String>, RobustError> {
    let objective = set.search.objective;
    let free = |vars: &[Var]| -> Vec<Var> {
        vars.iter()
            .copied()
            .filter(|v| v.bounds(set).is_some())
            .collect()
    };
    let gains = free(&Var::ALL);
    let mut step = 2f64.ln();
    while step > 1.01f64.ln() {
        let mut improved = false;
        for &g in &gains {
            for dir in [1.0, -1.0] {
                if state.runs + per_trial > set.search.evaluations {
                    return Ok(Some("evaluations".into()));
                }
                if clock.elapsed().as_secs_f64() > set.search.wall_seconds {
                    return Ok(Some("wall time".into()));
                }
                let (lo, hi) = g.bounds(set).expect("a free gain");
                let value = (g.get(&state.design) * (dir * step).exp()).clamp(lo, hi);
                if value == g.get(&state.design) {
                    continue;
                }
                let mut trial = with(set, &state.design, g, value);
                if g != Var::Velocity {
                    let inner = free(&[Var::Velocity]);
                    trial = line_searches(set, trial, &inner, closed, &mut state.count);
                }
                let e = evaluate(&trial, &mut state.runs)?;
                if e.score(objective) > state.best.score(objective) + 1e-9 {
                    progress(&format!(
                        "{}: smallest margin {:.4}",
                        trial.describe(),
                        e.min_margin()
                    ));
                    (state.design, state.best) = (trial, e);
                    improved = true;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    Ok(None)
}

/// The design variables of `design` at an end of their bounds.
fn at_bounds(set: &RobustSet, design: &DesignPoint) -> Vec<String> {
    Var::ALL
        .into_iter()
        .filter(|v| {
            v.bounds(set)
                .is_some_and(|(lo, hi)| [lo, hi].contains(&v.get(design)))
        })
        .map(|v| v.name().to_string())
        .collect()
}

/// What the search found and what it cost.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SearchReport {
    /// The design chosen.
    pub design: DesignPoint,
    /// Its worst case (the closed forms', or the corners' runs where they were made).
    pub evaluation: Evaluation,
    /// The scenario's own design, evaluated alike.
    pub nominal: Evaluation,
    /// Whether the corners were run during the search (the closed forms do not cover the set).
    pub simulated: bool,
    /// Closed-form evaluations of a design over the set's extremes.
    pub closed_form_evaluations: usize,
    /// Runs made.
    pub runs: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// What ran out (`evaluations` or `wall time`), if the budget did.
    pub exhausted: Option<String>,
    /// The design variables the search left at an end of their bounds (a wider bound may do
    /// better).
    pub at_bounds: Vec<String>,
}

/// Searches the set's design variables for the design whose worst case has the largest margin
/// (or, objective `amplitude`, the smallest worst oscillation among those that meet every
/// requirement). A set no design meets is refused with the requirement that binds.
pub fn search(set: &RobustSet, progress: &dyn Fn(&str)) -> Result<SearchReport, RobustError> {
    let clock = Instant::now();
    let objective = set.search.objective;
    let mut count = 0;
    let closed = |d: &DesignPoint| evaluate_closed_form(set, d).score(objective);
    let free: Vec<Var> = Var::ALL
        .into_iter()
        .filter(|v| v.bounds(set).is_some())
        .collect();
    progress("closed forms over the set's extremes");
    let mut design = line_searches(set, start(set), &free, &closed, &mut count);
    let simulated = !set.closed_forms_suffice();
    let mut runs = 0;
    let mut exhausted = None;
    let corner_points = corners(set);
    let evaluate = |d: &DesignPoint, runs: &mut usize| -> Result<Evaluation, RobustError> {
        let mut e = evaluate_closed_form(set, d);
        if simulated {
            // The closed forms do not describe this loop: its margins are the runs' alone (the
            // closed forms still choose the planned impact velocity, and give the amplitude).
            e.worst.clear();
            let points: Vec<(usize, &Point)> = corner_points.iter().enumerate().collect();
            for rp in run_points(set, d, &points, true)? {
                for (req, m, value) in rp.margins {
                    e.merge(req, m, value, &rp.point, true);
                }
            }
            *runs += corner_points.len();
            e.runs = corner_points.len();
        }
        Ok(e)
    };
    let nominal = evaluate(&set.nominal_design(), &mut runs)?;
    let mut best = evaluate(&design, &mut runs)?;
    if simulated {
        progress("runs at the set's corners");
        let mut state = Compass {
            design,
            best,
            runs,
            count,
        };
        let per_trial = corner_points.len();
        exhausted = compass(
            set,
            (&clock, per_trial),
            &mut state,
            &evaluate,
            &closed,
            progress,
        )?;
        (design, best, runs, count) = (state.design, state.best, state.runs, state.count);
    }
    if best.min_margin() < 0.0 {
        let b = best.binding();
        return Err(RobustError::Infeasible {
            requirement: b.requirement.name(),
            shortfall: -b.margin,
            at: describe(set, &design, &b.at),
            design: design.describe(),
        });
    }
    Ok(SearchReport {
        at_bounds: at_bounds(set, &design),
        design,
        evaluation: best,
        nominal,
        simulated,
        closed_form_evaluations: count,
        runs,
        wall_time_s: clock.elapsed().as_secs_f64(),
        exhausted,
    })
}
