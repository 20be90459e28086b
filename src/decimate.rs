//! Min/max decimation of a stream of trace rows, for plots whose memory does not grow with the
//! run and which can be fed while the trace is written: [`StreamDecimator`] keeps each column's
//! envelope exactly in at most a fixed number of time buckets, and doubles its bucket width when
//! a window outgrows them, so it needs no window ends in advance. [`PlotStream`] feeds the three
//! windows the run's plots draw (the whole run, the approach and the contact phase).

use deorbit_sim::{Trace, column};

/// `v` replaces the kept extreme `kept` when it is further out (`below`: lower), or when the kept
/// one is NaN and `v` is not (so a NaN never hides the values after it).
fn further(v: f64, kept: f64, below: bool) -> bool {
    (kept.is_nan() && !v.is_nan()) || if below { v < kept } else { v > kept }
}

/// Min/max decimation of rows (the first column is t, non-decreasing) into at most `capacity`
/// buckets of one width on a grid centred on the first row's time. A bucket keeps up to two rows
/// as they are; beyond that each column's first-occurring minimum and maximum with their times,
/// the first row and the last time, and it is drawn as two rows at its first and last times
/// holding each column's extremes in the order they occurred. The width starts at the first
/// positive gap between rows (so a window of evenly spaced rows shorter than `capacity` keeps
/// every row) and doubles, merging neighbours exactly, whenever the rows span more buckets than
/// `capacity`; a window longer than that is drawn from between `capacity / 2` and `capacity`
/// buckets. Every column's envelope is kept exactly, with the times of its extremes.
///
/// Its storage is allocated once, at [`StreamDecimator::new`] (untouched pages cost no memory),
/// so pushing rows never allocates: a run's steps stay allocation-free with the plots fed.
#[derive(Clone, Debug)]
pub struct StreamDecimator {
    capacity: usize,
    width_cols: usize,
    origin: f64,
    width: f64,
    pending_width: bool,
    /// Grid index of the first bucket, its slot, and the number of buckets (empty ones
    /// included) from it.
    start: i64,
    head: usize,
    len: usize,
    count: Vec<usize>,
    last_t: Vec<f64>,
    first: Vec<f64>,
    second: Vec<f64>,
    /// Each column's extremes and their times (apart, so that untouched storage stays
    /// unmapped zero pages).
    min: Vec<f64>,
    min_t: Vec<f64>,
    max: Vec<f64>,
    max_t: Vec<f64>,
}

impl StreamDecimator {
    /// An empty decimator of rows of `width` columns into at most `capacity` (at least 2)
    /// buckets.
    pub fn new(width: usize, capacity: usize) -> Self {
        let capacity = capacity.max(2);
        let cells = capacity * width;
        Self {
            capacity,
            width_cols: width,
            origin: f64::NAN,
            width: f64::INFINITY,
            pending_width: true,
            start: 0,
            head: 0,
            len: 0,
            count: vec![0; capacity],
            last_t: vec![0.0; capacity],
            first: vec![0.0; cells],
            second: vec![0.0; cells],
            min: vec![0.0; cells],
            min_t: vec![0.0; cells],
            max: vec![0.0; cells],
            max_t: vec![0.0; cells],
        }
    }

    fn slot(&self, i: usize) -> usize {
        (self.head + i) % self.capacity
    }

    fn cells(&self, slot: usize) -> std::ops::Range<usize> {
        slot * self.width_cols..(slot + 1) * self.width_cols
    }

    /// Starts bucket `slot` with `row`.
    fn begin_bucket(&mut self, slot: usize, row: &[f64]) {
        let t = row[0];
        let c = self.cells(slot);
        self.count[slot] = 1;
        self.last_t[slot] = t;
        self.first[c.clone()].copy_from_slice(row);
        self.min[c.clone()].copy_from_slice(row);
        self.max[c.clone()].copy_from_slice(row);
        self.min_t[c.clone()].fill(t);
        self.max_t[c].fill(t);
    }

    /// Adds `row` to the non-empty bucket `slot`.
    fn add_row(&mut self, slot: usize, row: &[f64]) {
        let t = row[0];
        let c = self.cells(slot);
        if self.count[slot] == 1 {
            self.second[c.clone()].copy_from_slice(row);
        }
        self.count[slot] += 1;
        self.last_t[slot] = t;
        for (j, &v) in c.zip(row) {
            if further(v, self.min[j], true) {
                (self.min[j], self.min_t[j]) = (v, t);
            }
            if further(v, self.max[j], false) {
                (self.max[j], self.max_t[j]) = (v, t);
            }
        }
    }

