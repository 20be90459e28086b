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

/// Rows handed to the writer thread at a time.
const BLOCK_ROWS: usize = 256;
/// Blocks of rows in flight: one being filled, the others queued or being written. A full
/// queue makes the run wait for the writer, so memory stays bounded however long the run.
const BLOCKS: usize = 3;

/// Rows of values, row-major, as the run hands them to the writer thread.
struct Block {
    values: Vec<f64>,
    rows: usize,
}

/// What the run and the writer thread share: the blocks each side holds for the other, and how
/// the writing ended. Its queues never grow past [`BLOCKS`], so nothing allocates per row.
struct Queue {
    full: std::collections::VecDeque<Block>,
    empty: Vec<Block>,
    closed: bool,
    failed: Option<String>,
}

struct Shared {
    queue: std::sync::Mutex<Queue>,
    changed: std::sync::Condvar,
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, Queue> {
        // A writer that panicked leaves the queue as it was: its state is still consistent.
        self.queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// The file as the writer thread leaves it: the writer and the plots' windows.
type Written = (std::io::BufWriter<std::fs::File>, Option<PlotStream>);

/// The writer thread: formats each block's rows as [`trace_csv`] does, writes them, feeds the
/// plots' windows, and gives the block back. After a write error it keeps taking blocks (so the
/// run never waits on it) and writes nothing more; the error is in `failed`.
fn write_blocks(
    shared: &Shared,
    mut out: std::io::BufWriter<std::fs::File>,
    mut plots: Option<PlotStream>,
    columns: usize,
    tmp: &Path,
) -> Written {
    use std::io::Write;
    let mut line = Vec::with_capacity(32 * columns);
    let mut ryu = ryu::Buffer::new();
    loop {
        let mut block = {
            let mut q = shared.lock();
            loop {
                if let Some(b) = q.full.pop_front() {
                    break b;
                }
                if q.closed {
                    return (out, plots);
                }
                q = shared
                    .changed
                    .wait(q)
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
            }
        };
        let mut failed = shared.lock().failed.is_some();
        for row in block.values.chunks_exact(columns).take(block.rows) {
            if failed {
                break;
            }
            line.clear();
            push_row(&mut line, row, &mut ryu);
            if let Err(e) = out.write_all(&line) {
                shared.lock().failed = Some(format!("{}: {e}", tmp.display()));
                failed = true;
            }
            if let Some(p) = &mut plots {
                p.push(row);
            }
        }
        block.rows = 0;
        shared.lock().empty.push(block);
        shared.changed.notify_all();
    }
}

/// A `traces.csv` written row by row as a run goes (a [`TraceSink`]): into a temporary name in
/// the output folder, renamed into place by [`TraceFile::finish`]. Dropped without `finish` (a
/// failed run), it removes its temporary file. Rows are formatted as [`trace_csv`] formats them,
/// so the file is byte-identical to the in-memory route. The rows also feed the plots' decimated
/// windows ([`PlotStream`]), so the plots need not read the file back.
///
/// The formatting, the writing and the plots' windows run on a thread of their own, beside the
/// run: rows go to it in blocks of 256, at most three blocks in flight, all allocated when the
/// schema is known. A write error stops the run at its next block (or at `finish`).
pub struct TraceFile {
    path: PathBuf,
    tmp: PathBuf,
    /// The file until the schema is known (then the writer thread holds it).
    out: Option<std::io::BufWriter<std::fs::File>>,
    columns: usize,
    current: Option<Block>,
    shared: std::sync::Arc<Shared>,
    writer: Option<std::thread::JoinHandle<Option<Written>>>,
    finished: bool,
    rows: usize,
}

impl TraceFile {
    /// Creates the temporary file for `path`.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let tmp = temp_path(path);
        let file = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
        let queue = Queue {
            full: std::collections::VecDeque::with_capacity(BLOCKS),
            empty: Vec::with_capacity(BLOCKS),
            closed: false,
            failed: None,
        };
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
            columns: 0,
            current: None,
            shared: std::sync::Arc::new(Shared {
                queue: std::sync::Mutex::new(queue),
                changed: std::sync::Condvar::new(),
            }),
            writer: None,
            finished: false,
            rows: 0,
        })
    }

    /// Rows written.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Queues the block being filled for the writer and takes an empty one, waiting for the
    /// writer if none is free.
    fn hand_over(&mut self) -> Result<(), TraceSinkError> {
        let block = self.current.take().expect("a block between rows");
        let mut q = self.shared.lock();
        q.full.push_back(block);
        self.shared.changed.notify_all();
        loop {
            if let Some(e) = &q.failed {
                return Err(TraceSinkError(e.clone()));
            }
            if let Some(b) = q.empty.pop() {
                self.current = Some(b);
                return Ok(());
            }
            q = self
                .shared
                .changed
                .wait(q)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
    }

    /// Closes the queue and waits for the writer thread; the file and the plots' windows back.
    fn stop_writer(&mut self) -> Option<Result<Written, String>> {
        let writer = self.writer.take()?;
        self.shared.lock().closed = true;
        self.shared.changed.notify_all();
        let failed = || format!("{}: the trace writer failed", self.tmp.display());
        Some(writer.join().ok().flatten().ok_or_else(failed))
    }

    /// Flushes the file and renames it into place; returns its path and the plots' windows of
    /// its rows.
    pub fn finish(mut self) -> Result<(PathBuf, Option<PlotStream>), OutputError> {
        use std::io::Write;
        if let Some(block) = self.current.take() {
            self.shared.lock().full.push_back(block);
        }
        let (mut out, plots) = match self.stop_writer() {
            Some(written) => written.map_err(|e| io_err(&self.tmp, e))?,
            None => (self.out.take().expect("open until finish"), None),
        };
        if let Some(e) = self.shared.lock().failed.take() {
            return Err(io_err(&self.tmp, e));
        }
        self.finished = true;
        let kept = self.tmp.clone();
        let done = (|| {
            out.flush().map_err(|e| io_err(&kept, e))?;
            let file = out.into_inner().map_err(|e| io_err(&kept, e.error()))?;
            file.sync_all().map_err(|e| io_err(&kept, e))?;
            drop(file);
            std::fs::rename(&kept, &self.path).map_err(|e| io_err(&self.path, e))
        })();
        if done.is_err() {
            let _ = std::fs::remove_file(&kept);
        }
        done.map(|()| (self.path.clone(), plots))
    }
}

