//! Partners of touching pairs. A cable lying against a found one is often seen only on a narrow
//! strip next to it (the found cable shadows the rest), too little for the per-seed fits of step 2,
//! which need a neighbourhood dominated by one tube. Knowing the found cable changes that: the
//! partner is a circle *tangent* to it in every cross-section, so along the found cable the points
//! that are on no other cable's tube are stacked in windows of the cable's own frame, and a pair of
//! tangent circles (the found cable's own, whose radius may have been the pair's envelope, and the
//! partner's) is searched for by sampled hypotheses. Windows that agree (the same side,
//! offset and radius) become a new cable along the found one, which the caller refines together
//! with all others (so each point goes to the tube it lies on) and grows.

use super::geom::*;
use super::refine::Refined;
use super::trace::RawCable;
use crate::cloud::SpatialIndex;
use rayon::prelude::*;

/// Parameters of the partner search (lengths in metres).
#[derive(Debug, Clone, Copy)]
pub struct PairParams {
    /// Inlier band of the circle fits (about 2.5 × the surface noise).
    pub eps: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Length of a stacking window along the found cable.
    pub window: f64,
    /// Sampled circle hypotheses per window.
    pub hypotheses: usize,
    /// Fewest inliers of a window's partner circle.
    pub min_inliers: usize,
    /// Least drop of the truncated squared residual (in units of eps²) from the best single
    /// circle to the best tangent pair.
    pub min_gain: f64,
    /// Shortest run of agreeing windows that makes a partner.
    pub min_length: f64,
}

impl Default for PairParams {
    fn default() -> Self {
        PairParams {
            eps: 0.0075,
            r_min: 0.015,
            r_max: 0.08,
            window: 0.4,
            hypotheses: 200,
            min_inliers: 12,
            min_gain: 6.0,
            min_length: 0.5,
        }
    }
}

/// Cross-section frame of a vertex: `u` horizontal and normal to the tangent, `v = t × u`
/// (upwards for a horizontal cable), so offsets compare along the cable. `None` on steep stretches.
fn frame(pts: &[V3], k: usize) -> Option<(V3, V3, V3)> {
    let n = pts.len();
    let a = pts[k.saturating_sub(2)];
    let b = pts[(k + 2).min(n - 1)];
    let t = unit(sub(b, a))?;
    if t[2].abs() > 0.8 {
        return None;
    }
    let u = unit(cross([0.0, 0.0, 1.0], t))?;
    let v = cross(t, u);
    Some((t, u, v))
}

/// The circle through three points with a radius in `[r_lo, r_hi]`, `None` when they are (nearly)
/// collinear or the radius is outside ([`radius_in`]).
fn circle3(a: [f64; 2], b: [f64; 2], c: [f64; 2], r_lo: f64, r_hi: f64) -> Option<Circle> {
    let (bx, by) = (b[0] - a[0], b[1] - a[1]);
    let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
    let det = 2.0 * (bx * cy - by * cx);
    if det.abs() < 1e-12 {
        return None;
    }
    let lb = bx * bx + by * by;
    let lc = cx * cx + cy * cy;
    let ox = (lb * cy - lc * by) / det;
    let oy = (bx * lc - cx * lb) / det;
    let r = radius_in(ox, oy, r_lo, r_hi)?;
    Some(Circle {
        c: [a[0] + ox, a[1] + oy],
        r,
    })
}

/// A window's partner circle (in the frame of the window's middle vertex) and its inliers.
#[derive(Debug, Clone, Copy)]
struct Hit {
    /// The found cable's circle (re-fitted: its radius may have been an envelope).
    a: Circle,
    /// The partner's.
    b: Circle,
}

/// Whether point `p` lies on or inside one of `cables`' tubes (within `band` of the surface).
struct Tubes<'a> {
    cables: &'a [Refined],
    /// Every vertex of every cable: (cable, vertex).
    owners: Vec<(u32, u32)>,
    index: SpatialIndex,
    reach: f64,
}

impl<'a> Tubes<'a> {
    fn new(cables: &'a [Refined]) -> Self {
        let mut verts = Vec::new();
        let mut owners = Vec::new();
        let mut r_max = 0.0f64;
        for (c, cab) in cables.iter().enumerate() {
            r_max = r_max.max(cab.radius);
            for (k, p) in cab.pts.iter().enumerate() {
                verts.push(*p);
                owners.push((c as u32, k as u32));
            }
        }
        let index = SpatialIndex::new(&verts);
        Tubes {
            cables,
            owners,
            index,
            reach: r_max,
        }
    }