    /// Bucket `into` (non-empty) followed by bucket `from` (all of whose rows come later), as if
    /// their rows had been pushed in order; `from` is left as it was.
    fn absorb(&mut self, into: usize, from: usize) {
        let (ci, cf) = (self.cells(into), self.cells(from));
        if self.count[into] == 1 {
            self.second[ci.clone()].copy_from_slice(&self.first[cf.clone()]);
        }
        self.count[into] += self.count[from];
        self.last_t[into] = self.last_t[from];
        for (i, f) in ci.zip(cf) {
            if further(self.min[f], self.min[i], true) {
                (self.min[i], self.min_t[i]) = (self.min[f], self.min_t[f]);
            }
            if further(self.max[f], self.max[i], false) {
                (self.max[i], self.max_t[i]) = (self.max[f], self.max_t[f]);
            }
        }
    }

    /// Makes bucket `into` a copy of bucket `from`.
    fn copy_bucket(&mut self, into: usize, from: usize) {
        if into == from {
            return;
        }
        let (ci, cf) = (self.cells(into), self.cells(from));
        self.count[into] = self.count[from];
        self.last_t[into] = self.last_t[from];
        self.first.copy_within(cf.clone(), ci.start);
        self.second.copy_within(cf.clone(), ci.start);
        self.min.copy_within(cf.clone(), ci.start);
        self.min_t.copy_within(cf.clone(), ci.start);
        self.max.copy_within(cf.clone(), ci.start);
        self.max_t.copy_within(cf, ci.start);
    }

    /// Adds a row (a row with a non-finite time, or earlier than the last bucket, joins the last
    /// bucket). Rows of another width than the decimator's are ignored.
    pub fn push(&mut self, row: &[f64]) {
        if row.len() != self.width_cols || row.is_empty() {
            return;
        }
        let t = row[0];
        if self.len == 0 {
            self.origin = if t.is_finite() { t } else { 0.0 };
            (self.start, self.head, self.len) = (0, 0, 1);
            self.begin_bucket(0, row);
            return;
        }
        if self.pending_width && t.is_finite() && t > self.origin {
            // Buckets centred on the grid the first two rows start (so rows at even spacing
            // never meet their neighbours' rounding).
            self.width = t - self.origin;
            self.origin -= 0.5 * self.width;
            self.pending_width = false;
        }
        let k = loop {
            let last = self.start + self.len as i64 - 1;
            let k = match ((t - self.origin) / self.width).floor() {
                x if x.is_finite() && x < i64::MAX as f64 => (x as i64).max(last),
                _ => last,
            };
            if k < self.start + self.capacity as i64 {
                break k;
            }
            self.coarsen();
        };
        while self.start + (self.len as i64) <= k {
            let s = self.slot(self.len);
            self.count[s] = 0;
            self.len += 1;
        }
        let s = self.slot(self.len - 1);
        if self.count[s] == 0 {
            self.begin_bucket(s, row);
        } else {
            self.add_row(s, row);
        }
    }

    /// Doubles the width: each pair of neighbouring buckets on the new grid becomes one, in
    /// place (a merged bucket's slot is never after its sources').
    fn coarsen(&mut self) {
        self.width *= 2.0;
        let start = self.start.div_euclid(2);
        let end = (self.start + self.len as i64 - 1).div_euclid(2);
        for m in start..=end {
            let into = self.slot((m - start) as usize);
            let mut filled = false;
            for k in [2 * m, 2 * m + 1] {
                if k < self.start || k >= self.start + self.len as i64 {
                    continue;
                }
                let from = self.slot((k - self.start) as usize);
                if self.count[from] == 0 {
                    continue;
                }
                if filled {
                    self.absorb(into, from);
                } else {
                    self.copy_bucket(into, from);
                    filled = true;
                }
            }
            if !filled {
                self.count[into] = 0;
            }
        }
        self.start = start;
        self.len = (end - start + 1) as usize;
    }

    /// Drops the buckets whose rows all come before `t`.
    pub fn forget_before(&mut self, t: f64) {
        while self.len > 1 {
            let s = self.head;
            if self.count[s] > 0 && self.last_t[s] >= t {
                break;
            }
            self.head = (self.head + 1) % self.capacity;
            self.start += 1;
            self.len -= 1;
        }
    }

