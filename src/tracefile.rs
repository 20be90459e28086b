//! Trace files: `traces.csv` written at once from memory ([`trace_csv`]) or row by row as a run
//! goes ([`TraceFile`], a `TraceSink`), and read back whole or streamed (`docs/outputs.md`).

use std::path::{Path, PathBuf};

use deorbit_sim::{Trace, TraceSchema, TraceSink, TraceSinkError};

use crate::files::{OutputError, io_err, temp_path};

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
        return Err(bad("missing column 't' (the first column must be t)".into()));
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
    let mut trace = Trace::default();
    stream_trace_csv(path, |columns, row| {
        if trace.columns.is_empty() {
            trace.columns = columns.to_vec();
        }
        trace.data.extend_from_slice(row);
    })?;
    for required in ["t", "contact_error", "f_ext"] {
        if !trace.columns.iter().any(|c| c == required) {
            return Err(OutputError::Trace {
                path: path.display().to_string(),
                message: format!("missing column '{required}'"),
            });
        }
    }
    Ok(trace)
}
