//! Maximum inscribed sphere per seed on dense scans (many points across a cable, good normals): for a
//! seed surface point, the local cable axis direction is the
//! direction the surrounding normals are all perpendicular to (smallest eigenvector of the normal
//! tensor); in the cross-section plane normal to it, the inscribed circle tangent to the surface at
//! the seed (centre = seed + R·normal) is found by a curvature vote of the neighbours and refined by a
//! robust geometric circle fit. Its centre is the medial (axis) point of the seed, its radius the
//! local cable radius. Seeds whose neighbourhood is not a tube of plausible radius (planes of
//! brackets and boxes, box edges, thin rungs, buckets, mist) give nothing.

use super::fit::{arc_stats_dirs, AxisPoint};
use super::geom::*;
use crate::cloud::SpatialIndex;
use crate::deadline::Deadline;
use rayon::prelude::*;

/// Parameters of the per-seed fits (all lengths in metres).
#[derive(Debug, Clone, Copy)]
pub struct DenseParams {
    pub rho: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Surface noise scale (RMS), from the measured local thickness.
    pub eps: f64,
}

/// Fits every seed in parallel; returns the accepted medial points in seed order. Seeds are
/// skipped once `deadline` has passed (the caller checks it).
pub fn axis_points(
    pts: &[V3],
    nrm: &[(V3, f64)],
    index: &SpatialIndex,
    seeds: &[usize],
    fp: &DenseParams,
    deadline: &Deadline,
) -> Vec<AxisPoint> {
    seeds
        .par_iter()
        .filter_map(|&s| {
            if deadline.expired() {
                return None;
            }
            let first = fit_seed(pts, nrm, index, s, fp.rho, fp)?;
            if first.r > 1.2 * fp.rho {
                // Wide cable: refit over a neighbourhood matched to its radius.
                let rho2 = (1.1 * first.r).min(2.0 * fp.rho).max(fp.rho);
                return fit_seed(pts, nrm, index, s, rho2, fp).or(Some(first));
            }
            Some(first)
        })
        .collect()
}

fn fit_seed(
    pts: &[V3],
    nrm: &[(V3, f64)],
    index: &SpatialIndex,
    s: usize,
    rho: f64,
    fp: &DenseParams,
) -> Option<AxisPoint> {
    let ps = pts[s];
    let ns = nrm[s].0;
    if norm(ns) < 0.5 {
        return None;
    }
    let nb = index.within(&ps, rho);
    if nb.len() < 10 {
        return None;
    }
    // Axis direction: the normals of a tube all lie in the cross-section plane.
    let mut t = Cov::default();
    for &j in &nb {
        let n = nrm[j].0;
        if norm(n) > 0.5 {
            t.add(n, 1.0);
        }
    }
    let (vals, vecs) = sym_eigen(t.raw());
    if vals[1] < 0.02 || vals[2] > 0.5 * vals[1] {
        return None; // flat (one normal direction) or blob (normals in every direction)
    }
    let d = vecs[2];
    let (u, v) = basis(d);
    let mut n2 = [dot(ns, u), dot(ns, v)];
    let l = n2[0].hypot(n2[1]);
    if l < 0.7 {
        return None;
    }
    n2 = [n2[0] / l, n2[1] / l];
    let q: Vec<[f64; 2]> = nb
        .iter()
        .map(|&j| {
            let w = sub(pts[j], ps);
            [dot(w, u), dot(w, v)]
        })
        .collect();
    // Curvature vote: the circle tangent at the seed with signed curvature k passes through w when
    // k = 2 (n·w) / |w|².
    let kmax = 1.0 / (0.7 * fp.r_min);
    let kmin = 1.0 / (1.3 * fp.r_max);
    let mut ks: Vec<f64> = q
        .iter()
        .filter_map(|w| {
            let l2 = w[0] * w[0] + w[1] * w[1];
            if l2 < (0.4 * rho).powi(2) {
                return None;
            }
            let k = 2.0 * (n2[0] * w[0] + n2[1] * w[1]) / l2;
            (k.abs() <= kmax && k.abs() >= 0.5 * kmin).then_some(k)
        })
        .collect();
    if ks.len() < 6 {
        return None;
    }
    ks.sort_by(f64::total_cmp);
    let width = (8.0 * fp.eps / (rho * rho)).max(0.12 * kmin);
    let mut best = (0usize, 0usize);
    let mut j = 0usize;
    for i in 0..ks.len() {
        while ks[i] - ks[j] > width {
            j += 1;
        }
        if i + 1 - j > best.1 - best.0 {
            best = (j, i + 1);
        }
    }
    let k0 = ks[best.0..best.1].iter().sum::<f64>() / (best.1 - best.0) as f64;
    if k0.abs() < 0.5 * kmin {
        return None;
    }
    let r0 = 1.0 / k0.abs();
    let sign = k0.signum();
    let init = Circle {
        c: [sign * r0 * n2[0], sign * r0 * n2[1]],
        r: r0,
    };
    let clip = (3.0 * fp.eps).max(0.25 * r0);
    let (c1, _, _) = fit_circle_geometric(&q, init, clip, None, 6)?;
    let clip2 = (3.0 * fp.eps).max(0.12 * c1.r);
    let (c, rms, n_in) = fit_circle_geometric(&q, c1, clip2, None, 6)?;
    if c.r < 0.7 * fp.r_min || c.r > 1.3 * fp.r_max {
        return None;
    }
    // The seed itself must lie on the circle, the fit must be tight and cover a real arc.
    let seed_res = (c.c[0].hypot(c.c[1]) - c.r).abs();
    if seed_res > clip2 || rms > (1.6 * fp.eps).max(0.06 * c.r) || n_in < 8 || 2 * n_in < nb.len() {
        return None;
    }
    let mut dirs = Vec::with_capacity(q.len());
    let mut normal_dirs = Vec::with_capacity(q.len());
    for (w, &j) in q.iter().zip(&nb) {
        if (((w[0] - c.c[0]).powi(2) + (w[1] - c.c[1]).powi(2)).sqrt() - c.r).abs() >= clip2 {
            continue;
        }
        dirs.push([w[0] - c.c[0], w[1] - c.c[1]]);
        // The surface normal, oriented away from the centre: radial on a tube; on a sharp edge
        // fitted by a circle the normals bunch at the two face directions instead.
        let n = nrm[j].0;
        let (mut a, mut b) = (dot(n, u), dot(n, v));
        if a * (w[0] - c.c[0]) + b * (w[1] - c.c[1]) < 0.0 {
            a = -a;
            b = -b;
        }
        normal_dirs.push([a, b]);
    }
    let (span, hole) = arc_stats_dirs(&dirs);
    if span < 0.9 || hole > 0.35 * span {
        return None;
    }
    let (nspan, nhole) = arc_stats_dirs(&normal_dirs);
    if nspan < 0.6 * span || nhole > 0.3 * nspan {
        return None;
    }
    Some(AxisPoint {
        p: add(ps, add(scale(u, c.c[0]), scale(v, c.c[1]))),
        d,
        r: c.r,
        support: n_in,
    })
}
