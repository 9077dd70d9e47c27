//! Cable accuracy against ground truth (used by the tests and by `wellbim eval`).
//!
//! - coverage: per true cable, the fraction of its length (sampled every 1 cm, gaps included) within
//!   max(2 cm, radius) of some reconstructed centreline;
//! - centreline error: per true cable, the median distance of its samples outside the gaps to its
//!   matched reconstructed centreline (the one covering most of it);
//! - radius error: |reconstructed − true| radius of the matched cable;
//! - count: reconstructed vs true number of cables;
//! - ghost fraction: the fraction of reconstructed centreline length farther than 3 cm from every
//!   true centreline.

use crate::pipeline::types::Cable;
use crate::sample::truth::TruthCable;
use crate::skeleton::geom::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrueCableScore {
    pub id: String,
    pub true_radius: f64,
    pub length: f64,
    pub coverage: f64,
    /// Index into the reconstructed cables of the best match, if any covers it.
    pub matched: Option<usize>,
    /// How many reconstructed cables cover ≥ 10 % of this one (1 is right; 2+ means it was split).
    pub pieces: usize,
    pub median_error: f64,
    pub radius_error: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CableMetrics {
    pub true_count: usize,
    pub found_count: usize,
    pub cables: Vec<TrueCableScore>,
    pub min_coverage: f64,
    /// Median over all true-cable samples (outside gaps) of the distance to the matched cable.
    pub median_error: f64,
    pub max_radius_error: f64,
    pub ghost_fraction: f64,
}

fn dist_to_polyline(p: V3, pl: &[V3]) -> f64 {
    match pl.len() {
        0 => f64::INFINITY,
        1 => dist(p, pl[0]),
        _ => pl
            .windows(2)
            .map(|w| point_segment(p, w[0], w[1]).0)
            .fold(f64::INFINITY, f64::min),
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Scores reconstructed cables against the truth.
pub fn cable_metrics(found: &[Cable], truth: &[TruthCable]) -> CableMetrics {
    let mut all_err = Vec::new();
    let mut scores = Vec::new();
    for t in truth {
        let samples = resample(&t.centerline, 0.01);
        let mut cum = vec![0.0];
        for w in samples.windows(2) {
            cum.push(cum[cum.len() - 1] + dist(w[0], w[1]));
        }
        let tol = t.radius.max(0.02);
        let d: Vec<Vec<f64>> = samples
            .iter()
            .map(|p| {
                found
                    .iter()
                    .map(|f| dist_to_polyline(*p, &f.centerline))
                    .collect()
            })
            .collect();
        let n = samples.len().max(1);
        let covered = d.iter().filter(|row| row.iter().any(|x| *x <= tol)).count();
        let per_found: Vec<usize> = (0..found.len())
            .map(|k| d.iter().filter(|row| row[k] <= tol).count())
            .collect();
        let matched = per_found
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .max_by_key(|(_, c)| **c)
            .map(|(k, _)| k);
        let pieces = per_found.iter().filter(|c| **c * 10 >= n).count();
        let (median_error, radius_error) = match matched {
            Some(k) => {
                let mut e: Vec<f64> = d
                    .iter()
                    .zip(&cum)
                    .filter(|(_, s)| !t.gaps.iter().any(|g| **s >= g[0] && **s <= g[1]))
                    .map(|(row, _)| row[k])
                    .filter(|x| *x <= tol)
                    .collect();
                all_err.extend_from_slice(&e);
                (median(&mut e), (found[k].radius - t.radius).abs())
            }
            None => (f64::INFINITY, f64::INFINITY),
        };
        scores.push(TrueCableScore {
            id: t.id.clone(),
            true_radius: t.radius,
            length: polyline_length(&t.centerline),
            coverage: covered as f64 / n as f64,
            matched,
            pieces,
            median_error,
            radius_error,
        });
    }
    let mut ghost = 0.0;
    let mut total = 0.0;
    for f in found {
        let s = resample(&f.centerline, 0.01);
        for w in s.windows(2) {
            let l = dist(w[0], w[1]);
            let m = lerp(w[0], w[1], 0.5);
            total += l;
            if truth.iter().all(|t| dist_to_polyline(m, &t.centerline) > 0.03) {
                ghost += l;
            }
        }
    }
    CableMetrics {
        true_count: truth.len(),
        found_count: found.len(),
        min_coverage: scores.iter().map(|s| s.coverage).fold(1.0, f64::min),
        median_error: median(&mut all_err),
        max_radius_error: scores.iter().map(|s| s.radius_error).fold(0.0, f64::max),
        ghost_fraction: if total > 0.0 { ghost / total } else { 0.0 },
        cables: scores,
    }
}

impl CableMetrics {
    /// A plain-text table of the scores.
    pub fn table(&self) -> String {
        let mut s = format!(
            "true {} found {}  min coverage {:.3}  median error {:.1} mm  max radius error {:.1} mm  ghosts {:.3}\n",
            self.true_count,
            self.found_count,
            self.min_coverage,
            self.median_error * 1000.0,
            self.max_radius_error * 1000.0,
            self.ghost_fraction
        );
        for c in &self.cables {
            s.push_str(&format!(
                "  {:>4} r={:.1}mm len={:.2}m cov={:.3} pieces={} med={:.1}mm dr={:.1}mm\n",
                c.id,
                c.true_radius * 1000.0,
                c.length,
                c.coverage,
                c.pieces,
                c.median_error * 1000.0,
                c.radius_error * 1000.0
            ));
        }
        s
    }
}

/// How much of a true cable the scan actually saw: the fraction of its length (1 cm samples, gaps
/// included) with one of its own surface points within `radius + 2 cm` of the axis, and the longest
/// unseen stretch (metres). No method can cover what was never scanned (a cable hidden behind its
/// touching partner, or outside the scanner's field of view), so this is the ceiling of `coverage`.
pub fn observed_fraction(truth: &TruthCable, own_points: &[V3]) -> (f64, f64) {
    let samples = resample(&truth.centerline, 0.01);
    if own_points.is_empty() || samples.is_empty() {
        return (0.0, polyline_length(&truth.centerline));
    }
    let idx = crate::cloud::SpatialIndex::new(own_points);
    let tol = truth.radius + 0.02;
    let (mut hit, mut run, mut longest) = (0usize, 0.0f64, 0.0f64);
    for p in &samples {
        if idx.nearest_one(p).is_some_and(|(_, d)| d < tol) {
            hit += 1;
            run = 0.0;
        } else {
            run += 0.01;
            longest = longest.max(run);
        }
    }
    (hit as f64 / samples.len() as f64, longest)
}
