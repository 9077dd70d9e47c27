//! Maximum inscribed sphere per seed: for a seed surface point, the local cable direction is the
//! principal axis of its neighbourhood; in the cross-section plane normal to it, the circle through
//! the seed that most neighbours lie on is found from sampled hypotheses (seed + two neighbours) and
//! refined by a robust geometric fit; the direction is then re-estimated from that circle's inliers
//! only (so a touching neighbour cable does not tilt it) and the fit repeated. The circle's centre is
//! the medial (axis) point of the seed, its radius the local cable radius. No normals are needed,
//! which matters on sparse scans (a few points across a cable). Seeds whose neighbourhood is not a
//! tube of plausible radius (planes, box edges, thin rungs, buckets, mist) give nothing.

use super::geom::*;
use crate::cloud::SpatialIndex;
use crate::deadline::Deadline;
use rayon::prelude::*;

/// A medial point: the centre of the maximal inscribed circle of one seed's cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisPoint {
    pub p: V3,
    /// Unit axis direction (sign arbitrary).
    pub d: V3,
    pub r: f64,
    /// Number of inlier surface points of the fit.
    pub support: usize,
}

/// Parameters of the per-seed fits (all lengths in metres).
#[derive(Debug, Clone, Copy)]
pub struct FitParams {
    /// Neighbourhood radius of a seed (long enough along a cable for its direction).
    pub rho: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Inlier band of the circle fits (about 2.5 × the surface noise).
    pub eps: f64,
    /// Most neighbours used per seed (a deterministic subsample beyond that).
    pub max_neighbours: usize,
    /// Random circle hypotheses per seed.
    pub hypotheses: usize,
}

/// Fits every seed in parallel; returns the accepted medial points in seed order, with the RMS
/// residual of each fit. Seeds are skipped once `deadline` has passed (the caller checks it).
pub fn axis_points(
    pts: &[V3],
    index: &SpatialIndex,
    seeds: &[usize],
    fp: &FitParams,
    deadline: &Deadline,
) -> Vec<(AxisPoint, f64)> {
    seeds
        .par_iter()
        .filter_map(|&s| {
            if deadline.expired() {
                return None;
            }
            fit_seed(pts, index, s, fp)
        })
        .collect()
}

/// The circle through the origin and two points with a radius in `[r_lo, r_hi]`; `None` when they
/// are (nearly) collinear or the radius is outside ([`radius_in`]).
fn circle_through_origin(a: [f64; 2], b: [f64; 2], r_lo: f64, r_hi: f64) -> Option<Circle> {
    // |c|² = |c − a|² and |c|² = |c − b|²  ⇒  2 c·a = |a|², 2 c·b = |b|².
    let det = 2.0 * (a[0] * b[1] - a[1] * b[0]);
    if det.abs() < 1e-12 {
        return None;
    }
    let la = a[0] * a[0] + a[1] * a[1];
    let lb = b[0] * b[0] + b[1] * b[1];
    let cx = (la * b[1] - lb * a[1]) / det;
    let cy = (a[0] * lb - b[0] * la) / det;
    let r = radius_in(cx, cy, r_lo, r_hi)?;
    Some(Circle { c: [cx, cy], r })
}

fn project(pts: &[V3], nb: &[usize], o: V3, u: V3, v: V3) -> Vec<[f64; 2]> {
    nb.iter()
        .map(|&j| {
            let w = sub(pts[j], o);
            [dot(w, u), dot(w, v)]
        })
        .collect()
}

