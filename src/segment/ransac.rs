//! RANSAC plane fitting (seeded, repeatable) with least-squares refinement.

use super::linalg::{covariance, cross, dot, eigenvalues, eigenvector, norm2};
use super::normals::LocalSurface;
use crate::rng::Rng;
use rayon::prelude::*;

/// A plane `normal · p + d = 0` with a unit normal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    pub normal: [f64; 3],
    pub d: f64,
}

impl Plane {
    /// The plane through `c` with normal `n` (normalised here).
    pub fn through(c: [f64; 3], n: [f64; 3]) -> Option<Plane> {
        let l = norm2(n).sqrt();
        if l.is_nan() || l <= 1e-12 {
            return None;
        }
        let n = [n[0] / l, n[1] / l, n[2] / l];
        Some(Plane {
            normal: n,
            d: -dot(n, c),
        })
    }

    pub fn signed_distance(&self, p: &[f64; 3]) -> f64 {
        dot(self.normal, *p) + self.d
    }

    /// Height of the plane above (x, y); NaN-free only for non-vertical planes.
    pub fn z_at(&self, x: f64, y: f64) -> f64 {
        -(self.normal[0] * x + self.normal[1] * y + self.d) / self.normal[2]
    }
}

/// Which planes a search accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    Any,
    /// Normal within `max_angle` (radians) of +z or −z: floors and ceilings.
    Horizontal {
        max_angle: f64,
    },
    /// Normal within `max_angle` of the xy plane: walls.
    Vertical {
        max_angle: f64,
    },
}

impl Orientation {
    fn accepts(&self, n: [f64; 3]) -> bool {
        match *self {
            Orientation::Any => true,
            Orientation::Horizontal { max_angle } => n[2].abs() >= max_angle.cos(),
            Orientation::Vertical { max_angle } => n[2].abs() <= max_angle.sin(),
        }
    }
}

/// Options of [`fit_plane`].
#[derive(Debug, Clone, PartialEq)]
pub struct RansacOptions {
    /// Hypotheses drawn.
    pub iterations: usize,
    /// Inlier distance (metres).
    pub threshold: f64,
    /// Hypotheses are scored on at most this many candidates (a fixed seeded subset).
    pub max_eval: usize,
    /// Least-squares refinement rounds (refit on inliers, recollect inliers).
    pub refine_rounds: usize,
    /// When normals are given, an inlier's normal must be within this angle (radians) of the plane's.
    pub normal_angle: f64,
    pub seed: u64,
}

impl Default for RansacOptions {
    fn default() -> Self {
        RansacOptions {
            iterations: 250,
            threshold: 0.015,
            max_eval: 3000,
            refine_rounds: 3,
            normal_angle: 25f64.to_radians(),
            seed: 0x3A11,
        }
    }
}

/// A fitted plane and its inliers among the candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneFit {
    pub plane: Plane,
    /// Indices (into the point slice) of the inliers.
    pub inliers: Vec<usize>,
    /// Root-mean-square distance of the inliers to the plane.
    pub rms: f64,
}

fn normal_ok(normals: Option<&[LocalSurface]>, i: usize, plane_n: [f64; 3], cos_min: f64) -> bool {
    match normals {
        Some(ns) => dot(ns[i].normal, plane_n).abs() >= cos_min,
        None => true,
    }
}

