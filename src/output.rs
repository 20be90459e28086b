//! Output files of a run: `summary.json`, `traces.csv` and the plots (`docs/outputs.md`).

use std::path::{Path, PathBuf};

use deorbit_sim::{Summary, Trace};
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

/// The `summary.json` schema version (`docs/outputs.md`). 2: `trace_schema_version` added;
/// 3: `warnings` added.
pub const SUMMARY_SCHEMA_VERSION: u32 = 3;

fn figures_json(f: &deorbit_sim::OrbitFigures) -> Value {
    json!({
        "semi_major_axis": f.semi_major_axis,
        "eccentricity": f.eccentricity,
        "perigee_altitude": f.perigee_altitude,
        "apogee_altitude": f.apogee_altitude,
    })
}

/// The `orbit` object of `summary.json` (`docs/outputs.md`).
pub fn orbit_json(o: &deorbit_sim::OrbitOutcome) -> Value {
    json!({
        "orbits": o.orbits,
        "delta_v": o.delta_v,
        "delta_v_lvlh": o.delta_v_lvlh,
        "contact_work": o.contact_work,
        "energy_change": o.energy_change,
        "initial": figures_json(&o.initial),
        "final": figures_json(&o.last),
        "initial_mean": o.initial_mean.as_ref().map(figures_json),
        "final_mean": o.mean.as_ref().map(figures_json),
        "inclination_deg": o.inclination.to_degrees(),
        "thrust_impulse": o.thrust_impulse,
        "propellant": o.propellant,
        "wheel_momentum": o.wheel_momentum,
        "peak_wheel_momentum": o.peak_wheel_momentum,
        "lifetime_before_years": o.lifetime_before,
        "lifetime_after_years": o.lifetime_after,
        "decays": o.decays,
        "within_25_years": o.decays && o.lifetime_after <= 25.0,
        "within_5_years": o.decays && o.lifetime_after <= 5.0,
        "recentrings": o.recentrings,
    })
}

/// The summary as its `summary.json` object (`docs/outputs.md`). The `orbit` object is there
/// for runs in orbit only.
pub fn summary_json(s: &Summary) -> Value {
    let mut v = summary_json_void(s);
    if let (Some(o), Some(map)) = (&s.orbit, v.as_object_mut()) {
        map.insert("orbit".into(), orbit_json(o));
    }
    v
}

fn summary_json_void(s: &Summary) -> Value {
    let d = &s.design;
    json!({
        "schema_version": SUMMARY_SCHEMA_VERSION,
        "trace_schema_version": deorbit_sim::TRACE_SCHEMA_VERSION,
        "m_d": d.m_d,
        "b_d": d.b_d,
        "k_d": d.params.k_d,
        "zeta_c": d.zeta_c,
        "omega_nc": d.omega_nc,
        "v_d": d.v_d,
        "e_ss": d.e_ss,
        "v_max": opt(s.v_max),
        "contact_made": s.contact_made,
        "contact_onset_time": opt(s.contact_onset_time),
        "impact_velocity": opt(s.impact_velocity),
        "first_undershoot": opt(s.first_undershoot.map(|u| u.0)),
        "contact_lost": s.contact_lost,
        "contact_losses": s.contact_losses,
        "steady_state_error": opt(s.steady_state_error),
        "steady_state_force": opt(s.steady_state_force),
        "peak_joint_torques": s.peak_joint_torques,
        "peak_base_force": s.peak_base_force,
        "peak_base_torque": s.peak_base_torque,
        "target_final_velocity": s.target_final_velocity,
        "wall_time_s": s.wall_time_s,
        "first_undershoot_time": opt(s.first_undershoot.map(|u| u.1)),
        "undershoot_eq57": opt(d.undershoot().map(|u| u.0)),
        "planned_impact_velocity": s.planned_impact_velocity,
        "min_contact_error": opt(s.min_contact_error),
        "loss_times": s.loss_times,
        "max_free_space_tracking_error": s.max_free_space_tracking_error,
        "max_w_condition": s.max_w_condition,
        "target_attitude_disturbance": s.target_attitude_disturbance,
        "saturated": s.saturated,
        "momentum_change": s.momentum_change,
        "actuator_impulse": s.actuator_impulse,
        "momentum_bookkeeping_error": s.momentum_bookkeeping_error,
        "steps": s.steps,
        "rejected_steps": s.rejected_steps,
        "rhs_evaluations": s.rhs_evaluations,
        "end_time": s.end_time,
        "warnings": s.warnings().iter().map(crate::scenario::render).collect::<Vec<_>>(),
    })
}

