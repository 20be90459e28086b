//! Output files of a run: `summary.json`, `traces.csv` and the plots (`docs/outputs.md`).

use std::path::{Path, PathBuf};

use deorbit_sim::{Entry, Figure, Summary, Trace};
use serde_json::{Value, json};

pub use crate::files::{OutputError, ensure_dir, temp_path, write_atomic};
use crate::tracefile::trace_csv;
pub use crate::tracefile::{TraceFile, read_trace_csv, stream_trace_csv};

fn opt(v: Option<f64>) -> Value {
    match v {
        Some(x) if x.is_finite() => json!(x),
        _ => Value::Null,
    }
}

pub use deorbit_sim::SUMMARY_SCHEMA_VERSION;

fn figures_json(f: &deorbit_sim::OrbitFigures) -> Value {
    json!({
        "semi_major_axis": f.semi_major_axis,
        "eccentricity": f.eccentricity,
        "perigee_altitude": f.perigee_altitude,
        "apogee_altitude": f.apogee_altitude,
    })
}

/// The `orbit` object of `summary.json` (`docs/outputs.md`), from `deorbit_sim::ORBIT_FIELDS`.
pub fn orbit_json(o: &deorbit_sim::OrbitOutcome) -> Value {
    figures_object(deorbit_sim::orbit_figures(o))
}

/// The summary as its `summary.json` object (`docs/outputs.md`): its fields as
/// `deorbit_sim::summary_figures` declares them. The `orbit` object is there for runs in orbit
/// only.
pub fn summary_json(s: &Summary) -> Value {
    figures_object(deorbit_sim::summary_figures(s))
}

/// The design's figures as `deorbit design --json` prints them (`docs/outputs.md`).
pub fn design_json(d: &deorbit_control::ImpedanceDesign) -> Value {
    figures_object(deorbit_sim::design_figures(d))
}

fn figures_object<'a>(entries: impl Iterator<Item = Entry<'a>>) -> Value {
    let map = entries
        .filter_map(|e| Some((e.key.to_string(), figure_json(e.figure)?)))
        .collect();
    Value::Object(map)
}

/// A figure's JSON value (`None`: the key is left out).
fn figure_json(f: Figure<'_>) -> Option<Value> {
    Some(match f {
        Figure::Version(v) => json!(v),
        Figure::Number(x) => json!(x),
        Figure::Maybe(x) => opt(x),
        Figure::Count(n) => json!(n),
        Figure::Flag(b) => json!(b),
        Figure::Numbers(v) => json!(v),
        Figure::Sentences(m) => json!(m.iter().map(crate::scenario::render).collect::<Vec<_>>()),
        Figure::Orbit(o) => orbit_json(o?),
        Figure::Elements(f) => f.map_or(Value::Null, figures_json),
        Figure::Friction(f) => figures_object(deorbit_sim::friction_figures(f?)),
    })
}

/// Writes `summary.json` into `dir` (created if needed).
pub fn write_summary(dir: &Path, summary: &Summary) -> Result<PathBuf, OutputError> {
    ensure_dir(dir)?;
    let json = serde_json::to_string_pretty(&summary_json(summary)).expect("JSON of plain numbers");
    let p = dir.join("summary.json");
    write_atomic(&p, json.as_bytes())?;
    Ok(p)
}

/// Writes `summary.json`, `traces.csv` (if the trace has rows) and the plots into `dir`.
/// Returns the files written.
pub fn write_run(
    dir: &Path,
    summary: &Summary,
    trace: &Trace,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = vec![write_summary(dir, summary)?];
    if trace.rows() > 0 {
        let p = dir.join("traces.csv");
        write_atomic(&p, &trace_csv(trace)?)?;
        files.push(p);
        files.extend(crate::plot::plot_run(
            dir,
            trace,
            summary.contact_onset_time,
        )?);
    }
    Ok(files)
}

/// Writes `summary.json` into `dir`, moves a streamed trace into place and draws the plots from
/// the windows its rows fed as they were written. Returns the files written.
pub fn write_streamed_run(
    dir: &Path,
    summary: &Summary,
    trace: Option<TraceFile>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = vec![write_summary(dir, summary)?];
    if let Some(t) = trace
        && t.rows() > 0
    {
        let (p, plots) = t.finish()?;
        if let Some(plots) = plots {
            files.extend(crate::plot::plot_stream(
                dir,
                plots,
                summary.contact_onset_time,
            )?);
        }
        files.push(p);
    }
    Ok(files)
}

