//! The certificate: a design's closed-form margins at the set's extremes, then runs at every
//! corner of the set (a covering design of strength 2 beyond 10 uncertain quantities) and at a
//! seeded Latin-hypercube sample, each requirement's worst case found, reproducible from the
//! seed.

use std::time::Instant;

use deorbit_sim::SplitMix64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::margins::{DesignPoint, Requirement, margins};
use super::search::{Evaluation, Worst, evaluate_closed_form, keep_worst};
use super::set::{CERTIFICATE_SAMPLES, RobustSet};
use super::{Point, RobustError};

/// One run of a certificate or a search: where, with which noise seed, its margins, and why
/// the engine stopped if it failed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunPoint {
    /// Its place in the certificate's list of points (the corners, then the sample).
    pub index: usize,
    /// The point of the set.
    pub point: Point,
    /// The noise generator's seed, with noise.
    pub noise_seed: Option<u64>,
    /// Whether it is a corner (else a sample point).
    pub corner: bool,
    /// Each requirement's margin and value.
    #[serde(deserialize_with = "super::margins::margins_nan_if_null")]
    pub margins: Vec<(Requirement, f64, f64)>,
    /// The engine's error, if the run failed (every margin is then -1).
    pub failed: Option<String>,
}

impl RunPoint {
    /// Its smallest margin.
    pub fn min_margin(&self) -> f64 {
        self.margins
            .iter()
            .map(|m| m.1)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Every corner of `n` quantities (at most 10: 1,024 corners), or beyond that a covering design
/// of strength 2: rows drawn from `seed` until every pair of quantities has been seen at all
/// four combinations of their ends (then each row is needed by no pair only by chance).
pub fn cover_corners(n: usize, seed: u64) -> Vec<Vec<bool>> {
    if n <= 10 {
        return (0..1usize << n)
            .map(|m| (0..n).map(|i| m >> i & 1 == 1).collect())
            .collect();
    }
    let mut seen = vec![[false; 4]; n * n];
    let mut missing = 4 * n * (n - 1) / 2;
    let mut rows = Vec::new();
    let mut rng = SplitMix64::keyed(seed, 0xC0_4E5);
    while missing > 0 && rows.len() < 4096 {
        let row: Vec<bool> = (0..n).map(|_| rng.next_u64() & 1 == 1).collect();
        let mut new = 0;
        for i in 0..n {
            for j in i + 1..n {
                let c = 2 * row[i] as usize + row[j] as usize;
                if !seen[i * n + j][c] {
                    seen[i * n + j][c] = true;
                    new += 1;
                }
            }
        }
        if new > 0 {
            missing -= new;
            rows.push(row);
        }
    }
    rows
}

/// The set's corners as points.
pub(crate) fn corners(set: &RobustSet) -> Vec<Point> {
    cover_corners(set.uncertain.len(), set.certificate.seed)
        .into_iter()
        .map(|row| row.into_iter().map(|b| Some(b as u8 as f64)).collect())
        .collect()
}

/// A Latin hypercube of `samples` points in `n` dimensions from `seed`: each coordinate's
/// `samples` strata hit once each, in an order and at an offset drawn per coordinate.
pub fn latin_hypercube(n: usize, samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(n);
    for j in 0..n {
        let mut rng = SplitMix64::keyed(seed, j as u64 + 1);
        let mut order: Vec<usize> = (0..samples).collect();
        for i in (1..samples).rev() {
            let k = (rng.next_u64() % (i as u64 + 1)) as usize;
            order.swap(i, k);
        }
        columns.push(
            order
                .into_iter()
                .map(|s| (s as f64 + rng.next_f64()) / samples as f64)
                .collect(),
        );
    }
    (0..samples)
        .map(|i| columns.iter().map(|c| c[i]).collect())
        .collect()
}

/// Runs design `d` at every point (with each noise seed when the scenario has noise), two at a
/// time on two cores (rayon). A run the engine stops with an error fails every requirement
/// there; a scenario that does not build is the set's error.
pub(crate) fn run_points(
    set: &RobustSet,
    d: &DesignPoint,
    points: &[(usize, &Point)],
    corner: bool,
) -> Result<Vec<RunPoint>, RobustError> {
    let seeds = noise_seeds(set);
    let jobs: Vec<(usize, &Point, Option<u64>)> = points
        .iter()
        .flat_map(|&(i, p)| seeds.iter().map(move |s| (i, p, *s)))
        .collect();
    jobs.par_iter()
        .map(|&(index, point, noise_seed)| {
            let (margins, failed) = match set.run_at(d, point, noise_seed) {
                Ok(o) => (margins(&o, &set.requirements), None),
                Err(RobustError::Run { message, .. }) => (
                    vec![
                        (Requirement::ContactKept, -1.0, f64::NAN),
                        (Requirement::ContactBy, -1.0, f64::NAN),
                    ],
                    Some(message),
                ),
                Err(e) => return Err(e),
            };
            Ok(RunPoint {
                index,
                point: point.clone(),
                noise_seed,
                corner,
                margins,
                failed,
            })
        })
        .collect()
}

/// The noise seeds each point is run with: the scenario's, and as many more as the set asks
/// (`None`: the scenario has no noise).
fn noise_seeds(set: &RobustSet) -> Vec<Option<u64>> {
    let noise = &set.scenario.controller.noise;
    if !noise.any() {
        return vec![None];
    }
    (0..set.certificate.noise_seeds as u64)
        .map(|i| Some(noise.seed.wrapping_add(i)))
        .collect()
}

/// A design's certificate (or one shard's part of it).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Certificate {
    /// Which design (`robust` or `nominal`).
    pub label: String,
    /// The design.
    pub design: DesignPoint,
    /// Its closed-form margins at the set's extremes.
    pub closed_form: Evaluation,
    /// Corners run.
    pub corners: usize,
    /// Space-filling points run.
    pub samples: usize,
    /// Every run.
    pub runs: Vec<RunPoint>,
    /// Each requirement's worst case over the runs.
    pub worst: Vec<Worst>,
    /// Whether it is a certificate: at least [`CERTIFICATE_SAMPLES`] space-filling points.
    pub certified: bool,
    /// The sample's seed.
    pub seed: u64,
    /// Which shard of how many ran these points (`None`: all of them).
    pub shard: Option<(usize, usize)>,
    /// Wall time (s; of a merged certificate, summed over its shards).
    pub wall_time_s: f64,
}

impl Certificate {
    /// The smallest margin any run found, and that run.
    pub fn binding(&self) -> Option<&Worst> {
        self.worst
            .iter()
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
    }
}

/// Certifies design `d` (named `label`) over the set: its closed forms at the extremes, then
/// runs at the corners and at `samples` Latin-hypercube points from the set's seed (the set's
/// number unless given); with `shard = Some((k, n))` only the points whose place in that list is
/// `k - 1` modulo `n` (merge the shards with [`Certificate::merge`]). `progress(done, total)`
/// after each batch of runs.
pub fn certify(
    set: &RobustSet,
    d: &DesignPoint,
    label: &str,
    (samples, shard): (Option<usize>, Option<(usize, usize)>),
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Certificate, RobustError> {
    let clock = Instant::now();
    let samples = samples.unwrap_or(set.certificate.samples);
    let corner_points = corners(set);
    let sample_points: Vec<Point> =
        latin_hypercube(set.uncertain.len(), samples, set.certificate.seed)
            .into_iter()
            .map(|row| row.into_iter().map(Some).collect())
            .collect();
    let ours = |i: &usize| shard.is_none_or(|(k, n)| i % n == k - 1);
    let indexed = |from: usize, points: &[Point]| -> Vec<(usize, Point)> {
        (from..)
            .zip(points.iter().cloned())
            .filter(|(i, _)| ours(i))
            .collect()
    };
    let batches = [
        (indexed(0, &corner_points), true),
        (indexed(corner_points.len(), &sample_points), false),
    ];
    let total = batches[0].0.len() + batches[1].0.len();
    let mut runs = Vec::with_capacity(total);
    for (points, corner) in &batches {
        for chunk in points.chunks(64) {
            let chunk: Vec<(usize, &Point)> = chunk.iter().map(|(i, p)| (*i, p)).collect();
            runs.extend(run_points(set, d, &chunk, *corner)?);
            progress(runs.len().min(total), total);
        }
    }
    Ok(Certificate {
        label: label.into(),
        design: *d,
        closed_form: evaluate_closed_form(set, d),
        corners: corner_points.len(),
        samples,
        worst: worst_of(&runs),
        runs,
        certified: samples >= CERTIFICATE_SAMPLES,
        seed: set.certificate.seed,
        shard,
        wall_time_s: clock.elapsed().as_secs_f64(),
    })
}

/// Each requirement's worst case over `runs`, in the requirements' order.
fn worst_of(runs: &[RunPoint]) -> Vec<Worst> {
    let mut worst = Vec::new();
    for r in runs {
        for &m in &r.margins {
            keep_worst(&mut worst, m, &r.point, true);
        }
    }
    worst.sort_by_key(|w| w.requirement);
    worst
}

impl Certificate {
    /// The certificate of every shard's runs together: the shards must be of one design, label,
    /// seed and sample, each of `1..=n` exactly once. The runs in their places, each
    /// requirement's worst over all of them, the wall time summed.
    pub fn merge(parts: Vec<Certificate>) -> Result<Certificate, String> {
        let first = parts.first().ok_or("no shard to merge")?.clone();
        let n = first.shard.map_or(1, |s| s.1);
        let mut seen = vec![false; n];
        let mut runs = Vec::new();
        let mut wall = 0.0;
        for p in parts {
            let same = p.design == first.design
                && p.label == first.label
                && p.seed == first.seed
                && (p.samples, p.corners) == (first.samples, first.corners);
            if !same {
                return Err(format!(
                    "the {} shards are not of one design, seed and sample",
                    first.label
                ));
            }
            let (k, m) = p.shard.ok_or("a whole certificate is not a shard")?;
            if m != n || k == 0 || k > n || std::mem::replace(&mut seen[k - 1], true) {
                return Err(format!(
                    "shard {k}/{m} does not fit shards 1..={n} once each"
                ));
            }
            wall += p.wall_time_s;
            runs.extend(p.runs);
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(format!("shard {}/{n} is missing", k + 1));
        }
        runs.sort_by_key(|r| (r.index, r.noise_seed));
        Ok(Certificate {
            worst: worst_of(&runs),
            runs,
            shard: None,
            wall_time_s: wall,
            ..first
        })
    }
}