    /// Smallest (axis distance − radius) over all cables but `skip` near `p` (negative inside a
    /// tube).
    fn clearance(&self, p: V3, band: f64, skip: usize) -> f64 {
        let mut best = f64::INFINITY;
        for j in self.index.within(&p, self.reach + band + 0.03) {
            let (c, k) = self.owners[j];
            if c as usize == skip {
                continue;
            }
            let cab = &self.cables[c as usize];
            let k = k as usize;
            let n = cab.pts.len();
            let mut d = f64::INFINITY;
            for s in k.saturating_sub(1)..(k + 1).min(n - 1) {
                d = d.min(point_segment(p, cab.pts[s], cab.pts[s + 1]).0);
            }
            if n == 1 {
                d = dist(p, cab.pts[0]);
            }
            best = best.min(d - cab.radius);
        }
        best
    }
}

/// What the search found along the cables.
#[derive(Debug, Clone, Default)]
pub struct Partners {
    /// New cables (not yet refined).
    pub cables: Vec<RawCable>,
    /// Per input cable, its radius re-measured beside its partner where partners cover at least
    /// half of it (a found cable's radius is often its pair's envelope).
    pub radius: Vec<Option<f64>>,
}

/// Searches a partner along every cable.
pub fn find_partners(cables: &[Refined], pts: &[V3], index: &SpatialIndex, pp: &PairParams) -> Partners {
    if cables.is_empty() {
        return Partners::default();
    }
    let tubes = Tubes::new(cables);
    let per: Vec<(Vec<RawCable>, Option<f64>)> = cables
        .par_iter()
        .enumerate()
        .map(|(ci, c)| partners_of(ci, c, &tubes, pts, index, pp))
        .collect();
    let mut out = Partners::default();
    for (c, r) in per {
        out.cables.extend(c);
        out.radius.push(r);
    }
    out
}

