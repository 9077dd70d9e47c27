//! Delaunay triangulation, alpha shapes and the adaptive alpha (the paper's boundary condition
//! checking and curvature complexity analysis).
//!
//! The alpha shape at `alpha` is the union of the Delaunay triangles whose circumradius is at most
//! `alpha`. Triangles are sorted by circumradius once, so the shape at any alpha is a prefix of that
//! order; the boundary check runs an incremental union-find over that prefix, which finds exactly
//! the alpha a bisection over the (monotone) condition converges to, without re-triangulating.

use super::fit::fit_line;
use super::grid::Prepared;
use super::{ContourOptions, STAGE};
use crate::error::{Error, Result};
use rayon::prelude::*;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation};

/// A triangulation vertex: a grid centroid and whether wall points made it.
#[derive(Debug, Clone, Copy)]
struct Vertex {
    p: Point2<f64>,
    wall: bool,
    /// Index in the input points.
    id: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

const NONE: u32 = u32::MAX;

/// Reusable buffers of [`Mesh::largest_filled`].
#[derive(Default)]
pub(crate) struct Scratch {
    outside: Vec<bool>,
    stack: Vec<u32>,
    parent: Vec<u32>,
    size: Vec<u32>,
}

/// A triangulation as flat arrays.
pub(crate) struct Mesh {
    pub pts: Vec<[f64; 2]>,
    /// Vertices of each triangle, counter-clockwise; edge `i` runs from `tris[t][i]` to `tris[t][(i+1)%3]`.
    pub tris: Vec<[u32; 3]>,
    /// The triangle across edge `i`, or `NONE` on the convex hull.
    pub nbr: Vec<[u32; 3]>,
    /// Circumradius of each triangle.
    pub radius: Vec<f64>,
    /// Triangles by increasing circumradius.
    pub order: Vec<u32>,
    /// Position of each triangle in `order`: it belongs to the shape of the first `k` iff `rank < k`.
    pub rank: Vec<u32>,
    /// Length of edge `i` of triangle `t`, at `3 t + i`.
    pub elen: Vec<f64>,
    /// For a convex hull vertex, `3 t + i` of the hull edge `i` of triangle `t` that starts at it.
    pub hull_start: Vec<u32>,
}

fn circumradius(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let la = ((b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2)).sqrt();
    let lb = ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt();
    let lc = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let area2 = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
    if area2 <= 1e-18 * (la * lb).max(1e-300) {
        f64::INFINITY
    } else {
        la * lb * lc / (2.0 * area2)
    }
}

/// See [`dashed_gaps`]: the band (m) a dashed wall's places lie in about their line (and their
/// largest RMS distance from it), the fewest places on the line, how far (m) beyond `wall_gap`
/// the places around a place are gathered, the band (m) beside the line that must stay nearly
/// empty, and the radius (m) around a gap's middle searched for floor on both sides.
const DASH_BAND: f64 = 0.01;
const DASH_MIN: usize = 4;
const DASH_REACH: f64 = 0.2;
const DASH_BESIDE: f64 = 0.08;
const DASH_FLOOR: f64 = 0.1;

/// A wall seen at a grazing angle, or from far away, is a dashed line in plan: clumps a scan
/// column wide, 10–30 cm apart. Its clumps are too short to be the runs [`wall_bridges`] joins,
/// and the floor's edge stops short of the wall, so the Delaunay edges between them are missing
/// and the alpha disc passes between the clumps into the chamber. The gap from a wall place to
/// the next one along the wall is returned (indices into `w3`) when
/// * of the lines through the place and another place within `wall_gap` + [`DASH_REACH`], the
///   one most places lie on (within [`DASH_BAND`]; refitted, RMS at most [`DASH_BAND`]) holds at
///   least [`DASH_MIN`] of them in three clumps or more (two clumps always make a line);
/// * fewer than a third as many places lie close beside the line (from 2 [`DASH_BAND`] to
///   [`DASH_BESIDE`]), not counting a wall that crosses it at a corner: clutter lines up by
///   chance, but with its other places beside the line;
/// * the gap is longer than half of `wall_link` (shorter ones are Delaunay edges anyway) and at
///   most `wall_gap`, the line reaches at least `wall_link` behind the place, and the wall goes
///   on past the far end, along the line or round a corner: a lone place after a long unseen
///   stretch is no dash, and joining it alone makes a spike in the outline.
fn dashed_gaps(
    w3: &[[f64; 3]],
    index: &crate::cloud::SpatialIndex,
    wall_link: f64,
    wall_gap: f64,
) -> Vec<[usize; 2]> {
    use super::fit::{cross, norm, sub};
    // gaps longer than this are no Delaunay edge between the places when the floor's places
    // lie close by; shorter ones always are
    let step = 0.5 * wall_link;
    let found: Vec<Vec<[usize; 2]>> = (0..w3.len())
        .into_par_iter()
        .map(|a| {
            let q = [w3[a][0], w3[a][1]];
            let near = index.within(&w3[a], wall_gap + DASH_REACH);
            if near.len() < DASH_MIN {
                return Vec::new();
            }
            let xy: Vec<[f64; 2]> = near.iter().map(|&j| [w3[j][0], w3[j][1]]).collect();
            // the wall's line through the place: of the lines through it and another place, the
            // one most places lie on (a wall around a corner, clutter beside it are off it),
            // refitted to them
            let within = |d: [f64; 2], o: [f64; 2], band: f64| -> Vec<usize> {
                (0..xy.len())
                    .filter(|&k| cross(d, sub(xy[k], o)).abs() <= band)
                    .collect()
            };
            let mut best: Option<Vec<usize>> = None;
            for p in &xy {
                let v = sub(*p, q);
                let l = norm(v);
                if l <= wall_link {
                    continue;
                }
                // scored in the narrow band: a line tilted across the wall's clumps gathers
                // as many places in the wide one
                let on = within([v[0] / l, v[1] / l], q, DASH_BAND);
                if best.as_ref().is_none_or(|b| on.len() > b.len()) {
                    best = Some(on);
                }
            }
            let Some(on) = best.filter(|b| b.len() >= DASH_MIN) else {
                return Vec::new();
            };
            let on_xy: Vec<[f64; 2]> = on.iter().map(|&k| xy[k]).collect();
            let Some((line, _)) = fit_line(&on_xy, None) else {
                return Vec::new();
            };
            let on = within(line.d, line.p, 2.0 * DASH_BAND);
            let rms =
                (on.iter().map(|&k| line.side(xy[k]).powi(2)).sum::<f64>() / on.len().max(1) as f64).sqrt();
            // three clumps at least: two always make a line
            let mut ts: Vec<f64> = on.iter().map(|&k| line.at(xy[k])).collect();
            ts.sort_by(f64::total_cmp);
            let clumps = 1 + ts.windows(2).filter(|w| w[1] - w[0] > step).count();
            // clutter lines up by chance, but with its other places close beside the line; a
            // wall crossing the line at a corner is not beside it
            let ts_all: Vec<[f64; 2]> = xy.iter().map(|p| [line.at(*p), line.side(*p)]).collect();
            let crossing = |p: [f64; 2]| {
                ts_all.iter().any(|r| {
                    (r[0] - p[0]).abs() <= DASH_BAND
                        && (1.5 * DASH_BAND..=5.0 * DASH_BAND).contains(&(r[1] - p[1]).abs())
                })
            };
            let beside = ts_all
                .iter()
                .filter(|p| (2.0 * DASH_BAND..=DASH_BESIDE).contains(&p[1].abs()) && !crossing(**p))
                .count();
            if on.len() < DASH_MIN
                || clumps < 3
                || rms > DASH_BAND
                || line.side(q).abs() > 2.0 * DASH_BAND
                || 3 * beside > on.len()
            {
                return Vec::new();
            }
            let t0 = line.at(q);
            let mut pairs = Vec::new();
            for sign in [1.0, -1.0] {
                // the next place along the wall on this side, and how far the line reaches behind
                let mut next: Option<(f64, usize)> = None;
                let mut behind = 0.0f64;
                for (k, &[tk, side]) in ts_all.iter().enumerate() {
                    if side.abs() > 2.0 * DASH_BAND {
                        continue;
                    }
                    let t = sign * (tk - t0);
                    behind = behind.max(-t);
                    if t > 1e-9 && next.is_none_or(|(nt, _)| t < nt) {
                        next = Some((t, near[k]));
                    }
                }
                // the wall goes on past the gap's far end: on along the line (as far as it reaches
                // behind the place), or round a corner (wall places off the line near the end)
                let goes_on = |b: usize, gap: f64| {
                    index.within(&w3[b], wall_gap).into_iter().any(|j| {
                        let p = [w3[j][0], w3[j][1]];
                        let side = line.side(p).abs();
                        let t = sign * (line.at(p) - t0);
                        side <= 2.0 * DASH_BAND && t >= gap + wall_link || side > 2.0 * DASH_BAND
                    })
                };
                if let Some((gap, b)) = next {
                    if gap > step && gap <= wall_gap && behind >= wall_link && goes_on(b, gap) {
                        pairs.push([a.min(b), a.max(b)]);
                    }
                }
            }
            pairs
        })
        .collect();
    let mut out: Vec<[usize; 2]> = found.into_iter().flatten().collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// A hidden corner proposed for an end: (reach sum, the other end, the corner, the shorter reach).
type HiddenCorner = (f64, usize, [f64; 2], f64);

/// See [`wall_bridges`]: the side clearance (m) of a gap on the outline.
const BRIDGE_CLEARANCE: f64 = 0.25;

/// Gaps in the walls' footprint (a cable's shadow on the wall, a duct opening, a stretch no
/// station saw) that the outline should cross as a wall, not enter: solid links for the
/// triangulation, found from the wall points themselves rather than from Delaunay edges (floor
/// points in the gap or strays outside it often leave no edge between its two ends).
///
/// An *end* is a wall point where a straight run of wall points stops: its neighbours near the
/// run's line reach back at least `wall_link` (and 10 cm) without a gap of half of `wall_link`,
/// and nothing of that line lies ahead within `2 wall_link` (and 20 cm). Two ends more than
/// `wall_link` and at most `wall_gap` apart are joined
/// * straight when their runs face each other on one line (within 8°; the far end off the near
///   run's line by at most 1.5 cm + 5 % of the gap, and `wall_link / 2`) and no other wall points
///   lie beside the gap within [`BRIDGE_CLEARANCE`];
/// * through the corner where their lines meet when the runs turn by 30°–150°, each reaching it
///   within `wall_gap`, both ends choosing each other (the nearest corner), both runs straight
///   (the nearer and farther halves of the run's window within 5°), and the corner sharp:
///   one run ends within `wall_link` of it, or the floor reaches within `wall_link` of it (a
///   rounded corner that no station saw keeps its floor outline).
///
/// Returns the corner points added (indices `points.len()..`) and the joined pairs.
fn wall_bridges(
    points: &[[f64; 2]],
    is_wall: &[bool],
    wall_link: f64,
    wall_gap: f64,
) -> (Vec<[f64; 2]>, Vec<[usize; 2]>) {
    let is_wall = |i: usize| is_wall.get(i).copied().unwrap_or(false);
    let walls: Vec<usize> = (0..points.len()).filter(|&i| is_wall(i)).collect();
    if walls.len() < 8 || wall_gap.is_nan() || wall_link.is_nan() || wall_gap <= wall_link || wall_link <= 0.0
    {
        return (Vec::new(), Vec::new());
    }
    let w3: Vec<[f64; 3]> = walls.iter().map(|&i| [points[i][0], points[i][1], 0.0]).collect();
    let index = crate::cloud::SpatialIndex::new(&w3);
    let reach = (2.0 * wall_link).max(0.2);
    let back = wall_link.max(0.1);
    // the principal axis of some of the wall points (they are distinct grid centroids)
    let axis = |nb: &[usize]| {
        let xy: Vec<[f64; 2]> = nb.iter().map(|&j| [w3[j][0], w3[j][1]]).collect();
        fit_line(&xy, None).map_or([1.0, 0.0], |(l, _)| l.d)
    };
    let tip = 0.3 * wall_link;
    let band = 0.35 * wall_link;
    // per wall point, when it ends a straight, continuous run: its free direction, and whether the
    // run is straight enough to make a hidden corner
    let ends: Vec<Option<([f64; 2], bool)>> = w3
        .par_iter()
        .map(|q| {
            let local = index.within(q, wall_link);
            if local.len() < 3 {
                return None;
            }
            let d0 = axis(&local);
            // the run: the wall points near the line through q (a wall around a corner, clutter
            // beside the wall are not part of it)
            let nb = index.within(q, reach);
            let off = |j: usize, d: [f64; 2]| ((w3[j][1] - q[1]) * d[0] - (w3[j][0] - q[0]) * d[1]).abs();
            let run: Vec<usize> = nb.iter().copied().filter(|&j| off(j, d0) <= band).collect();
            if run.len() < 4 {
                return None;
            }
            let d = axis(&run);
            let at = |j: usize| (w3[j][0] - q[0]) * d[0] + (w3[j][1] - q[1]) * d[1];
            let mut along: Vec<f64> = run
                .iter()
                .filter(|&&j| off(j, d) <= band)
                .map(|&j| at(j))
                .collect();
            along.sort_by(f64::total_cmp);
            // nothing of the wall's line ahead; behind, a continuous run reaching back most of the way
            let ahead = |sign: f64| nb.iter().any(|&j| sign * at(j) > tip && off(j, d) <= 1.5 * band);
            let continuous = |xs: &[f64]| xs.windows(2).all(|w| w[1] - w[0] <= 0.5 * wall_link);
            let (lo, hi) = (along[0], along[along.len() - 1]);
            // a straight wall: the run's nearer and farther halves have one direction; on an arc
            // (the visible part of a rounded corner) they differ. A run shorter than the window
            // cannot tell: no hidden corner from it
            let straight = |sign: f64| {
                let half = 0.5 * reach;
                let pick = |near: bool| -> Vec<usize> {
                    run.iter()
                        .copied()
                        .filter(|&j| off(j, d) <= band && (-sign * at(j) <= half) == near)
                        .collect()
                };
                let (n, f) = (pick(true), pick(false));
                if n.len() < 3 || f.len() < 3 {
                    return false;
                }
                let (an, af) = (axis(&n), axis(&f));
                (an[0] * af[0] + an[1] * af[1]).abs() >= 5f64.to_radians().cos()
            };
            if !ahead(1.0) && lo <= -back && continuous(&along) {
                Some((d, straight(1.0)))
            } else if !ahead(-1.0) && hi >= back && continuous(&along) {
                Some(([-d[0], -d[1]], straight(-1.0)))
            } else {
                None
            }
        })
        .collect();
    // A gap on the outline has no other wall beside it: wall points within BRIDGE_CLEARANCE of
    // its middle part, off its line, mean it lies inside (between cables or brackets along a
    // wall, in front of the wall itself).
    let clear = |p: [f64; 2], q: [f64; 2]| {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let l = dx.hypot(dy);
        if l <= 0.0 {
            return true;
        }
        let e = [dx / l, dy / l];
        let m = [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.0];
        !index.within(&m, 0.5 * l + BRIDGE_CLEARANCE).into_iter().any(|j| {
            let (vx, vy) = (w3[j][0] - p[0], w3[j][1] - p[1]);
            let t = vx * e[0] + vy * e[1];
            let off = (vy * e[0] - vx * e[1]).abs();
            t > 0.2 * l && t < 0.8 * l && off > 0.5 * wall_link && off <= BRIDGE_CLEARANCE
        })
    };
    let cos15 = 15f64.to_radians().cos();
    let mut out: Vec<[usize; 2]> = Vec::new();
    // per end: its nearest hidden corner (reach sum, other end, corner, the shorter reach)
    let mut corner_of: Vec<Option<HiddenCorner>> = vec![None; walls.len()];
    for (a, ua) in ends.iter().enumerate() {
        let Some((ua, run_a)) = *ua else { continue };
        let mut best: Option<(f64, usize)> = None;
        for b in index.within(&w3[a], wall_gap) {
            let Some((ub, run_b)) = ends[b] else { continue };
            let (dx, dy) = (w3[b][0] - w3[a][0], w3[b][1] - w3[a][1]);
            let l = dx.hypot(dy);
            if l <= wall_link {
                continue;
            }
            let facing = -(ua[0] * ub[0] + ua[1] * ub[1]);
            if facing < cos15 {
                // both walls straight up to their ends (not the visible part of an arc)
                if !(run_a && run_b) {
                    continue;
                }
                // Two runs at an angle: a corner hidden between their ends when both reach it
                // straight on (each at most `wall_gap`), turning by 30°–150°.
                let cross = ua[0] * ub[1] - ua[1] * ub[0];
                if facing.abs() > 30f64.to_radians().cos() || cross.abs() < 30f64.to_radians().sin() {
                    continue;
                }
                // a + s ua = b + t ub
                let sa = (dx * ub[1] - dy * ub[0]) / cross;
                let tb = (dx * ua[1] - dy * ua[0]) / cross;
                if sa < -tip || tb < -tip || sa > wall_gap || tb > wall_gap {
                    continue;
                }
                let p = [w3[a][0] + sa * ua[0], w3[a][1] + sa * ua[1]];
                if corner_of[a].is_none_or(|c| sa + tb < c.0) {
                    corner_of[a] = Some((sa + tb, b, p, sa.min(tb)));
                }
                continue;
            }
            // the two runs face each other on one line
            let off = (dy * ua[0] - dx * ua[1]).abs();
            if facing < 8f64.to_radians().cos()
                || off > (0.5 * wall_link).min(0.015 + 0.05 * l)
                || dx * ua[0] + dy * ua[1] <= 0.0
            {
                continue;
            }
            if best.is_none_or(|(bl, _)| l < bl) {
                best = Some((l, b));
            }
        }
        if let Some((_, b)) = best {
            let pair = [walls[a.min(b)], walls[a.max(b)]];
            if !out.contains(&pair) && clear([w3[a][0], w3[a][1]], [w3[b][0], w3[b][1]]) {
                out.push(pair);
            }
        }
    }
    // A dashed wall's gaps, where the floor lies on one side only (clutter standing in the
    // chamber lines up by chance, with floor all round)
    let dashed = dashed_gaps(&w3, &index, wall_link, wall_gap);
    let mut extra: Vec<[f64; 2]> = Vec::new();
    if dashed.is_empty() && corner_of.iter().all(Option::is_none) {
        return (extra, out);
    }
    let floor: Vec<[f64; 3]> = (0..points.len())
        .filter(|&i| !is_wall(i))
        .map(|i| [points[i][0], points[i][1], 0.0])
        .collect();
    let floor_index = crate::cloud::SpatialIndex::new(&floor);
    let one_sided = |p: [f64; 2], q: [f64; 2]| {
        let l = (q[0] - p[0]).hypot(q[1] - p[1]);
        let gap = super::fit::Line {
            p,
            d: [(q[0] - p[0]) / l, (q[1] - p[1]) / l],
        };
        let m = [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.0];
        let (mut left, mut right) = (0, 0);
        for j in floor_index.within(&m, (0.5 * l).max(DASH_FLOOR)) {
            let side = gap.side([floor[j][0], floor[j][1]]);
            if side > 2.0 * DASH_BAND {
                left += 1;
            } else if side < -2.0 * DASH_BAND {
                right += 1;
            }
        }
        left.min(right) < 2
    };
    for [a, b] in dashed {
        let (p, q) = ([w3[a][0], w3[a][1]], [w3[b][0], w3[b][1]]);
        let pair = [walls[a], walls[b]];
        if !out.contains(&pair) && clear(p, q) && one_sided(p, q) {
            out.push(pair);
        }
    }
    // A hidden corner is kept when both ends chose each other and it is sharp, not a rounded one
    // no station saw: one run reaches it (its end is on the other run's line), or the floor does.
    for a in 0..walls.len() {
        let Some((_, b, p, reach_min)) = corner_of[a] else {
            continue;
        };
        if a > b || corner_of[b].is_none_or(|c| c.1 != a) {
            continue;
        }
        if reach_min > wall_link
            && floor_index
                .nearest_one(&[p[0], p[1], 0.0])
                .is_none_or(|(_, d)| d > wall_link)
        {
            continue;
        }
        let k = points.len() + extra.len();
        extra.push(p);
        out.push([walls[a], k]);
        out.push([k, walls[b]]);
    }
    (extra, out)
}

impl Mesh {
    /// Triangulates `points`; edges between two `is_wall` points no longer than `wall_link` are
    /// solid: the alpha disc never passes them (the walls' footprint is the outline).
    ///
    /// Longer edges between wall points, up to `wall_gap`, are solid too when they run along the
    /// wall at both ends (within 25° of the wall direction there): they bridge gaps in the walls'
    /// footprint, while links across a corner or an arm (at an angle to the walls) stay open. And
    /// the gaps of [`wall_bridges`] are constrained edges of the triangulation (a constrained
    /// Delaunay triangulation), solid whatever points lie around them.
    pub fn new(points: &[[f64; 2]], is_wall: &[bool], wall_link: f64, wall_gap: f64) -> Result<Mesh> {
        let (extra, bridges) = wall_bridges(points, is_wall, wall_link, wall_gap);
        let n_in = points.len();
        let verts: Vec<Vertex> = points
            .iter()
            .zip(is_wall.iter().copied().chain(std::iter::repeat(false)))
            .chain(extra.iter().map(|p| (p, true)))
            .enumerate()
            .map(|(i, (p, w))| Vertex {
                p: Point2::new(p[0], p[1]),
                wall: w,
                id: i as u32,
            })
            .collect();
        let mut t: ConstrainedDelaunayTriangulation<Vertex> =
            ConstrainedDelaunayTriangulation::bulk_load(verts)
                .map_err(|e| Error::stage(STAGE, format!("Delaunay triangulation failed: {e:?}")))?;
        if !bridges.is_empty() {
            let mut handle = vec![None; n_in + extra.len()];
            for v in t.vertices() {
                if let Some(h) = handle.get_mut(v.data().id as usize) {
                    *h = Some(v.fix());
                }
            }
            for [a, b] in bridges {
                if let (Some(ha), Some(hb)) = (handle[a], handle[b]) {
                    if ha != hb && t.can_add_constraint(ha, hb) {
                        t.add_constraint(ha, hb);
                    }
                }
            }
        }
        let mut pts = vec![[0.0; 2]; t.num_vertices()];
        let mut wall = vec![false; t.num_vertices()];
        for v in t.vertices() {
            let p = v.position();
            pts[v.fix().index()] = [p.x, p.y];
            wall[v.fix().index()] = v.data().wall;
        }
        let nf = t.num_inner_faces();
        if nf == 0 {
            return Err(Error::stage(
                STAGE,
                format!(
                    "the {} distinct floor/wall places are collinear: they enclose no area",
                    pts.len()
                ),
            ));
        }
        let mut face_slot = vec![NONE; t.num_all_faces()];
        for (i, f) in t.inner_faces().enumerate() {
            face_slot[f.fix().index()] = i as u32;
        }
        let mut tris = Vec::with_capacity(nf);
        let mut bridged: Vec<bool> = Vec::with_capacity(3 * nf);
        let mut nbr = Vec::with_capacity(nf);
        let mut radius = Vec::with_capacity(nf);
        for f in t.inner_faces() {
            let e = f.adjacent_edges();
            bridged.extend((0..3).map(|i| t.is_constraint_edge(e[i].fix().as_undirected())));
            let v = [
                e[0].from().fix().index() as u32,
                e[1].from().fix().index() as u32,
                e[2].from().fix().index() as u32,
            ];
            let n = [0, 1, 2].map(|i| match e[i].rev().face().as_inner() {
                Some(g) => face_slot[g.fix().index()],
                None => NONE,
            });
            radius.push(circumradius(
                pts[v[0] as usize],
                pts[v[1] as usize],
                pts[v[2] as usize],
            ));
            tris.push(v);
            nbr.push(n);
        }
        let mut order: Vec<u32> = (0..nf as u32).collect();
        order.sort_unstable_by(|a, b| radius[*a as usize].total_cmp(&radius[*b as usize]));
        let mut rank = vec![0u32; nf];
        for (r, t) in order.iter().enumerate() {
            rank[*t as usize] = r as u32;
        }
        let mut hull_start = vec![NONE; pts.len()];
        for (t, nb) in nbr.iter().enumerate() {
            for i in 0..3 {
                if nb[i] == NONE {
                    hull_start[tris[t][i] as usize] = (3 * t + i) as u32;
                }
            }
        }
        // Local wall direction at each wall vertex: principal axis of it and its short wall links.
        let nv = pts.len();
        let mut mom = vec![[0.0f64; 5]; nv]; // sum dx, dy, dxx, dxy, dyy over linked neighbours
        for v in &tris {
            for i in 0..3 {
                let (a, b) = (v[i] as usize, v[(i + 1) % 3] as usize);
                if !(wall[a] && wall[b]) {
                    continue;
                }
                let (pa, pb) = (pts[a], pts[b]);
                let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
                if (dx * dx + dy * dy).sqrt() > wall_link {
                    continue;
                }
                for (k, s) in [(a, 1.0), (b, -1.0)] {
                    let m = &mut mom[k];
                    m[0] += s * dx;
                    m[1] += s * dy;
                    m[2] += dx * dx;
                    m[3] += dx * dy;
                    m[4] += dy * dy;
                }
            }
        }
        let dir: Vec<Option<[f64; 2]>> = mom
            .iter()
            .map(|m| {
                if m[2] + m[4] <= 0.0 {
                    return None;
                }
                let th = 0.5 * (2.0 * m[3]).atan2(m[2] - m[4]);
                Some([th.cos(), th.sin()])
            })
            .collect();
        let along = |a: usize, d: [f64; 2]| match dir[a] {
            Some(w) => (w[0] * d[0] + w[1] * d[1]).abs() >= 25f64.to_radians().cos(),
            None => false,
        };
        // Edge "lengths" for the alpha disc: solid wall links count as zero.
        let elen = tris
            .iter()
            .enumerate()
            .flat_map(|(ti, v)| {
                let p = v.map(|i| pts[i as usize]);
                let w = v.map(|i| wall[i as usize]);
                let bridged = &bridged;
                [0, 1, 2].map(move |i| {
                    let j = (i + 1) % 3;
                    let (a, b) = (p[i], p[j]);
                    let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                    let solid = bridged[3 * ti + i]
                        || w[i]
                            && w[j]
                            && (l <= wall_link
                                || (l <= wall_gap && {
                                    let d = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
                                    along(v[i] as usize, d) && along(v[j] as usize, d)
                                }));
                    if solid {
                        0.0
                    } else {
                        l
                    }
                })
            })
            .collect();
        Ok(Mesh {
            elen,
            hull_start,
            pts,
            tris,
            nbr,
            radius,
            order,
            rank,
        })
    }

    /// Number of triangles in the shape at `alpha`.
    pub fn count_at(&self, alpha: f64) -> usize {
        self.order.partition_point(|t| self.radius[*t as usize] <= alpha)
    }

    /// The filled shape of the first `k` triangles: every triangle that is kept or enclosed by kept
    /// ones (a hole). A triangle is outside when the alpha disc can roll into it from outside the
    /// convex hull: through not-kept triangles, across edges longer than 2 alpha.
    pub fn filled(&self, alpha: f64, outside: &mut Vec<bool>, stack: &mut Vec<u32>) {
        let k = self.count_at(alpha);
        let kept = |t: u32| (self.rank[t as usize] as usize) < k;
        // The alpha disc passes an edge only when the edge is longer than its diameter.
        let open = |t: usize, i: usize| self.elen[3 * t + i] > 2.0 * alpha;
        outside.clear();
        outside.resize(self.tris.len(), false);
        stack.clear();
        for (t, nb) in self.nbr.iter().enumerate() {
            if !kept(t as u32) && (0..3).any(|i| nb[i] == NONE && open(t, i)) {
                outside[t] = true;
                stack.push(t as u32);
            }
        }
        while let Some(t) = stack.pop() {
            for (i, &u) in self.nbr[t as usize].iter().enumerate() {
                if u != NONE && !outside[u as usize] && !kept(u) && open(t as usize, i) {
                    outside[u as usize] = true;
                    stack.push(u);
                }
            }
        }
    }

    /// The alpha of the shape made of the first `k` triangles (the largest circumradius in it).
    pub fn alpha_of(&self, k: usize) -> f64 {
        if k == 0 {
            0.0
        } else {
            self.radius[self.order[k - 1] as usize]
        }
    }

    /// Number of vertices in the largest vertex-connected component of the filled shape of the
    /// first `k` triangles (vertices on its boundary or inside it).
    pub fn largest_filled(&self, alpha: f64, scratch: &mut Scratch) -> usize {
        self.filled(alpha, &mut scratch.outside, &mut scratch.stack);
        let n = self.pts.len();
        let parent = &mut scratch.parent;
        parent.clear();
        parent.extend(0..n as u32);
        let size = &mut scratch.size;
        size.clear();
        size.resize(n, 1);
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                let g = p[p[x as usize] as usize];
                p[x as usize] = g;
                x = g;
            }
            x
        }
        let mut largest = 0usize;
        for (t, v) in self.tris.iter().enumerate() {
            if scratch.outside[t] {
                continue;
            }
            largest = largest.max(1);
            for (a, b) in [(v[0], v[1]), (v[1], v[2])] {
                let (ra, rb) = (find(parent, a), find(parent, b));
                if ra != rb {
                    let (big, small) = if size[ra as usize] >= size[rb as usize] {
                        (ra, rb)
                    } else {
                        (rb, ra)
                    };
                    parent[small as usize] = big;
                    size[big as usize] += size[small as usize];
                    largest = largest.max(size[big as usize] as usize);
                }
            }
        }
        largest
    }

