//! Cable instances from the skeleton: branches are traced from the most directional samples along
//! their direction, step by step, accepting only continuations that keep position (small lateral
//! offset), direction and radius — so a cable lying against another (lateral offset ≥ r1 + r2) or
//! crossing it (different direction, offset ≥ r1 + r2) is never followed into. Branches are then
//! bridged end to end across gaps of missing data by position, direction and radius continuity
//! (a circular-arc consistency test on the two end tangents), greedily by cost, never closing a loop
//! and never giving an end two partners, and the bridge is filled by a cubic Hermite curve.

use super::geom::*;
use crate::cloud::SpatialIndex;

#[derive(Debug, Clone, Copy)]
pub struct TraceParams {
    /// Skeleton sample spacing scale (the L1 support).
    pub h: f64,
    /// Largest gap bridged.
    pub max_gap: f64,
    /// Smallest σ to start a branch at.
    pub sigma_start: f64,
    /// Noise band of the medial points' fits.
    pub eps: f64,
}

/// One traced branch.
#[derive(Debug, Clone)]
pub struct Branch {
    pub pts: Vec<V3>,
    pub radius: f64,
}

/// A joined cable before refinement: vertices and whether each one is measured (false: bridged).
#[derive(Debug, Clone)]
pub struct RawCable {
    pub pts: Vec<V3>,
    pub measured: Vec<bool>,
    pub radius: f64,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let m = v.len() / 2;
    v.select_nth_unstable_by(m, f64::total_cmp);
    v[m]
}

/// Traces branches over the skeleton samples.
pub fn trace(x: &[V3], dirs: &[V3], sigma: &[f64], radius: &[f64], tp: &TraceParams) -> Vec<Branch> {
    let n = x.len();
    if n < 2 {
        return Vec::new();
    }
    let index = SpatialIndex::new(x);
    let mut order: Vec<usize> = (0..n).filter(|&i| sigma[i] >= tp.sigma_start).collect();
    order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]).then(a.cmp(&b)));
    let mut used = vec![false; n];
    let mut out = Vec::new();
    let step_max = 2.5 * tp.h;
    for &s in &order {
        if used[s] {
            continue;
        }
        used[s] = true;
        let fwd = walk(x, dirs, radius, &index, &mut used, s, dirs[s], step_max, tp.eps);
        let bwd = walk(
            x,
            dirs,
            radius,
            &index,
            &mut used,
            s,
            scale(dirs[s], -1.0),
            step_max,
            tp.eps,
        );
        let mut idx: Vec<usize> = bwd.into_iter().rev().collect();
        idx.push(s);
        idx.extend(fwd);
        if idx.len() < 3 {
            continue;
        }
        let pts: Vec<V3> = idx.iter().map(|&i| x[i]).collect();
        let mut rs: Vec<f64> = idx.iter().map(|&i| radius[i]).collect();
        out.push(Branch {
            pts,
            radius: median(&mut rs),
        });
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn walk(
    x: &[V3],
    dirs: &[V3],
    radius: &[f64],
    index: &SpatialIndex,
    used: &mut [bool],
    start: usize,
    t0: V3,
    step_max: f64,
    eps: f64,
) -> Vec<usize> {
    let mut out = Vec::new();
    let mut cur = x[start];
    let mut t = t0;
    let mut r = radius[start];
    let cos_max = (40f64).to_radians().cos();
    loop {
        let lat_tol = (0.5 * r).max(2.0 * eps).clamp(0.006, 0.03);
        let cands = index.within(&cur, step_max);
        let mut best: Option<(f64, usize)> = None;
        for &j in &cands {
            if used[j] {
                continue;
            }
            let w = sub(x[j], cur);
            let a = dot(w, t);
            if a <= 0.15 * step_max {
                continue;
            }
            let lat = norm(sub(w, scale(t, a)));
            if lat > lat_tol {
                continue;
            }
            let c = dot(dirs[j], t).abs();
            if c < cos_max {
                continue;
            }
            if (radius[j] - r).abs() > 0.35 * radius[j].max(r) {
                continue;
            }
            let cost = lat / lat_tol + a / step_max + 3.0 * (1.0 - c);
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, j));
            }
        }
        let Some((_, j)) = best else { break };
        // Absorb the samples of this cable between the current point and the next one.
        let w_next = sub(x[j], cur);
        let a_next = dot(w_next, t);
        for &k in &cands {
            let w = sub(x[k], cur);
            let a = dot(w, t);
            if a <= a_next + 0.1 * step_max && norm(sub(w, scale(t, a))) <= 0.6 * lat_tol {
                used[k] = true;
            }
        }
        used[j] = true;
        out.push(j);
        let step_dir = unit(w_next).unwrap_or(t);
        let dj = if dot(dirs[j], t) < 0.0 {
            scale(dirs[j], -1.0)
        } else {
            dirs[j]
        };
        t = unit(add(step_dir, dj)).unwrap_or(t);
        r = 0.8 * r + 0.2 * radius[j];
        cur = x[j];
    }
    out
}

