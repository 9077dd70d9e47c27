//! Growing cables along their own axis: from each end of a refined cable a fixed-radius cylinder is
//! tracked forward through the working cloud, one short slab at a time. With the radius and the
//! direction known, a centre needs only a handful of surface points on one side of the cable, so
//! sparse stretches where independent seed fits failed (a few points across the cable, one side
//! seen) are still followed, and an end that stopped short of its wall reaches it. Points on another
//! cable's tube are not used, an end stops where it would retrace another cable, at the wall,
//! after `max_gap` without support, and, without support, before another piece of its own cable
//! ahead (left to the joining); gaps it crossed are bridged by the Hermite curve of the skeleton
//! join.

use super::fit::arc_stats_dirs;
use super::geom::*;
use super::refine::Refined;
use super::trace::{bridge_points, end_tangent};
use crate::cloud::SpatialIndex;

/// Parameters of the tracker (lengths in metres).
#[derive(Debug, Clone, Copy)]
pub struct GrowParams {
    /// Advance per step when no support is found.
    pub step: f64,
    /// Slab length ahead of the current centre; doubled (once) on sparse stretches.
    pub window: f64,
    /// Range noise (the refinement's eps).
    pub eps: f64,
    /// Longest unsupported stretch crossed.
    pub max_gap: f64,
    /// Largest total length added at one end.
    pub max_length: f64,
    /// Fewest surface points of a slab fit.
    pub min_points: usize,
    /// Largest change of direction from one accepted centre to the next (radians).
    pub max_turn: f64,
}

impl Default for GrowParams {
    fn default() -> Self {
        GrowParams {
            step: 0.04,
            window: 0.12,
            eps: 0.004,
            max_gap: 0.4,
            max_length: 8.0,
            min_points: 6,
            max_turn: 25f64.to_radians(),
        }
    }
}

/// Largest angle (radians) between a growing end's direction and the reversed outward tangent of
/// a piece ahead of it for [`Claims::piece_ahead`].
const PIECE_FACING: f64 = 30f64.to_radians();

/// The chamber limits of tracking: floor outline (plan) and the z range.
#[derive(Debug, Clone, Copy)]
pub struct Bounds<'a> {
    pub contour: &'a [[f64; 2]],
    pub z_range: [f64; 2],
}

/// Vertices of all cables (2 cm apart) with their owner, for "is this on another cable" queries.
struct Claims {
    verts: Vec<V3>,
    owner: Vec<(usize, f64)>,
    index: SpatialIndex,
    r_max: f64,
    /// Every cable's two ends: owner, radius, end vertex and outward unit tangent.
    ends: Vec<(usize, f64, V3, V3)>,
}

impl Claims {
    fn new(cables: &[Refined]) -> Claims {
        let mut verts = Vec::new();
        let mut owner = Vec::new();
        for (c, k) in cables.iter().enumerate() {
            for p in resample(&k.pts, 0.02) {
                verts.push(p);
                owner.push((c, k.radius));
            }
        }
        let r_max = owner.iter().map(|o| o.1).fold(0.0, f64::max);
        let index = SpatialIndex::new(&verts);
        let ends = cables
            .iter()
            .enumerate()
            .filter(|(_, k)| k.pts.len() >= 2)
            .flat_map(|(c, k)| k.ends().map(|(e, t)| (c, k.radius, e, t)))
            .collect();
        Claims {
            verts,
            owner,
            index,
            r_max,
            ends,
        }
    }