/// Best circle through the seed (the origin) by sampled hypotheses, refined on its inliers.
fn seed_circle(q: &[[f64; 2]], fp: &FitParams, rng: &mut crate::rng::Rng) -> Option<(Circle, f64, usize)> {
    let n = q.len();
    let mut best: Option<(usize, Circle)> = None;
    for _ in 0..fp.hypotheses {
        let a = rng.below(n);
        let b = rng.below(n);
        if a == b {
            continue;
        }
        let Some(c) = circle_through_origin(q[a], q[b], 0.7 * fp.r_min, 1.3 * fp.r_max) else {
            continue;
        };
        // |‖p − c‖ − r| < ε without a square root: (r − ε)² < ‖p − c‖² < (r + ε)².
        let lo = (c.r - fp.eps).max(0.0).powi(2);
        let hi = (c.r + fp.eps).powi(2);
        // Only a count above the best so far matters: stop once the points left cannot reach it.
        let need = best.map_or(0, |(k, _)| k + 1);
        let mut cnt = 0usize;
        for (i, p) in q.iter().enumerate() {
            if cnt + (n - i) < need {
                break;
            }
            let (dx, dy) = (p[0] - c.c[0], p[1] - c.c[1]);
            let d2 = dx * dx + dy * dy;
            cnt += (d2 > lo && d2 < hi) as usize;
        }
        if cnt >= need {
            best = Some((cnt, c));
        }
    }
    let (_, c0) = best?;
    let (c1, _, _) = fit_circle_geometric(q, c0, 2.0 * fp.eps, None, 6)?;
    let out = fit_circle_geometric(q, c1, 1.5 * fp.eps, None, 6)?;
    // One circle laid over two touching cables leaves structured residuals (outside at each
    // cable's crown, inside at the crease): too few sign runs along the arc.
    let mut res: Vec<(f64, f64)> = q
        .iter()
        .filter_map(|p| {
            let (dx, dy) = (p[0] - out.0.c[0], p[1] - out.0.c[1]);
            let e = (dx * dx + dy * dy).sqrt() - out.0.r;
            (e.abs() < 1.5 * fp.eps).then(|| (pseudo_angle(p[0] - out.0.c[0], p[1] - out.0.c[1]), e))
        })
        .collect();
    if res.len() >= 12 {
        res.sort_by(|a, b| a.0.total_cmp(&b.0));
        let runs = 1 + res
            .windows(2)
            .filter(|w| (w[0].1 > 0.0) != (w[1].1 > 0.0))
            .count();
        if 4 * runs < res.len() {
            return None;
        }
    }
    Some(out)
}

/// A strictly increasing function of `dy.atan2(dx)` (values in (−2, 2]) without the arctangent: for
/// ordering points around a circle.
fn pseudo_angle(dx: f64, dy: f64) -> f64 {
    let t = dx / (dx.abs() + dy.abs());
    if dy < 0.0 {
        t - 1.0
    } else {
        1.0 - t
    }
}

fn fit_seed(pts: &[V3], index: &SpatialIndex, s: usize, fp: &FitParams) -> Option<(AxisPoint, f64)> {
    let ps = pts[s];
    let mut nb = index.within(&ps, fp.rho);
    if nb.len() < 8 {
        return None;
    }
    nb.sort_unstable();
    if nb.len() > fp.max_neighbours {
        let step = nb.len() as f64 / fp.max_neighbours as f64;
        nb = (0..fp.max_neighbours)
            .map(|k| nb[(k as f64 * step) as usize])
            .collect();
        if !nb.contains(&s) {
            nb.push(s);
        }
    }
    // Direction: principal axis of the neighbourhood (a cable is long within it).
    let mut cov = Cov::default();
    for &j in &nb {
        cov.add(sub(pts[j], ps), 1.0);
    }
    let (vals, vecs) = sym_eigen(cov.central());
    if vals[0] <= 0.0 || vals[1] > 0.6 * vals[0] {
        return None;
    }
    let mut rng = crate::rng::Rng::stream(0x5eed, s as u64);
    let mut d = vecs[0];
    let mut result = None;
    for round in 0..2 {
        let (u, v) = basis(d);
        let q = project(pts, &nb, ps, u, v);
        let (c, rms, n_in) = seed_circle(&q, fp, &mut rng)?;
        // Inliers as positions in `nb` (and `q`).
        let inl: Vec<usize> = q
            .iter()
            .enumerate()
            .filter(|(_, w)| {
                let (dx, dy) = (w[0] - c.c[0], w[1] - c.c[1]);
                ((dx * dx + dy * dy).sqrt() - c.r).abs() < 1.5 * fp.eps
            })
            .map(|(k, _)| k)
            .collect();
        if round == 0 {
            // Re-estimate the direction from this cable's own points only.
            let mut ci = Cov::default();
            for &k in &inl {
                ci.add(sub(pts[nb[k]], ps), 1.0);
            }
            let n_inl = inl.len();
            result = Some((c, rms, n_in, u, v, q, inl));
            let (vv, ve) = sym_eigen(ci.central());
            if n_inl < 6 || vv[1] > 0.5 * vv[0] {
                break;
            }
            let nd = if dot(ve[0], d) < 0.0 {
                scale(ve[0], -1.0)
            } else {
                ve[0]
            };
            // The same direction (within ~3°): the second round would repeat the first.
            if dot(nd, d) > 0.9986 {
                break;
            }
            d = nd;
        } else {
            result = Some((c, rms, n_in, u, v, q, inl));
        }
    }
    // `q` is the cross-section of the round that gave the circle (same frame `u`, `v`).
    let (c, rms, n_in, u, v, q, inl) = result?;
    if c.r < 0.7 * fp.r_min || c.r > 1.3 * fp.r_max || n_in < 6 || 3 * n_in < nb.len() {
        return None;
    }
    let seed_res = (c.c[0].hypot(c.c[1]) - c.r).abs();
    if seed_res > 1.5 * fp.eps || rms > 0.8 * fp.eps {
        return None;
    }
    let inside = q
        .iter()
        .filter(|w| {
            let (a, b) = (w[0] - c.c[0], w[1] - c.c[1]);
            a * a + b * b < 0.36 * c.r * c.r
        })
        .count();
    if 5 * inside > n_in {
        return None;
    }
    let dirs: Vec<[f64; 2]> = inl
        .iter()
        .map(|&k| [q[k][0] - c.c[0], q[k][1] - c.c[1]])
        .collect();
    let (span, hole) = arc_stats_dirs(&dirs);
    if span < 0.8 || hole > 0.5 * span {
        return None;
    }
    Some((
        AxisPoint {
            p: add(ps, add(scale(u, c.c[0]), scale(v, c.c[1]))),
            d,
            r: c.r,
            support: n_in,
        },
        rms,
    ))
}