/// Outward unit tangent at one end of a polyline, from the chord over about `span` of arc length.
pub fn end_tangent(pts: &[V3], at_start: bool, span: f64) -> V3 {
    let n = pts.len();
    if n < 2 {
        return [1.0, 0.0, 0.0];
    }
    let (e, iter): (V3, Box<dyn Iterator<Item = &V3>>) = if at_start {
        (pts[0], Box::new(pts.iter().skip(1)))
    } else {
        (pts[n - 1], Box::new(pts.iter().rev().skip(1)))
    };
    let mut far = e;
    let mut acc = 0.0;
    let mut prev = e;
    for p in iter {
        acc += dist(prev, *p);
        prev = *p;
        far = *p;
        if acc >= span {
            break;
        }
    }
    unit(sub(e, far)).unwrap_or([1.0, 0.0, 0.0])
}

fn find(p: &mut [usize], i: usize) -> usize {
    let mut r = i;
    while p[r] != r {
        r = p[r];
    }
    let mut k = i;
    while p[k] != r {
        let nx = p[k];
        p[k] = r;
        k = nx;
    }
    r
}

/// Smallest bend radius (m) a bridge across a gap may have: cables are laid with bend radii of
/// ten or more diameters (0.4 m and more in the samples).
pub const MIN_BRIDGED_BEND: f64 = 0.3;
/// Radii differing by more than this share of the larger are unlike (for the bend test).
const UNLIKE_RADII: f64 = 0.2;
/// Gaps (m) from which the ends' tangents measure the bend's radius well enough for that test.
const MIN_BEND_GAP: f64 = 0.15;
/// Half the S excess (°) up to which an S-shaped bridge is put down to the ends' tangent errors.
const MIN_S_ANGLE: f64 = 20.0;