    /// Whether another cable of about the same radius begins ahead of `p` within `reach` along
    /// `t`, less than 2 R off that line (sparse one-sided fits let an end sag by a centimetre or
    /// two before it loses support), facing back along it: the rest of this cable, found on its
    /// own. Growing on, the slabs find this cable's points claimed by that piece and may fit a
    /// circle to whatever lies beside it (1M straight-s10: the bracket under the cable and the
    /// neighbour beside it gave a trace 4 cm below it for 0.7 m, and the cable came out in two
    /// pieces); the ends are left to the joining, which bridges them along the axis. Asked only
    /// once an end has lost support: a cable growing on its own points beside a touching partner
    /// of the same radius goes on.
    fn piece_ahead(&self, p: V3, t: V3, me: usize, r: f64, reach: f64) -> bool {
        self.ends.iter().any(|&(c, rb, e, tb)| {
            if c == me || !super::radii_agree(r, rb) {
                return false;
            }
            let w = sub(e, p);
            let a = dot(w, t);
            let lat = norm(sub(w, scale(t, a)));
            let tol = r.max(rb);
            a > -tol && a < reach && lat < 2.0 * tol && dot(tb, t) < -PIECE_FACING.cos()
        })
    }

    /// Whether `p` lies on or inside the tube of a cable other than `me`.
    fn taken(&self, p: V3, me: usize, eps: f64) -> bool {
        if self.verts.is_empty() {
            return false;
        }
        let reach = self.r_max * 1.5 + 3.0 * eps;
        self.index.within(&p, reach).into_iter().any(|j| {
            let (c, r) = self.owner[j];
            c != me && dist(p, self.verts[j]) < r + (3.0 * eps).max(0.3 * r)
        })
    }

    /// Whether a centre `p` of a cable of radius `r` would lie on another cable's axis (retracing).
    fn on_other_axis(&self, p: V3, me: usize, r: f64) -> bool {
        if self.verts.is_empty() {
            return false;
        }
        self.index.within(&p, self.r_max.max(r)).into_iter().any(|j| {
            let (c, ro) = self.owner[j];
            c != me && dist(p, self.verts[j]) < 0.8 * ro.max(r)
        })
    }
}

/// Whether a centre is still inside the chamber (more than `margin` from the walls, floor and
/// ceiling).
pub(crate) fn inside(p: V3, b: &Bounds, margin: f64) -> bool {
    if p[2] < b.z_range[0] + margin || p[2] > b.z_range[1] - margin {
        return false;
    }
    if b.contour.len() < 3 {
        return true;
    }
    crate::model::polygon::signed_distance(b.contour, [p[0], p[1]]) > margin
}

/// One slab fit ahead of `o` along `t`: the centre of the fixed-radius circle through the free
/// surface points in `(0, window]`, or `None` without a plausible one-sided arc.
#[allow(clippy::too_many_arguments)]
fn slab_fit(
    o: V3,
    t: V3,
    r: f64,
    window: f64,
    pts: &[V3],
    index: &SpatialIndex,
    claims: &Claims,
    me: usize,
    gp: &GrowParams,
) -> Option<(V3, usize)> {
    let (u, v) = basis(t);
    let band = (3.0 * gp.eps).max(0.4 * r);
    let mid = add(o, scale(t, 0.5 * window));
    let reach = (0.25 * window * window + (r + band) * (r + band)).sqrt();
    let mut q: Vec<[f64; 2]> = Vec::new();
    let mut along: Vec<f64> = Vec::new();
    for i in index.within(&mid, reach) {
        let d = sub(pts[i], o);
        let a = dot(d, t);
        if a <= 0.0 || a > window {
            continue;
        }
        let x = [dot(d, u), dot(d, v)];
        if x[0] * x[0] + x[1] * x[1] > (r + band) * (r + band) {
            continue;
        }
        if claims.taken(pts[i], me, gp.eps) {
            continue;
        }
        q.push(x);
        along.push(a);
    }
    if q.len() < gp.min_points {
        return None;
    }
    let clip = (3.0 * gp.eps).max(0.25 * r);
    let (c, rms, n_in) = fit_circle_geometric(&q, Circle { c: [0.0, 0.0], r }, clip, Some(r), 12)?;
    if n_in < gp.min_points || c.c[0].hypot(c.c[1]) > 0.5 * r || rms > 0.6 * clip {
        return None;
    }
    // A real one-sided arc: spread over the circle without a hole, empty inside.
    let mut dirs = Vec::new();
    let mut a_sum = 0.0;
    let mut inner = 0usize;
    for (x, a) in q.iter().zip(&along) {
        let dx = x[0] - c.c[0];
        let dy = x[1] - c.c[1];
        let e = (dx * dx + dy * dy).sqrt() - r;
        if e.abs() < clip {
            dirs.push([dx, dy]);
            a_sum += a;
        } else if e < -0.5 * r {
            inner += 1;
        }
    }
    let (span, hole) = arc_stats_dirs(&dirs);
    if span < 0.9 || hole > 0.6 * span || 3 * inner > n_in {
        return None;
    }
    let a_mean = a_sum / dirs.len().max(1) as f64;
    Some((
        add(add(o, scale(t, a_mean)), add(scale(u, c.c[0]), scale(v, c.c[1]))),
        n_in,
    ))
}