/// The best plane of the given orientation through the `candidates` of `points` by RANSAC, refined by
/// least squares (PCA of the inliers). `None` when fewer than 3 candidates or no hypothesis fits.
pub fn fit_plane(
    points: &[[f64; 3]],
    candidates: &[usize],
    normals: Option<&[LocalSurface]>,
    orientation: Orientation,
    opts: &RansacOptions,
) -> Option<PlaneFit> {
    if candidates.len() < 3 {
        return None;
    }
    let mut rng = Rng::new(opts.seed);
    let eval: Vec<usize> = if candidates.len() <= opts.max_eval {
        candidates.to_vec()
    } else {
        (0..opts.max_eval)
            .map(|_| candidates[rng.below(candidates.len())])
            .collect()
    };
    let cos_min = opts.normal_angle.cos();
    let t = opts.threshold;
    // Draw all hypotheses first (sequential RNG → repeatable), score them in parallel.
    let mut hyps: Vec<Plane> = Vec::with_capacity(opts.iterations);
    let mut picks = Vec::with_capacity(3);
    let mut tries = 0;
    while hyps.len() < opts.iterations && tries < opts.iterations * 20 {
        tries += 1;
        rng.sample_distinct(candidates.len(), 3, &mut picks);
        let (a, b, c) = (
            points[candidates[picks[0]]],
            points[candidates[picks[1]]],
            points[candidates[picks[2]]],
        );
        let n = cross(
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let Some(pl) = Plane::through(a, n) else { continue };
        if orientation.accepts(pl.normal) {
            hyps.push(pl);
        }
    }
    // The evaluation subset gathered once into contiguous arrays: every hypothesis scans it, and
    // scattered reads through `eval` indices cost more than the arithmetic.
    let eval_pts: Vec<[f64; 3]> = eval.iter().map(|&i| points[i]).collect();
    let eval_normals: Option<Vec<[f64; 3]>> = normals.map(|ns| eval.iter().map(|&i| ns[i].normal).collect());
    let count = |pl: &Plane, pts: &[[f64; 3]], ns: &Option<Vec<[f64; 3]>>| -> usize {
        match ns {
            Some(ns) => pts
                .iter()
                .zip(ns)
                .filter(|(p, n)| pl.signed_distance(p).abs() <= t && dot(**n, pl.normal).abs() >= cos_min)
                .count(),
            None => pts.iter().filter(|p| pl.signed_distance(p).abs() <= t).count(),
        }
    };
    // Preemptive scoring: every hypothesis is counted on PREVIEW evaluation points spread evenly
    // through the subset, and only the best tenth on all of them. The count on 500 points has a
    // sampling error of about ±11, far below the gap between a chamber's planes and a wrong
    // hypothesis.
    const PREVIEW: usize = 500;
    let finalists: Vec<usize> = if eval_pts.len() > 2 * PREVIEW && hyps.len() > 20 {
        let stride = eval_pts.len() / PREVIEW;
        let pv_pts: Vec<[f64; 3]> = eval_pts.iter().step_by(stride).copied().collect();
        let pv_ns: Option<Vec<[f64; 3]>> = eval_normals
            .as_ref()
            .map(|ns| ns.iter().step_by(stride).copied().collect());
        let mut pre: Vec<(usize, usize)> = hyps
            .par_iter()
            .enumerate()
            .map(|(h, pl)| (count(pl, &pv_pts, &pv_ns), h))
            .collect();
        pre.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let keep = (hyps.len() / 10).max(10);
        let mut f: Vec<usize> = pre[..keep.min(pre.len())].iter().map(|x| x.1).collect();
        f.sort_unstable();
        f
    } else {
        (0..hyps.len()).collect()
    };
    let scored: Vec<(usize, usize)> = finalists
        .par_iter()
        .map(|&h| (count(&hyps[h], &eval_pts, &eval_normals), h))
        .collect();
    // Highest count; the earliest hypothesis on ties.
    let &(best_count, best_h) = scored.iter().max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))?;
    if best_count < 3 {
        return None;
    }
    let mut plane = hyps[best_h];
    let collect = |pl: &Plane| -> Vec<usize> {
        candidates
            .iter()
            .copied()
            .filter(|&i| {
                pl.signed_distance(&points[i]).abs() <= t && normal_ok(normals, i, pl.normal, cos_min)
            })
            .collect()
    };
    let mut inliers = collect(&plane);
    for _ in 0..opts.refine_rounds {
        let Some(refined) = least_squares_plane(points, &inliers) else {
            break;
        };
        if !orientation.accepts(refined.normal) {
            break;
        }
        let next = collect(&refined);
        if next.len() < 3 {
            break;
        }
        plane = refined;
        let same = next == inliers;
        inliers = next;
        if same {
            break;
        }
    }
    let rms = (inliers
        .iter()
        .map(|&i| plane.signed_distance(&points[i]).powi(2))
        .sum::<f64>()
        / inliers.len().max(1) as f64)
        .sqrt();
    Some(PlaneFit { plane, inliers, rms })
}

/// The total-least-squares plane of the points at `idx` (PCA: normal = smallest eigenvector).
pub fn least_squares_plane(points: &[[f64; 3]], idx: &[usize]) -> Option<Plane> {
    if idx.len() < 3 {
        return None;
    }
    let (c, m) = covariance(idx.iter().map(|&i| points[i]))?;
    let l = eigenvalues(&m);
    if l[1] <= 1e-18 {
        return None; // collinear
    }
    let mut n = eigenvector(&m, l[0]);
    if n[2] < 0.0 {
        n = [-n[0], -n[1], -n[2]];
    }
    Plane::through(c, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_tilted_plane_among_outliers_repeatably() {
        let mut rng = Rng::new(5);
        let truth = Plane::through([0.0, 0.0, 1.0], [0.02, -0.01, 1.0]).unwrap();
        let mut pts = Vec::new();
        for _ in 0..4000 {
            let (x, y) = (rng.range(-2.0, 2.0), rng.range(-1.0, 1.0));
            pts.push([x, y, truth.z_at(x, y) + rng.gauss(0.0, 0.003)]);
        }
        for _ in 0..2000 {
            pts.push([rng.range(-2.0, 2.0), rng.range(-1.0, 1.0), rng.range(0.0, 3.0)]);
        }
        let cand: Vec<usize> = (0..pts.len()).collect();
        let o = Orientation::Horizontal {
            max_angle: 10f64.to_radians(),
        };
        let f = fit_plane(&pts, &cand, None, o, &RansacOptions::default()).unwrap();
        let g = fit_plane(&pts, &cand, None, o, &RansacOptions::default()).unwrap();
        assert_eq!(f, g, "same seed, same plane");
        assert!(dot(f.plane.normal, truth.normal) > 0.99999);
        assert!(
            (f.plane.z_at(0.0, 0.0) - 1.0).abs() < 0.001,
            "{}",
            f.plane.z_at(0.0, 0.0)
        );
        let true_in = f.inliers.iter().filter(|&&i| i < 4000).count();
        assert!(true_in > 3950, "{true_in}");
        assert!(f.rms < 0.005);
        // A vertical-only search finds no horizontal plane.
        let v = fit_plane(
            &pts[..4000],
            &(0..4000).collect::<Vec<_>>(),
            None,
            Orientation::Vertical {
                max_angle: 10f64.to_radians(),
            },
            &RansacOptions::default(),
        );
        assert!(v.is_none_or(|v| v.inliers.len() < 200));
    }
}