/// The compatibility cost of bridging end `a` (position, outward tangent, radius) to end `b`, or
/// `None` when they cannot be one cable.
#[allow(clippy::too_many_arguments)]
fn bridge_cost(pa: V3, ta: V3, ra: f64, pb: V3, tb: V3, rb: f64, max_gap: f64, h: f64) -> Option<f64> {
    let d = dist(pa, pb);
    if d > max_gap {
        return None;
    }
    if (ra - rb).abs() > 0.3 * ra.max(rb) + 0.004 {
        return None;
    }
    let turn = dot(ta, scale(tb, -1.0)).clamp(-1.0, 1.0).acos();
    if d < 1.5 * h.max(0.02) {
        // Touching ends (a branch broken at a crossing): only the directions must agree.
        return (turn < 45f64.to_radians()).then(|| d / max_gap + turn);
    }
    let u = scale(sub(pb, pa), 1.0 / d);
    let a1 = dot(ta, u).clamp(-1.0, 1.0).acos();
    let a2 = dot(tb, scale(u, -1.0)).clamp(-1.0, 1.0).acos();
    // A smooth (near circular) bend makes equal angles with the chord at both ends.
    let lim = 60f64.to_radians();
    if a1 > lim || a2 > lim || (a1 - a2).abs() > 25f64.to_radians() || turn > 110f64.to_radians() {
        return None;
    }
    // Over a long gap the ends' tangents give the bend's radius: tighter than a cable bends, between
    // pieces of unlike radii, is something else (a bracket arm reaching to the wall next to where
    // the cable was lost, a ladder's rail and rung). Of like radii it may be one cable whose end
    // tangent is off (a sparse scan's hooked end).
    if d > MIN_BEND_GAP
        && d < 2.0 * MIN_BRIDGED_BEND * (0.5 * turn).sin()
        && (ra - rb).abs() > UNLIKE_RADII * ra.max(rb)
    {
        return None;
    }
    // The angles to the chord add up to more than the turn when the bridge is an S (the far end
    // offset sideways or up from the near end's line, the directions nearly parallel): two bends
    // of radius about d / (4 sin s), with s half the excess. Tighter than a cable bends is two
    // cables side by side, or one crossing over another (one lost where the other comes into
    // view) — where the far end lies clear of the near one's line by more than the two radii, so
    // that two cables could lie there; closer, the S is the ends' tangent errors.
    let s_half = 0.5 * (a1 + a2 - turn);
    let offset = d * a1.min(a2).sin();
    if d > MIN_BEND_GAP
        && s_half > MIN_S_ANGLE.to_radians()
        && offset > ra + rb
        && d < 4.0 * MIN_BRIDGED_BEND * s_half.sin()
    {
        return None;
    }
    Some(d / max_gap + (a1 + a2) / std::f64::consts::FRAC_PI_2 + 2.0 * (ra - rb).abs() / ra.max(rb))
}