/// Tracks one end (the last vertex of `path`) forward; returns the vertices to append (bridges
/// included) and the surface points used.
#[allow(clippy::too_many_arguments)]
fn track(
    path: &[V3],
    r: f64,
    me: usize,
    pts: &[V3],
    index: &SpatialIndex,
    claims: &Claims,
    bounds: &Bounds,
    gp: &GrowParams,
) -> (Vec<V3>, usize) {
    let mut out: Vec<V3> = Vec::new();
    let mut used = 0usize;
    let Some(&start) = path.last() else {
        return (out, 0);
    };
    let mut t = end_tangent(path, false, 0.2);
    let mut last = start;
    let mut probe = start;
    let mut gap = 0.0;
    let mut grown = 0.0;
    let margin = 0.5 * r;
    while grown < gp.max_length && inside(probe, bounds, margin) {
        if gap > 0.0 && claims.piece_ahead(probe, t, me, r, 3.0 * gp.window) {
            break;
        }
        let mut hit = slab_fit(probe, t, r, gp.window, pts, index, claims, me, gp);
        if hit.is_none() {
            hit = slab_fit(probe, t, r, 2.0 * gp.window, pts, index, claims, me, gp);
        }
        let accepted = hit.and_then(|(c, n)| {
            let d = dist(c, last);
            if d < 0.25 * gp.step {
                return None;
            }
            let tn = unit(sub(c, last))?;
            let turn = dot(tn, t).clamp(-1.0, 1.0).acos();
            (turn <= gp.max_turn && inside(c, bounds, margin) && !claims.on_other_axis(c, me, r))
                .then_some((c, tn, n))
        });
        match accepted {
            Some((c, tn, n)) => {
                if gap > 0.0 {
                    out.extend(bridge_points(last, t, c, scale(tn, -1.0), 0.02));
                }
                grown += dist(last, c);
                out.push(c);
                used += n;
                t = unit(add(t, tn)).unwrap_or(tn);
                last = c;
                probe = c;
                gap = 0.0;
            }
            None => {
                gap += gp.step;
                if gap > gp.max_gap {
                    break;
                }
                probe = add(probe, scale(t, gp.step));
            }
        }
    }
    (out, used)
}

/// Whether `end_tangent(pts, false, span)` stops within `pts` (the polyline is at least `span`
/// long walked back from its last vertex, summed as `end_tangent` sums it): then vertices put before
/// `pts[0]` do not change it.
fn tangent_within(pts: &[V3], span: f64) -> bool {
    let Some(&e) = pts.last() else {
        return false;
    };
    let mut acc = 0.0;
    let mut prev = e;
    for p in pts.iter().rev().skip(1) {
        acc += dist(prev, *p);
        prev = *p;
        if acc >= span {
            return true;
        }
    }
    false
}

