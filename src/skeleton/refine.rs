//! Cross-section refinement: every surface point is given to the cable whose tube surface it lies on
//! (smallest | distance to axis − radius |), so a cable lying against another only sees its own
//! points. At every centreline vertex the owned points of a short slab are projected on the plane
//! normal to the local direction and a geometric circle is fitted to that partial (one-sided) arc:
//! first free (local radius), then with the cable's robust radius fixed (the centre of a partial arc
//! is much better determined when the radius is known). The centre puts the vertex on the true axis.

use super::fit::arc_stats_dirs;
use super::geom::*;
use super::trace::{bridge_points, end_tangent, RawCable};
use crate::cloud::SpatialIndex;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy)]
pub struct RefineParams {
    pub step: f64,
    pub eps: f64,
    pub r_min: f64,
    pub r_max: f64,
    pub passes: usize,
}

/// A refined cable: centreline on the axis, robust radius, and how much of it is backed by fits.
#[derive(Debug, Clone)]
pub struct Refined {
    pub pts: Vec<V3>,
    pub radius: f64,
    /// Fraction of the vertices with an accepted cross-section fit.
    pub fitted_fraction: f64,
    /// Number of surface points owned.
    pub support: usize,
}

impl Refined {
    /// The cable as input to another refinement (every vertex counted as measured).
    pub fn to_raw(&self) -> RawCable {
        RawCable {
            measured: vec![true; self.pts.len()],
            pts: self.pts.clone(),
            radius: self.radius,
        }
    }

    /// The first and the last vertex, each with its outward unit tangent over the last 0.2 m (the
    /// ends that joining and growth compare). The cable has at least one vertex.
    pub fn ends(&self) -> [(V3, V3); 2] {
        [
            (self.pts[0], end_tangent(&self.pts, true, 0.2)),
            (self.pts[self.pts.len() - 1], end_tangent(&self.pts, false, 0.2)),
        ]
    }
}

struct Work {
    pts: Vec<V3>,
    measured: Vec<bool>,
    radius: f64,
}

fn resample_flags(raw: &RawCable, step: f64) -> Work {
    let mut cum = vec![0.0];
    for w in raw.pts.windows(2) {
        cum.push(cum[cum.len() - 1] + dist(w[0], w[1]));
    }
    let pts = resample(&raw.pts, step);
    let mut measured = Vec::with_capacity(pts.len());
    let total = cum[cum.len() - 1];
    let n = pts.len();
    for k in 0..n {
        let s = if n > 1 {
            total * k as f64 / (n - 1) as f64
        } else {
            0.0
        };
        let i = match cum.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(raw.pts.len().saturating_sub(1));
        let j = (i + 1).min(raw.pts.len() - 1);
        measured.push(raw.measured[i] && raw.measured[j]);
    }
    Work {
        pts,
        measured,
        radius: raw.radius,
    }
}

fn smooth(pts: &[V3], keep: &[bool], half: usize) -> Vec<V3> {
    let n = pts.len();
    (0..n)
        .map(|k| {
            if !keep[k] || k < half || k + half >= n {
                return pts[k];
            }
            let mut s = [0.0; 3];
            for p in &pts[k - half..=k + half] {
                s = add(s, *p);
            }
            scale(s, 1.0 / (2 * half + 1) as f64)
        })
        .collect()
}

fn tangent(pts: &[V3], k: usize) -> V3 {
    central_tangent(pts, k).unwrap_or([1.0, 0.0, 0.0])
}

/// The unit direction of a polyline at vertex `k`, from two vertices before it to two after (fewer
/// at the ends); `None` when those coincide.
pub(super) fn central_tangent(pts: &[V3], k: usize) -> Option<V3> {
    let n = pts.len();
    unit(sub(pts[(k + 2).min(n - 1)], pts[k.saturating_sub(2)]))
}

