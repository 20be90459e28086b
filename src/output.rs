//! Output files of a run: `summary.json`, `traces.csv` and the plots (`docs/outputs.md`). Every
//! file is written to a temporary name in the same folder and renamed into place, so a failed run
//! never leaves a half-written file.

use std::path::{Path, PathBuf};

use deorbit_sim::{Summary, Trace, TraceSchema, TraceSink, TraceSinkError};
use serde_json::{Value, json};

/// Errors writing or reading output files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A trace file is malformed.
    #[error("{path}: {message}")]
    Trace {
        /// The file.
        path: String,
        /// What is wrong, with the line.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file.
        path: String,
        /// The drawing backend's message.
        message: String,
    },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// A temporary sibling of `path` for atomic writes.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = temp_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// Creates `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))
}

fn opt(v: Option<f64>) -> Value {
    match v {
        Some(x) if x.is_finite() => json!(x),
        _ => Value::Null,
    }
}

/// The `summary.json` schema version (`docs/outputs.md`). 2: `trace_schema_version` added.
pub const SUMMARY_SCHEMA_VERSION: u32 = 2;

/// The summary as its `summary.json` object (`docs/outputs.md`).
pub fn summary_json(s: &Summary) -> Value {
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
    })
}

/// The trace as CSV text (header row, then one row per sample).
pub fn trace_csv(trace: &Trace) -> Result<Vec<u8>, OutputError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let map = |e: csv::Error| OutputError::Io {
        path: "traces.csv".into(),
        message: e.to_string(),
    };
    w.write_record(&trace.columns).map_err(map)?;
    let mut rec: Vec<String> = Vec::with_capacity(trace.columns.len());
    for i in 0..trace.rows() {
        rec.clear();
        rec.extend(trace.row(i).iter().map(|v| format!("{v:e}")));
        w.write_record(&rec).map_err(map)?;
    }
    w.into_inner().map_err(|e| OutputError::Io {
        path: "traces.csv".into(),
        message: e.to_string(),
    })
}

/// A `traces.csv` written row by row as a run goes (a [`TraceSink`]): into a temporary name in
/// the output folder, renamed into place by [`TraceFile::finish`]. Dropped without `finish` (a
/// failed run), it removes its temporary file. Rows are formatted as [`trace_csv`] formats them,
/// so the file is byte-identical to the in-memory route.
pub struct TraceFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    field: String,
    rows: usize,
}

impl TraceFile {
    /// Creates the temporary file for `path`.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let tmp = temp_path(path);
        let file = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
            field: String::with_capacity(32),
            rows: 0,
        })
    }

    /// Rows written.
    pub fn rows(&self) -> usize {
        self.rows
    }

    fn put(&mut self, line: &[u8]) -> Result<(), TraceSinkError> {
        use std::io::Write;
        let out = self.out.as_mut().expect("open until finish");
        out.write_all(line)
            .map_err(|e| TraceSinkError(format!("{}: {e}", self.tmp.display())))
    }

    /// Flushes the file and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        use std::io::Write;
        let mut out = self.out.take().expect("open until finish");
        out.flush().map_err(|e| io_err(&self.tmp, e))?;
        let file = out.into_inner().map_err(|e| io_err(&self.tmp, e.error()))?;
        file.sync_all().map_err(|e| io_err(&self.tmp, e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| io_err(&self.path, e))?;
        Ok(self.path.clone())
    }
}

impl Drop for TraceFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl TraceSink for TraceFile {
    fn begin(&mut self, schema: &TraceSchema) -> Result<(), TraceSinkError> {
        let header = schema.names().join(",") + "\n";
        self.put(header.as_bytes())
    }

    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError> {
        use std::fmt::Write;
        let mut line = std::mem::take(&mut self.field);
        line.clear();
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            let _ = write!(line, "{v:e}");
        }
        line.push('\n');
        let r = self.put(line.as_bytes());
        self.field = line;
        self.rows += 1;
        r
    }
}

/// Streams the rows of a trace CSV to `row(columns, values)`, checking every line as
/// [`read_trace_csv`] does, without holding the file in memory.
pub fn stream_trace_csv(
    path: &Path,
    mut row: impl FnMut(&[String], &[f64]),
) -> Result<usize, OutputError> {
    let bad = |message: String| OutputError::Trace {
        path: path.display().to_string(),
        message,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| io_err(path, e))?;
    let columns: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    if columns.first().map(String::as_str) != Some("t") {
        return Err(bad("the first column must be 't'".into()));
    }
    let mut values = vec![0.0; columns.len()];
    let mut rec = csv::StringRecord::new();
    let mut n = 0;
    while r.read_record(&mut rec).map_err(|e| bad(e.to_string()))? {
        if rec.len() != columns.len() {
            return Err(bad(format!(
                "line {}: {} fields, header has {}",
                n + 2,
                rec.len(),
                columns.len()
            )));
        }
        for (j, f) in rec.iter().enumerate() {
            values[j] = f.trim().parse().map_err(|_| {
                bad(format!(
                    "line {}: column '{}' is not a number: '{f}'",
                    n + 2,
                    columns[j]
                ))
            })?;
        }
        row(&columns, &values);
        n += 1;
    }
    Ok(n)
}

/// Reads a trace CSV written by [`trace_csv`].
pub fn read_trace_csv(path: &Path) -> Result<Trace, OutputError> {
    let bad = |message: String| OutputError::Trace {
        path: path.display().to_string(),
        message,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| io_err(path, e))?;
    let columns: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    for required in ["t", "contact_error", "f_ext"] {
        if !columns.iter().any(|c| c == required) {
            return Err(bad(format!("missing column '{required}'")));
        }
    }
    let mut data = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        if rec.len() != columns.len() {
            return Err(bad(format!(
                "line {}: {} fields, header has {}",
                i + 2,
                rec.len(),
                columns.len()
            )));
        }
        for (j, f) in rec.iter().enumerate() {
            let v: f64 = f.trim().parse().map_err(|_| {
                bad(format!(
                    "line {}: column '{}' is not a number: '{f}'",
                    i + 2,
                    columns[j]
                ))
            })?;
            data.push(v);
        }
    }
    Ok(Trace { columns, data })
}

/// Writes `summary.json`, `traces.csv` (if the trace has rows) and the plots into `dir`.
/// Returns the files written.
pub fn write_run(
    dir: &Path,
    summary: &Summary,
    trace: &Trace,
) -> Result<Vec<PathBuf>, OutputError> {
    ensure_dir(dir)?;
    let mut files = Vec::new();
    let json = serde_json::to_string_pretty(&summary_json(summary)).expect("JSON of plain numbers");
    let p = dir.join("summary.json");
    write_atomic(&p, json.as_bytes())?;
    files.push(p);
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
    ensure_dir(dir)?;
    let mut files = Vec::new();
    let json = serde_json::to_string_pretty(&summary_json(summary)).expect("JSON of plain numbers");
    let p = dir.join("summary.json");
    write_atomic(&p, json.as_bytes())?;
    files.push(p);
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
    let d = &s.design;
    let f = |v: Option<f64>, unit: &str| {
        v.map(|x| format!("{x:.4e} {unit}"))
            .unwrap_or_else(|| "-".into())
    };
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("  {k:<30} {v}\n"));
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
    out
}