/// Puts a stretch grown from the cable's first vertex (in growing order) before it.
fn prepend(c: &mut Refined, (add, used): (Vec<V3>, usize)) {
    if !add.is_empty() {
        c.support += used;
        let mut v: Vec<V3> = add.into_iter().rev().collect();
        v.extend_from_slice(&c.pts);
        c.pts = v;
    }
}

/// Puts a stretch grown from the cable's last vertex after it.
fn append(c: &mut Refined, (add, used): (Vec<V3>, usize)) {
    if !add.is_empty() {
        c.support += used;
        c.pts.extend(add);
    }
}

/// Grows every cable at both ends (cable after cable, so a grown stretch is claimed before the next
/// cable grows). Cables keep their radius; `support` counts the points the new stretches used.
/// The two ends of one cable are tracked side by side when the second end's start tangent cannot
/// see what the first added (the same result as one after the other).
pub fn grow(
    cables: &mut [Refined],
    pts: &[V3],
    index: &SpatialIndex,
    bounds: &Bounds,
    gp: &GrowParams,
    deadline: &crate::deadline::Deadline,
) -> crate::error::Result<()> {
    for me in 0..cables.len() {
        // Claims ignore `me`'s own vertices, so one set serves both of its ends.
        let claims = Claims::new(cables);
        let c = &cables[me];
        if c.pts.len() < 2 {
            deadline.check("cables")?;
            continue;
        }
        let r = c.radius;
        let run = |path: &[V3]| track(path, r, me, pts, index, &claims, bounds, gp);
        let start_path: Vec<V3> = c.pts.iter().rev().copied().collect();
        deadline.check("cables")?;
        if tangent_within(&c.pts, 0.2) {
            let (start, end) = rayon::join(|| run(&start_path), || run(&c.pts));
            let c = &mut cables[me];
            prepend(c, start);
            deadline.check("cables")?;
            append(c, end);
            continue;
        }
        let start = run(&start_path);
        let c = &mut cables[me];
        prepend(c, start);
        deadline.check("cables")?;
        let end = track(&c.pts, r, me, pts, index, &claims, bounds, gp);
        append(c, end);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deadline::Deadline;
    use crate::rng::Rng;

    /// A one-sided scan of a straight horizontal cable (only the half facing +z seen), sparse.
    fn half_tube(r: f64, x0: f64, x1: f64, per_m: usize, noise: f64, seed: u64) -> Vec<V3> {
        let mut rng = Rng::new(seed);
        let n = ((x1 - x0) * per_m as f64) as usize;
        (0..n)
            .map(|_| {
                let x = x0 + (x1 - x0) * rng.f64();
                let a = std::f64::consts::PI * rng.f64();
                let rr = r + noise * (2.0 * rng.f64() - 1.0);
                [x, 1.0 + rr * a.cos(), 0.5 + rr * a.sin()]
            })
            .collect()
    }

    /// A straight piece along x at (y, z) = (1, 0.5): n + 1 vertices `step` apart from `x0`.
    fn piece(x0: f64, step: f64, n: usize, r: f64) -> Refined {
        Refined {
            pts: (0..=n).map(|k| [x0 + step * k as f64, 1.0, 0.5]).collect(),
            radius: r,
            fitted_fraction: 1.0,
            support: 100,
        }
    }

    /// Grows `cables` in a box chamber [0, x_max] × [0, 2] × [0, 2].
    fn grow_in_box(cables: &mut [Refined], pts: &[V3], x_max: f64) {
        let index = SpatialIndex::new(pts);
        let contour = [[0.0, 0.0], [x_max, 0.0], [x_max, 2.0], [0.0, 2.0]];
        let bounds = Bounds {
            contour: &contour,
            z_range: [0.0, 2.0],
        };
        grow(
            cables,
            pts,
            &index,
            &bounds,
            &GrowParams::default(),
            &Deadline::NONE,
        )
        .unwrap();
    }

    #[test]
    fn grows_a_short_piece_to_the_walls_across_a_gap() {
        let r = 0.04;
        let mut pts = half_tube(r, 0.0, 1.6, 80, 0.002, 1);
        pts.extend(half_tube(r, 1.9, 4.0, 80, 0.002, 2));
        let mut cables = vec![piece(1.0, 0.03, 10, r)];
        grow_in_box(&mut cables, &pts, 4.0);
        let c = &cables[0];
        let xs: Vec<f64> = c.pts.iter().map(|p| p[0]).collect();
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(lo < 0.2 && hi > 3.8, "grown to {lo:.3}..{hi:.3}");
        // On the axis (y = 1, z = 0.5) where measured.
        let mut err: Vec<f64> = c
            .pts
            .iter()
            .filter(|p| p[0] < 1.5 || p[0] > 2.0)
            .map(|p| (p[1] - 1.0).hypot(p[2] - 0.5))
            .collect();
        err.sort_by(f64::total_cmp);
        assert!(
            err[err.len() / 2] < 0.004,
            "median axis error {}",
            err[err.len() / 2]
        );
        assert!(
            err[err.len() * 9 / 10] < 0.01,
            "90 % axis error {}",
            err[err.len() * 9 / 10]
        );
    }

    #[test]
    fn an_end_that_lost_support_stops_before_the_next_piece_of_its_cable() {
        // One cable along x, found as two pieces: the first (seen on x in [0.5, 1.5]) sags to
        // 1.5 R below the axis (z = 0.5) of the second (seen from x = 2.0 on), as a one-sided
        // sparse end does before it loses support. Touching the second piece below it runs a
        // neighbour nobody has found yet, its axis 0.4 R under the first piece's line. Growing
        // across the unseen stretch, the first piece must stop before the second piece's end
        // (the joining bridges them) instead of taking up the neighbour beside it.
        let r = 0.03;
        let sag = 0.5 - 1.5 * r;
        let mut pts: Vec<V3> = half_tube(r, 0.5, 1.5, 100, 0.002, 6)
            .into_iter()
            .map(|p| [p[0], p[1], p[2] - 1.5 * r])
            .collect();
        pts.extend(half_tube(r, 2.0, 3.5, 100, 0.002, 7));
        pts.extend(
            half_tube(r, 1.9, 3.5, 100, 0.002, 8)
                .into_iter()
                .map(|p| [p[0], p[1], p[2] - 1.9 * r]),
        );
        let mut first = piece(0.6, 0.05, 18, r);
        for p in &mut first.pts {
            p[2] = sag;
        }
        let mut cables = vec![first, piece(2.05, 0.05, 28, r)];
        grow_in_box(&mut cables, &pts, 4.0);
        let hi = cables[0]
            .pts
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            hi < 2.0,
            "the first piece grew on beside the second: up to x = {hi:.3}"
        );
    }

    #[test]
    fn does_not_grow_onto_a_neighbour_or_through_noise() {
        let r = 0.03;
        // The piece's own cable stops at x = 1.5; a second cable continues in line from x = 1.6, but
        // is already a cable of its own; beyond, only scattered noise.
        let mut pts = half_tube(r, 0.5, 1.5, 100, 0.002, 3);
        pts.extend(half_tube(r, 1.6, 2.6, 100, 0.002, 4));
        let mut rng = Rng::new(5);
        for _ in 0..400 {
            pts.push([
                2.7 + 1.2 * rng.f64(),
                0.7 + 0.6 * rng.f64(),
                0.2 + 0.6 * rng.f64(),
            ]);
        }
        let mut cables = vec![piece(0.6, 0.05, 10, r), piece(1.6, 0.05, 20, r)];
        grow_in_box(&mut cables, &pts, 5.0);
        let hi0 = cables[0]
            .pts
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(hi0 < 1.6, "first cable retraced the second: up to x = {hi0:.3}");
        let hi1 = cables[1]
            .pts
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(hi1 < 2.75, "second cable grew into noise: up to x = {hi1:.3}");
    }
}