fn partners_of(
    ci: usize,
    cab: &Refined,
    tubes: &Tubes,
    pts: &[V3],
    index: &SpatialIndex,
    pp: &PairParams,
) -> (Vec<RawCable>, Option<f64>) {
    let n = cab.pts.len();
    let r = cab.radius;
    if n < 4 {
        return (Vec::new(), None);
    }
    let band = 1.5 * pp.eps;
    let reach = r + 2.0 * pp.r_max + 2.0 * pp.eps;
    let frames: Vec<Option<(V3, V3, V3)>> = (0..n).map(|k| frame(&cab.pts, k)).collect();
    // Points near this cable that are on no other cable's tube (its own points stay: its circle is
    // searched again), each given to the slab of its vertex.
    let mut per_v: Vec<Vec<[f64; 2]>> = vec![Vec::new(); n];
    for k in 0..n {
        let Some((t, u, v)) = frames[k] else { continue };
        // The slab of vertex k: half-way to each neighbour.
        let lo = if k > 0 {
            0.5 * dist(cab.pts[k - 1], cab.pts[k])
        } else {
            0.01
        };
        let hi = if k + 1 < n {
            0.5 * dist(cab.pts[k], cab.pts[k + 1])
        } else {
            0.01
        };
        for i in index.within(&cab.pts[k], reach) {
            let p = pts[i];
            let w = sub(p, cab.pts[k]);
            let along = dot(w, t);
            if along < -lo || along >= hi {
                continue;
            }
            if tubes.clearance(p, band, ci) <= band {
                continue;
            }
            per_v[k].push([dot(w, u), dot(w, v)]);
        }
    }
    // Windows along the cable, half-overlapping.
    let len = polyline_length(&cab.pts);
    let step = len / (n - 1) as f64;
    let wn = ((pp.window / step.max(1e-3)).round() as usize).clamp(4, n);
    let stride = (wn / 2).max(1);
    let mut hits: Vec<(usize, usize, Hit)> = Vec::new();
    let mut rng = crate::rng::Rng::stream(0x9a1e, ci as u64);
    let mut start = 0;
    loop {
        let end = (start + wn).min(n);
        let q: Vec<[f64; 2]> = per_v[start..end].iter().flatten().copied().collect();
        if let Some(h) = window_partner(&q, r, pp, &mut rng) {
            // Not an already found cable seen again (its points off its fitted tube).
            let mid = (start + end) / 2;
            let on_other = frames[mid].is_some_and(|(_, u, v)| {
                let c = add(cab.pts[mid], add(scale(u, h.b.c[0]), scale(v, h.b.c[1])));
                tubes.clearance(c, 0.0, ci) < 0.0
            });
            if !on_other {
                hits.push((start, end, h));
            }
        }
        if end == n {
            break;
        }
        start += stride;
    }
    let agree = |a: &Hit, b: &Hit| {
        norm2d(a.b.c[0] - b.b.c[0], a.b.c[1] - b.b.c[1]) < 0.015
            && (a.b.r - b.b.r).abs() < 0.25 * a.b.r.max(b.b.r)
    };
    // A stray window (another circle tangent to this cable by chance) between two that agree
    // with each other is dropped.
    let mut k = 1;
    while k + 1 < hits.len() {
        if !agree(&hits[k].2, &hits[k - 1].2)
            && agree(&hits[k - 1].2, &hits[k + 1].2)
            && hits[k + 1].0 <= hits[k - 1].1 + wn
        {
            hits.remove(k);
        } else {
            k += 1;
        }
    }
    // Runs of agreeing windows (at most one window missing between two, centres within 1.5 cm,
    // radii within 25 %).
    let mut out = Vec::new();
    let mut lead_r: Vec<f64> = Vec::new();
    let mut covered = 0usize;
    let mut i = 0;
    while i < hits.len() {
        let mut j = i + 1;
        while j < hits.len() && hits[j].0 <= hits[j - 1].1 + wn && agree(&hits[j - 1].2, &hits[j].2) {
            j += 1;
        }
        let (k0, k1) = (hits[i].0, hits[j - 1].1);
        let run_len = step * (k1 - k0).saturating_sub(1) as f64;
        if run_len >= pp.min_length && j - i >= 2 {
            let mut rs: Vec<f64> = hits[i..j].iter().map(|h| h.2.b.r).collect();
            rs.sort_by(f64::total_cmp);
            let radius = rs[rs.len() / 2];
            // Offset per vertex: the circle of the window whose middle is nearest.
            let mids: Vec<(f64, [f64; 2])> = hits[i..j]
                .iter()
                .map(|h| (0.5 * (h.0 + h.1) as f64, h.2.b.c))
                .collect();
            let mut pl = Vec::new();
            for (k, f) in frames.iter().enumerate().take(k1).skip(k0) {
                let Some((_, u, v)) = *f else { continue };
                let off = mids
                    .iter()
                    .min_by(|a, b| (a.0 - k as f64).abs().total_cmp(&(b.0 - k as f64).abs()))
                    .map(|m| m.1)
                    .unwrap_or([0.0, 0.0]);
                pl.push(add(cab.pts[k], add(scale(u, off[0]), scale(v, off[1]))));
            }
            if pl.len() >= 4 {
                covered += k1 - k0;
                lead_r.extend(hits[i..j].iter().map(|h| h.2.a.r));
                out.push(RawCable {
                    measured: vec![true; pl.len()],
                    pts: pl,
                    radius,
                });
            }
        }
        i = j;
    }
    let lead = (2 * covered >= n && !lead_r.is_empty()).then(|| {
        lead_r.sort_by(f64::total_cmp);
        lead_r[lead_r.len() / 2]
    });
    (out, lead)
}

