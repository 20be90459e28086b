//! Trace files: `traces.csv` written at once from memory ([`trace_csv`]) or row by row as a run
//! goes ([`TraceFile`], a `TraceSink`), and read back whole or streamed (`docs/outputs.md`).

use std::path::{Path, PathBuf};

use deorbit_sim::{Trace, TraceSchema, TraceSink, TraceSinkError};

use crate::decimate::PlotStream;
use crate::files::{OutputError, io_err, temp_path};

/// Appends `v` in the form `format!("{v:e}")` writes (the shortest digits that read back to
/// `v`, in exponent form: `4.07e-2`, `1e0`, `-0e0`, `NaN`, `inf`), from `ryu`'s digits, about
/// three times faster. Where two shortest forms are equally close to `v` (417 of 400,000 random
/// doubles in the test), `ryu` and the standard library may pick different last
/// digits; both read back to `v`.
pub fn push_exp(out: &mut Vec<u8>, v: f64, ryu: &mut ryu::Buffer) {
    if !v.is_finite() {
        use std::io::Write;
        let _ = write!(out, "{v:e}");
        return;
    }
    let text = ryu.format_finite(v).as_bytes();
    let (negative, rest) = match text {
        [b'-', tail @ ..] => (true, tail),
        _ => (false, text),
    };
    let mut digits = [0u8; 40];
    let (count, e) = significant_digits(rest, &mut digits);
    if count == 0 {
        out.extend_from_slice(if negative { b"-0e0" } else { b"0e0" });
        return;
    }
    let mut buf = [0u8; 48];
    let mut n = 0;
    if negative {
        buf[0] = b'-';
        n = 1;
    }
    buf[n] = digits[0];
    n += 1;
    if count > 1 {
        buf[n] = b'.';
        buf[n + 1..n + count].copy_from_slice(&digits[1..count]);
        n += count;
    }
    buf[n] = b'e';
    n += 1;
    if e < 0 {
        buf[n] = b'-';
        n += 1;
    }
    let mut mag = e.unsigned_abs();
    let width = if mag >= 100 {
        3
    } else if mag >= 10 {
        2
    } else {
        1
    };
    for k in (0..width).rev() {
        buf[n + k] = b'0' + (mag % 10) as u8;
        mag /= 10;
    }
    n += width;
    out.extend_from_slice(&buf[..n]);
}

/// The significant digits of ryu's unsigned `I.F`, `IeX` or `I.FeX` into `digits` (leading and
/// trailing zeros dropped) and the decimal exponent of the first: `(how many, exponent)`, no
/// digits for zero.
fn significant_digits(text: &[u8], digits: &mut [u8; 40]) -> (usize, i32) {
    // The decimal point's place counted from the first significant digit.
    let (mut count, mut point, mut before_point) = (0usize, 0i32, true);
    let mut exponent = 0i32;
    for (i, &d) in text.iter().enumerate() {
        match d {
            b'.' => before_point = false,
            b'e' => {
                let (neg, tail) = match &text[i + 1..] {
                    [b'-', t @ ..] => (true, t),
                    t => (false, t),
                };
                let x = tail.iter().fold(0i32, |x, d| 10 * x + (d - b'0') as i32);
                exponent = if neg { -x } else { x };
                break;
            }
            d if count == 0 && d == b'0' => point -= (!before_point) as i32,
            d => {
                digits[count] = d;
                count += 1;
                point += before_point as i32;
            }
        }
    }
    while count > 0 && digits[count - 1] == b'0' {
        count -= 1;
    }
    (count, point - 1 + exponent)
}

/// One CSV line of `values` (their [`push_exp`] forms, comma-separated, then a newline).
fn push_row(line: &mut Vec<u8>, values: &[f64], ryu: &mut ryu::Buffer) {
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        push_exp(line, v, ryu);
    }
    line.push(b'\n');
}

/// The trace as CSV text (header row, then one row per sample).
pub fn trace_csv(trace: &Trace) -> Result<Vec<u8>, OutputError> {
    let mut text = trace.columns.join(",").into_bytes();
    text.push(b'\n');
    let mut ryu = ryu::Buffer::new();
    for i in 0..trace.rows() {
        push_row(&mut text, trace.row(i), &mut ryu);
    }
    Ok(text)
}