/// A readable table of a run's figures: a row for every field with a label in its declaration
/// (`deorbit_sim::summary_figures`), the friction's and the orbit's rows, then the warnings.
pub fn summary_table(s: &Summary) -> String {
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("  {k:<30} {v}\n"));
    for e in deorbit_sim::summary_figures(s) {
        if let (Some(label), Some(v)) = (e.label, table_value(&e.figure, e.unit)) {
            line(label, v);
        }
    }
    if let Some(f) = &s.friction {
        for e in deorbit_sim::friction_figures(f) {
            if let (Some(label), Some(v)) = (e.label, table_value(&e.figure, e.unit)) {
                line(label, v);
            }
        }
    }
    if let Some(o) = &s.orbit {
        orbit_lines(o, &mut line);
    }
    for w in s.warnings() {
        out.push_str(&format!("  warning: {}\n", crate::scenario::render(&w)));
    }
    out
}

/// Lists longer than this print their first entries and their length.
const TABLE_LIST: usize = 8;

/// A number with five significant digits: fixed-point between 1e-3 and 1e5, else scientific.
fn table_number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (4 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.4e}")
    }
}

/// A figure as the table writes it (`None`: it has no row).
fn table_value(f: &Figure<'_>, unit: &str) -> Option<String> {
    let unit = match unit {
        "-" | "bool" => String::new(),
        u => format!(" {u}"),
    };
    Some(match f {
        Figure::Number(x) | Figure::Maybe(Some(x)) => format!("{}{unit}", table_number(*x)),
        Figure::Maybe(None) => "-".into(),
        Figure::Count(n) => n.to_string(),
        Figure::Flag(b) => if *b { "yes" } else { "no" }.into(),
        Figure::Numbers([]) => "none".into(),
        Figure::Numbers(v) => {
            let shown: Vec<String> = v
                .iter()
                .take(TABLE_LIST)
                .map(|x| table_number(*x))
                .collect();
            let more = if v.len() > TABLE_LIST {
                format!(", ... ({} in all)", v.len())
            } else {
                String::new()
            };
            format!("[{}{more}]{unit}", shown.join(", "))
        }
        Figure::Version(_)
        | Figure::Sentences(_)
        | Figure::Orbit(_)
        | Figure::Elements(_)
        | Figure::Friction(_) => {
            return None;
        }
    })
}

/// The `orbit` rows of [`summary_table`].
fn orbit_lines(o: &deorbit_sim::OrbitOutcome, line: &mut impl FnMut(&str, String)) {
    let km = |m: f64| m / 1e3;
    line("orbits flown", format!("{:.3}", o.orbits));
    line(
        "target delta-v (LVLH)",
        format!(
            "{:.4} m/s [{:.4}, {:.4}, {:.4}] (radial, along-track, normal)",
            o.delta_v, o.delta_v_lvlh[0], o.delta_v_lvlh[1], o.delta_v_lvlh[2]
        ),
    );
    let fig = |f: &deorbit_sim::OrbitFigures| {
        format!(
            "{:.3} x {:.3} km (a = {:.3} km, e = {:.5})",
            km(f.perigee_altitude),
            km(f.apogee_altitude),
            km(f.semi_major_axis),
            f.eccentricity
        )
    };
    line("orbit at t = 0", fig(&o.initial));
    line("orbit at the end", fig(&o.last));
    if let Some(m) = &o.mean {
        line("mean orbit at the end (J2)", fig(m));
    }
    line(
        "propellant",
        format!(
            "{:.4} kg ({:.1} N s of thrust)",
            o.propellant, o.thrust_impulse
        ),
    );
    line(
        "wheel momentum",
        format!(
            "{:.4} N m s at the end, {:.4} N m s peak",
            (o.wheel_momentum[0].powi(2)
                + o.wheel_momentum[1].powi(2)
                + o.wheel_momentum[2].powi(2))
            .sqrt(),
            o.peak_wheel_momentum
        ),
    );
    let life = |y: f64, decays: bool| {
        if decays {
            format!("{y:.2} years")
        } else {
            format!("more than {y:.0} years")
        }
    };
    let entry = o.entry_altitude / 1e3;
    let after = match o.entered_at {
        Some(t) => format!(
            "fell below the entry altitude ({entry:.1} km) at t = {t:.1} s, where the run ended"
        ),
        None if o.enters_within_this_orbit => {
            format!("enters within this orbit (perigee below the entry altitude, {entry:.1} km)")
        }
        None => format!(
            "{} after: {}",
            life(o.lifetime_after, o.decays),
            if o.decays && o.lifetime_after <= 5.0 {
                "within the 5-year and 25-year rules"
            } else if o.decays && o.lifetime_after <= 25.0 {
                "within the 25-year rule, not the 5-year"
            } else {
                "not within the 25-year rule"
            }
        ),
    };
    line(
        "lifetime (static atmosphere)",
        format!("{} before, {after}", life(o.lifetime_before, true)),
    );
}