/// The best pair of tangent circles in a window's points: `a` near the found cable's axis (the
/// origin; its radius `r` may be a touching pair's envelope, so `a` is searched too) and `b`
/// tangent to it, if the pair explains clearly more points than any single circle there.
fn window_partner(q: &[[f64; 2]], r: f64, pp: &PairParams, rng: &mut crate::rng::Rng) -> Option<Hit> {
    const MAXN: usize = 192;
    let q: Vec<[f64; 2]> = if q.len() > MAXN {
        let step = q.len() as f64 / MAXN as f64;
        (0..MAXN).map(|k| q[(k as f64 * step) as usize]).collect()
    } else {
        q.to_vec()
    };
    let n = q.len();
    if n < 2 * pp.min_inliers {
        return None;
    }
    let eps = pp.eps;
    let tangent_tol = 1.5 * eps;
    let c2 = eps * eps;
    // Truncated squared residual of every point to a circle (MSAC): a pair's envelope passes a few
    // millimetres off both arcs, the right circles within the noise.
    let residuals = |c: &Circle| -> Vec<f64> {
        q.iter()
            .map(|p| {
                let e = norm2d(p[0] - c.c[0], p[1] - c.c[1]) - c.r;
                (e * e).min(c2)
            })
            .collect()
    };
    // Hypotheses: circles through three sampled points with a plausible radius.
    let mut circles: Vec<Circle> = Vec::with_capacity(pp.hypotheses);
    for _ in 0..pp.hypotheses {
        let (a, b, c) = (rng.below(n), rng.below(n), rng.below(n));
        if a == b || b == c || a == c {
            continue;
        }
        if let Some(circ) = circle3(q[a], q[b], q[c], pp.r_min, pp.r_max) {
            circles.push(circ);
        }
    }
    // A hypothesis counts with enough inliers; it keeps its residuals and their sum.
    let scored = |c: &Circle| -> Option<(Circle, Vec<f64>, f64)> {
        let res = residuals(c);
        (res.iter().filter(|&&e| e < c2).count() >= pp.min_inliers).then(|| {
            let cost = res.iter().sum();
            (*c, res, cost)
        })
    };
    // The found cable's own circle (A candidates): near the axis, not larger than it was found.
    let is_a = |c: &Circle| c.c[0].hypot(c.c[1]) <= 0.5 * r + eps && c.r >= 0.5 * r && c.r <= 1.15 * r;
    // The few best A hypotheses (stable order: by cost, then drawn first) are paired with every
    // other hypothesis.
    let mut a_hyps: Vec<(Circle, Vec<f64>, f64)> =
        circles.iter().filter(|c| is_a(c)).filter_map(scored).collect();
    a_hyps.sort_by(|x, y| x.2.total_cmp(&y.2));
    a_hyps.truncate(8);
    let single = a_hyps.first().map_or(f64::INFINITY, |h| h.2);
    let tangent = |ca: &Circle, cb: &Circle| {
        let d = norm2d(ca.c[0] - cb.c[0], ca.c[1] - cb.c[1]);
        (d - (ca.r + cb.r)).abs() <= tangent_tol
    };
    // Only the other hypotheses tangent to one of those can pair: the rest are not scored (in
    // drawing order, as the pairing below goes through them).
    let b_hyps: Vec<(Circle, Vec<f64>, f64)> = circles
        .iter()
        .filter(|cb| !is_a(cb) && a_hyps.iter().any(|(ca, _, _)| tangent(ca, cb)))
        .filter_map(scored)
        .collect();
    let mut best: Option<(f64, usize, usize)> = None;
    for (ia, (ca, ra, _)) in a_hyps.iter().enumerate() {
        for (ib, (cb, rb, _)) in b_hyps.iter().enumerate() {
            if !tangent(ca, cb) {
                continue;
            }
            let mut cost = 0.0;
            let mut own_b = 0usize;
            for (x, y) in ra.iter().zip(rb) {
                if y < x {
                    cost += y;
                    own_b += (*y < c2) as usize;
                } else {
                    cost += x;
                }
            }
            if own_b < pp.min_inliers {
                continue;
            }
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, ia, ib));
            }
        }
    }
    let (cost, ia, ib) = best?;
    if cost > single - pp.min_gain * c2 {
        return None;
    }
    // Refine each circle on its own points (those nearer to it than to the other).
    let (ca0, cb0) = (a_hyps[ia].0, b_hyps[ib].0);
    let res = |c: &Circle, p: &[f64; 2]| (norm2d(p[0] - c.c[0], p[1] - c.c[1]) - c.r).abs();
    let own_b: Vec<[f64; 2]> = q
        .iter()
        .filter(|p| res(&cb0, p) < res(&ca0, p))
        .copied()
        .collect();
    let own_a: Vec<[f64; 2]> = q
        .iter()
        .filter(|p| res(&ca0, p) <= res(&cb0, p))
        .copied()
        .collect();
    let ca = fit_circle_geometric(&own_a, ca0, eps, None, 8)
        .map(|f| f.0)
        .unwrap_or(ca0);
    // The partner is seen on a narrow strip: its free radius is ill-determined, so it is fitted
    // tangent to A (two parameters: radius and direction).
    let cb = fit_tangent(&own_b, &ca, &cb0, pp, c2);
    let res_b: Vec<f64> = own_b.iter().map(|p| res(&cb, p)).collect();
    let inl_b: Vec<f64> = res_b.iter().copied().filter(|e| *e < eps).collect();
    let n_in = inl_b.len();
    let rms = (inl_b.iter().map(|e| e * e).sum::<f64>() / n_in.max(1) as f64).sqrt();
    if n_in < pp.min_inliers || rms > 0.6 * eps {
        return None;
    }
    // A real arc, not a flat patch (a rack arm or a wall seen through the band) or a corner.
    let inl: Vec<[f64; 2]> = own_b.iter().filter(|p| res(&cb, p) < eps).copied().collect();
    let dirs: Vec<[f64; 2]> = inl.iter().map(|p| [p[0] - cb.c[0], p[1] - cb.c[1]]).collect();
    let (span, hole) = super::fit::arc_stats_dirs(&dirs);
    if span < 0.9 || hole > 0.5 * span {
        return None;
    }
    // RMS distance of the inliers to their total-least-squares line.
    let line_rms = crate::contour::fit::fit_line(&inl, None).map_or(0.0, |(_, q)| q.rms);
    if line_rms < 1.5 * rms.max(0.3 * eps) {
        return None;
    }
    // Hollow: few points inside the partner.
    let inside = q
        .iter()
        .filter(|p| norm2d(p[0] - cb.c[0], p[1] - cb.c[1]) < 0.6 * cb.r)
        .count();
    if 4 * inside > n_in {
        return None;
    }
    Some(Hit { a: ca, b: cb })
}