    /// Boundary condition checking: the smallest alpha (a triangle's circumradius) whose filled
    /// shape has one component holding at least `need` vertices (all the others are strays),
    /// found by bisection over the sorted circumradii (the condition is monotone in alpha).
    /// Returns the alpha and the number of triangles of that shape; `None` when no alpha up to
    /// `alpha_max` passes.
    pub fn boundary_check(&self, need: usize, alpha_min: f64, alpha_max: f64) -> Option<(f64, usize)> {
        let mut sc = Scratch::default();
        let lo_k = self.count_at(alpha_min);
        let hi_k = self.count_at(alpha_max);
        if hi_k == 0 || self.largest_filled(alpha_max, &mut sc) < need {
            return None;
        }
        if self.largest_filled(alpha_min, &mut sc) >= need {
            return Some((alpha_min, lo_k));
        }
        // Invariant: fails at lo (lo_k triangles), passes at hi.
        let (mut lo, mut hi) = (lo_k, hi_k);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.largest_filled(self.alpha_of(mid), &mut sc) >= need {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((self.alpha_of(hi).max(alpha_min), hi))
    }

    /// The outer boundary of the shape made of the first `k` triangles with its holes filled: the
    /// loop between the outside (see [`Mesh::filled`]) and the rest that encloses the largest area;
    /// smaller separate pieces are dropped. At a vertex where the shape only touches itself the
    /// loop passes through (it turns through the outside), so it stays one loop. Vertices
    /// counter-clockwise, not repeated at the end; `None` when the shape is empty.
    pub fn outer_loop(&self, alpha: f64, sc: &mut Scratch) -> Option<(Vec<[f64; 2]>, f64)> {
        self.filled(alpha, &mut sc.outside, &mut sc.stack);
        let outside = &sc.outside;
        let inside = |t: u32| t != NONE && !outside[t as usize];
        let boundary = |t: u32, i: usize| !inside(self.nbr[t as usize][i]);
        let mut seen = vec![false; self.tris.len() * 3];
        let mut best: Option<(Vec<u32>, f64)> = None;
        let mut cur: Vec<u32> = Vec::new();
        for t0 in 0..self.tris.len() as u32 {
            if !inside(t0) {
                continue;
            }
            for i0 in 0..3 {
                if seen[t0 as usize * 3 + i0] || !boundary(t0, i0) {
                    continue;
                }
                cur.clear();
                let (mut t, mut i) = (t0, i0);
                let mut area2 = 0.0;
                let mut guard = 0usize;
                loop {
                    seen[t as usize * 3 + i] = true;
                    let tri = self.tris[t as usize];
                    let (a, v) = (tri[i], tri[(i + 1) % 3]);
                    cur.push(a);
                    let (pa, pv) = (self.pts[a as usize], self.pts[v as usize]);
                    area2 += pa[0] * pv[1] - pv[0] * pa[1];
                    // Turn counter-clockwise around v through the outside until the shape resumes.
                    let mut x = self.nbr[t as usize][i];
                    // The edge of `x` (or of the hull) arriving at v, as (triangle, edge index).
                    let mut prev_u = a;
                    let mut next: Option<(u32, usize)> = None;
                    for _ in 0..256 {
                        let (s_t, s_i) = if x == NONE {
                            // Across the outer face: the hull edge that starts at v.
                            let h = self.hull_start[v as usize];
                            if h == NONE {
                                break;
                            }
                            (h / 3, (h % 3) as usize)
                        } else {
                            // In x the shared edge runs v -> prev_u; the next edge around v
                            // (counter-clockwise) arrives at v from the third vertex.
                            let xt = self.tris[x as usize];
                            let Some(p) = xt.iter().position(|q| *q == v) else {
                                break;
                            };
                            let z = xt[(p + 2) % 3];
                            debug_assert_eq!(xt[(p + 1) % 3], prev_u);
                            let y = self.nbr[x as usize][(p + 2) % 3];
                            prev_u = z;
                            if y == NONE {
                                x = NONE;
                                continue;
                            }
                            let yt = self.tris[y as usize];
                            let Some(q) = yt.iter().position(|w| *w == v) else {
                                break;
                            };
                            (y, q)
                        };
                        if inside(s_t) {
                            next = Some((s_t, s_i));
                            break;
                        }
                        x = s_t;
                        prev_u = self.tris[s_t as usize][(s_i + 1) % 3];
                    }
                    let Some((nt, ni)) = next else { break };
                    t = nt;
                    i = ni;
                    guard += 1;
                    if seen[t as usize * 3 + i] || guard > seen.len() {
                        break;
                    }
                }
                let area = area2 / 2.0;
                if best.as_ref().is_none_or(|b| area > b.1) {
                    best = Some((cur.clone(), area));
                }
            }
        }
        best.filter(|b| b.0.len() >= 3 && b.1 > 0.0)
            .map(|(ids, area)| (ids.iter().map(|i| self.pts[*i as usize]).collect(), area))
    }
}

/// Curvature of each vertex of a closed contour: `λ_min / (λ_min + λ_max)` of the covariance of the
/// vertex and its `k` neighbours on each side (0 on a straight run, up to 0.5 where the contour
/// scatters equally in all directions).
pub fn vertex_curvature(contour: &[[f64; 2]], k: usize) -> Vec<f64> {
    let m = contour.len();
    if m < 3 {
        return vec![0.0; m];
    }
    let k = k.max(1).min((m - 1) / 2).max(1);
    let w = (2 * k + 1) as f64;
    (0..m)
        .map(|i| {
            let (mut sx, mut sy) = (0.0, 0.0);
            let c = contour[i];
            let nb = |j: isize| contour[((i as isize + j).rem_euclid(m as isize)) as usize];
            for j in -(k as isize)..=(k as isize) {
                let p = nb(j);
                sx += p[0] - c[0];
                sy += p[1] - c[1];
            }
            let (mx, my) = (sx / w, sy / w);
            let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
            for j in -(k as isize)..=(k as isize) {
                let p = nb(j);
                let (dx, dy) = (p[0] - c[0] - mx, p[1] - c[1] - my);
                xx += dx * dx;
                xy += dx * dy;
                yy += dy * dy;
            }
            let tr = xx + yy;
            if tr <= 0.0 {
                return 0.0;
            }
            let det = xx * yy - xy * xy;
            let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
            let lmin = (tr / 2.0 - disc).max(0.0);
            lmin / tr
        })
        .collect()
}

/// How many following alphas of the curvature complexity curve the settle test looks ahead.
const SETTLE_WINDOW: usize = 3;

/// Where the curvature complexity curve (`[alpha, complexity]`, alpha rising) has settled: the
/// first alpha whose complexity is within `settle` of the curve's drop (its maximum minus) above
/// the lowest complexity of the next [`SETTLE_WINDOW`] alphas. A curve that levels off and falls
/// again much later (large alphas bridge reflex corners, and the outline gets simpler by cutting
/// across them) settles where it levelled, not at the end of the second fall; a curve that keeps
/// falling settles where it stops, as with the curve's global minimum.
fn settled(curve: &[[f64; 2]], settle: f64) -> usize {
    let cmax = curve.iter().map(|c| c[1]).fold(f64::MIN, f64::max);
    (0..curve.len())
        .find(|&i| {
            let lo = curve[i..(i + SETTLE_WINDOW + 1).min(curve.len())]
                .iter()
                .map(|c| c[1])
                .fold(f64::MAX, f64::min);
            curve[i][1] <= lo + settle * (cmax - lo) + 1e-12
        })
        .unwrap_or(0)
}

/// Curvature complexity of a closed contour: the share of its vertices whose curvature
/// ([`vertex_curvature`]) exceeds `threshold`.
pub fn complexity(contour: &[[f64; 2]], k: usize, threshold: f64) -> f64 {
    if contour.is_empty() {
        return 0.0;
    }
    let c = vertex_curvature(contour, k);
    c.iter().filter(|x| **x > threshold).count() as f64 / c.len() as f64
}

/// The chosen alpha shape.
pub(crate) struct Shape {
    /// Outer boundary at the chosen alpha, local coordinates, counter-clockwise.
    pub outline: Vec<[f64; 2]>,
    pub chosen: f64,
    pub boundary_check: f64,
    pub curve: Vec<[f64; 2]>,
}

/// Adaptive alpha: boundary condition checking, then curvature complexity analysis.
pub(crate) fn adaptive(pts: &Prepared, opts: &ContourOptions) -> Result<Shape> {
    let mesh = Mesh::new(&pts.pts, &pts.is_wall, opts.wall_link * pts.cell, opts.wall_gap)?;
    let n = mesh.pts.len();
    let need = ((1.0 - opts.small_component_share) * n as f64).ceil() as usize;
    let need = need.clamp(1, n);
    let alpha1 = match mesh.boundary_check(need, opts.alpha_min, opts.alpha_max) {
        Some((a, _)) => a,
        None => {
            // No alpha in range joins the points: go on with the largest piece at alpha_max when it
            // is most of the points, else the input is not one floor.
            let mut sc = Scratch::default();
            let k = mesh.count_at(opts.alpha_max);
            if k > 0 && mesh.largest_filled(opts.alpha_max, &mut sc) * 2 >= n {
                opts.alpha_max
            } else {
                return Err(Error::stage(
                    STAGE,
                    format!(
                        "the floor/wall points do not form one region for any alpha up to {} m \
                         (no piece holds half of the {n} grid points)",
                        opts.alpha_max
                    ),
                ));
            }
        }
    };

    // Curvature complexity curve from alpha1 upwards.
    let mut sc = Scratch::default();
    let mut curve = Vec::new();
    let mut counts = Vec::new();
    let mut area0 = None;
    let mut a = alpha1;
    for step in 0..opts.curve_steps.max(1) {
        if step > 0 && a > opts.alpha_max {
            break;
        }
        let k = mesh.count_at(a);
        let Some((outline, area)) = mesh.outer_loop(a, &mut sc) else {
            break;
        };
        let a0 = *area0.get_or_insert(area);
        if step > 0 && area > a0 * (1.0 + opts.max_area_growth) {
            break;
        }
        let c = complexity(&outline, opts.curvature_neighbors, opts.curvature_threshold);
        if counts.last() != Some(&k) {
            curve.push([a, c]);
            counts.push(k);
        }
        a *= opts.curve_ratio;
    }
    if curve.is_empty() {
        return Err(Error::stage(
            STAGE,
            format!("the alpha shape at alpha {alpha1:.4} m has no outline"),
        ));
    }
    let pick = settled(&curve, opts.settle);
    let chosen = curve[pick][0];
    let (outline, _) = mesh
        .outer_loop(chosen, &mut sc)
        .ok_or_else(|| Error::Internal("alpha shape outline vanished".into()))?;
    Ok(Shape {
        outline,
        chosen,
        boundary_check: alpha1,
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wall points every centimetre along `a → b`, leaving out the stretches in `skip` (arc-length
    /// ranges from `a`).
    fn wall(a: [f64; 2], b: [f64; 2], skip: &[(f64, f64)], out: &mut Vec<[f64; 2]>) {
        let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (l / 0.01).round() as usize;
        for k in 0..=n {
            let t = k as f64 * 0.01;
            if skip.iter().any(|(s0, s1)| t > *s0 && t < *s1) {
                continue;
            }
            out.push([a[0] + (b[0] - a[0]) * t / l, a[1] + (b[1] - a[1]) * t / l]);
        }
    }

    /// Floor points on a 2 cm grid inside the square [0, 2]², keeping those `keep` accepts.
    fn floor(keep: impl Fn([f64; 2]) -> bool) -> Vec<[f64; 2]> {
        (1..100)
            .flat_map(|i| (1..100).map(move |j| [i as f64 * 0.02, j as f64 * 0.02]))
            .filter(|p| keep(*p))
            .collect()
    }

    fn bridges_of(walls: &[[f64; 2]], floor: &[[f64; 2]]) -> (Vec<[f64; 2]>, Vec<[usize; 2]>, usize) {
        let mut pts = walls.to_vec();
        pts.extend_from_slice(floor);
        let is_wall: Vec<bool> = (0..pts.len()).map(|i| i < walls.len()).collect();
        let (extra, pairs) = wall_bridges(&pts, &is_wall, 0.03, 0.4);
        (extra, pairs, pts.len())
    }

    #[test]
    fn a_gap_in_a_straight_wall_is_bridged_across() {
        let mut w = Vec::new();
        wall([0.0, 0.0], [2.0, 0.0], &[(0.9, 1.15)], &mut w);
        wall([2.0, 0.0], [2.0, 2.0], &[], &mut w);
        wall([2.0, 2.0], [0.0, 2.0], &[], &mut w);
        wall([0.0, 2.0], [0.0, 0.0], &[], &mut w);
        let (extra, pairs, n) = bridges_of(&w, &floor(|_| true));
        assert!(extra.is_empty(), "no corner: {extra:?}");
        assert!(!pairs.is_empty());
        for [a, b] in pairs {
            assert!(a < n && b < n);
            let (xa, xb) = (w[a][0].min(w[b][0]), w[a][0].max(w[b][0]));
            assert!(w[a][1].abs() < 1e-9 && w[b][1].abs() < 1e-9);
            assert!((xa - 0.9).abs() < 0.011 && (xb - 1.15).abs() < 0.011, "{xa} {xb}");
        }
    }

    #[test]
    fn a_gap_over_a_sharp_corner_is_closed_at_the_corner() {
        // the bottom wall stops 0.25 m short of the corner (2, 0), the right wall 5 cm above it;
        // the floor reaches the corner
        let mut w = Vec::new();
        wall([0.0, 0.0], [2.0, 0.0], &[(1.75, 3.0)], &mut w);
        wall([2.0, 0.0], [2.0, 2.0], &[(-1.0, 0.05)], &mut w);
        wall([2.0, 2.0], [0.0, 2.0], &[], &mut w);
        wall([0.0, 2.0], [0.0, 0.0], &[], &mut w);
        let (extra, pairs, n) = bridges_of(&w, &floor(|_| true));
        assert_eq!(extra.len(), 1, "{extra:?}");
        let c = extra[0];
        assert!((c[0] - 2.0).abs() < 0.005 && c[1].abs() < 0.005, "{c:?}");
        assert_eq!(pairs.iter().filter(|p| p.contains(&n)).count(), 2);
    }

    #[test]
    fn a_rounded_corner_no_station_saw_is_not_made_sharp() {
        // a 0.25 m fillet at (2, 0), its arc unseen: the walls stop at its tangent points and the
        // floor follows the arc
        let r = 0.25;
        let mut w = Vec::new();
        wall([0.0, 0.0], [2.0, 0.0], &[(2.0 - r, 3.0)], &mut w);
        wall([2.0, 0.0], [2.0, 2.0], &[(-1.0, r)], &mut w);
        wall([2.0, 2.0], [0.0, 2.0], &[], &mut w);
        wall([0.0, 2.0], [0.0, 0.0], &[], &mut w);
        let inside = |p: [f64; 2]| {
            let (cx, cy) = (2.0 - r, r);
            p[0] <= cx || p[1] >= cy || ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt() <= r
        };
        let (extra, _, _) = bridges_of(&w, &floor(inside));
        assert!(extra.is_empty(), "{extra:?}");
    }

    #[test]
    fn clumps_of_a_far_wall_are_no_ends_but_are_joined_along_it() {
        // a thinly scanned wall: 1 cm clumps every 8 cm; no run ends there (no hidden corner),
        // but each gap between its clumps is joined along the wall
        let mut w = Vec::new();
        for k in 0..25 {
            w.push([k as f64 * 0.08, 0.0]);
            w.push([k as f64 * 0.08 + 0.01, 0.0]);
        }
        wall([2.0, 0.0], [2.0, 2.0], &[], &mut w);
        wall([2.0, 2.0], [0.0, 2.0], &[], &mut w);
        wall([0.0, 2.0], [0.0, 0.02], &[], &mut w);
        let (extra, pairs, _) = bridges_of(&w, &floor(|_| true));
        assert!(extra.is_empty(), "{extra:?}");
        assert!(pairs.len() >= 20, "{pairs:?}");
        for [a, b] in pairs {
            assert!(
                w[a][1].abs() < 1e-9 && w[b][1].abs() < 1e-9,
                "{:?} {:?}",
                w[a],
                w[b]
            );
            let gap = (w[a][0] - w[b][0]).abs();
            assert!(
                (gap - 0.07).abs() < 1e-6,
                "not the next clump: {:?} {:?}",
                w[a],
                w[b]
            );
        }
    }

    /// Clumps of three points a centimetre apart every `step` along `a → b`, starting `from`
    /// along it.
    fn dashes(a: [f64; 2], b: [f64; 2], from: f64, step: f64, out: &mut Vec<[f64; 2]>) {
        let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let d = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
        let mut t = from;
        while t + 0.02 <= l {
            for k in 0..3 {
                let u = t + 0.01 * k as f64;
                out.push([a[0] + d[0] * u, a[1] + d[1] * u]);
            }
            t += step;
        }
    }

    fn dashed_of(w: &[[f64; 2]], link: f64) -> Vec<[usize; 2]> {
        let w3: Vec<[f64; 3]> = w.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let index = crate::cloud::SpatialIndex::new(&w3);
        dashed_gaps(&w3, &index, link, 0.4)
    }

    /// A wall seen at a grazing angle: clumps every 20 cm and the floor's edge 12 cm short of it.
    /// The outline runs along the wall, not along the floor's edge between the clumps.
    #[test]
    fn a_dashed_wall_is_the_outline() {
        let (wx, wy) = (3.0, 2.0);
        let mut w = Vec::new();
        wall([wx, 0.0], [wx, wy], &[], &mut w);
        wall([wx, wy], [0.0, wy], &[], &mut w);
        wall([0.0, wy], [0.0, 0.0], &[], &mut w);
        dashes([0.0, 0.0], [wx, 0.0], 0.15, 0.2, &mut w);
        let floor: Vec<[f64; 2]> = (1..150)
            .flat_map(|i| (7..100).map(move |j| [i as f64 * 0.02, j as f64 * 0.02]))
            .collect();
        let input = crate::contour::ContourInput {
            floor: &floor,
            walls: &w,
            spacing: 0.0,
            neck: None,
        };
        let r = crate::contour::extract(&input, &crate::contour::ContourOptions::default()).unwrap();
        let truth = [[0.0, 0.0], [wx, 0.0], [wx, wy], [0.0, wy]];
        let h = crate::contour::metrics::hausdorff(&r.contour, &truth, 0.01);
        assert!(
            h <= 0.015,
            "Hausdorff {h:.3} m: {:?} raw {:?} alpha {:?}",
            r.contour,
            r.raw,
            r.alpha.chosen
        );
    }

    #[test]
    fn dashes_round_a_corner_are_not_joined_across_it() {
        // two dashed walls meeting square at the origin, their clumps 0.1–0.2 m from the corner
        let mut w = Vec::new();
        dashes([0.0, 0.0], [1.5, 0.0], 0.12, 0.2, &mut w);
        dashes([0.0, 0.0], [0.0, 1.5], 0.17, 0.2, &mut w);
        let pairs = dashed_of(&w, 0.03);
        assert!(pairs.len() >= 10, "{pairs:?}");
        for [a, b] in pairs {
            let (p, q) = (w[a], w[b]);
            assert!(
                p[1].abs() < 1e-9 && q[1].abs() < 1e-9 || p[0].abs() < 1e-9 && q[0].abs() < 1e-9,
                "across the corner: {p:?} {q:?}"
            );
        }
    }

    #[test]
    fn a_lone_clump_after_an_unseen_stretch_is_not_joined() {
        // dashes every 20 cm up to x = 0.95, then nothing for 35 cm, one clump, nothing after:
        // joining the clump alone would make a spike of wall sticking out of the floor's edge
        let mut w = Vec::new();
        dashes([0.0, 0.0], [1.0, 0.0], 0.15, 0.2, &mut w);
        let lone = w.len();
        w.extend([[1.3, 0.0], [1.31, 0.0], [1.32, 0.0]]);
        let pairs = dashed_of(&w, 0.03);
        assert!(pairs.len() >= 3, "{pairs:?}");
        for [a, b] in pairs {
            assert!(
                a < lone && b < lone,
                "joined the lone clump: {:?} {:?}",
                w[a],
                w[b]
            );
        }
    }

    #[test]
    fn scattered_wall_places_make_no_dashed_wall() {
        // clutter standing in the chamber: places 15 cm apart along x, scattered ±6 cm across.
        // Some three of them line up within 1 cm; the floor on both sides keeps them apart.
        let off = [
            0.05, -0.04, 0.01, -0.06, 0.03, -0.01, 0.06, -0.05, 0.0, 0.04, -0.03, 0.02,
        ];
        let w: Vec<[f64; 2]> = off
            .iter()
            .enumerate()
            .flat_map(|(k, o)| {
                let x = 0.1 + k as f64 * 0.15;
                [[x, 1.0 + o], [x + 0.01, 1.0 + o]]
            })
            .collect();
        let (extra, pairs, _) = bridges_of(&w, &floor(|_| true));
        assert!(extra.is_empty(), "{extra:?}");
        assert!(
            pairs.is_empty(),
            "{:?}",
            pairs.iter().map(|[a, b]| (w[*a], w[*b])).collect::<Vec<_>>()
        );
    }

    /// The curve of cross-s19 at 1M points: level from the third alpha on, then falling again at
    /// the last two, where the outline cuts across a reflex corner. The global minimum picked the
    /// last alpha (0.40 m, 14× the boundary check's; the corner came out as a 0.73 m arc, 18.8 cm
    /// off); the curve settled at the third.
    #[test]
    fn a_curve_settles_where_it_levels_not_where_it_falls_again() {
        let c = [
            0.0704, 0.0667, 0.0556, 0.0560, 0.0562, 0.0599, 0.0599, 0.0599, 0.0601, 0.0574, 0.0579, 0.0585,
            0.0590, 0.0599, 0.0609, 0.0633, 0.0662, 0.0620, 0.0504, 0.0418,
        ];
        let curve: Vec<[f64; 2]> = c
            .iter()
            .enumerate()
            .map(|(i, &v)| [0.028 * 1.15f64.powi(i as i32), v])
            .collect();
        assert_eq!(settled(&curve, 0.1), 2);
        // a curve that keeps falling settles where it stops
        let falling: Vec<[f64; 2]> = [0.10, 0.09, 0.08, 0.07, 0.06, 0.05, 0.04, 0.04, 0.041]
            .iter()
            .enumerate()
            .map(|(i, &v)| [i as f64, v])
            .collect();
        assert_eq!(settled(&falling, 0.1), 6);
        // a flat curve at once
        assert_eq!(settled(&[[0.01, 0.05], [0.02, 0.05], [0.03, 0.05]], 0.1), 0);
    }
}