    /// Drops the buckets whose rows all come after `t`.
    pub fn forget_after(&mut self, t: f64) {
        while self.len > 1 {
            let s = self.slot(self.len - 1);
            if self.count[s] > 0 && self.first[s * self.width_cols] <= t {
                break;
            }
            self.len -= 1;
        }
    }

    /// The buckets holding rows.
    pub fn buckets(&self) -> usize {
        (0..self.len)
            .filter(|&i| self.count[self.slot(i)] > 0)
            .count()
    }

    /// Appends the rows bucket `slot` stands for to `data`.
    fn rows_into(&self, slot: usize, data: &mut Vec<f64>) {
        let c = self.cells(slot);
        match self.count[slot] {
            0 => {}
            1 => data.extend_from_slice(&self.first[c]),
            2 => {
                data.extend_from_slice(&self.first[c.clone()]);
                data.extend_from_slice(&self.second[c]);
            }
            _ => {
                let at = data.len();
                let min_first = |j: usize| self.min_t[j] <= self.max_t[j];
                let (lo, hi) = (&self.min, &self.max);
                data.extend(c.clone().map(|j| if min_first(j) { lo[j] } else { hi[j] }));
                data.extend(c.clone().map(|j| if min_first(j) { hi[j] } else { lo[j] }));
                data[at] = self.first[c.start];
                data[at + self.width_cols] = self.last_t[slot];
            }
        }
    }

    /// The decimated rows as a trace with `columns`.
    pub fn finish(&self, columns: &[String]) -> Trace {
        let mut data = Vec::new();
        for i in 0..self.len {
            self.rows_into(self.slot(i), &mut data);
        }
        Trace {
            columns: columns.to_vec(),
            data,
        }
    }
}

/// The plots' three windows fed row by row: the whole run; the approach (the rows before the
/// first row in contact); the contact phase (from a second before onset to the end). The
/// contact window's second before onset is kept apart (a lead-in holding only the last
/// second's buckets until the first row in contact), so that merging buckets never carries rows
/// from before it into the window: the window starts at its first row, unless more rows than the
/// capacity fall in that second (then within a bucket of it). Memory is bounded by four
/// decimators whatever the run's length.
#[derive(Clone, Debug)]
pub struct PlotStream {
    columns: Vec<String>,
    in_contact: Option<usize>,
    whole: StreamDecimator,
    approach: StreamDecimator,
    lead_in: StreamDecimator,
    contact: StreamDecimator,
    first_contact: Option<f64>,
}

impl PlotStream {
    /// Windows of `columns` (the first is t), each at most `capacity` buckets.
    pub fn new(columns: &[String], capacity: usize) -> Self {
        // Each its own allocation (a clone would touch the zero pages).
        let d = || StreamDecimator::new(columns.len(), capacity);
        Self {
            columns: columns.to_vec(),
            in_contact: columns.iter().position(|c| c == column::IN_CONTACT.name),
            whole: d(),
            approach: d(),
            lead_in: d(),
            contact: d(),
            first_contact: None,
        }
    }

    /// Adds a row.
    pub fn push(&mut self, row: &[f64]) {
        self.whole.push(row);
        if self.first_contact.is_none() {
            if self.in_contact.is_some_and(|j| row[j] > 0.5) {
                self.first_contact = Some(row[0]);
            } else {
                self.approach.push(row);
                self.lead_in.push(row);
                self.lead_in.forget_before(row[0] - 1.0);
                return;
            }
        }
        self.contact.push(row);
    }

    /// The time of the first row in contact.
    pub fn first_contact(&self) -> Option<f64> {
        self.first_contact
    }