/// The design's figures as `deorbit design --json` prints them (`docs/outputs.md`).
pub fn design_json(d: &deorbit_control::ImpedanceDesign) -> Value {
    json!({
        "m_d": d.m_d,
        "b_d": d.b_d,
        "k_d": d.params.k_d,
        "zeta_c": d.zeta_c,
        "omega_nc": d.omega_nc,
        "v_d": d.v_d,
        "e_ss": d.e_ss,
        "a_c_min": d.amplitude_min(),
        "undershoot": opt(d.undershoot().map(|u| u.0)),
        "v_max": opt(d.envelope_max()),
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
/// it (streaming). Returns the files written.
pub fn write_streamed_run(
    dir: &Path,
    summary: &Summary,
    trace: Option<TraceFile>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = vec![write_summary(dir, summary)?];
    if let Some(t) = trace
        && t.rows() > 0
    {
        let p = t.finish()?;
        files.extend(crate::plot::plot_run_file(
            dir,
            &p,
            Some((summary.contact_onset_time, summary.end_time)),
        )?);
        files.push(p);
    }
    Ok(files)
}

/// A readable table of a run's figures.
pub fn summary_table(s: &Summary) -> String {
    let f = |v: Option<f64>, unit: &str| {
        v.map(|x| format!("{x:.4e} {unit}"))
            .unwrap_or_else(|| "-".into())
    };
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("  {k:<30} {v}\n"));
    summary_lines(s, &f, &mut line);
    if let Some(o) = &s.orbit {
        orbit_lines(o, &mut line);
    }
    for w in s.warnings() {
        out.push_str(&format!("  warning: {}\n", crate::scenario::render(&w)));
    }
    out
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
    line(
        "lifetime (static atmosphere)",
        format!(
            "{} before, {} after: {}",
            life(o.lifetime_before, true),
            life(o.lifetime_after, o.decays),
            if o.decays && o.lifetime_after <= 5.0 {
                "within the 5-year and 25-year rules"
            } else if o.decays && o.lifetime_after <= 25.0 {
                "within the 25-year rule, not the 5-year"
            } else {
                "not within the 25-year rule"
            }
        ),
    );
}

/// The rows of [`summary_table`] every run has.
fn summary_lines(
    s: &Summary,
    f: &impl Fn(Option<f64>, &str) -> String,
    line: &mut impl FnMut(&str, String),
) {
    let d = &s.design;
    line("m_d, b_d", format!("{:.4} kg, {:.4} N s/m", d.m_d, d.b_d));
    line(
        "zeta_c, omega_nc",
        format!("{:.4}, {:.4} rad/s", d.zeta_c, d.omega_nc),
    );
    line("v_d (eq. 55)", format!("{:.4e} m/s", d.v_d));
    line("v_max (envelope)", f(s.v_max, "m/s"));
    line("e_ss (eq. 46)", format!("{:.4e} m", d.e_ss));
    line("contact onset", f(s.contact_onset_time, "s"));
    line("impact velocity", f(s.impact_velocity, "m/s"));
    line("first undershoot", f(s.first_undershoot.map(|u| u.0), "m"));
    line(
        "undershoot of eq. (57)",
        f(d.undershoot().map(|u| u.0), "m"),
    );
    line(
        "contact lost",
        if s.contact_lost {
            format!(
                "yes, {} times (first at {:.4} s)",
                s.contact_losses, s.loss_times[0]
            )
        } else if s.contact_made {
            "never".into()
        } else {
            "no contact made".into()
        },
    );
    line("steady-state error", f(s.steady_state_error, "m"));
    line("steady-state force", f(s.steady_state_force, "N"));
    actuation_lines(s, line);
}

/// The summary's lines on actuation, the target's motion and the run's bookkeeping.
fn actuation_lines(s: &Summary, line: &mut impl FnMut(&str, String)) {
    line(
        "peak joint torques",
        format!(
            "{:?} N m",
            s.peak_joint_torques
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
        ),
    );
    line(
        "peak base force",
        format!(
            "[{:.4}, {:.4}, {:.4}] N",
            s.peak_base_force[0], s.peak_base_force[1], s.peak_base_force[2]
        ),
    );
    line(
        "peak base torque",
        format!(
            "[{:.4}, {:.4}, {:.4}] N m",
            s.peak_base_torque[0], s.peak_base_torque[1], s.peak_base_torque[2]
        ),
    );
    line(
        "target final velocity",
        format!(
            "[{:.4e}, {:.4e}, {:.4e}] m/s",
            s.target_final_velocity[0], s.target_final_velocity[1], s.target_final_velocity[2]
        ),
    );
    line(
        "max free-space tracking error",
        format!("{:.3e} m", s.max_free_space_tracking_error),
    );
    line("worst W condition", format!("{:.3e}", s.max_w_condition));
    line(
        "target attitude disturbance",
        format!("{:.3e} rad", s.target_attitude_disturbance),
    );
    line(
        "momentum bookkeeping",
        format!(
            "{:.2e} (|dP - impulse| / |impulse|, chaser + target)",
            s.momentum_bookkeeping_error
        ),
    );
    line(
        "steps / rejected / RHS evals",
        format!("{} / {} / {}", s.steps, s.rejected_steps, s.rhs_evaluations),
    );
    line("wall time", format!("{:.3} s", s.wall_time_s));
}