/// Owner of each surface point: (cable, nearest vertex) when it lies on some cable's tube surface
/// (the cable with the smallest |axis distance − radius| wins).
fn ownership(works: &[Work], pts: &[V3], index: &SpatialIndex, eps: f64) -> Vec<Option<(u32, u32)>> {
    let cands: Vec<Vec<(u32, f64, u32, u32)>> = works
        .par_iter()
        .enumerate()
        .map(|(c, w)| {
            let r = w.radius;
            let reach = 1.6 * r + 3.0 * eps;
            let tol = (3.0 * eps).max(0.35 * r);
            let n = w.pts.len();
            let mut out = Vec::new();
            for k in 0..n {
                let lo = k.saturating_sub(1);
                let hi = (k + 1).min(n - 1);
                for i in index.within(&w.pts[k], reach) {
                    let p = pts[i];
                    let mut d = f64::INFINITY;
                    for s in lo..hi {
                        d = d.min(point_segment(p, w.pts[s], w.pts[s + 1]).0);
                    }
                    if lo == hi {
                        d = dist(p, w.pts[k]);
                    }
                    let res = (d - r).abs();
                    if res <= tol {
                        let score = res + 0.05 * dist(p, w.pts[k]);
                        out.push((i as u32, score, c as u32, k as u32));
                    }
                }
            }
            out
        })
        .collect();
    let mut best: Vec<Option<(f64, u32, u32)>> = vec![None; pts.len()];
    for list in &cands {
        for &(i, score, c, k) in list {
            let b = &mut best[i as usize];
            if b.is_none_or(|b| score < b.0) {
                *b = Some((score, c, k));
            }
        }
    }
    best.into_iter().map(|b| b.map(|b| (b.1, b.2))).collect()
}

/// Refines every cable.
pub fn refine(raw: &[RawCable], pts: &[V3], index: &SpatialIndex, rp: &RefineParams) -> Vec<Refined> {
    let mut works: Vec<Work> = raw
        .iter()
        .map(|r| {
            let mut w = resample_flags(r, rp.step);
            w.pts = smooth(&w.pts, &w.measured, 2);
            w
        })
        .collect();
    let mut fitted_frac = vec![0.0; works.len()];
    let mut support = vec![0usize; works.len()];
    for _pass in 0..rp.passes.max(1) {
        let owner = ownership(&works, pts, index, rp.eps);
        // Owned points per cable and vertex.
        let mut per: Vec<Vec<Vec<usize>>> = works.iter().map(|w| vec![Vec::new(); w.pts.len()]).collect();
        for (i, o) in owner.iter().enumerate() {
            if let Some((c, k)) = o {
                per[*c as usize][*k as usize].push(i);
            }
        }
        let results: Vec<(Work, f64, usize)> = works
            .par_iter()
            .zip(per.par_iter())
            .map(|(w, per_v)| refine_one(w, per_v, pts, rp))
            .collect();
        for (c, (w, f, s)) in results.into_iter().enumerate() {
            works[c] = w;
            fitted_frac[c] = f;
            support[c] = s;
        }
    }
    works
        .into_iter()
        .enumerate()
        .map(|(c, w)| Refined {
            pts: w.pts,
            radius: w.radius,
            fitted_fraction: fitted_frac[c],
            support: support[c],
        })
        .collect()
}