impl Drop for TraceFile {
    fn drop(&mut self) {
        let _ = self.stop_writer();
        if !self.finished {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl TraceSink for TraceFile {
    fn begin(&mut self, schema: &TraceSchema) -> Result<(), TraceSinkError> {
        use std::io::Write;
        let names = schema.names();
        let mut out = self
            .out
            .take()
            .ok_or_else(|| TraceSinkError(format!("{}: begun twice", self.tmp.display())))?;
        let header = names.join(",") + "\n";
        out.write_all(header.as_bytes())
            .map_err(|e| TraceSinkError(format!("{}: {e}", self.tmp.display())))?;
        let plots = Some(PlotStream::new(names, crate::plot::DECIMATION_BUCKETS));
        let columns = names.len().max(1);
        let block = || Block {
            values: vec![0.0; BLOCK_ROWS * columns],
            rows: 0,
        };
        self.current = Some(block());
        self.shared
            .lock()
            .empty
            .extend((1..BLOCKS).map(|_| block()));
        let (shared, tmp) = (self.shared.clone(), self.tmp.clone());
        let writer = std::thread::Builder::new()
            .name("trace-writer".into())
            .spawn(move || {
                let written = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    write_blocks(&shared, out, plots, columns, &tmp)
                }));
                if written.is_err() {
                    // The run must not wait for a writer that is gone.
                    let mut q = shared.lock();
                    q.failed = Some(format!("{}: the trace writer failed", tmp.display()));
                    q.closed = true;
                    drop(q);
                    shared.changed.notify_all();
                }
                written.ok()
            })
            .map_err(|e| {
                TraceSinkError(format!("{}: no writer thread: {e}", self.tmp.display()))
            })?;
        self.columns = columns;
        self.writer = Some(writer);
        Ok(())
    }

    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError> {
        let n = self.columns;
        let Some(block) = self.current.as_mut().filter(|_| values.len() == n) else {
            return Err(TraceSinkError(format!(
                "{}: a row of {} values where the header has {n}, or a row before the header",
                self.tmp.display(),
                values.len()
            )));
        };
        block.values[block.rows * n..(block.rows + 1) * n].copy_from_slice(values);
        block.rows += 1;
        self.rows += 1;
        if block.rows == BLOCK_ROWS {
            self.hand_over()?;
        }
        Ok(())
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

    #[test]
    fn the_writer_thread_gives_the_in_memory_bytes_and_plots_over_many_blocks() {
        let dir = std::env::temp_dir().join(format!("deorbit-tracefile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let schema = TraceSchema::new(1);
        let n = schema.names().len();
        // Five full blocks and a partial one; values that exercise the exponent form.
        let rows = 5 * BLOCK_ROWS + 17;
        let mut trace = Trace {
            columns: schema.names().iter().map(|c| c.to_string()).collect(),
            data: Vec::new(),
        };
        let mut file = TraceFile::create(&dir.join("t.csv")).unwrap();
        file.begin(&schema).unwrap();
        for r in 0..rows {
            let row: Vec<f64> = (0..n)
                .map(|c| (r as f64 * 0.1 + c as f64).sin() * 10f64.powi(c as i32 - 5))
                .collect();
            file.write_row(&row).unwrap();
            trace.data.extend_from_slice(&row);
        }
        assert_eq!(file.rows(), rows);
        // A row of the wrong length is an error, not a panic.
        assert!(file.write_row(&[1.0]).is_err());
        let (path, plots) = file.finish().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), trace_csv(&trace).unwrap());
        let mut direct = PlotStream::new(schema.names(), crate::plot::DECIMATION_BUCKETS);
        for r in 0..rows {
            direct.push(trace.row(r));
        }
        assert_eq!(format!("{:?}", plots.unwrap()), format!("{direct:?}"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_trace_file_dropped_unfinished_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("deorbit-tracedrop-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let schema = TraceSchema::new(1);
        let mut file = TraceFile::create(&dir.join("t.csv")).unwrap();
        file.begin(&schema).unwrap();
        let row = vec![1.0; schema.names().len()];
        for _ in 0..2 * BLOCK_ROWS {
            file.write_row(&row).unwrap();
        }
        drop(file);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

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