/// The angular extent (radians) covered by the directions `dirs` (vectors from a circle's centre;
/// the zero vector counts as angle 0, as `atan2(0, 0)`): 2π minus the largest empty gap, and the
/// largest empty gap inside that extent (a sharp edge fitted by a circle leaves one at the
/// corner). With an arctangent for the two largest gaps only: the directions are ordered by
/// [`pseudo_angle`] and the gaps compared by [`pseudo_turn`], both strictly increasing in the true
/// angle, so the gaps found (up to exact ties) and their sizes are those of the sorted `atan2`
/// angles.
pub fn arc_stats_dirs(dirs: &[[f64; 2]]) -> (f64, f64) {
    let n = dirs.len();
    if n < 2 {
        return (0.0, 0.0);
    }
    let mut k: Vec<(f64, [f64; 2])> = dirs
        .iter()
        .map(|&d| {
            // −0.0 as +0.0 (the pseudo-angle's convention: a direction along −x is at +π).
            let d = if d[0] == 0.0 && d[1] == 0.0 {
                [1.0, 0.0]
            } else {
                [d[0], d[1] + 0.0]
            };
            (pseudo_angle(d[0], d[1]), d)
        })
        .collect();
    k.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Gap j runs from k[j] to k[j + 1]; gap n − 1 wraps from the last to the first (a full turn
    // when all directions are equal). The wrap is looked at first, ties keep the earlier gap.
    let turn = |j: usize| {
        let (a, b) = (k[j], k[(j + 1) % n]);
        let kd = if j == n - 1 { b.0 + 4.0 - a.0 } else { b.0 - a.0 };
        pseudo_turn(a.1, b.1, kd)
    };
    let (mut i1, mut t1) = (n - 1, turn(n - 1));
    // A valid index even when every comparison is NaN (non-finite directions): no panic.
    let (mut i2, mut t2) = (0, f64::NEG_INFINITY);
    for j in 0..n - 1 {
        let t = turn(j);
        if t > t1 {
            (i2, t2) = (i1, t1);
            (i1, t1) = (j, t);
        } else if t > t2 {
            (i2, t2) = (j, t);
        }
    }
    let angle = |j: usize| k[j].1[1].atan2(k[j].1[0]);
    let gap = |j: usize| {
        if j == n - 1 {
            angle(0) + std::f64::consts::TAU - angle(n - 1)
        } else {
            angle(j + 1) - angle(j)
        }
    };
    (std::f64::consts::TAU - gap(i1), gap(i2).max(0.0))
}

/// A strictly increasing function of the counter-clockwise turn from direction `a` to `b` in
/// [0, 2π] (values in [0, 4]), without the arctangent. `kd` is the pseudo-angle difference of the
/// turn (in [0, 4]); the turn is at least `kd` radians and at most 2π − (4 − `kd`), so it tells a
/// turn near 0 from one near 2π where the sign of the cross product is round-off.
fn pseudo_turn(a: [f64; 2], b: [f64; 2], kd: f64) -> f64 {
    let cr = a[0] * b[1] - a[1] * b[0];
    let dt = a[0] * b[0] + a[1] * b[1];
    let s = cr.abs() + dt.abs();
    let t = if s > 0.0 { dt / s } else { 1.0 };
    // Below half a turn: 1 − t ∈ [0, 2]; above it: 3 + t ∈ [2, 4] (both 2 at half a turn).
    let below_half = if kd < 1.0 {
        true
    } else if kd > 3.0 {
        false
    } else {
        cr >= 0.0
    };
    if below_half {
        1.0 - t
    } else {
        3.0 + t
    }
}

#[cfg(test)]
mod tests {
    use super::pseudo_angle;

    /// Extent and largest hole from the sorted `atan2` angles, as the stage computed them before
    /// [`super::arc_stats_dirs`]: the reference it is checked against.
    fn arc_stats(angles: &mut [f64]) -> (f64, f64) {
        if angles.len() < 2 {
            return (0.0, 0.0);
        }
        angles.sort_by(f64::total_cmp);
        let mut g1 = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
        let mut g2 = 0.0f64;
        for w in angles.windows(2) {
            let g = w[1] - w[0];
            if g > g1 {
                g2 = g1;
                g1 = g;
            } else {
                g2 = g2.max(g);
            }
        }
        (std::f64::consts::TAU - g1, g2)
    }

    #[test]
    fn arc_stats_dirs_measures_like_arc_stats_of_the_angles() {
        let mut rng = crate::rng::Rng::stream(7, 1);
        for case in 0..400 {
            let n = 2 + case % 60;
            // Arcs of every extent, with holes, duplicates, axis directions and the zero vector.
            let a0 = rng.f64() * 7.0 - 3.5;
            let ext = rng.f64() * 6.5;
            let mut dirs: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    let mut a = a0 + ext * rng.f64();
                    if rng.below(5) == 0 {
                        a = a0 + ext * 0.5; // a cluster: equal angles
                    }
                    let r = 0.005 + 0.05 * rng.f64();
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            match case % 7 {
                0 => dirs[0] = [0.0, 0.0],
                1 => dirs[0] = [-0.02, 0.0],
                2 => dirs[0] = [0.0, -0.01],
                3 => dirs[n - 1] = dirs[0],
                // Nearly equal directions (the cross product's sign is round-off).
                4 => {
                    let d = dirs[0];
                    dirs[n - 1] = [d[0], d[1] * (1.0 + 1e-15)];
                    if n > 2 {
                        dirs[1] = [d[0] * (1.0 - 1e-15), d[1]];
                    }
                }
                _ => {}
            }
            let mut ang: Vec<f64> = dirs.iter().map(|d| d[1].atan2(d[0])).collect();
            let want = arc_stats(&mut ang);
            let got = super::arc_stats_dirs(&dirs);
            assert!(
                (got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12,
                "case {case}: {got:?} vs {want:?}"
            );
        }
        // All directions equal: no extent, and one direction alone the same.
        assert_eq!(super::arc_stats_dirs(&[[0.01, 0.02]; 5]), (0.0, 0.0));
        assert_eq!(super::arc_stats_dirs(&[[0.01, 0.02]]), (0.0, 0.0));
        // Non-finite directions (a degenerate normal) do not panic; [∞, 1] against [1, 1] makes
        // every gap's comparison NaN.
        let _ = super::arc_stats_dirs(&[[f64::INFINITY, 1.0], [1.0, 1.0]]);
        let _ = super::arc_stats_dirs(&[[f64::NAN, 0.0], [f64::NAN, f64::NAN]]);
        let _ = super::arc_stats_dirs(&[[f64::NAN, 0.0], [0.0, 1.0], [1.0, 0.0]]);
    }

    #[test]
    fn pseudo_angle_orders_like_atan2() {
        let mut pts: Vec<(f64, f64)> = (0..720)
            .map(|i| {
                let a = -std::f64::consts::PI + (i as f64 + 0.5) * std::f64::consts::TAU / 720.0;
                let r = 0.01 + 0.003 * (i % 7) as f64;
                (r * a.cos(), r * a.sin())
            })
            .collect();
        pts.push((-0.02, 0.0)); // atan2 = π, the largest
        let mut by_atan = pts.clone();
        by_atan.sort_by(|a, b| a.1.atan2(a.0).total_cmp(&b.1.atan2(b.0)));
        let mut by_pseudo = pts;
        by_pseudo.sort_by(|a, b| pseudo_angle(a.0, a.1).total_cmp(&pseudo_angle(b.0, b.1)));
        assert_eq!(by_atan, by_pseudo);
    }
}