/// The circle tangent to `a` that best fits `q` (truncated squared residuals), searched over its
/// radius and the direction of its centre from `a` around the hypothesis `b0`.
fn fit_tangent(q: &[[f64; 2]], a: &Circle, b0: &Circle, pp: &PairParams, c2: f64) -> Circle {
    let phi0 = (b0.c[1] - a.c[1]).atan2(b0.c[0] - a.c[0]);
    // The circle of radius `rb` tangent to `a` in the direction (cos, sin).
    let make = |rb: f64, cs: f64, sn: f64| Circle {
        c: [a.c[0] + (a.r + rb) * cs, a.c[1] + (a.r + rb) * sn],
        r: rb,
    };
    // The cost, summed until it reaches `bound` (the terms are non-negative: past it, it can only
    // lose).
    let cost = |c: &Circle, bound: f64| -> f64 {
        let mut k = 0.0;
        for p in q {
            let e = norm2d(p[0] - c.c[0], p[1] - c.c[1]) - c.r;
            k += (e * e).min(c2);
            if k >= bound {
                break;
            }
        }
        k
    };
    let mut best = (
        cost(
            &make(b0.r.clamp(pp.r_min, pp.r_max), phi0.cos(), phi0.sin()),
            f64::INFINITY,
        ),
        b0.r.clamp(pp.r_min, pp.r_max),
        phi0,
    );
    // Coarse grid, then a fine one around the best.
    for (r_lo, r_hi, dr, p_lo, p_hi, dp) in [
        (pp.r_min, pp.r_max, 0.002, phi0 - 0.4, phi0 + 0.4, 0.02),
        (-0.002, 0.002, 0.00025, -0.02, 0.02, 0.0025),
    ] {
        let (r_c, p_c) = if dr < 0.001 { (best.1, best.2) } else { (0.0, 0.0) };
        let nr = ((r_hi - r_lo) / dr).round() as usize;
        let np = ((p_hi - p_lo) / dp).round() as usize;
        // The grid's directions and their cosines and sines, once per grid (not per radius).
        let dirs: Vec<(f64, f64, f64)> = (0..=np)
            .map(|j| {
                let phi = p_c + p_lo + j as f64 * dp;
                (phi, phi.cos(), phi.sin())
            })
            .collect();
        for i in 0..=nr {
            let rb = r_c + r_lo + i as f64 * dr;
            if rb < pp.r_min || rb > pp.r_max {
                continue;
            }
            for &(phi, cs, sn) in &dirs {
                let k = cost(&make(rb, cs, sn), best.0);
                if k < best.0 {
                    best = (k, rb, phi);
                }
            }
        }
    }
    make(best.1, best.2.cos(), best.2.sin())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Distance from `c` to the 2-D segment a–b.
    fn seg_dist(c: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let t = (((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        norm2d(a[0] + t * dx - c[0], a[1] + t * dy - c[1])
    }

    /// Points of two touching cylinders along x (cross-section centres `c1`, `c2` in (y, z)) seen
    /// from `scanner` (y, z): front-facing and not hidden by the other one, ~1.5 cm apart, 3 mm
    /// range noise; plus `extra` points.
    fn pair_scan(c1: ([f64; 2], f64), c2: ([f64; 2], f64), scanner: [f64; 2], seed: u64) -> Vec<V3> {
        let mut rng = Rng::new(seed);
        let mut out = Vec::new();
        for (me, other) in [(c1, c2), (c2, c1)] {
            let (c, r) = me;
            let n_ang = ((std::f64::consts::TAU * r) / 0.012).ceil() as usize;
            for i in 0..200 {
                let x = i as f64 * 0.01;
                for k in 0..n_ang {
                    if rng.f64() < 0.5 {
                        continue;
                    }
                    let a = std::f64::consts::TAU * (k as f64 + rng.f64()) / n_ang as f64;
                    let nrm = [a.cos(), a.sin()];
                    let p = [c[0] + r * nrm[0], c[1] + r * nrm[1]];
                    let to_s = [scanner[0] - p[0], scanner[1] - p[1]];
                    if nrm[0] * to_s[0] + nrm[1] * to_s[1] <= 0.0 {
                        continue;
                    }
                    if seg_dist(other.0, p, scanner) < other.1 {
                        continue;
                    }
                    let l = norm2d(to_s[0], to_s[1]);
                    let e = rng.gauss(0.0, 0.003);
                    out.push([x, p[0] - e * to_s[0] / l, p[1] - e * to_s[1] / l]);
                }
            }
        }
        out
    }

    fn lead(c: [f64; 2], r: f64) -> Refined {
        Refined {
            pts: (0..100).map(|i| [i as f64 * 0.02, c[0], c[1]]).collect(),
            radius: r,
            fitted_fraction: 1.0,
            support: 1000,
        }
    }

    fn params() -> PairParams {
        PairParams {
            eps: 0.0075,
            ..PairParams::default()
        }
    }

    #[test]
    fn partner_hidden_behind_a_found_cable_is_found() {
        // A 45 mm cable with a 30 mm one lying beside it, the scanner above and to the side of
        // the big one, so the small one is seen on a narrow strip.
        let (r1, r2) = (0.045, 0.030);
        let c1 = [0.0, 0.0];
        let c2 = [r1 + r2, 0.0];
        let pts = pair_scan((c1, r1), (c2, r2), [-1.0, 1.2], 7);
        let index = SpatialIndex::new(&pts);
        for (found_c, found_r, what) in [
            (c1, r1, "right lead"),
            // The lead as the pair's envelope: too big and pulled towards the partner.
            ([0.008, 0.002], 0.056, "envelope lead"),
        ] {
            let found = vec![lead(found_c, found_r)];
            let p = find_partners(&found, &pts, &index, &params());
            assert_eq!(p.cables.len(), 1, "{what}: one partner, got {}", p.cables.len());
            let b = &p.cables[0];
            let len = polyline_length(&b.pts);
            assert!(len >= 1.4, "{what}: partner covers {len:.2} m of 2 m");
            assert!(
                (b.radius - r2).abs() < 0.004,
                "{what}: partner radius {:.4}",
                b.radius
            );
            let mut errs: Vec<f64> = b.pts.iter().map(|p| norm2d(p[1] - c2[0], p[2] - c2[1])).collect();
            errs.sort_by(f64::total_cmp);
            let med = errs[errs.len() / 2];
            assert!(
                med < 0.006,
                "{what}: median partner axis error {:.1} mm",
                med * 1e3
            );
            if what == "envelope lead" {
                let lr = p.radius[0].expect("the lead's radius re-measured");
                assert!((lr - r1).abs() < 0.005, "lead radius {lr:.4}");
            }
        }
    }

    #[test]
    fn no_partner_beside_a_lone_cable_or_a_flat_plate() {
        let r1 = 0.045;
        let mut pts = pair_scan(([0.0, 0.0], r1), ([5.0, 5.0], 0.02), [-1.0, 1.2], 3);
        pts.retain(|p| norm2d(p[1], p[2]) < 0.1);
        // A bracket plate under the cable, 2 cm below its bottom, 12 cm wide.
        let mut rng = Rng::new(5);
        for i in 0..140 {
            for k in 0..9 {
                pts.push([
                    i as f64 * 0.014,
                    -0.06 + k as f64 * 0.015,
                    -r1 - 0.02 + rng.gauss(0.0, 0.003),
                ]);
            }
        }
        let index = SpatialIndex::new(&pts);
        let p = find_partners(&[lead([0.0, 0.0], r1)], &pts, &index, &params());
        assert!(p.cables.is_empty(), "ghost partners: {}", p.cables.len());
    }
}