    /// The windows' rows `[contact, approach, whole]`, the contact window from a second before
    /// `onset` (the located onset when known, else the first row in contact; without contact,
    /// all three are the whole run), and the onset used. A contact made and lost between two
    /// rows (no row in contact) has its windows cut from the whole run's and the approach's
    /// buckets at the located onset (to a bucket).
    pub fn finish(mut self, onset: Option<f64>) -> ([Trace; 3], Option<f64>) {
        let onset = onset.or(self.first_contact);
        let whole = self.whole.finish(&self.columns);
        match onset {
            Some(t) if self.first_contact.is_some() => {
                self.lead_in.forget_before(t - 1.0);
                let mut contact = self.lead_in.finish(&self.columns);
                contact.data.extend(self.contact.finish(&self.columns).data);
                let approach = self.approach.finish(&self.columns);
                ([contact, approach, whole], onset)
            }
            Some(t) => {
                self.whole.forget_before(t - 1.0);
                self.approach.forget_after(t);
                let contact = self.whole.finish(&self.columns);
                let approach = self.approach.finish(&self.columns);
                ([contact, approach, whole], onset)
            }
            None => ([whole.clone(), whole.clone(), whole], onset),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(d: &StreamDecimator) -> Vec<Vec<f64>> {
        let t = d.finish(&["t".into(), "x".into()]);
        t.data.chunks(2).map(|r| r.to_vec()).collect()
    }

    #[test]
    fn few_evenly_spaced_rows_are_kept_as_they_are() {
        let mut d = StreamDecimator::new(2, 8);
        let input: Vec<Vec<f64>> = (0..8)
            .map(|i| vec![0.5 * i as f64, (i * i) as f64])
            .collect();
        for r in &input {
            d.push(r);
        }
        assert_eq!(rows(&d), input);
    }

    /// Against a direct computation: every bucket's extremes are the extremes of the input rows
    /// in its time span, the envelope is the input's, and the bucket count stays in its band.
    #[test]
    fn a_long_stream_keeps_its_envelope_in_a_bounded_number_of_buckets() {
        let mut d = StreamDecimator::new(2, 100);
        let n = 10_007;
        let x = |i: usize| ((i as f64) * 0.37).sin() * (1.0 + (i % 13) as f64);
        for i in 0..n {
            d.push(&[0.01 * i as f64, x(i)]);
        }
        let out = rows(&d);
        let buckets = d.buckets();
        assert!((50..=100).contains(&buckets), "{buckets} buckets");
        assert_eq!(out.len(), 2 * buckets);
        let (lo, hi) = (0..n)
            .map(x)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let got = out
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r[1]), b.max(r[1])));
        assert_eq!(got, (lo, hi));
        // Each output pair covers a span of the grid; its values are that span's extremes.
        for pair in out.chunks(2) {
            let (t0, t1) = (pair[0][0], pair[1][0]);
            let span: Vec<f64> = (0..n)
                .filter(|&i| (0.01 * i as f64) >= t0 && (0.01 * i as f64) <= t1)
                .map(x)
                .collect();
            let (a, b) = span
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            let mut got = [pair[0][1], pair[1][1]];
            got.sort_by(f64::total_cmp);
            assert_eq!(got, [a, b], "span [{t0}, {t1}]");
        }
        // The first and last rows' times are the stream's.
        assert_eq!(
            (out[0][0], out[out.len() - 1][0]),
            (0.0, 0.01 * (n - 1) as f64)
        );
    }

    /// Merging buckets gives what pushing the same rows into one bucket gives.
    #[test]
    fn absorbing_a_bucket_equals_pushing_its_rows() {
        let input = [
            [0.0, 3.0],
            [1.0, -1.0],
            [2.0, 5.0],
            [3.0, -1.0],
            [4.0, f64::NAN],
        ];
        for split in 1..input.len() {
            let mut d = StreamDecimator::new(2, 4);
            d.begin_bucket(0, &input[0]);
            input[1..].iter().for_each(|r| d.add_row(0, r));
            d.begin_bucket(1, &input[0]);
            input[1..split].iter().for_each(|r| d.add_row(1, r));
            d.begin_bucket(2, &input[split]);
            input[split + 1..].iter().for_each(|r| d.add_row(2, r));
            d.absorb(1, 2);
            let (mut x, mut y) = (Vec::new(), Vec::new());
            d.rows_into(0, &mut x);
            d.rows_into(1, &mut y);
            assert_eq!(format!("{x:?}"), format!("{y:?}"), "split at {split}");
        }
    }

    /// Two single rows merged are kept as they are, in order, and so are rows at uneven gaps
    /// through any number of doublings.
    #[test]
    fn merged_rows_stay_in_time_order() {
        let mut d = StreamDecimator::new(2, 2);
        d.begin_bucket(0, &[1.0, 10.0]);
        d.begin_bucket(1, &[2.0, 20.0]);
        d.absorb(0, 1);
        let mut out = Vec::new();
        d.rows_into(0, &mut out);
        assert_eq!(out, [1.0, 10.0, 2.0, 20.0]);
        let mut d = StreamDecimator::new(2, 16);
        let mut t = 0.0;
        for i in 0..1000 {
            t += 0.01 * (1 + i % 7) as f64;
            d.push(&[t, -t]);
        }
        let rows = rows(&d);
        assert!(rows.windows(2).all(|p| p[1][0] > p[0][0]), "{rows:?}");
        assert!(rows.iter().all(|r| r[1] == -r[0]), "{rows:?}");
    }

    #[test]
    fn a_nan_does_not_hide_the_values_after_it() {
        let mut d = StreamDecimator::new(2, 2);
        d.begin_bucket(0, &[0.0, f64::NAN]);
        d.add_row(0, &[1.0, 2.0]);
        d.add_row(0, &[2.0, -4.0]);
        let mut out = Vec::new();
        d.rows_into(0, &mut out);
        assert_eq!(out, [0.0, 2.0, 2.0, -4.0]);
    }

    #[test]
    fn the_contact_window_starts_a_second_before_onset() {
        let cols: Vec<String> = ["t", column::IN_CONTACT.name, "x"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut p = PlotStream::new(&cols, 4000);
        for i in 0..=200 {
            let t = 0.1 * i as f64;
            p.push(&[t, (t > 10.05) as u8 as f64, t]);
        }
        assert_eq!(p.first_contact(), Some(0.1 * 101.0));
        let ([contact, approach, whole], onset) = p.finish(Some(10.05));
        assert_eq!(onset, Some(10.05));
        assert_eq!((whole.rows(), approach.rows()), (201, 101));
        // Rows from 9.1 s (the first at or after 10.05 - 1) to the end.
        assert_eq!(contact.rows(), 200 - 91 + 1);
        assert_eq!(contact.data[0], 0.1 * 91.0);
    }

    /// However far the contact phase's buckets merge, no row from before the window joins it.
    #[test]
    fn a_long_contact_phase_takes_no_rows_from_before_its_window() {
        let cols: Vec<String> = ["t", column::IN_CONTACT.name, "x"]
            .map(String::from)
            .to_vec();
        let mut p = PlotStream::new(&cols, 64);
        for i in 0..=100_000 {
            let t = 0.1 * i as f64;
            // x: -1 during the approach, +1 in contact.
            let c = (t > 100.05) as u8 as f64;
            p.push(&[t, c, 2.0 * c - 1.0]);
        }
        let ([contact, approach, _], _) = p.finish(Some(100.05));
        let t: Vec<f64> = contact.data.chunks(3).map(|r| r[0]).collect();
        assert!(t[0] >= 99.05 && t[0] < 99.15, "window starts at {}", t[0]);
        let before = contact.data.chunks(3).filter(|r| r[2] < 0.0).count();
        assert_eq!(
            before, 10,
            "the ten approach rows of the second before onset"
        );
        // Two rows a bucket of the contact phase, and the lead-in as it was.
        assert!(contact.rows() <= 2 * 64 + 10, "{} rows", contact.rows());
        assert!(approach.data.chunks(3).all(|r| r[0] <= 100.05));
    }

    /// A bounce shorter than the row spacing leaves no row in contact: the windows still start
    /// and end at the located onset.
    #[test]
    fn a_contact_between_two_rows_still_cuts_the_windows_at_onset() {
        let cols: Vec<String> = ["t", column::IN_CONTACT.name].map(String::from).to_vec();
        let mut p = PlotStream::new(&cols, 4000);
        for i in 0..=100 {
            p.push(&[0.1 * i as f64, 0.0]);
        }
        let ([contact, approach, whole], onset) = p.finish(Some(5.05));
        assert_eq!(onset, Some(5.05));
        assert_eq!(whole.rows(), 101);
        let t = |tr: &Trace| tr.data.chunks(2).map(|r| r[0]).collect::<Vec<_>>();
        let (c, a) = (t(&contact), t(&approach));
        assert!(c[0] >= 4.05 && c[0] < 4.15 && c.len() == 101 - 41, "{c:?}");
        assert!(a[a.len() - 1] <= 5.05 && a.len() == 51, "{a:?}");
    }

    #[test]
    fn without_contact_every_window_is_the_whole_run() {
        let cols: Vec<String> = ["t", column::IN_CONTACT.name].map(String::from).to_vec();
        let mut p = PlotStream::new(&cols, 16);
        for i in 0..50 {
            p.push(&[i as f64, 0.0]);
        }
        let (w, onset) = p.finish(None);
        assert_eq!(onset, None);
        assert!(w.iter().all(|t| t.data == w[2].data && t.rows() > 8));
    }
}