fn refine_one(w: &Work, per_v: &[Vec<usize>], pts: &[V3], rp: &RefineParams) -> (Work, f64, usize) {
    let n = w.pts.len();
    let half_min = (0.6 * w.radius).max(0.02);
    let support: usize = per_v.iter().map(|v| v.len()).sum();
    // Cross-sections: a slab around each vertex, widened on sparse scans until it holds enough
    // points (up to ±15 cm).
    let sections: Vec<(V3, V3, V3, Vec<[f64; 2]>)> = (0..n)
        .map(|k| {
            let t = tangent(&w.pts, k);
            let (u, v) = basis(t);
            let o = w.pts[k];
            let mut m = ((half_min / rp.step).ceil() as usize).max(1);
            let count = |m: usize| -> usize {
                per_v[k.saturating_sub(m)..(k + m + 1).min(n)]
                    .iter()
                    .map(|l| l.len())
                    .sum()
            };
            while count(m) < 14 && (m as f64) * rp.step < 0.15 {
                m += 1;
            }
            let half_w = m as f64 * rp.step;
            let mut q = Vec::new();
            for list in &per_v[k.saturating_sub(m)..(k + m + 1).min(n)] {
                for &i in list {
                    let d = sub(pts[i], o);
                    if dot(d, t).abs() <= half_w {
                        q.push([dot(d, u), dot(d, v)]);
                    }
                }
            }
            (o, u, v, q)
        })
        .collect();
    let clip = |r: f64| (3.0 * rp.eps).max(0.25 * r);
    let good_arc = |q: &[[f64; 2]], c: &Circle, cl: f64| {
        let dirs: Vec<[f64; 2]> = q
            .iter()
            .filter(|p| (norm2d(p[0] - c.c[0], p[1] - c.c[1]) - c.r).abs() < cl)
            .map(|p| [p[0] - c.c[0], p[1] - c.c[1]])
            .collect();
        let (span, hole) = arc_stats_dirs(&dirs);
        span >= 1.0 && hole <= 0.3 * span
    };
    // Free fits: local radius.
    let free: Vec<Option<(Circle, usize)>> = sections
        .iter()
        .map(|(_, _, _, q)| {
            if q.len() < 8 {
                return None;
            }
            let init = Circle {
                c: [0.0, 0.0],
                r: w.radius,
            };
            // Centre first with the prior radius, then radius and centre free within a tight
            // band: a wide band lets the points of a touching partner near the crease pull the
            // circle out to the pair's envelope.
            let (c0, _, _) = fit_circle_geometric(q, init, clip(w.radius), Some(w.radius), 10)?;
            let (c, _, n_in) = fit_circle_geometric(q, c0, 1.5 * rp.eps, None, 10)?;
            let ok = c.r >= 0.6 * rp.r_min
                && c.r <= 1.4 * rp.r_max
                && c.c[0].hypot(c.c[1]) < 0.8 * w.radius.max(c.r)
                && n_in >= 8
                && good_arc(q, &c, clip(c.r));
            ok.then_some((c, n_in))
        })
        .collect();
    let mut rs: Vec<(f64, usize)> = free.iter().flatten().map(|(c, n)| (c.r, *n)).collect();
    let radius = if rs.is_empty() {
        w.radius
    } else {
        rs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: usize = rs.iter().map(|x| x.1).sum();
        let mut acc = 0;
        let mut med = rs[0].0;
        for (r, c) in &rs {
            acc += c;
            med = *r;
            if 2 * acc >= total {
                break;
            }
        }
        med
    };
    // Start of a fixed-radius centre fit at section k: the free circle's centre where there is one.
    let start = |k: usize, r: f64| Circle {
        c: free[k].map_or([0.0, 0.0], |(c, _)| c.c),
        r,
    };
    // A slab over a touching pair gives free circles enveloping both cables' visible arcs, all
    // alike, so their median is the envelope's radius, not this cable's. When the median moved
    // away from the prior (the medial fits' radius on the first pass), keep whichever radius
    // explains the cross-sections better by a truncated squared residual (MSAC, band eps): the
    // envelope lies a few millimetres off both arcs, the right circle on one arc within the noise.
    let radius = if (radius - w.radius).abs() > (0.003f64).max(0.08 * w.radius) {
        let cost = |r: f64| -> f64 {
            let c2 = rp.eps * rp.eps;
            sections
                .iter()
                .enumerate()
                .map(|(k, (_, _, _, q))| {
                    if q.len() < 8 {
                        return 0.0;
                    }
                    let init = start(k, r);
                    let c = fit_circle_geometric(q, init, clip(r), Some(r), 10)
                        .map(|f| f.0)
                        .unwrap_or(init);
                    q.iter()
                        .map(|p| {
                            let e = norm2d(p[0] - c.c[0], p[1] - c.c[1]) - r;
                            (e * e).min(c2)
                        })
                        .sum::<f64>()
                })
                .sum()
        };
        if cost(w.radius) <= cost(radius) {
            w.radius
        } else {
            radius
        }
    } else {
        radius
    };
    // Centre fits with the robust radius.
    let centres: Vec<Option<V3>> = sections
        .iter()
        .enumerate()
        .map(|(k, (o, u, v, q))| {
            if q.len() < 8 {
                return None;
            }
            let (c, _, n_in) = fit_circle_geometric(q, start(k, radius), clip(radius), Some(radius), 10)?;
            if n_in < 8 || c.c[0].hypot(c.c[1]) > 0.8 * radius || !good_arc(q, &c, clip(radius)) {
                return None;
            }
            Some(add(*o, add(scale(*u, c.c[0]), scale(*v, c.c[1]))))
        })
        .collect();
    let fitted = centres.iter().filter(|c| c.is_some()).count();
    // Rebuild the polyline: fitted vertices, bridges between them where unfitted runs are.
    let idx: Vec<usize> = (0..n).filter(|&k| centres[k].is_some()).collect();
    if idx.len() < 2 {
        return (
            Work {
                pts: w.pts.clone(),
                measured: w.measured.clone(),
                radius,
            },
            fitted as f64 / n.max(1) as f64,
            support,
        );
    }
    let cpts: Vec<V3> = idx.iter().filter_map(|&k| centres[k]).collect();
    // Robust smoothing of the fitted centres: median of 5 per coordinate then a 3-tap mean.
    let med = median_filter(&cpts, 2);
    let sm: Vec<V3> = (0..med.len())
        .map(|i| {
            if i == 0 || i + 1 == med.len() {
                med[i]
            } else {
                scale(add(add(med[i - 1], scale(med[i], 2.0)), med[i + 1]), 0.25)
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut measured = Vec::new();
    // Leading unfitted vertices are kept (shifted like the first fitted one).
    let shift0 = sub(sm[0], w.pts[idx[0]]);
    for k in 0..idx[0] {
        out.push(add(w.pts[k], shift0));
        measured.push(w.measured[k]);
    }
    for (a, &k) in idx.iter().enumerate() {
        if a > 0 {
            let prev = idx[a - 1];
            if k - prev > 1 {
                let gap = dist(sm[a - 1], sm[a]);
                if gap > 0.06 {
                    let lo = a.saturating_sub(5);
                    let hi = (a + 5).min(sm.len() - 1);
                    let ta = end_tangent(&sm[lo..a], false, 0.1);
                    let tb = end_tangent(&sm[a..=hi], true, 0.1);
                    for p in bridge_points(sm[a - 1], ta, sm[a], tb, rp.step) {
                        out.push(p);
                        measured.push(false);
                    }
                }
            }
        }
        out.push(sm[a]);
        measured.push(true);
    }
    let last = idx[idx.len() - 1];
    let shift1 = sub(sm[sm.len() - 1], w.pts[last]);
    for k in last + 1..n {
        out.push(add(w.pts[k], shift1));
        measured.push(w.measured[k]);
    }
    (
        Work {
            pts: out,
            measured,
            radius,
        },
        fitted as f64 / n.max(1) as f64,
        support,
    )
}

fn median_filter(p: &[V3], half: usize) -> Vec<V3> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half).min(n - 1);
            let mut out = [0.0; 3];
            for (a, o) in out.iter_mut().enumerate() {
                let mut v: Vec<f64> = p[lo..=hi].iter().map(|q| q[a]).collect();
                v.sort_by(f64::total_cmp);
                *o = v[v.len() / 2];
            }
            out
        })
        .collect()
}