/// The cubic Hermite basis at `s` in [0, 1]: the weights of p0, m0, p1, m1.
fn hermite_basis(s: f64) -> [f64; 4] {
    let s2 = s * s;
    let s3 = s2 * s;
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

fn hermite(p0: V3, m0: V3, p1: V3, m1: V3, s: f64) -> V3 {
    let [h00, h10, h01, h11] = hermite_basis(s);
    add(
        add(scale(p0, h00), scale(m0, h10)),
        add(scale(p1, h01), scale(m1, h11)),
    )
}

/// Points strictly between two ends on the Hermite bridge, about `step` apart.
pub fn bridge_points(pa: V3, ta: V3, pb: V3, tb: V3, step: f64) -> Vec<V3> {
    let d = dist(pa, pb);
    let n = (d / step).ceil() as usize;
    let m0 = scale(ta, d);
    let m1 = scale(tb, -d);
    (1..n)
        .map(|k| hermite(pa, m0, pb, m1, k as f64 / n as f64))
        .collect()
}

/// Points strictly between two ends `pa` and `pb` on the path of a cable hidden round a corner
/// `c`: straight towards the corner, a circular arc tangent to both legs, straight on to `pb`,
/// about `step` apart. The arc is the widest that fits (it starts at the end of the shorter leg):
/// a cable takes the gentlest bend the two pieces leave room for. Falls back to the straight
/// chord when the legs are degenerate.
pub fn corner_bridge_points(pa: V3, c: V3, pb: V3, step: f64) -> Vec<V3> {
    let (l1, l2) = (dist(pa, c), dist(c, pb));
    let straight = |a: V3, b: V3| -> Vec<V3> {
        let n = (dist(a, b) / step).ceil().max(1.0) as usize;
        (1..n).map(|k| lerp(a, b, k as f64 / n as f64)).collect()
    };
    if l1 < 1e-9 || l2 < 1e-9 {
        return straight(pa, pb);
    }
    let (u1, u2) = (scale(sub(c, pa), 1.0 / l1), scale(sub(pb, c), 1.0 / l2));
    let cos = dot(u1, u2).clamp(-1.0, 1.0);
    let turn = cos.acos();
    // Straight on (nothing to round) or turned back (no arc of finite radius).
    if !(1e-6..=std::f64::consts::PI - 1e-3).contains(&turn) {
        return straight(pa, pb);
    }
    let tl = l1.min(l2);
    let radius = tl / (0.5 * turn).tan();
    let (t1, t2) = (sub(c, scale(u1, tl)), add(c, scale(u2, tl)));
    // Centre on the inner bisector; e1 from the centre to the first tangent point, e2 = u1 the
    // direction of travel there.
    let inward = sub(u2, u1);
    let centre = add(c, scale(inward, radius / (0.5 * turn).cos() / norm(inward)));
    let e1 = scale(sub(t1, centre), 1.0 / radius);
    let mut out = straight(pa, t1);
    if dist(pa, t1) > 1e-9 {
        out.push(t1);
    }
    let n = (radius * turn / step).ceil().max(1.0) as usize;
    for k in 1..n {
        let a = turn * k as f64 / n as f64;
        out.push(add(
            centre,
            add(scale(e1, radius * a.cos()), scale(u1, radius * a.sin())),
        ));
    }
    if dist(t2, pb) > 1e-9 {
        out.push(t2);
        out.extend(straight(t2, pb));
    }
    out
}

/// [`corner_bridge_points`] for a corner found in plan: the path is rounded in plan, and its
/// height follows the cubic Hermite between the ends' heights with the ends' slopes (`ta`, `tb`
/// outward unit tangents), so a cable sagging between its brackets dips on the hidden stretch as
/// its ends say.
pub fn plan_corner_bridge_points(pa: V3, ta: V3, c: V3, pb: V3, tb: V3, step: f64) -> Vec<V3> {
    let flat = |p: V3| [p[0], p[1], 0.0];
    let mut pts = corner_bridge_points(flat(pa), flat(c), flat(pb), step);
    let mut s = Vec::with_capacity(pts.len() + 1);
    let mut prev = flat(pa);
    let mut acc = 0.0;
    for p in &pts {
        acc += dist(prev, *p);
        s.push(acc);
        prev = *p;
    }
    let total = acc + dist(prev, flat(pb));
    if total < 1e-9 {
        return pts;
    }
    let slope = |t: V3| {
        let h = t[0].hypot(t[1]);
        if h < 1e-6 {
            0.0
        } else {
            t[2] / h
        }
    };
    // dz/ds along the way from pa to pb: outward at pa, inward at pb.
    let (m0, m1) = (slope(ta) * total, -slope(tb) * total);
    for (p, &si) in pts.iter_mut().zip(&s) {
        let h = hermite_basis(si / total);
        p[2] = h[0] * pa[2] + h[1] * m0 + h[2] * pb[2] + h[3] * m1;
    }
    pts
}

/// Joins branches across gaps into cables.
pub fn join(branches: &[Branch], tp: &TraceParams) -> Vec<RawCable> {
    let nb = branches.len();
    let span = (4.0 * tp.h).clamp(0.1, 0.25);
    let ends: Vec<[(V3, V3); 2]> = branches
        .iter()
        .map(|b| {
            [
                (b.pts[0], end_tangent(&b.pts, true, span)),
                (b.pts[b.pts.len() - 1], end_tangent(&b.pts, false, span)),
            ]
        })
        .collect();
    let mut cands: Vec<(f64, usize, usize, usize, usize)> = Vec::new();
    for a in 0..nb {
        for ea in 0..2 {
            for b in (a + 1)..nb {
                for eb in 0..2 {
                    let (pa, ta) = ends[a][ea];
                    let (pb, tb) = ends[b][eb];
                    if let Some(c) = bridge_cost(
                        pa,
                        ta,
                        branches[a].radius,
                        pb,
                        tb,
                        branches[b].radius,
                        tp.max_gap,
                        tp.h,
                    ) {
                        cands.push((c, a, ea, b, eb));
                    }
                }
            }
        }
    }
    cands.sort_by(|x, y| {
        x.0.total_cmp(&y.0)
            .then((x.1, x.2, x.3, x.4).cmp(&(y.1, y.2, y.3, y.4)))
    });
    let mut parent: Vec<usize> = (0..nb).collect();
    let mut link: Vec<[Option<(usize, usize)>; 2]> = vec![[None, None]; nb];
    for (_, a, ea, b, eb) in cands {
        if link[a][ea].is_some() || link[b][eb].is_some() {
            continue;
        }
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra == rb {
            continue;
        }
        parent[ra] = rb;
        link[a][ea] = Some((b, eb));
        link[b][eb] = Some((a, ea));
    }
    let mut visited = vec![false; nb];
    let mut out = Vec::new();
    for start in 0..nb {
        if visited[start] {
            continue;
        }
        // Start from a free end of this group.
        let e_in = if link[start][0].is_none() {
            0
        } else if link[start][1].is_none() {
            1
        } else {
            continue; // interior of a chain; reached from its free end
        };
        let mut pts: Vec<V3> = Vec::new();
        let mut measured: Vec<bool> = Vec::new();
        let mut rsum = 0.0;
        let mut wsum = 0.0;
        let mut c = start;
        let mut e = e_in;
        loop {
            visited[c] = true;
            let b = &branches[c];
            let seq: Vec<V3> = if e == 0 {
                b.pts.clone()
            } else {
                b.pts.iter().rev().copied().collect()
            };
            if let Some(&last) = pts.last() {
                let (_, t_prev) = ends_out(&pts);
                let t_in = ends[c][e].1;
                for q in bridge_points(last, t_prev, seq[0], t_in, 0.01) {
                    pts.push(q);
                    measured.push(false);
                }
            }
            let l = polyline_length(&seq).max(1e-3);
            rsum += b.radius * l;
            wsum += l;
            measured.extend(std::iter::repeat_n(true, seq.len()));
            pts.extend(seq);
            let e_out = 1 - e;
            match link[c][e_out] {
                Some((c2, e2)) if !visited[c2] => {
                    c = c2;
                    e = e2;
                }
                _ => break,
            }
        }
        out.push(RawCable {
            pts,
            measured,
            radius: rsum / wsum.max(1e-12),
        });
    }
    out
}

fn ends_out(pts: &[V3]) -> (V3, V3) {
    (pts[pts.len() - 1], end_tangent(pts, false, 0.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Round a plan corner the bridge keeps to the arc in plan and dips as the ends' slopes say:
    /// a cable sagging between its brackets (both ends sloping down 5 % towards the hidden
    /// stretch, at one height) is lowest half-way.
    #[test]
    fn a_plan_corner_bridge_sags_as_its_ends_slope() {
        let g = 0.05;
        let n = (1.0f64 + g * g).sqrt();
        // corner (1, 0) of legs 1 m: arc of radius 1 about (0, 1) from (0, 0) to (1, 1)
        let (pa, pb) = ([0.0, 0.0, 0.5], [1.0, 1.0, 0.5]);
        let (ta, tb) = ([1.0 / n, 0.0, -g / n], [0.0, 1.0 / n, -g / n]);
        let pts = plan_corner_bridge_points(pa, ta, [1.0, 0.0, 0.5], pb, tb, 0.02);
        assert!(pts.len() > 70);
        for p in &pts {
            assert!((p[0].hypot(p[1] - 1.0) - 1.0).abs() < 1e-9, "{p:?} off the arc");
            assert!(p[2] < 0.5);
        }
        let low = pts.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        let mid = pts[pts.len() / 2];
        assert!((mid[2] - low).abs() < 1e-4, "lowest half-way");
        // the Hermite sag of a path of length L with end slopes g: L g / 4
        let len = std::f64::consts::FRAC_PI_2;
        assert!((0.5 - low - len * g / 4.0).abs() < 1e-3, "sag {}", 0.5 - low);
    }

    #[test]
    fn bridges_a_bend_and_keeps_parallel_cables_apart() {
        // Two parallel lines 5 cm apart, each broken by a 0.3 m gap.
        let mk = |y: f64, x0: f64, x1: f64| Branch {
            pts: (0..=((x1 - x0) / 0.02) as usize)
                .map(|i| [x0 + 0.02 * i as f64, y, 0.5])
                .collect(),
            radius: 0.025,
        };
        let bs = vec![
            mk(0.0, 0.0, 1.0),
            mk(0.05, 0.0, 1.0),
            mk(0.0, 1.3, 2.0),
            mk(0.05, 1.3, 2.0),
        ];
        let tp = TraceParams {
            h: 0.04,
            max_gap: 0.4,
            sigma_start: 0.8,
            eps: 0.003,
        };
        let cables = join(&bs, &tp);
        assert_eq!(cables.len(), 2);
        for c in &cables {
            let y = c.pts[0][1];
            assert!(c.pts.iter().all(|p| (p[1] - y).abs() < 1e-6));
            assert!(c.measured.iter().filter(|m| !**m).count() >= 25);
        }
    }

    #[test]
    fn a_bridge_tighter_than_a_cable_bends_is_refused() {
        // A cable along -x lost at the origin; 0.35 m on, a piece heading +y (90° round): a bend
        // of 0.25 m radius, as a bracket arm (radius 17 mm) reaching for the wall next to the
        // cable (28 mm) would make (1M network seed 3 W-009).
        let ta = [-1.0, 0.0, 0.0];
        let q = [-0.25, 0.25, 0.0];
        let tb = [0.0, -1.0, 0.0]; // outward from its end, back towards the cable
        assert!(bridge_cost([0.0; 3], ta, 0.028, q, tb, 0.017, 0.4, 0.025).is_none());
        // of like radii it may be one cable with an end tangent off: bridged
        assert!(bridge_cost([0.0; 3], ta, 0.028, q, tb, 0.025, 0.4, 0.025).is_some());
        // The same 90° over a 0.57 m chord is a 0.4 m bend (the samples' tightest), and 45° of a
        // 0.4 m bend over a 0.3 m gap too: bridged.
        let (r, a) = (0.4, 45f64.to_radians());
        let q = [-r * a.sin(), r * (1.0 - a.cos()), 0.0];
        let tb = [a.cos(), -a.sin(), 0.0];
        assert!(bridge_cost([0.0; 3], ta, 0.028, q, tb, 0.028, 0.4, 0.025).is_some());
        let q = [-0.4, 0.4, 0.0];
        assert!(bridge_cost([0.0; 3], ta, 0.028, q, tb_of(90.0), 0.028, 0.6, 0.025).is_some());
    }

    #[test]
    fn an_s_bridge_to_a_cable_crossing_over_is_refused() {
        // 1M network seed 1 W-001 (turned so that the near end runs along -x): a 22 mm cable at
        // the floor rack, lost where another of 22 mm crossing over it comes into view 0.24 m
        // higher and 0.24 m on, heading 26° off: 45° and 47° to the chord, a bridge of two 0.16 m
        // bends (an S), not one cable.
        let ta = [-1.0, 0.0, 0.0];
        let b = [-0.244, 0.042, 0.237];
        let tb = [0.892, 0.419, -0.13];
        assert!(bridge_cost([0.0; 3], ta, 0.022, b, tb, 0.022, 0.45, 0.025).is_none());
        // A parallel S over 0.16 m, the far end 6 cm up: two cables of 22 mm could lie so, one
        // of 50 mm not (6 cm is less than the two radii: its end tangents are off). And a smooth
        // 25° bend over 0.35 m: bridged.
        let a = 22f64.to_radians();
        let b = [-0.16 * a.cos(), 0.0, 0.16 * a.sin()];
        assert!(bridge_cost([0.0; 3], ta, 0.022, b, [1.0, 0.0, 0.0], 0.022, 0.45, 0.025).is_none());
        assert!(bridge_cost([0.0; 3], ta, 0.05, b, [1.0, 0.0, 0.0], 0.05, 0.45, 0.025).is_some());
        let (r, a) = (0.8, 25f64.to_radians());
        let b = [-r * a.sin(), r * (1.0 - a.cos()), 0.0];
        assert!(bridge_cost([0.0; 3], ta, 0.022, b, tb_of(25.0), 0.022, 0.45, 0.025).is_some());
    }

    fn tb_of(deg: f64) -> V3 {
        // the outward tangent at the far end of a bend of `deg` from -x, turning towards +y
        let a = deg.to_radians();
        [a.cos(), -a.sin(), 0.0]
    }
}