/// A `traces.csv` written row by row as a run goes (a [`TraceSink`]): into a temporary name in
/// the output folder, renamed into place by [`TraceFile::finish`]. Dropped without `finish` (a
/// failed run), it removes its temporary file. Rows are formatted as [`trace_csv`] formats them,
/// so the file is byte-identical to the in-memory route. The rows also feed the plots' decimated
/// windows ([`PlotStream`]), so the plots need not read the file back.
pub struct TraceFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    field: Vec<u8>,
    ryu: ryu::Buffer,
    rows: usize,
    plots: Option<PlotStream>,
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
            field: Vec::with_capacity(512),
            ryu: ryu::Buffer::new(),
            rows: 0,
            plots: None,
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

    /// Flushes the file and renames it into place; returns its path and the plots' windows of
    /// its rows.
    pub fn finish(mut self) -> Result<(PathBuf, Option<PlotStream>), OutputError> {
        use std::io::Write;
        let mut out = self.out.take().expect("open until finish");
        out.flush().map_err(|e| io_err(&self.tmp, e))?;
        let file = out.into_inner().map_err(|e| io_err(&self.tmp, e.error()))?;
        file.sync_all().map_err(|e| io_err(&self.tmp, e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| io_err(&self.path, e))?;
        Ok((self.path.clone(), self.plots.take()))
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
        let names = schema.names();
        self.plots = Some(PlotStream::new(names, crate::plot::DECIMATION_BUCKETS));
        let header = names.join(",") + "\n";
        self.put(header.as_bytes())
    }

    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError> {
        let mut line = std::mem::take(&mut self.field);
        line.clear();
        push_row(&mut line, values, &mut self.ryu);
        let r = self.put(&line);
        self.field = line;
        self.rows += 1;
        if let Some(p) = &mut self.plots {
            p.push(values);
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(v: f64) -> String {
        let mut s = Vec::new();
        push_exp(&mut s, v, &mut ryu::Buffer::new());
        String::from_utf8(s).expect("ASCII")
    }

    /// `exp(v)` reads back to `v` and is as short as the standard library's form, and equal to
    /// it but for a tie in the last digit; returns whether it differs.
    fn check(v: f64) -> bool {
        let (ours, std) = (exp(v), format!("{v:e}"));
        let back: f64 = ours.parse().unwrap();
        assert!(
            back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()),
            "{v:?}: {ours}"
        );
        assert_eq!(ours.len(), std.len(), "{v:?}: {ours} against {std}");
        if ours == std {
            return false;
        }
        let (a, b) = (ours.split_once('e').unwrap(), std.split_once('e').unwrap());
        let stem = a.0.len() - 1;
        assert!(
            a.1 == b.1 && a.0[..stem] == b.0[..stem],
            "{ours} against {std}"
        );
        true
    }

    #[test]
    fn exponent_form_matches_std_on_edge_values() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            100.0,
            123456.0,
            1e15,
            1e16,
            1.5e16,
            1e21,
            1e22,
            1e-5,
            1e-7,
            4.072831181433122e-2,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(exp(v), format!("{v:e}"), "{v:?}");
        }
    }

    /// SplitMix64: a seeded stream of bit patterns.
    fn bits(seed: u64) -> impl Iterator<Item = u64> {
        let mut x = seed;
        std::iter::repeat_with(move || {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        })
    }

    #[test]
    fn exponent_form_reads_back_on_random_doubles() {
        // Any bit pattern (every exponent, subnormals, NaNs), then values of a trace's sizes
        // (a random mantissa times a power of ten from 1e-30 to 1e30).
        let mut ties = 0;
        for b in bits(1).take(200_000) {
            ties += check(f64::from_bits(b)) as usize;
        }
        for b in bits(2).take(200_000) {
            let m = (b >> 11) as f64 / (1u64 << 53) as f64 * 2e6 - 1e6;
            ties += check(m * 10f64.powi((b % 61) as i32 - 30)) as usize;
        }
        // Measured: 417 (0.1%).
        assert!(ties < 2_000, "{ties} ties in 400,000");
    }
}
