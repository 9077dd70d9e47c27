//! Vectorisation of the alpha-shape outline into straight lines and circular arcs.
//!
//! 1. The outline (grid centroids along the walls) is cut by Douglas–Peucker at half the tolerance,
//!    then pieces are merged bottom-up, cheapest first, while the merged piece still fits a line
//!    (preferred) or a circle within the tolerance.
//! 2. Every wall point within `fit_band` of the rough outline supports its nearest piece; lines are
//!    refitted by robust total least squares and arcs by robust geometric circle fits to them.
//! 3. Nearly collinear neighbours are merged; an arc between two lines becomes the fillet tangent
//!    to both (radius by least squares, centre on the bisector); other neighbours are joined at
//!    their intersection. The result is checked (simple, counter-clockwise, close to the outline),
//!    with a plain polygon as the fallback.

use super::fit::{
    cross, dot, fit_circle, fit_circle_robust, fit_fillet, fit_line, fit_line_restarted, fit_line_robust,
    mad, norm, sub, Circle, Line,
};
use super::grid::Prepared;
use super::metrics;
use super::{ContourOptions, STAGE};
use crate::error::{Error, Result};
use crate::pipeline::types::Segment;
use rayon::prelude::*;

pub(crate) struct Vectorized {
    pub contour: Vec<[f64; 2]>,
    pub segments: Vec<Segment>,
}

#[derive(Debug, Clone, Copy)]
enum Geom {
    Line(Line),
    /// Circle and sweep direction (true: counter-clockwise).
    Arc(Circle, bool),
}

/// A piece of the outline: loop vertices `s ..= s + len` (indices modulo the loop length).
#[derive(Debug, Clone)]
struct Prim {
    s: usize,
    len: usize,
    geom: Geom,
    /// Wall points supporting it (local coordinates).
    support: Vec<[f64; 2]>,
    /// A fillet between the two lines around it (its sweep comes from them, not from the loop).
    fillet: bool,
    /// How many wall points support it (0 when it stands on the outline's vertices only).
    walls: usize,
    /// How many wall points the first assignment gave it, also when too few to fit to.
    seen: usize,
}

/// Sampling step of arcs in the output polyline (metres).
pub(crate) const ARC_STEP: f64 = 0.02;

fn piece_points(l: &[[f64; 2]], s: usize, len: usize) -> Vec<[f64; 2]> {
    (0..=len).map(|j| l[(s + j) % l.len()]).collect()
}

/// Signed angle swept around `c` by the points in order.
fn swept(c: [f64; 2], pts: &[[f64; 2]]) -> f64 {
    let mut total = 0.0;
    for w in pts.windows(2) {
        let (a, b) = (sub(w[0], c), sub(w[1], c));
        total += cross(a, b).atan2(dot(a, b));
    }
    total
}

/// The model of a piece: a line if it fits within `tol`, else an arc if a circle does; with the cost
/// used to order merges (lines first).
fn model(pts: &[[f64; 2]], tol: f64, max_r: f64) -> Option<(Geom, f64)> {
    if let Some((line, q)) = fit_line(pts, None) {
        if q.max <= tol {
            return Some((Geom::Line(line), q.rms));
        }
    }
    if pts.len() >= 5 {
        if let Some((c, q)) = fit_circle(pts) {
            let sw = swept(c.c, pts);
            if q.max <= tol && c.r <= max_r && c.r >= 2.0 * tol && sw.abs() >= 20f64.to_radians() {
                return Some((Geom::Arc(c, sw > 0.0), q.rms + tol));
            }
        }
    }
    None
}

/// Douglas–Peucker breakpoints of the closed loop `l` (indices, sorted).
pub(crate) fn dp_closed(l: &[[f64; 2]], tol: f64) -> Vec<usize> {
    let m = l.len();
    let far = (1..m)
        .max_by(|a, b| metrics::dist(l[0], l[*a]).total_cmp(&metrics::dist(l[0], l[*b])))
        .unwrap_or(m / 2);
    let mut keep = vec![0usize, far];
    let mut stack = vec![(0usize, far), (far, m)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (a, b) = (l[i % m], l[j % m]);
        let (mut best, mut bi) = (-1.0, i);
        for k in i + 1..j {
            let d = metrics::point_segment_dist(l[k % m], a, b);
            if d > best {
                best = d;
                bi = k;
            }
        }
        if best > tol {
            keep.push(bi);
            stack.push((i, bi));
            stack.push((bi, j));
        }
    }
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// Bottom-up merging of the loop's pieces into lines and arcs.
fn segment_loop(l: &[[f64; 2]], tol: f64, max_r: f64) -> Vec<Prim> {
    let m = l.len();
    let breaks = dp_closed(l, tol / 2.0);
    let mut prims: Vec<Prim> = breaks
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let e = if i + 1 < breaks.len() {
                breaks[i + 1]
            } else {
                breaks[0] + m
            };
            let len = e - b;
            let pts = piece_points(l, b, len);
            let geom = match fit_line(&pts, None) {
                Some((line, _)) => Geom::Line(line),
                None => Geom::Line(Line {
                    p: pts[0],
                    d: [1.0, 0.0],
                }),
            };
            Prim {
                s: b,
                len,
                geom,
                support: Vec::new(),
                fillet: false,
                walls: 0,
                seen: 0,
            }
        })
        .collect();
    let cost_of = |a: &Prim, b: &Prim| -> Option<(Geom, f64)> {
        if a.len + b.len >= m {
            return None;
        }
        model(&piece_points(l, a.s, a.len + b.len), tol, max_r)
    };
    let mut costs: Vec<Option<(Geom, f64)>> = (0..prims.len())
        .map(|i| cost_of(&prims[i], &prims[(i + 1) % prims.len()]))
        .collect();
    while prims.len() > 2 {
        let best = costs
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.map(|c| (i, c)))
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
        let Some((i, (geom, _))) = best else { break };
        let n = prims.len();
        let j = (i + 1) % n;
        prims[i].len += prims[j].len;
        prims[i].geom = geom;
        prims.remove(j);
        costs.remove(j);
        let n = prims.len();
        let i = if j < i { i - 1 } else { i };
        let prev = (i + n - 1) % n;
        costs[i] = cost_of(&prims[i], &prims[(i + 1) % n]);
        costs[prev] = cost_of(&prims[prev], &prims[i]);
    }
    prims
}

/// Where a primitive's support ends, for assigning wall points: a segment or an arc's range.
enum Extent {
    Seg([f64; 2], [f64; 2]),
    Arc(Circle, [f64; 2], [f64; 2], f64),
}

impl Extent {
    fn new(p: &Prim, l: &[[f64; 2]]) -> Extent {
        let a = l[p.s % l.len()];
        let b = l[(p.s + p.len) % l.len()];
        match p.geom {
            Geom::Line(line) => Extent::Seg(line.foot(a), line.foot(b)),
            Geom::Arc(c, _) => {
                let sw = swept(c.c, &piece_points(l, p.s, p.len));
                Extent::Arc(c, a, b, sw)
            }
        }
    }
    fn dist(&self, q: [f64; 2]) -> f64 {
        match self {
            Extent::Seg(a, b) => metrics::point_segment_dist(q, *a, *b),
            Extent::Arc(c, a, b, sw) => {
                let (va, vq) = (sub(*a, c.c), sub(q, c.c));
                let ang = cross(va, vq).atan2(dot(va, vq));
                let inside = if *sw >= 0.0 {
                    let t = if ang < 0.0 {
                        ang + std::f64::consts::TAU
                    } else {
                        ang
                    };
                    t <= *sw
                } else {
                    let t = if ang > 0.0 {
                        ang - std::f64::consts::TAU
                    } else {
                        ang
                    };
                    t >= *sw
                };
                if inside {
                    c.residual(q).abs()
                } else {
                    metrics::dist(q, *a).min(metrics::dist(q, *b))
                }
            }
        }
    }
}

/// Gives every wall point within `band` to its nearest primitive and refits the primitives.
/// At most this many wall points are used for fitting (an even thinning of them): plenty for
/// least squares, and the cost stays flat for dense scans.
const MAX_FIT_POINTS: usize = 12_000;

/// The wall points used for fitting: all of them, or an even thinning to [`MAX_FIT_POINTS`].
fn fit_points(walls: &[[f64; 2]]) -> impl Iterator<Item = &[f64; 2]> {
    walls.iter().step_by(walls.len().div_ceil(MAX_FIT_POINTS).max(1))
}

fn refit(prims: &mut [Prim], l: &[[f64; 2]], walls: &[[f64; 2]], band: f64) {
    let ext: Vec<Extent> = prims.iter().map(|p| Extent::new(p, l)).collect();
    // Bounding boxes grown by the band, to skip far primitives cheaply.
    let boxes: Vec<[f64; 4]> = prims
        .iter()
        .map(|p| {
            let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
            for q in piece_points(l, p.s, p.len) {
                b = [b[0].min(q[0]), b[1].min(q[1]), b[2].max(q[0]), b[3].max(q[1])];
            }
            if let Geom::Arc(c, _) = p.geom {
                // The fitted arc may bulge past its vertices.
                let r = c.r.min(1.0) * 0.3;
                b = [b[0] - r, b[1] - r, b[2] + r, b[3] + r];
            }
            [b[0] - band, b[1] - band, b[2] + band, b[3] + band]
        })
        .collect();
    for p in prims.iter_mut() {
        p.support.clear();
    }
    for q in fit_points(walls) {
        let mut best = (band, usize::MAX);
        for (i, e) in ext.iter().enumerate() {
            let b = &boxes[i];
            if q[0] < b[0] || q[0] > b[2] || q[1] < b[1] || q[1] > b[3] {
                continue;
            }
            let d = e.dist(*q);
            if d < best.0 {
                best = (d, i);
            }
        }
        if best.1 != usize::MAX {
            prims[best.1].support.push(*q);
        }
    }
    prims.par_iter_mut().for_each(|p| {
        p.seen = p.support.len();
        refit_one(p, l);
    });
}

const MIN_SUPPORT: usize = 10;
const NOISE_FLOOR: f64 = 0.003;

fn refit_one(p: &mut Prim, l: &[[f64; 2]]) {
    p.walls = p.support.len();
    if p.support.len() < MIN_SUPPORT {
        p.walls = 0;
        p.support = piece_points(l, p.s, p.len);
    }
    match p.geom {
        Geom::Line(line) => {
            if let Some(nl) = fit_line_robust(&p.support, line.d, NOISE_FLOOR) {
                p.geom = Geom::Line(nl);
            }
        }
        Geom::Arc(c, ccw) => {
            if let Some(nc) = fit_circle_robust(&p.support, NOISE_FLOOR) {
                if nc.r < 2.0 * c.r && nc.r > 0.5 * c.r && norm(sub(nc.c, c.c)) < 0.5 * c.r {
                    p.geom = Geom::Arc(nc, ccw);
                    return;
                }
            }
            // The outline bowed along an unseen strip of floor in front of a straight wall: the
            // wall points refit no circle like the outline's, and lie on a line far closer than on
            // that circle. The piece is that wall's line.
            if p.walls >= STRAIGHT_ARC_SUPPORT {
                let chord = sub(l[(p.s + p.len) % l.len()], l[p.s % l.len()]);
                if let Some(nl) = fit_line_robust(&p.support, chord, NOISE_FLOOR) {
                    if STRAIGHT_ARC_RATIO * line_sigma(&nl, &p.support).max(NOISE_FLOOR)
                        < circle_sigma(&c, &p.support)
                    {
                        p.geom = Geom::Line(nl);
                    }
                }
            }
        }
    }
}

/// Wall points an arc needs before its points can show it is a straight wall ([`refit_one`]).
const STRAIGHT_ARC_SUPPORT: usize = 30;
/// How many times closer to a line than to its circle an arc's wall points must lie to make it
/// that line ([`refit_one`]).
const STRAIGHT_ARC_RATIO: f64 = 2.0;

/// Merges neighbouring lines that are one wall (angle below 2°, offset below `tol`).
fn merge_collinear(prims: &mut Vec<Prim>, l: &[[f64; 2]], tol: f64) {
    let mut changed = true;
    while changed && prims.len() > 3 {
        changed = false;
        let n = prims.len();
        for i in 0..n {
            let j = (i + 1) % n;
            if let (Geom::Line(a), Geom::Line(b)) = (prims[i].geom, prims[j].geom) {
                let sin = cross(a.d, b.d).abs();
                if dot(a.d, b.d) > 0.0
                    && sin < 2f64.to_radians().sin()
                    && a.side(b.p).abs() < tol
                    && b.side(a.p).abs() < tol
                {
                    let other = prims[j].clone();
                    prims[i].len += other.len;
                    prims[i].seen += other.seen;
                    if prims[i].walls == 0 {
                        prims[i].support.clear();
                    }
                    if other.walls > 0 {
                        prims[i].support.extend(other.support);
                    }
                    refit_one(&mut prims[i], l);
                    prims.remove(j);
                    changed = true;
                    break;
                }
            }
        }
    }
}

/// The noise band of a wall whose points scatter by `sigma` about its line: 2.5 σ, at least 8 mm.
fn wall_band(sigma: f64) -> f64 {
    (2.5 * sigma).max(0.008)
}

/// +1 when the outline `l` runs counter-clockwise (the chamber on the left of its direction, where
/// [`Line::side`] is positive), else −1: the sign that makes a side distance "into the chamber".
fn inner_sign(l: &[[f64; 2]]) -> f64 {
    if metrics::area(l) >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Share of `pts` within `band` of `line`.
fn share_within(line: &Line, pts: &[[f64; 2]], band: f64) -> f64 {
    pts.iter().filter(|q| line.side(**q).abs() <= band).count() as f64 / pts.len().max(1) as f64
}

/// Merges neighbouring lines whose wall points are one straight wall: a robust line through the
/// wall points of both holds most of each piece's points within their noise band. A wall can come
/// out of the outline's segmentation as several lines that differ by a few degrees (one of them
/// holding the start of a rounded corner, another a notch); the angle test of [`merge_collinear`]
/// keeps them apart, and a corner between such fragments would be judged on a fragment's length.
fn merge_consistent(prims: &mut Vec<Prim>, l: &[[f64; 2]], max_r: f64) {
    let inner_sign = inner_sign(l);
    let mut changed = true;
    while changed && prims.len() > 3 {
        changed = false;
        let n = prims.len();
        // The first pair (by its first piece, then by the notch between) that is one wall: the
        // pairs are tested in parallel, and the first in that order is merged.
        let prims_ro: &[Prim] = prims;
        let found = (0..n).into_par_iter().find_map_first(|i| {
            let prims = prims_ro;
            // The next piece, or the one after a notch of up to [`MAX_NOTCH_PIECES`] pieces (a
            // cable, a bracket or a cable rack against the wall), or after a longer notch that the
            // floor outline makes into the chamber ([`MAX_BLIND_NOTCH`]) without any wall point or
            // with a few on the wall's line ([`THIN_STRETCH`]).
            let mut notch = 0.0;
            let mut blind = true;
            for skip in 0..=MAX_BLIND_NOTCH_PIECES {
                if n < 4 + skip {
                    break;
                }
                let j = (i + 1 + skip) % n;
                if skip > 0 {
                    let p = &prims[(i + skip) % n];
                    notch += rough_len(p, l);
                    blind &= p.walls == 0;
                    // Past the ordinary notch, an unseen or thinly scanned stretch (checked below).
                    let fits = notch < MAX_BLIND_NOTCH;
                    if !fits {
                        break;
                    }
                }
                let (a, b) = (&prims[i], &prims[j]);
                let (Geom::Line(la), Geom::Line(lb)) = (a.geom, b.geom) else {
                    continue;
                };
                // A wall takes in a fragment; two fragments (short chords of a big rounded corner
                // are all nearly straight) do not make a wall.
                // A short part's own line is no measure of its direction (a dashed far wall's last
                // clumps: corner-s16, 13 points on 0.23 m, 8-10° off the wall's line): below
                // 2 × LONG and thinly scanned it may turn by up to 25°, and the points decide.
                let density = |p: &Prim| p.walls as f64 / rough_len(p, l).max(1e-9);
                let thin_short = |p: &Prim, o: &Prim| {
                    rough_len(p, l) < 2.0 * LONG && density(p) < THIN_STRETCH * density(o)
                };
                // Nor has a stub below LONG / 2, however well scanned: it may turn by as much when
                // its points lie on its neighbour's own line (cross-s329: 14 points on 5 cm, 13.5°
                // off the 19 cm piece before a corner, whose line they lie on within 0.2 mm; the
                // chords of a rounded corner have their points on their own lines).
                let stub_on = |p: &Prim, o: &Prim, lo: &Line| {
                    rough_len(p, l) < 0.5 * LONG
                        && share_within(lo, &p.support, wall_band(line_sigma(lo, &o.support))) >= 0.7
                };
                let max_turn = if skip == 0
                    && (thin_short(a, b) || thin_short(b, a) || stub_on(a, b, &lb) || stub_on(b, a, &la))
                {
                    25f64
                } else {
                    10f64
                };
                // Side by side, two short pieces may make a wall's length together (cross-s329: the
                // last 0.28 m of a wall before a corner, as 9 and 19 cm pieces); the points decide.
                let reach = if skip == 0 {
                    rough_len(a, l) + rough_len(b, l)
                } else {
                    rough_len(a, l).max(rough_len(b, l))
                };
                if a.walls < MIN_SUPPORT
                    || b.walls < MIN_SUPPORT
                    || reach < LONG
                    || dot(la.d, lb.d) < max_turn.to_radians().cos()
                {
                    continue;
                }
                let both: Vec<[f64; 2]> = a.support.iter().chain(b.support.iter()).copied().collect();
                let Some(line) = fit_line_robust(&both, la.d, NOISE_FLOOR) else {
                    continue;
                };
                let band = wall_band(line_sigma(&la, &a.support).max(line_sigma(&lb, &b.support)));
                // A thinly scanned part (a wall far from every station) whose few wall points are
                // outnumbered by clutter in front of it (brackets, cables) holds fewer of them on
                // the wall's line; it is the wall's continuation when none of them lies beyond it
                // (straight-s66: 13 points on 1.2 m, 5 of them on the line, the piece's own line
                // turned by 2.6° and its corner 3.9 cm off).
                // A part's points on the line of the wall across its far end (the corner's points of
                // that wall) are not the part's to fit: a far wall's last clump of 19 points took 10
                // of the end wall's, 2-3 cm in front of its line, held 66 % on the joined line, and
                // the wall stayed in two with an arc to a clump of clutter between them (60k 5 mm
                // cross-s528, 12.1 cm).
                let fits = |p: &Prim, other: &Prim, across: &Prim| {
                    let own = off_wall_across(p, across);
                    let share = share_within(&line, &own, band);
                    share >= 0.7
                        || (share >= THIN_ON_LINE
                            && density(p) < THIN_STRETCH * density(other)
                            && own.iter().all(|q| inner_sign * line.side(*q) >= -band))
                };
                let (before, after) = (&prims[(i + n - 1) % n], &prims[(j + 1) % n]);
                if !fits(a, b, before) || !fits(b, a, after) || curved(&line, &both, max_r) {
                    continue;
                }
                // A notch is something in front of the wall (a cable, a bracket, a shadow the floor
                // outline retreats around), never a wall seen behind the line: a skipped piece with
                // most of its wall points beyond it makes the line a chord in front of that wall
                // (5 mm tee-s424: an arm's end wall, 134 points on 0.4 m, skipped between a clump at
                // the end of the long wall beside it and the end wall's far part; the chord cut the
                // corner by 17.8 cm).
                let behind = (1..=skip).any(|k| {
                    let p = &prims[(i + k) % n];
                    p.walls >= MIN_SUPPORT
                        && p.support
                            .iter()
                            .filter(|q| inner_sign * line.side(**q) < -band)
                            .count()
                            * 2
                            > p.support.len()
                });
                if behind {
                    continue;
                }
                // Beyond the ordinary notch, only an unseen or thinly scanned stretch: the floor
                // outline retreats into the chamber (every vertex on the chamber's side of the
                // wall, within its band) because no station saw the floor or the wall there, or
                // saw the wall only in a few points, all on its line.
                if skip > MAX_NOTCH_PIECES || notch >= MAX_NOTCH {
                    let inside = (1..=skip).all(|k| {
                        let p = &prims[(i + k) % n];
                        piece_points(l, p.s, p.len)
                            .iter()
                            .all(|q| inner_sign * line.side(*q) >= -band)
                    });
                    let between: Vec<[f64; 2]> = (1..=skip)
                        .flat_map(|k| prims[(i + k) % n].support.iter().copied())
                        .collect();
                    // ... and thinly: a stretch scanned like the wall would have been a part of it
                    let thin = (between.len() as f64) < THIN_STRETCH * density(a).max(density(b)) * notch;
                    if !inside || !(blind || (thin && share_within(&line, &between, band) >= 0.7)) {
                        continue;
                    }
                }
                return Some((i, skip));
            }
            None
        });
        if let Some((i, skip)) = found {
            // The notch's own wall points are not on this wall; its vertices are.
            prims.rotate_left(i);
            let last = prims.remove(1 + skip);
            let add: usize = last.len + prims.drain(1..1 + skip).map(|p| p.len).sum::<usize>();
            prims[0].len += add;
            prims[0].support.extend(last.support);
            refit_one(&mut prims[0], l);
            changed = true;
        }
    }
}

/// The wall points of `p` off the line of `across`, a neighbouring line of at least
/// [`MIN_SUPPORT`] wall points meeting it at ≥ 45° (the wall across its far end, whose corner
/// points it may hold), beyond that line's noise band; all of them when `across` is no such line
/// or fewer than [`MIN_SUPPORT`] would be left.
fn off_wall_across(p: &Prim, across: &Prim) -> Vec<[f64; 2]> {
    let (Geom::Line(lp), Geom::Line(lx)) = (p.geom, across.geom) else {
        return p.support.clone();
    };
    if across.walls < MIN_SUPPORT || cross(lp.d, lx.d).abs() < ACROSS_SIN {
        return p.support.clone();
    }
    let own: Vec<[f64; 2]> = off_band_of(lx, across, &p.support).copied().collect();
    if own.len() < MIN_SUPPORT {
        p.support.clone()
    } else {
        own
    }
}

/// The points of `pts` farther from `line`, the line of piece `of`, than the noise band of its
/// wall points.
fn off_band_of<'a>(line: Line, of: &Prim, pts: &'a [[f64; 2]]) -> impl Iterator<Item = &'a [f64; 2]> {
    let band = wall_band(line_sigma(&line, &of.support));
    pts.iter().filter(move |q| line.side(**q).abs() > band)
}

/// A notch in a wall (pieces between two parts of one wall) is at most this many pieces and this
/// long along the outline. A rack with cables on a wall is 0.7–0.9 m of jagged outline; the two
/// parts must still share one line through their wall points, so a step in a wall is no notch.
/// (Sweep of 100 wells: 3 pieces / 0.4 m 69 meet every target, 8 / 1.0 m 78, 12 / 1.5 m 77.)
const MAX_NOTCH_PIECES: usize = 8;
const MAX_NOTCH: f64 = 1.0;
/// A notch without a single wall point that lies wholly on the chamber's side of the wall (the
/// floor outline retreating around a stretch no station saw: a shadow reaching the wall) may be
/// longer: on dense scans the outline's fine steps make it tens of pieces (straight-s9 at 1M
/// points: 28 pieces, 2 m of outline beside a 0.8 m unseen stretch of wall).
const MAX_BLIND_NOTCH_PIECES: usize = 64;
const MAX_BLIND_NOTCH: f64 = 3.0;
/// A stretch as long as a blind notch but with wall points joins the wall around it when they lie
/// on its line and are this much sparser per metre than the better scanned of its two parts: a
/// wall far from every station (60k corner-s1 at 2 mm: 20 points on 1.04 m, against 185 per metre
/// on the wall before it; a cable rack on a wall has as many as the wall).
const THIN_STRETCH: f64 = 0.25;
/// The share of a thinly scanned wall part's points that must lie on its wall's line when the
/// rest lie in front of it (clutter), for it to be the wall's continuation.
const THIN_ON_LINE: f64 = 0.3;

/// How much closer than on the line the points must lie on the circle ([`bent`]). It was 2: with
/// 5 mm range noise (1M-point cross-s11 and tee-s5) the chord of a 0.3 m reflex fillet has a
/// robust σ of 6.7–8.7 mm against the circle's ~4 mm, so it stood as a wall and its two corners
/// got 2 cm fillets (3.0 and 3.4 cm off). It was 1.7 until session 31: at 5 mm noise on 60k
/// points a 0.25 m chord of a fillet seen in elongated scan-line clumps has about 1.6 times the
/// σ about its line that it has about its circle, and the fillet came out as a chord with two
/// sharp corners (cross-s70, 3.7 cm; cross-s6 2.8 cm). 1.5 changed 17 of 1048 wells, none worse.
const BENT_RATIO: f64 = 1.5;
/// The circle that `pts` lie on far closer than on `line` (a chord of a rounded corner), if any.
fn bent(line: &Line, pts: &[[f64; 2]], max_r: f64) -> Option<Circle> {
    let c = fit_circle_robust(pts, NOISE_FLOOR)?;
    let sigma_c = circle_sigma(&c, pts);
    // a clump at one end can tilt `line` so that a straight wall looks bent
    let sigma_l = match fit_line_restarted(pts, line.d, NOISE_FLOOR) {
        Some(alt) => line_sigma(line, pts).min(line_sigma(&alt, pts)),
        None => line_sigma(line, pts),
    };
    (c.r >= 0.05 && c.r <= max_r && sigma_l > NOISE_FLOOR && sigma_l > BENT_RATIO * sigma_c.max(0.0015))
        .then_some(c)
}

/// `pts` are curved rather than straight along `line` (see [`bent`]; radius up to `max_r`).
fn curved(line: &Line, pts: &[[f64; 2]], max_r: f64) -> bool {
    pts.len() >= 3 * MIN_SUPPORT && bent(line, pts, max_r).is_some()
}

/// Lines whose wall points lie on a circle, far closer than on the line, are arcs: the outline's
/// segmentation can cut a big rounded corner into chords, and a chord longer than a wall's minimum
/// length would stand as a wall of its own between the two real ones.
fn curved_to_arcs(prims: &mut [Prim], l: &[[f64; 2]], max_r: f64) {
    prims.par_iter_mut().for_each(|p| {
        let Geom::Line(line) = p.geom else { return };
        if p.walls < 3 * MIN_SUPPORT || rough_len(p, l) < LONG {
            return;
        }
        if let Some(c) = bent(&line, &p.support, max_r) {
            let sw = swept(c.c, &piece_points(l, p.s, p.len));
            p.geom = Geom::Arc(c, sw > 0.0);
        }
    });
}

/// Robust standard deviation of the support's distances from a circle.
fn circle_sigma(c: &Circle, pts: &[[f64; 2]]) -> f64 {
    1.4826 * mad(&mut pts.iter().map(|p| c.residual(*p)).collect::<Vec<_>>())
}

/// Merges an arc with a neighbouring arc or line when the wall points of both lie on one circle:
/// the outline's segmentation cuts a big rounded corner into several arcs and chords of different
/// radii, and a chord that is long enough would stand as a wall of its own and split the corner in
/// two (a 0.7 m fillet came out as two sharp corners). One circle must hold ≥ 70 % of each piece's
/// points within their noise band, and the points of both must be curved, not straight.
fn merge_arcs(prims: &mut Vec<Prim>, l: &[[f64; 2]], max_r: f64) {
    let own_sigma = |p: &Prim| match p.geom {
        Geom::Line(line) => line_sigma(&line, &p.support),
        Geom::Arc(c, _) => circle_sigma(&c, &p.support),
    };
    let mut changed = true;
    while changed && prims.len() > 3 {
        changed = false;
        let n = prims.len();
        // The first neighbours (in order) on one circle, tested in parallel.
        let prims_ro: &[Prim] = prims;
        let found = (0..n).into_par_iter().find_map_first(|i| {
            let prims = prims_ro;
            let j = (i + 1) % n;
            let (a, b) = (&prims[i], &prims[j]);
            let arcs = matches!(a.geom, Geom::Arc(..)) as usize + matches!(b.geom, Geom::Arc(..)) as usize;
            if arcs == 0 || a.fillet || b.fillet || a.walls < MIN_SUPPORT || b.walls < MIN_SUPPORT {
                return None;
            }
            let both: Vec<[f64; 2]> = a.support.iter().chain(b.support.iter()).copied().collect();
            let c = fit_circle_robust(&both, NOISE_FLOOR)?;
            if c.r < 0.05 || c.r > max_r {
                return None;
            }
            // The circle fits both about as well as the better fitting piece fits itself: a wall
            // and a corner's arc also leave most points near some big circle, but a looser one.
            let (sa, sb) = (own_sigma(a), own_sigma(b));
            if circle_sigma(&c, &both) > 1.25 * sa.min(sb).max(NOISE_FLOOR) {
                return None;
            }
            let band = wall_band(sa.max(sb));
            let on = |pts: &[[f64; 2]]| {
                pts.iter().filter(|q| c.residual(**q).abs() <= band).count() as f64 / pts.len().max(1) as f64
            };
            if on(&a.support) < 0.7 || on(&b.support) < 0.7 {
                return None;
            }
            let (line, _) = fit_line(&both, None)?;
            bent(&line, &both, max_r)?;
            // The wall points must lie along the merged arc, not in two clumps at its ends: any
            // circle passes through two clumps, and across a gap in the wall (a bracket's points
            // at one end, the next wall's at the other) it bulged out as a half circle (1M
            // straight-s23: 7.8 cm).
            let piece = piece_points(l, a.s, a.len + b.len);
            let sw = swept(c.c, &piece);
            if arc_coverage(&c, piece[0], sw, &both) < MERGE_COVERAGE {
                return None;
            }
            Some((i, j, c, sw))
        });
        if let Some((i, j, c, sw)) = found {
            let other = prims.remove(j);
            let i = if j < i { i - 1 } else { i };
            let p = &mut prims[i];
            p.len += other.len;
            p.seen += other.seen;
            p.walls += other.walls;
            p.support.extend(other.support);
            p.geom = Geom::Arc(c, sw > 0.0);
            changed = true;
        }
    }
}

/// A merged arc needs wall points on at least this share of its sweep ([`arc_coverage`]).
const MERGE_COVERAGE: f64 = 0.5;

/// Share of the arc of `c` from `start` sweeping `sweep` radians (signed, may exceed π) that has
/// points of `pts` on it: the sweep is cut into [`COVERAGE_BINS`] equal parts, and a part counts
/// when one of the points lies in its angular range.
fn arc_coverage(c: &Circle, start: [f64; 2], sweep: f64, pts: &[[f64; 2]]) -> f64 {
    let span = sweep.abs();
    if span < 1e-9 {
        return 0.0;
    }
    let a0 = sub(start, c.c);
    binned_share(pts.iter().filter_map(|q| {
        let v = sub(*q, c.c);
        let t = (cross(a0, v).atan2(dot(a0, v)) * sweep.signum()).rem_euclid(std::f64::consts::TAU);
        (t <= span).then(|| t / span)
    }))
}

/// Share of the [`COVERAGE_BINS`] equal parts of [0, 1] that hold one of the positions `ts` (each
/// in [0, 1]).
fn binned_share(ts: impl Iterator<Item = f64>) -> f64 {
    let mut bins = [false; COVERAGE_BINS];
    for t in ts {
        bins[((t * COVERAGE_BINS as f64) as usize).min(COVERAGE_BINS - 1)] = true;
    }
    bins.iter().filter(|b| **b).count() as f64 / COVERAGE_BINS as f64
}

fn line_circle(line: &Line, c: &Circle) -> Vec<[f64; 2]> {
    let f = line.foot(c.c);
    let h2 = c.r * c.r - norm(sub(f, c.c)).powi(2);
    if h2 < 0.0 {
        return Vec::new();
    }
    let h = h2.sqrt();
    let t = line.at(f);
    vec![line.point(t - h), line.point(t + h)]
}

fn circle_circle(a: &Circle, b: &Circle) -> Vec<[f64; 2]> {
    let d = norm(sub(b.c, a.c));
    if d < 1e-12 || d > a.r + b.r || d < (a.r - b.r).abs() {
        return Vec::new();
    }
    let x = (d * d + a.r * a.r - b.r * b.r) / (2.0 * d);
    let h = (a.r * a.r - x * x).max(0.0).sqrt();
    let u = [(b.c[0] - a.c[0]) / d, (b.c[1] - a.c[1]) / d];
    let m = [a.c[0] + x * u[0], a.c[1] + x * u[1]];
    vec![
        [m[0] - h * u[1], m[1] + h * u[0]],
        [m[0] + h * u[1], m[1] - h * u[0]],
    ]
}

fn project(g: &Geom, q: [f64; 2]) -> [f64; 2] {
    match g {
        Geom::Line(line) => line.foot(q),
        Geom::Arc(c, _) => {
            let v = sub(q, c.c);
            let n = norm(v).max(1e-12);
            [c.c[0] + c.r * v[0] / n, c.c[1] + c.r * v[1] / n]
        }
    }
}

fn nearest(cands: Vec<[f64; 2]>, q: [f64; 2], within: f64) -> Option<[f64; 2]> {
    cands
        .into_iter()
        .map(|p| (metrics::dist(p, q), p))
        .filter(|(d, _)| *d <= within)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|x| x.1)
}

/// End of `a` and start of `b` where they meet near the nominal point `q`.
fn junction(a: &Geom, b: &Geom, q: [f64; 2], tol: f64) -> ([f64; 2], [f64; 2]) {
    let reach = (10.0 * tol).max(0.15);
    let meet = match (a, b) {
        (Geom::Line(la), Geom::Line(lb)) => la
            .intersect(lb, 3f64.to_radians().sin())
            .filter(|p| metrics::dist(*p, q) <= reach.max(1.0)),
        (Geom::Line(la), Geom::Arc(c, _)) | (Geom::Arc(c, _), Geom::Line(la)) => {
            nearest(line_circle(la, c), q, reach)
        }
        (Geom::Arc(ca, _), Geom::Arc(cb, _)) => nearest(circle_circle(ca, cb), q, reach),
    };
    match meet {
        Some(p) => (p, p),
        None => (project(a, q), project(b, q)),
    }
}

/// Pieces shorter than this along the outline are not walls of their own (metres).
const LONG: f64 = 0.2;

fn rough_len(p: &Prim, l: &[[f64; 2]]) -> f64 {
    piece_points(l, p.s, p.len)
        .windows(2)
        .map(|w| metrics::dist(w[0], w[1]))
        .sum()
}

/// Robust standard deviation of the support's distances from a line about their median: the
/// noise of a wall, unlike [`line_sigma`] not widened when the line sits off the wall's points
/// (pulled in by bracket clumps on one side of it).
fn spread_sigma(line: &Line, pts: &[[f64; 2]]) -> f64 {
    1.4826 * mad(&mut about_median(line, pts))
}

/// The distances of `pts` from `line` less their median (none for no points).
fn about_median(line: &Line, pts: &[[f64; 2]]) -> Vec<f64> {
    let mut d: Vec<f64> = pts.iter().map(|p| line.side(*p)).collect();
    if d.is_empty() {
        return d;
    }
    let m = super::grid::quantile(&mut d, 0.5);
    for x in d.iter_mut() {
        *x -= m;
    }
    d
}

/// Robust standard deviation of the support's distances from a line.
fn line_sigma(line: &Line, pts: &[[f64; 2]]) -> f64 {
    1.4826 * mad(&mut pts.iter().map(|p| line.side(*p)).collect::<Vec<_>>())
}

/// The longest run of weakly supported pieces that is taken for a gap in the walls (a duct mouth,
/// a stretch hidden behind a cable rack) and dropped (metres).
const MAX_WALL_GAP: f64 = 0.8;

/// Length of the bins of [`occupancy`] (metres).
const OCCUPANCY_BIN: f64 = 0.1;

/// Share of a piece's length (in [`OCCUPANCY_BIN`] steps along its outline vertices) that has a
/// supporting wall point nearest to it. A wall far from every station is thinly scanned but
/// scanned all along; a gap in the walls (the floor's edge, a duct mouth) has next to nothing.
fn occupancy(p: &Prim, l: &[[f64; 2]]) -> f64 {
    if p.walls == 0 {
        return 0.0;
    }
    let pts = piece_points(l, p.s, p.len);
    let mut at = Vec::with_capacity(pts.len());
    let mut total = 0.0;
    at.push(0.0);
    for w in pts.windows(2) {
        total += metrics::dist(w[0], w[1]);
        at.push(total);
    }
    if total <= 0.0 {
        return 1.0;
    }
    let nb = ((total / OCCUPANCY_BIN).ceil() as usize).max(1);
    let mut bins = vec![false; nb];
    for q in &p.support {
        // Position along the piece: the foot on the nearest of its outline edges.
        let mut best = (f64::MAX, 0.0);
        for (k, w) in pts.windows(2).enumerate() {
            let d = metrics::point_segment_dist(*q, w[0], w[1]);
            if d < best.0 {
                let e = sub(w[1], w[0]);
                let len2 = dot(e, e);
                let t = if len2 > 0.0 {
                    (dot(sub(*q, w[0]), e) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                best = (d, at[k] + t * (at[k + 1] - at[k]));
            }
        }
        bins[((best.1 / total * nb as f64) as usize).min(nb - 1)] = true;
    }
    bins.iter().filter(|b| **b).count() as f64 / nb as f64
}

/// The extent of `pts` along `line` (metres): the spread of their feet on it.
fn extent_along(line: &Line, pts: &[[f64; 2]]) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for q in pts {
        let t = line.at(*q);
        lo = lo.min(t);
        hi = hi.max(t);
    }
    (hi - lo).max(0.0)
}

/// How far in front of a wall (into the chamber) a short piece's outline and wall points may lie
/// and still be that wall with clutter in front of it ([`corners_pass`]).
const CLUTTER_DEPTH: f64 = 0.05;

/// Lines this close in direction (sin of 2°) and offset are one wall ([`own_share`]).
const SAME_LINE_SIN: f64 = 0.035;

/// Share of piece `i`'s wall points that are not on the line of a neighbouring piece (within its
/// noise band, ≥ 8 mm). A chord across a corner nobody saw gets only the ends of its two walls.
fn own_share(prims: &[Prim], i: usize) -> f64 {
    let n = prims.len();
    let p = &prims[i];
    if p.support.is_empty() || n < 3 {
        return 1.0;
    }
    let own_line = match p.geom {
        Geom::Line(line) => Some(line),
        Geom::Arc(..) => None,
    };
    let lines: Vec<(Line, f64)> = [(i + n - 1) % n, (i + 1) % n]
        .iter()
        .filter_map(|&j| match prims[j].geom {
            Geom::Line(line) if prims[j].walls >= MIN_SUPPORT => {
                Some((line, wall_band(line_sigma(&line, &prims[j].support))))
            }
            _ => None,
        })
        // A neighbour on the piece's own line (a few points of the same wall beyond a notch)
        // says nothing about a chord: a chord's points lie on neighbours that meet it at an angle.
        .filter(|(line, band)| {
            own_line.is_none_or(|o| cross(o.d, line.d).abs() > SAME_LINE_SIN || line.side(o.p).abs() > *band)
        })
        .collect();
    let own = p
        .support
        .iter()
        .filter(|q| lines.iter().all(|(line, band)| line.side(**q).abs() > *band))
        .count();
    own as f64 / p.support.len() as f64
}

/// The median wall points per metre of the pieces at least [`LONG`]: a wall's density.
fn typical_density(prims: &[Prim], l: &[[f64; 2]]) -> f64 {
    let mut dens: Vec<f64> = prims
        .iter()
        .map(|p| (p, rough_len(p, l)))
        .filter(|(_, len)| *len >= LONG)
        .map(|(p, len)| p.walls as f64 / len)
        .collect();
    dens.sort_by(|a, b| a.total_cmp(b));
    dens.get(dens.len() / 2).copied().unwrap_or(0.0)
}

/// Noise band of the corner between lines `la` and `lb` (fitted to `sa` and `sb`): 1.5 `tol`, or
/// 4 robust sigmas of either line's wall points when wider ([`clean_sigma`]).
fn corner_band(tol: f64, la: &Line, sa: &[[f64; 2]], lb: &Line, sb: &[[f64; 2]]) -> f64 {
    (1.5 * tol)
        .max(4.0 * clean_sigma(la, sa))
        .max(4.0 * clean_sigma(lb, sb))
}

/// Robust standard deviation of `pts` about `line`, from the cleaner of its two sides: the
/// deviations about their median on each side are read apart, and the smaller spread is the
/// noise. What is not noise lies on one side: a fillet's start on the turn's side (60k tee-s415 at
/// 5 mm: 114 of a thinly scanned wall's 147 points within 0.2 m of a rounded reflex corner, 33 of
/// them 3 cm out; the two-sided 5.1 cm band left the 0.25 m fillet 12 candidates on 20 % of its
/// sweep, and the corner was drawn sharp, 8.6 cm off), clutter on the chamber's side. Both sides
/// need [`MIN_SUPPORT`] points, else it is [`spread_sigma`].
fn clean_sigma(line: &Line, pts: &[[f64; 2]]) -> f64 {
    let (mut lo, mut hi): (Vec<f64>, Vec<f64>) = about_median(line, pts).into_iter().partition(|x| *x < 0.0);
    if lo.len() < MIN_SUPPORT || hi.len() < MIN_SUPPORT {
        return spread_sigma(line, pts);
    }
    1.4826 * mad(&mut lo).min(mad(&mut hi))
}

/// Corners between long walls: the short pieces between two long lines are replaced by a fillet
/// arc when the wall points near the lines' intersection leave both lines on the inner side of the
/// turn (a rounded corner), else by nothing (a sharp corner at the intersection).
fn corners_pass(prims: Vec<Prim>, l: &[[f64; 2]], walls: &[[f64; 2]], tol: f64, max_r: f64) -> Vec<Prim> {
    // Pieces with no wall behind them (far fewer wall points per metre than the typical wall: the
    // floor's edge at a gap in the walls, a duct mouth) go; their neighbours take their vertices,
    // and walls that were split by them join again.
    let typical = typical_density(&prims, l);
    let orig = prims.clone();
    let mut kept: Vec<Prim> = Vec::with_capacity(prims.len());
    let mut lead = 0usize;
    let mut weak: Vec<bool> = prims
        .iter()
        .map(|p| {
            p.walls < MIN_SUPPORT
                || ((p.walls as f64) < 0.2 * typical * rough_len(p, l) && occupancy(p, l) < 0.5)
        })
        .collect();
    // A gap in the walls is short; a longer run of weak pieces is a part of the chamber that is
    // barely scanned (a far arm), and the pieces are the best there is of it.
    let n0 = prims.len();
    if let Some(start) = weak.iter().position(|w| !w) {
        let mut k = 0;
        while k < n0 {
            if !weak[(start + k) % n0] {
                k += 1;
                continue;
            }
            let run: Vec<usize> = (k..n0)
                .map(|k| (start + k) % n0)
                .take_while(|i| weak[*i])
                .collect();
            // ... when it has wall points at all: behind a gap (a duct mouth, the shadow of a
            // cable rack) the scan has none; and when its ends are as far apart as an arm's
            // mouth: along a floor shadow beside a 43 cm wall gap the outline wandered 1.1 m
            // between the gap's ends (cross-s48, 25.3 cm).
            let len: f64 = run.iter().map(|i| rough_len(&prims[*i], l)).sum();
            let seen: usize = run.iter().map(|i| prims[*i].seen).sum();
            let (first, last) = (&prims[run[0]], &prims[run[run.len() - 1]]);
            let chord = metrics::dist(l[first.s % l.len()], l[(last.s + last.len) % l.len()]);
            if len > MAX_WALL_GAP && chord > MAX_WALL_GAP && seen >= MIN_SUPPORT {
                for i in &run {
                    weak[*i] = false;
                }
            }
            k += run.len();
        }
    }
    for (p, weak) in prims.into_iter().zip(weak) {
        if weak {
            match kept.last_mut() {
                Some(last) => last.len += p.len,
                None => lead += p.len,
            }
        } else {
            kept.push(p);
        }
    }
    if kept.len() < 3 {
        return orig;
    }
    if let Some(last) = kept.last_mut() {
        last.len += lead;
    }
    merge_collinear(&mut kept, l, tol);
    merge_consistent(&mut kept, l, max_r);
    let (lens, mut long) = join_step_fragments(&mut kept, l, max_r);
    let prims = kept;
    let n = prims.len();
    let typical = typical_density(&prims, l);
    // Long walls are lines with wall points along at least half of them; arcs and other pieces
    // between two of them that meet at an angle are the corner's shape (a fillet or nothing). A
    // chord across a corner no station saw has wall points at its two ends only, and a line
    // fitted across a thinly scanned stretch has them in a few patches: neither is a wall.
    // Its wall points must also spread over half of it: a clump in one spot (a bracket post by the
    // wall) straddling two of a short piece's four bins gives no wall direction (straight-s30:
    // 12 points within 1.5 cm made a 0.32 m "wall" at a far corner, which then stood 14 cm out).
    // Below 40 cm it needs twice the support: 10 points of a bracket and outliers in front of a
    // wall made a 0.25 m piece 20° off it, and the corner was cut by a chord (tee-s38, 23.5 cm).
    // Two parallel long walls in a row make no corner: something joins them, the end wall of an
    // arm or the wall of a step. When it is seen only in patches (a shadow over half of it), the
    // longest line piece across between them is that wall (cross-s42: a step's wall with wall
    // points on 44 % of it, its two corners left to the outline's pieces, one cut by a 6 cm arc,
    // 3.4 cm off).
    let longs: Vec<usize> = (0..n).filter(|i| long[*i]).collect();
    for (k, &a) in longs.iter().enumerate() {
        let b = longs[(k + 1) % longs.len()];
        if !parallel_walls(&prims, a, b) {
            continue;
        }
        if let Some(i) = longest_across(&prims, &lens, a, b) {
            long[i] = true;
        }
    }
    // A long wall shorter than 2 LONG next to a longer long wall, with its outline and its wall
    // points on that wall's line or in front of it by at most CLUTTER_DEPTH, is a part of that
    // wall with clutter in front (a bracket post, a cable), not a wall of its own: the corner it
    // would make cuts the wall's real corner (cross-s13 at 5 mm: 24 points of a bracket post 1 cm
    // in front of a wall's last 0.28 m turned its line by 8°, and the corner with the end wall
    // was cut by a 0.3 m chord, 4.2 cm off). A real wall turning by 10° over 0.3 m ends 5 cm in.
    // Up to 4 LONG when it is as thinly scanned as a stretch that joins its wall (THIN_STRETCH):
    // the wall unseen and only clutter before it (cross-s330: 11 points 3 cm in front of an arm's
    // last 0.43 m, against 240 per metre on the rest of the wall; its corner was 3.2 cm in).
    let inner_sign = inner_sign(l);
    let longs: Vec<usize> = (0..n).filter(|i| long[*i]).collect();
    let m = longs.len();
    let part_of_wall: Vec<usize> = (0..m)
        .filter(|&k| {
            let i = longs[k];
            m > 3
                && lens[i] < 4.0 * LONG
                && [
                    (longs[(k + m - 1) % m], longs[(k + 1) % m]),
                    (longs[(k + 1) % m], longs[(k + m - 1) % m]),
                ]
                .iter()
                .any(|&(j, across)| {
                    let (Geom::Line(lj), Geom::Line(la)) = (prims[j].geom, prims[across].geom) else {
                        return false;
                    };
                    let band = wall_band(line_sigma(&lj, &prims[j].support));
                    let depth = |q: &[f64; 2]| inner_sign * lj.side(*q);
                    // The piece's wall points on the line of the long wall at its other end, and
                    // its outline on or beyond that line, are that wall's corner, not clutter in
                    // front of `j` (60k straight-s614 at 3 mm: a wall's last 0.3 m before an
                    // unseen corner, a clump 1 cm in front of it and 10 points of the wall across
                    // 5.5 cm in front of it, was a wall of its own, and the corner was cut by a
                    // chord, 5.4 cm off).
                    let thin = (prims[i].walls as f64 / lens[i].max(1e-9))
                        < THIN_STRETCH * prims[j].walls as f64 / lens[j].max(1e-9);
                    lens[j] > lens[i]
                        && (lens[i] < 2.0 * LONG || thin)
                        && piece_points(l, prims[i].s, prims[i].len)
                            .iter()
                            .filter(|q| inner_sign * la.side(**q) > tol)
                            .all(|q| (-tol..=CLUTTER_DEPTH).contains(&depth(q)))
                        && off_band_of(la, &prims[across], &prims[i].support)
                            .all(|q| (-band..=CLUTTER_DEPTH).contains(&depth(q)))
                })
        })
        .map(|k| longs[k])
        .collect();
    for i in part_of_wall {
        long[i] = false;
    }
    // A short long wall between two long walls that meet at an angle is a chord of their rounded
    // corner when the fillet tangent to both, fitted to the wall points in the turn, passes through
    // its points as closely as its own line does: at 5 mm noise a 0.23 m chord of a 0.34 m fillet
    // bends by 1.1 cm, too little for its own points to show it ([`curved`]), and it stood as a
    // wall with a sharp corner at each end (60k corner-s414 at 5 mm, read as irregular, 3.4 cm).
    let longs: Vec<usize> = (0..n).filter(|i| long[*i]).collect();
    let m = longs.len();
    let mut chord_before = false;
    for k in 0..m {
        let (a, i, b) = (longs[(k + m - 1) % m], longs[k], longs[(k + 1) % m]);
        let last_wraps = k + 1 == m && !long[longs[0]];
        chord_before = m > 3
            && !chord_before
            && !last_wraps
            && lens[i] < CHORD_LEN
            && chord_of_fillet(&prims, l, (a, i, b), tol);
        if chord_before {
            long[i] = false;
        }
    }
    if long.iter().filter(|x| **x).count() < 3 {
        return prims;
    }
    let Some(first) = long.iter().position(|x| *x) else {
        return prims;
    };
    let idx: Vec<usize> = (0..n).map(|k| (first + k) % n).collect();
    let mut out: Vec<Prim> = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        let a = idx[k];
        out.push(prims[a].clone());
        let mut shorts = Vec::new();
        k += 1;
        while k < n && !long[idx[k]] {
            shorts.push(idx[k]);
            k += 1;
        }
        let b = idx[k % n];
        let (Geom::Line(la), Geom::Line(lb)) = (prims[a].geom, prims[b].geom) else {
            out.extend(shorts.iter().map(|i| prims[*i].clone()));
            continue;
        };
        let Some(corner) = la.intersect(&lb, 10f64.to_radians().sin()) else {
            out.extend(shorts.iter().map(|i| prims[*i].clone()));
            continue;
        };
        let turn = if cross(la.d, lb.d) > 0.0 { 1.0 } else { -1.0 };
        let reach = corner_reach(&prims, l, a, b, corner);
        let off = corner_band(tol, &la, &prims[a].support, &lb, &prims[b].support);
        let inside_turn = in_turn(la, lb, corner, turn, off, reach);
        let mut cand = turn_points(&prims, a, b, inside_turn);
        // Seen from outside, a rounded reflex corner is a dent in the walls' footprint that the α
        // circle does not enter: the outline takes a chord across it, and the wall points of the
        // turn's middle, farther than the fit band from the chord, support no piece. They are
        // looked for among all the wall points (1M cross-s18: 0 candidates from the pieces,
        // a 0.16 m fillet drawn sharp, 6.1 cm off), and not only when the pieces hold none: a
        // chord holding a clump of them fits the fillet to that clump (sweeps of 2,120 wells:
        // Hausdorff smaller on 16 wells by up to 0.38 cm, larger on 3 by at most 0.02 cm).
        if turn < 0.0 {
            let all: Vec<[f64; 2]> = fit_points(walls).copied().filter(inside_turn).collect();
            if all.len() > cand.len() {
                cand = all;
            }
        }
        let s0 = shorts.first().map(|i| prims[*i].s).unwrap_or(prims[b].s);
        let len0: usize = shorts.iter().map(|i| prims[*i].len).sum();
        // Wall points per metre of the thinner of the two walls.
        let local =
            (prims[a].walls as f64 / lens[a].max(1e-9)).min(prims[b].walls as f64 / lens[b].max(1e-9));
        // A candidate is on a fillet within the band of its arc (not of its whole circle).
        let on_arc =
            |(c, t1, t2): &(Circle, [f64; 2], [f64; 2]), q: &[f64; 2]| c.arc_dist(*t1, *t2, *q) <= off;
        let mut scanned = false;
        let fillet = if cand.len() >= 8 {
            let r0 = start_radius(&cand, reach);
            let on = |f: &(Circle, [f64; 2], [f64; 2])| cand.iter().filter(|q| on_arc(f, q)).count();
            let mut fit = fit_fillet(&la, &lb, &cand, r0, NOISE_FLOOR, None);
            if let Some(p) = fit {
                let held = on(&p);
                let spread = |(c, t1, t2): &(Circle, [f64; 2], [f64; 2])| {
                    let mut res: Vec<f64> = cand.iter().map(|q| c.arc_dist(*t1, *t2, *q)).collect();
                    mad(&mut res)
                };
                // The radius most candidates agree on, scanned over [1 cm, reach], replaces the
                // least-squares one when that holds fewer than half of them (cables inside the
                // turn pull it: corner-s28) or when it holds as many with a clearly smaller
                // spread (two clumps that a 2 cm circle also passes through, behind its arc:
                // cross-s68). Scanning is the fallback, not the rule: taken always, it drew arcs
                // through clutter in sharp corners.
                if let Some(f) = fit_fillet(&la, &lb, &cand, r0, NOISE_FLOOR, Some((0.01, reach))) {
                    let got = on(&f);
                    if (2 * held < cand.len() && got > held)
                        || (got >= held && spread(&f) < SCAN_BETTER * spread(&p))
                    {
                        fit = Some(f);
                        scanned = true;
                    }
                }
            }
            fit.filter(|(c, t1, t2)| {
                // Wall points along it as on a wall: at least 15 % of the typical density, or of
                // the density of its two walls when both are scanned better than that (clutter at
                // the far corner of a well-scanned arm fitted a 0.48 m fillet with 25 points).
                let arc_len = c.r * cross(la.d, lb.d).atan2(dot(la.d, lb.d)).abs();
                c.r >= 0.01
                    && on(&(*c, *t1, *t2)) as f64 >= 0.15 * typical.max(local) * arc_len
                    && spread_along(c, *t1, *t2, off, &cand) >= FILLET_COVERAGE
                    && la.at(*t1) <= la.at(l[(prims[a].s + prims[a].len) % l.len()]) + BEYOND_WALL * reach
                    && metrics::dist(*t1, corner) <= reach
                    && metrics::dist(*t2, corner) <= reach
                    && !sharp_point_seen(&la, &lb, corner, (c, *t1, *t2), off, walls, typical.max(local))
            })
        } else {
            None
        };
        // A fillet found by the scan keeps only the points on it: the least-squares refit of
        // `build` over all of them would return to the radius the off-arc points pull it to.
        let support = match (&fillet, scanned) {
            (Some(f), true) => cand.iter().copied().filter(|q| on_arc(f, q)).collect(),
            _ => cand,
        };
        // A reflex corner (the chamber's floor wraps around it) that no wall point shows rounded:
        // its sharp point P lies on the chamber's side of the real wall, in the open. Where the
        // scan saw the floor there, the outline (floor and walls) runs around P on the wall's
        // side, and its vertices are the rounding's evidence; a sharp reflex corner leaves the
        // outline on the two lines.
        let fillet = fillet.or_else(|| {
            if turn > 0.0 {
                return None;
            }
            // The outline's vertices are smoothed grid centroids, not noisy wall points: the
            // lines' noise band does not apply to them.
            let off_outline = 1.5 * tol;
            let near: Vec<[f64; 2]> = l
                .iter()
                .copied()
                .filter(|q| {
                    metrics::dist(*q, corner) <= reach
                        && turn * la.side(*q) > off_outline
                        && turn * lb.side(*q) > off_outline
                })
                .collect();
            if near.len() < 2 {
                return None;
            }
            let r0 = start_radius(&near, reach);
            fit_fillet(&la, &lb, &near, r0, NOISE_FLOOR, None).filter(|(c, t1, t2)| {
                c.r >= 0.01
                    && near.iter().all(|q| c.residual(*q).abs() <= 2.0 * tol)
                    && metrics::dist(*t1, corner) <= reach
                    && metrics::dist(*t2, corner) <= reach
            })
        });
        match fillet {
            Some((c, _, _)) => out.push(Prim {
                s: s0,
                len: len0,
                geom: Geom::Arc(c, turn > 0.0),
                walls: support.len(),
                seen: support.len(),
                support,
                fillet: true,
            }),
            None => {
                if let Some(last) = out.last_mut() {
                    last.len += len0;
                }
            }
        }
    }
    out
}

/// How far from `corner` (where long walls `a` and `b` meet) the corner's shape may reach: most
/// of the way to the far end of either wall, at most 0.8 m (a wall shortened by a notch beyond the
/// corner still bounds its fillet by where it ends, not by its own length, which the fillet's
/// tangent stretch is not part of).
fn corner_reach(prims: &[Prim], l: &[[f64; 2]], a: usize, b: usize, corner: [f64; 2]) -> f64 {
    let far_a = metrics::dist(l[prims[a].s % l.len()], corner);
    let far_b = metrics::dist(l[(prims[b].s + prims[b].len) % l.len()], corner);
    (0.9 * far_a.min(far_b)).min(0.8)
}

/// Whether a wall point lies inside the turn from `la` to `lb` at `corner` (`turn` +1 to the left,
/// −1 to the right): within `reach` of the corner and farther than `off` from both lines on the
/// turn's side, where a rounded corner leaves its points.
fn in_turn(
    la: Line,
    lb: Line,
    corner: [f64; 2],
    turn: f64,
    off: f64,
    reach: f64,
) -> impl Fn(&[f64; 2]) -> bool + Copy {
    move |q: &[f64; 2]| {
        metrics::dist(*q, corner) <= reach && turn * la.side(*q) > off && turn * lb.side(*q) > off
    }
}

/// The wall points of pieces `a` to `b` (along the outline, both included) inside a corner's
/// turn (`inside`, from [`in_turn`]).
fn turn_points(prims: &[Prim], a: usize, b: usize, inside: impl Fn(&[f64; 2]) -> bool) -> Vec<[f64; 2]> {
    let n = prims.len();
    (0..=(b + n - a) % n)
        .map(|k| &prims[(a + k) % n])
        .filter(|p| p.walls > 0)
        .flat_map(|p| p.support.iter().copied())
        .filter(|q| inside(q))
        .collect()
}

/// The radius a fillet's fit starts from: the circle through `pts` (0.1 m when there is none), at
/// most `reach`.
fn start_radius(pts: &[[f64; 2]], reach: f64) -> f64 {
    fit_circle(pts).map(|c| c.0.r).unwrap_or(0.1).min(reach)
}

/// Longest long wall that may be a chord of a rounded corner between its two neighbours
/// ([`corners_pass`], [`chord_of_fillet`]).
const CHORD_LEN: f64 = 3.0 * LONG;

/// Whether long wall `i` is a chord of the rounded corner between long walls `a` and `b` (the
/// long walls before and after it): all three lines, `i` turning part of the way from `a` to `b`,
/// and the fillet tangent to `a` and `b`, fitted to the wall points inside their turn, holding
/// 70 % of `i`'s wall points within the corner's noise band and fitting them at least as closely
/// as `i`'s own line (a chamfer, a short straight wall across the corner, fits its line better).
fn chord_of_fillet(prims: &[Prim], l: &[[f64; 2]], (a, i, b): (usize, usize, usize), tol: f64) -> bool {
    let (Geom::Line(la), Geom::Line(li), Geom::Line(lb)) = (prims[a].geom, prims[i].geom, prims[b].geom)
    else {
        return false;
    };
    let Some(corner) = la.intersect(&lb, 10f64.to_radians().sin()) else {
        return false;
    };
    let turn = cross(la.d, lb.d).signum();
    if cross(la.d, li.d) * turn <= 0.0 || cross(li.d, lb.d) * turn <= 0.0 {
        return false;
    }
    let reach = corner_reach(prims, l, a, b, corner);
    let off = corner_band(tol, &la, &prims[a].support, &lb, &prims[b].support);
    let cand = turn_points(prims, a, b, in_turn(la, lb, corner, turn, off, reach));
    if cand.len() < 8 {
        return false;
    }
    let r0 = start_radius(&cand, reach);
    let Some((c, t1, t2)) = fit_fillet(&la, &lb, &cand, r0, NOISE_FLOOR, None) else {
        return false;
    };
    if metrics::dist(t1, corner) > reach || metrics::dist(t2, corner) > reach {
        return false;
    }
    let pts = &prims[i].support;
    let mut res: Vec<f64> = pts.iter().map(|q| c.arc_dist(t1, t2, *q)).collect();
    let on = res.iter().filter(|d| **d <= off).count();
    10 * on >= 7 * pts.len() && 1.4826 * mad(&mut res) <= line_sigma(&li, pts).max(NOISE_FLOOR)
}

/// The long walls among `prims` (`lens` their lengths along the outline): lines at least
/// [`LONG`] with wall points along at least half of them (see [`corners_pass`]).
fn long_walls(prims: &[Prim], l: &[[f64; 2]], lens: &[f64]) -> Vec<bool> {
    (0..prims.len())
        .map(|i| {
            lens[i] >= LONG
                && matches!(prims[i].geom, Geom::Line(la) if extent_along(&la, &prims[i].support) >= 0.5 * lens[i])
                && prims[i].walls >= if lens[i] < 2.0 * LONG { 2 * MIN_SUPPORT } else { MIN_SUPPORT }
                && occupancy(&prims[i], l) >= 0.5
                && own_share(prims, i) >= 0.5
        })
        .collect()
}

/// Whether long walls `a` and `b`, next to each other among the long walls, are parallel and
/// apart: they make no corner, something joins them (the end wall of an arm, a step), or they are
/// one wall's two parts in line with a step between them as long as a wall (else a notch).
fn parallel_walls(prims: &[Prim], a: usize, b: usize) -> bool {
    let (Geom::Line(la), Geom::Line(lb)) = (prims[a].geom, prims[b].geom) else {
        return false;
    };
    !(a == b
        || la.intersect(&lb, 10f64.to_radians().sin()).is_some()
        || (dot(la.d, lb.d) > 0.0 && la.side(lb.p).abs() < LONG))
}

/// Lines at least this steep (sin of the angle) to a wall run across it ([`longest_across`]).
const ACROSS_SIN: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The longest line piece between `a` and `b` (exclusive) that could be the wall joining them: at
/// least [`LONG`], with wall points of its own, at least 45° to `a`.
fn longest_across(prims: &[Prim], lens: &[f64], a: usize, b: usize) -> Option<usize> {
    let n = prims.len();
    let Geom::Line(la) = prims[a].geom else {
        return None;
    };
    (1..(b + n - a) % n)
        .map(|k| (a + k) % n)
        .filter(|i| {
            lens[*i] >= LONG
                && prims[*i].walls >= MIN_SUPPORT
                && own_share(prims, *i) >= 0.5
                && matches!(prims[*i].geom, Geom::Line(lc) if cross(la.d, lc.d).abs() >= ACROSS_SIN)
        })
        .max_by(|x, y| lens[*x].total_cmp(&lens[*y]))
}

/// Joins the wall between two parallel long walls from its fragments, when no single piece
/// between them is long enough to be it. A short wall (a tee's 0.65 m step between its arms)
/// seen at grazing incidence has a jagged outline, which the segmentation cuts into pieces of
/// 2–17 cm, a few degrees apart; [`merge_consistent`] joins a fragment to a wall but not two
/// fragments (chords of a big rounded corner are as straight), so the step was no wall, its two
/// corners were left to the outline's pieces, and a 0.15 m arc bulged across the sharp one (60k
/// tee-s62 at 5 mm noise, 8.7 cm). Between two parallel walls a wall must be there: from the
/// across piece with the most wall points, neighbours are taken in while a robust line through
/// all their wall points holds at least 70 % of each within the wall band, and the result is one
/// line piece when its wall points spread over at least [`LONG`] and it is not curved. Returns
/// the pieces' lengths along the outline and their long-wall flags ([`long_walls`]) afterwards,
/// which [`corners_pass`] goes on with.
fn join_step_fragments(prims: &mut Vec<Prim>, l: &[[f64; 2]], max_r: f64) -> (Vec<f64>, Vec<bool>) {
    let mut tries = 0;
    loop {
        let lens: Vec<f64> = prims.iter().map(|p| rough_len(p, l)).collect();
        let long = long_walls(prims, l, &lens);
        if prims.len() <= 4 || tries >= 8 || !join_one_step(prims, l, &lens, &long, max_r) {
            return (lens, long);
        }
        tries += 1;
    }
}

/// The first join of [`join_step_fragments`] (pieces' lengths `lens`, long walls `long`): whether
/// one was made.
fn join_one_step(prims: &mut Vec<Prim>, l: &[[f64; 2]], lens: &[f64], long: &[bool], max_r: f64) -> bool {
    let n = prims.len();
    let longs: Vec<usize> = (0..n).filter(|i| long[*i]).collect();
    if longs.len() < 2 {
        return false;
    }
    for (k, &a) in longs.iter().enumerate() {
        let b = longs[(k + 1) % longs.len()];
        if !parallel_walls(prims, a, b) || longest_across(prims, lens, a, b).is_some() {
            continue;
        }
        let Geom::Line(la) = prims[a].geom else {
            continue;
        };
        // Positions between a and b (1 ..= m), as offsets from a.
        let m = (b + n - a) % n - 1;
        let at = |k: usize| (a + k) % n;
        let Some(seed) = (1..=m)
            .filter(|&k| {
                let p = &prims[at(k)];
                p.walls >= MIN_SUPPORT
                    && matches!(p.geom, Geom::Line(lc) if cross(la.d, lc.d).abs() >= ACROSS_SIN)
            })
            .max_by_key(|&k| (prims[at(k)].walls, std::cmp::Reverse(k)))
        else {
            continue;
        };
        let Geom::Line(ls) = prims[at(seed)].geom else {
            continue;
        };
        let band = wall_band(line_sigma(&ls, &prims[at(seed)].support));
        let (mut lo, mut hi) = (seed, seed);
        let mut line = ls;
        let mut pts = prims[at(seed)].support.clone();
        loop {
            let mut grown = false;
            for k in [lo.wrapping_sub(1), hi + 1] {
                if k == 0 || k > m || prims[at(k)].walls < MIN_SUPPORT {
                    continue;
                }
                let with: Vec<[f64; 2]> = (lo.min(k)..=hi.max(k))
                    .flat_map(|j| prims[at(j)].support.iter().copied())
                    .collect();
                let Some(fit) = fit_line_robust(&with, line.d, NOISE_FLOOR) else {
                    continue;
                };
                if (lo.min(k)..=hi.max(k)).all(|j| share_within(&fit, &prims[at(j)].support, band) >= 0.7) {
                    line = fit;
                    pts = with;
                    lo = lo.min(k);
                    hi = hi.max(k);
                    grown = true;
                }
            }
            if !grown {
                break;
            }
        }
        if lo == hi
            || extent_along(&line, &pts) < LONG
            || cross(la.d, line.d).abs() < ACROSS_SIN
            || curved(&line, &pts, max_r)
        {
            continue;
        }
        // One piece from lo to hi: rotate so that the run does not wrap.
        prims.rotate_left(at(lo));
        let run = hi - lo + 1;
        let len: usize = prims[..run].iter().map(|p| p.len).sum();
        let seen: usize = prims[..run].iter().map(|p| p.seen).sum();
        prims.drain(1..run);
        let p = &mut prims[0];
        p.len = len;
        p.seen = seen;
        p.support = pts;
        p.geom = Geom::Line(along_run(line, l, p.s, p.len));
        p.fillet = false;
        refit_one(p, l);
        return true;
    }
    false
}

/// `line` with its direction along the outline from vertex `s` over `len` vertices: the pieces'
/// lines point the way the outline runs, which the corners' turn and the tangent points' order
/// read. A line grown from another piece keeps that piece's direction, and a short seed piece's
/// line may point against the run (60k cross-s643 at 3 mm: a wall after a rounded reflex corner,
/// grown from a 4 cm piece nearly across it, made the corner a convex one, drawn sharp 10.5 cm
/// off).
fn along_run(line: Line, l: &[[f64; 2]], s: usize, len: usize) -> Line {
    let run = sub(l[(s + len) % l.len()], l[s % l.len()]);
    if dot(line.d, run) < 0.0 {
        Line {
            p: line.p,
            d: [-line.d[0], -line.d[1]],
        }
    } else {
        line
    }
}

/// Whether the scan saw both walls run on to their sharp intersection `corner` behind a fillet
/// `(c, t1, t2)` (`t1` on `la`, `t2` on `lb`). A rounded corner hides that point: between each
/// tangent point and the corner the wall is solid behind the arc, and no station sees it. Wall
/// points there, on a line (within `off`) and off the arc (beyond 2 `off`), are a sharp corner
/// with something standing in the turn (a bracket rack, 60k straight-s98: 167 bracket points up
/// to 20 cm into the turn drew a 0.31 m fillet in front of 566 wall points at the corner). Both
/// walls must show it, one with wall points at a wall's density (≥ 15 % of `density` per metre)
/// over its hidden stretch, the other with at least [`MIN_SHARP`]: behind a real fillet neither
/// has any. A bracket in the turn shadows the wall it stands on, which then shows little more
/// than the corner itself, where the other wall ends (60k corner-s105: 7 points on its line, 6 of
/// them within 1 cm of the corner, against 77 on the other wall; a 0.30 m fillet drawn in front
/// of them, 12.5 cm off).
fn sharp_point_seen(
    la: &Line,
    lb: &Line,
    corner: [f64; 2],
    (c, t1, t2): (&Circle, [f64; 2], [f64; 2]),
    off: f64,
    walls: &[[f64; 2]],
    density: f64,
) -> bool {
    let seen = |line: &Line, t: [f64; 2]| {
        let (lo, hi) = {
            let (x, y) = (line.at(t), line.at(corner));
            (x.min(y), x.max(y))
        };
        let n = fit_points(walls)
            .filter(|q| {
                let a = line.at(**q);
                a >= lo && a <= hi && line.side(**q).abs() <= off && c.arc_dist(t1, t2, **q) > 2.0 * off
            })
            .count();
        (n, at_wall_density(n, density, hi - lo))
    };
    let ((na, dense_a), (nb, dense_b)) = (seen(la, t1), seen(lb, t2));
    (dense_a && nb >= MIN_SHARP) || (dense_b && na >= MIN_SHARP)
}

/// Whether a fillet `(c, t1, t2)` of the outline's own arc cuts wall points off the chamber: wall
/// points in the triangle between its tangent points and the lines' `corner`, beyond 2 `off` outside
/// the arc, at least [`MIN_SHARP`] and 15 % of a wall's `density` per metre of the two stretches.
/// Behind a real rounded corner the wall is solid and the scan has nothing there.
fn walls_cut_off(
    corner: [f64; 2],
    (c, t1, t2): (&Circle, [f64; 2], [f64; 2]),
    off: f64,
    walls: &[[f64; 2]],
    density: f64,
) -> bool {
    let inside = |q: [f64; 2]| {
        let (a, b, d) = (
            cross(sub(corner, t1), sub(q, t1)),
            cross(sub(t2, corner), sub(q, corner)),
            cross(sub(t1, t2), sub(q, t2)),
        );
        (a >= 0.0 && b >= 0.0 && d >= 0.0) || (a <= 0.0 && b <= 0.0 && d <= 0.0)
    };
    let n = fit_points(walls)
        .filter(|q| inside(**q) && metrics::dist(**q, c.c) > c.r + 2.0 * off)
        .count();
    at_wall_density(n, density, metrics::dist(t1, corner) + metrics::dist(t2, corner))
}

/// `n` wall points are a wall seen over `len` metres: at least [`MIN_SHARP`], and at least 15 % of
/// a wall's `density` per metre.
fn at_wall_density(n: usize, density: f64, len: f64) -> bool {
    n >= MIN_SHARP && n as f64 >= 0.15 * density * len
}

/// Fewest wall points on each line behind a fillet that show its corner sharp (the other line must
/// also show them at a wall's density).
const MIN_SHARP: usize = 5;

/// How far (in units of the corner's `reach`) a fillet's first tangent point may lie beyond the
/// end of the outline's piece of its arriving wall. 1 refused a 0.72 m fillet at 1M corner-s42
/// (seeds 26-50) whose tangent point lay 0.82 m beyond it, where reach is 0.8 m: the outline
/// leaves the wall early along so big a turn. That corner was drawn sharp, 29.9 cm off.
const BEYOND_WALL: f64 = 1.25;

/// Share of a fillet's sweep (from tangent point `t1` to `t2`, without its ends within `off` of the
/// lines) that has wall points on it: that part of the sweep is cut into [`COVERAGE_BINS`] equal
/// parts, and a part counts when one of `pts` lies in it.
/// A clump of clutter inside an unseen corner can fit a circle; a wall that really turns leaves
/// points all along the turn (cable shadows may hide a part of it).
fn spread_along(c: &Circle, t1: [f64; 2], t2: [f64; 2], off: f64, pts: &[[f64; 2]]) -> f64 {
    let (a1, a2) = (sub(t1, c.c), sub(t2, c.c));
    let sweep = cross(a1, a2).atan2(dot(a1, a2));
    // Only the middle of the turn, farther than `off` from both lines, can hold candidates.
    let end = (1.0 - off / c.r).clamp(-1.0, 1.0).acos();
    let mid = sweep.abs() - 2.0 * end;
    if mid < 1e-6 {
        return 1.0;
    }
    binned_share(pts.iter().filter_map(|q| {
        let v = sub(*q, c.c);
        let t = (cross(a1, v).atan2(dot(a1, v)) * sweep.signum() - end) / mid;
        (0.0..=1.0).contains(&t).then_some(t)
    }))
}

const COVERAGE_BINS: usize = 10;
/// A fillet needs wall points on at least this share of its sweep.
const FILLET_COVERAGE: f64 = 0.3;
/// A scanned fillet replaces the least-squares one that holds as many points when its median
/// residual is below this share of the least-squares one's.
const SCAN_BETTER: f64 = 0.6;

/// Builds the segments; `Err(i)` names a primitive that collapsed (to drop before retrying).
/// Consecutive lines turning by more than this (cos 150°) are a hairpin, not a corner.
const HAIRPIN_COS: f64 = -0.866;

/// Turns each wall line within [`SQUARE_DEG`] of the chamber's main directions (the wall-point
/// weighted mean of the lines' directions modulo 90°) onto that direction, through the median
/// offset of its wall points, when its wall points lie at least as close to the turned line (by
/// their robust σ, [`line_sigma`]) as to their own. Clutter in front of a wall that is only partly
/// seen tilts the wall's own line: on held-out 60k cross-s103 a bracket 2.5 cm in front of the
/// unseen far half of a 1.7 m wall turned it by 1.9°, its far corner 5.5 cm off. A wall that
/// really is a few degrees off square keeps its own line: its points spread about the turned one.
fn square_up(prims: &mut [Prim]) {
    let (mut c, mut s) = (0.0, 0.0);
    for p in prims.iter() {
        if let Geom::Line(line) = p.geom {
            let a = 4.0 * line.d[1].atan2(line.d[0]);
            c += p.walls as f64 * a.cos();
            s += p.walls as f64 * a.sin();
        }
    }
    if c.hypot(s) < MIN_SUPPORT as f64 {
        return;
    }
    let main = s.atan2(c) / 4.0;
    let quarter = std::f64::consts::FRAC_PI_2;
    for p in prims.iter_mut() {
        let Geom::Line(own) = p.geom else {
            continue;
        };
        if p.walls < MIN_SUPPORT {
            continue;
        }
        let a = own.d[1].atan2(own.d[0]);
        let target = main + ((a - main) / quarter).round() * quarter;
        if (a - target).abs() > SQUARE_DEG.to_radians() || a == target {
            continue;
        }
        let d = [target.cos(), target.sin()];
        let mut offs: Vec<f64> = p.support.iter().map(|q| cross(d, *q)).collect();
        let m = super::grid::quantile(&mut offs, 0.5);
        // The foot of the own line's anchor on the turned line, so that positions along it stay
        // where they were.
        let n = [-d[1], d[0]];
        let shift = m - cross(d, own.p);
        let turned = Line {
            p: [own.p[0] + shift * n[0], own.p[1] + shift * n[1]],
            d,
        };
        if line_sigma(&turned, &p.support) <= line_sigma(&own, &p.support) {
            p.geom = Geom::Line(turned);
        }
    }
}

/// Largest turn (degrees) of a wall line onto the chamber's main directions in [`square_up`]. It
/// was 3: at 5 mm noise, 60k cross-s12's thinly scanned wall (31 points on 0.8 m) is turned 3.5°
/// by clutter, 4.0 cm off at its corner (2.25 cm squared). 4 changed nothing else of 1048 wells.
/// It was 4 until 60k corner-s411's wall of 52 points in sparse clumps stood 4.1° off and cut its
/// corner (3.8 → 0.11 cm); 5 moved one other of 1320 wells, by less than 0.1 mm.
const SQUARE_DEG: f64 = 5.0;

fn build(
    prims: &mut [Prim],
    l: &[[f64; 2]],
    walls: &[[f64; 2]],
    tol: f64,
) -> std::result::Result<Vec<Segment>, usize> {
    let n = prims.len();
    let m = l.len();
    let density = typical_density(prims, l);
    let nominals: Vec<[f64; 2]> = prims.iter().map(|p| l[p.s % m]).collect();
    let nominal = |i: usize| nominals[i];
    let mut starts: Vec<Option<[f64; 2]>> = vec![None; n];
    let mut ends: Vec<Option<[f64; 2]>> = vec![None; n];
    // Fillets: an arc between two non-parallel lines, tangent to both.
    for j in 0..n {
        let (i, k) = ((j + n - 1) % n, (j + 1) % n);
        if let (Geom::Line(l1), Geom::Arc(c, _), Geom::Line(l2)) =
            (prims[i].geom, prims[j].geom, prims[k].geom)
        {
            if i == k || cross(l1.d, l2.d).abs() < 10f64.to_radians().sin() {
                continue;
            }
            if let Some((fc, t1, t2)) = fit_fillet(&l1, &l2, &prims[j].support, c.r, NOISE_FLOOR, None) {
                let ccw = cross(l1.d, l2.d) > 0.0;
                // The outline's own arc (the corner model checked its fillets) may be where the
                // outline bends in along a wall whose floor is hidden: no fillet in front of wall
                // points.
                // (Checked only for a fillet the radius test takes: it reads the wall points.)
                let sharp = || {
                    !prims[j].fillet
                        && l1.intersect(&l2, 10f64.to_radians().sin()).is_some_and(|corner| {
                            let off = corner_band(tol, &l1, &prims[i].support, &l2, &prims[k].support);
                            walls_cut_off(corner, (&fc, t1, t2), off, walls, density)
                        })
                };
                if fc.r < 5.0 * c.r + 0.05 && !sharp() {
                    prims[j].geom = Geom::Arc(fc, ccw);
                    ends[i] = Some(t1);
                    starts[j] = Some(t1);
                    ends[j] = Some(t2);
                    starts[k] = Some(t2);
                }
            }
        }
    }
    for j in 0..n {
        let i = (j + n - 1) % n;
        // Two lines that turn back on each other (by more than 150°) are no corner of a chamber
        // but a short piece fitted the wrong way round (a notch in the outline); their
        // intersection would be a spike. The piece with fewer wall points goes.
        if let (Geom::Line(a), Geom::Line(b)) = (prims[i].geom, prims[j].geom) {
            if i != j && dot(a.d, b.d) < HAIRPIN_COS {
                return Err(if prims[i].walls < prims[j].walls { i } else { j });
            }
        }
        if starts[j].is_none() || ends[i].is_none() {
            let (e, s) = junction(&prims[i].geom, &prims[j].geom, nominal(j), tol);
            ends[i].get_or_insert(e);
            starts[j].get_or_insert(s);
        }
    }
    let mut segs = Vec::with_capacity(2 * n);
    for j in 0..n {
        let (s, e) = (
            starts[j].unwrap_or(nominal(j)),
            ends[j].unwrap_or(nominal((j + 1) % n)),
        );
        match prims[j].geom {
            Geom::Line(line) => {
                let along = dot(sub(e, s), line.d);
                if along <= 1e-4 {
                    return Err(j);
                }
                segs.push(Segment::Line { start: s, end: e });
            }
            Geom::Arc(c, ccw) => {
                let seg = Segment::Arc {
                    start: s,
                    end: e,
                    center: c.c,
                    radius: c.r,
                    ccw,
                };
                let got = seg.sweep();
                let bad = if prims[j].fillet {
                    got.abs() > std::f64::consts::PI
                } else {
                    let want = swept(c.c, &piece_points(l, prims[j].s, prims[j].len));
                    got.signum() != want.signum() || (got - want).abs() > std::f64::consts::FRAC_PI_2 + 0.2
                };
                if bad || seg.length() < 1e-4 {
                    return Err(j);
                }
                segs.push(seg);
            }
        }
        let next = starts[(j + 1) % n].unwrap_or(e);
        if metrics::dist(e, next) > 1e-9 {
            segs.push(Segment::Line { start: e, end: next });
        }
    }
    Ok(segs)
}

fn sample(segs: &[Segment]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for s in segs {
        s.sample(ARC_STEP, &mut out);
    }
    metrics::dedup_closed(&mut out, 1e-7);
    out
}

/// Cuts a closed ring at every vertex it passes twice (an alpha-shape outline pinches where two
/// parts of the shape touch at one Delaunay vertex) and keeps the loop of largest signed area.
fn largest_loop(ring: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut loops: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut stack: Vec<[f64; 2]> = Vec::new();
    for &p in ring.iter().chain(std::iter::once(&ring[0])) {
        if let Some(k) = stack.iter().position(|q| *q == p) {
            let lp: Vec<[f64; 2]> = stack.drain(k..).collect();
            if lp.len() >= 3 {
                loops.push(lp);
            }
        }
        stack.push(p);
    }
    if stack.len() >= 3 {
        loops.push(stack);
    }
    loops
        .into_iter()
        .max_by(|a, b| metrics::area(a).total_cmp(&metrics::area(b)))
        .unwrap_or_default()
}

/// The convex hull (Andrew's monotone chain), counter-clockwise, without collinear vertices.
fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// The outline is acceptable: simple, counter-clockwise, of about the alpha outline's area and
/// nowhere far from it (it may cut across notches of the alpha outline at gaps in the walls).
fn acceptable(c: &[[f64; 2]], l: &[[f64; 2]], reach: f64) -> bool {
    let (ac, al) = (metrics::area(c), metrics::area(l));
    c.len() >= 3
        && ac > 0.0
        && (ac - al).abs() <= 0.1 * al
        && metrics::is_simple(c)
        && metrics::directed_hausdorff(c, l, 0.05) <= reach
}

pub(crate) fn vectorize(pts: &Prepared, outline: &[[f64; 2]], opts: &ContourOptions) -> Result<Vectorized> {
    let mut l = outline.to_vec();
    metrics::dedup_closed(&mut l, 1e-9);
    if l.len() < 3 {
        return Err(Error::stage(
            STAGE,
            "the alpha shape outline has fewer than 3 vertices",
        ));
    }
    let tol = opts.tolerance;
    let reach = opts.wall_gap.max(0.1);

    let mut prims = segment_loop(&l, tol, opts.max_arc_radius);
    if prims.len() >= 2 {
        refit(&mut prims, &l, &pts.walls, opts.fit_band);
        merge_collinear(&mut prims, &l, tol);
        curved_to_arcs(&mut prims, &l, opts.max_arc_radius);
        merge_arcs(&mut prims, &l, opts.max_arc_radius);
        prims = corners_pass(prims, &l, &pts.walls, tol, opts.max_arc_radius);
        square_up(&mut prims);
        let mut tries = 0;
        while prims.len() >= 2 && tries < 64 {
            tries += 1;
            match build(&mut prims, &l, &pts.walls, tol) {
                Ok(segs) => {
                    let c = sample(&segs);
                    if acceptable(&c, &l, reach) {
                        return Ok(Vectorized {
                            contour: c,
                            segments: segs,
                        });
                    }
                    break;
                }
                Err(j) => {
                    let victim = prims.remove(j);
                    let n = prims.len();
                    if n == 0 {
                        break;
                    }
                    // The neighbour before takes over the dropped piece's vertices.
                    let i = (j + n - 1) % n;
                    prims[i].len += victim.len;
                }
            }
        }
    }
    // Fallback: the Douglas–Peucker polygon, else the alpha outline itself with its pinches cut
    // off, else its convex hull: whatever is returned is simple and counter-clockwise.
    let breaks = dp_closed(&l, tol);
    let poly: Vec<[f64; 2]> = breaks.iter().map(|i| l[*i]).collect();
    let good = |c: &[[f64; 2]]| c.len() >= 3 && metrics::is_simple(c) && metrics::area(c) > 0.0;
    let c = if good(&poly) {
        poly
    } else if good(&l) {
        l
    } else {
        let unpinched = largest_loop(&l);
        if good(&unpinched) {
            unpinched
        } else {
            convex_hull(&l)
        }
    };
    let segs = (0..c.len())
        .map(|i| Segment::Line {
            start: c[i],
            end: c[(i + 1) % c.len()],
        })
        .collect();
    Ok(Vectorized {
        contour: c,
        segments: segs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// ±1 mm of scatter, so that noise bands are not zero.
    fn jitter(k: usize) -> f64 {
        if k % 2 == 0 {
            0.001
        } else {
            -0.001
        }
    }

    fn on_circle(c: [f64; 2], r: f64, from_deg: f64, to_deg: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| {
                let t = (from_deg + (to_deg - from_deg) * k as f64 / (n - 1).max(1) as f64).to_radians();
                [c[0] + r * t.cos(), c[1] + r * t.sin()]
            })
            .collect()
    }

    fn line_prim(from: [f64; 2], to: [f64; 2], n: usize) -> Prim {
        let support: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = k as f64 / (n - 1) as f64;
                let e = jitter(k);
                let d = sub(to, from);
                let len = norm(d);
                [
                    from[0] + t * d[0] - e * d[1] / len,
                    from[1] + t * d[1] + e * d[0] / len,
                ]
            })
            .collect();
        let (line, _) = fit_line(&support, None).unwrap();
        Prim {
            s: 0,
            len: 1,
            geom: Geom::Line(line),
            walls: support.len(),
            seen: support.len(),
            support,
            fillet: false,
        }
    }

    /// A wall with ±1 mm scatter whose line a one-sided clump (a bracket, 1.5–2.5 cm in front of
    /// it) pulled 7 mm off its points: the spread about the line is the offset, the spread about
    /// the points' median is the wall's own.
    #[test]
    fn spread_sigma_is_the_scatter_about_the_points_not_the_line() {
        let wall: Vec<[f64; 2]> = (0..60).map(|k| [k as f64 * 0.02, -0.007 + jitter(k)]).collect();
        let mut pts = wall.clone();
        pts.extend((0..20).map(|k| [0.4 + k as f64 * 0.005, 0.008 + 0.0005 * k as f64]));
        let line = Line {
            p: [0.0, 0.0],
            d: [1.0, 0.0],
        };
        assert!(line_sigma(&line, &pts) > 0.009, "{}", line_sigma(&line, &pts));
        let s = spread_sigma(&line, &pts);
        assert!(s < 0.003, "{s}");
        assert_eq!(spread_sigma(&line, &[]), 0.0);
    }

    /// 60k straight-s46: the wall points of 0.62 m of a wall (along it and off it, in mm, from
    /// the line the trimming put through them), the last fifth shared with a clump 3 cm in front
    /// of it (a cable where a notch in the wall starts).
    const S46: [(f64, f64); 135] = [
        (-316.2, 7.0),
        (-314.8, 6.8),
        (-314.0, 6.5),
        (-312.7, 5.7),
        (-312.7, 6.4),
        (-310.7, 4.7),
        (-306.3, 5.0),
        (-305.9, 6.3),
        (-305.4, 6.9),
        (-304.5, 8.1),
        (-302.9, 7.0),
        (-300.2, 6.9),
        (-299.7, 6.7),
        (-296.7, 7.3),
        (-295.5, 8.3),
        (-215.8, 2.7),
        (-215.8, 3.4),
        (-214.8, 1.9),
        (-214.0, 4.0),
        (-210.4, 2.4),
        (-209.0, 3.6),
        (-208.1, 5.7),
        (-207.7, 4.0),
        (-207.2, 2.6),
        (-205.8, 3.1),
        (-203.9, 2.5),
        (-202.4, 3.2),
        (-201.9, 1.2),
        (-201.1, 4.6),
        (-200.1, 3.5),
        (-199.5, 2.8),
        (-199.2, 2.6),
        (-125.3, -1.8),
        (-122.7, -1.8),
        (-120.0, -2.3),
        (-116.9, -1.6),
        (-114.3, -0.7),
        (-113.5, -1.8),
        (-113.2, 0.2),
        (-112.5, -1.4),
        (-112.4, -2.3),
        (-111.3, 0.9),
        (-111.0, 0.2),
        (-110.6, -1.9),
        (-110.2, -0.4),
        (-108.1, -0.3),
        (-105.0, -0.6),
        (-103.5, -0.5),
        (-101.8, 1.7),
        (-100.5, 0.8),
        (-33.5, -3.8),
        (-33.1, -3.8),
        (-32.5, -5.2),
        (-29.9, -3.5),
        (-29.5, -4.4),
        (-27.8, -2.5),
        (-26.2, -5.2),
        (-25.7, -4.0),
        (-25.2, -3.6),
        (-23.9, -4.5),
        (-23.8, -3.9),
        (-23.3, -4.4),
        (-22.8, -5.5),
        (-22.3, -2.7),
        (-20.1, -3.9),
        (-20.1, -3.8),
        (-16.5, -3.6),
        (-16.0, -3.0),
        (-11.9, -1.0),
        (52.1, -7.7),
        (52.8, -5.8),
        (53.0, -7.2),
        (53.0, -6.1),
        (54.4, -8.0),
        (54.7, -7.4),
        (54.9, -8.1),
        (55.0, -7.4),
        (56.4, -7.1),
        (56.8, -6.7),
        (56.9, -7.0),
        (57.9, -8.6),
        (58.2, -6.6),
        (58.5, -8.6),
        (59.0, -7.7),
        (60.6, -5.7),
        (61.9, -4.9),
        (62.7, -7.8),
        (63.5, -7.3),
        (64.4, -5.9),
        (64.5, -5.6),
        (125.7, -10.0),
        (126.2, -9.6),
        (126.9, -9.1),
        (127.2, -10.0),
        (127.9, -10.0),
        (130.2, -9.8),
        (130.6, -10.8),
        (131.3, -8.7),
        (131.6, -11.5),
        (131.6, -8.6),
        (132.5, -11.2),
        (132.6, -10.8),
        (132.6, -8.2),
        (133.3, -9.2),
        (134.9, -10.5),
        (135.4, -9.2),
        (136.9, -10.5),
        (136.9, -8.5),
        (137.7, -10.0),
        (140.7, -9.1),
        (257.4, 13.7),
        (257.8, 14.0),
        (259.8, 15.5),
        (260.5, 15.2),
        (261.5, 14.0),
        (262.4, 16.5),
        (262.9, 14.0),
        (263.9, 14.8),
        (264.1, 13.9),
        (265.3, 15.1),
        (265.6, 13.4),
        (265.7, 17.5),
        (266.5, 15.8),
        (268.4, 15.3),
        (268.6, -15.3),
        (268.8, 15.2),
        (269.6, 15.5),
        (269.7, 16.6),
        (269.9, 15.3),
        (270.0, 16.9),
        (271.4, 15.5),
        (288.6, -4.8),
        (292.1, -2.3),
        (292.9, -3.1),
        (294.3, -3.6),
    ];

    /// The trimmed line from the first fit of [`S46`] is tilted by the clump (σ 9 mm against 5 mm
    /// about a 2.7 m circle), and the wall became an arc that the notch's merge did not take (a
    /// 26 cm Hausdorff distance); the restarted line is the wall's.
    #[test]
    fn a_clump_at_a_walls_end_does_not_bend_it() {
        let dir = [0.8f64.cos(), 0.8f64.sin()];
        let at = |(t, off): (f64, f64)| {
            let (t, off) = (t / 1000.0, off / 1000.0);
            [2.0 + t * dir[0] - off * dir[1], -1.0 + t * dir[1] + off * dir[0]]
        };
        let pts: Vec<[f64; 2]> = S46.iter().map(|p| at(*p)).collect();
        let tilted = fit_line_robust(&pts, dir, NOISE_FLOOR).unwrap();
        let c = fit_circle_robust(&pts, NOISE_FLOOR).unwrap();
        let (sl, sc) = (line_sigma(&tilted, &pts), circle_sigma(&c, &pts));
        assert!(
            sl > BENT_RATIO * sc.max(0.0015) && c.r <= 5.0,
            "premise: sl {sl} sc {sc} r {}",
            c.r
        );
        let wall = fit_line_restarted(&pts, dir, NOISE_FLOOR).unwrap();
        assert!(line_sigma(&wall, &pts) < 0.6 * sl, "{}", line_sigma(&wall, &pts));
        assert!(bent(&tilted, &pts, 5.0).is_none());
        // a chord of a rounded corner as long is still bent
        let arc = on_circle([0.0, 0.0], 0.6, 0.0, 60.0, 120);
        let (chord, _) = fit_line(&arc, None).unwrap();
        assert!(bent(&chord, &arc, 5.0).is_some());
    }

    #[test]
    fn arc_coverage_counts_the_sweep_with_points() {
        let c = Circle {
            c: [0.0, 0.0],
            r: 0.1,
        };
        let start = [0.1, 0.0];
        // points all along a quarter turn, counter-clockwise
        let along = on_circle(c.c, c.r, 0.0, 90.0, 40);
        assert_eq!(arc_coverage(&c, start, FRAC_PI_2, &along), 1.0);
        // two clumps at the ends of a half turn
        let mut clumps = on_circle(c.c, c.r, 0.0, 15.0, 10);
        clumps.extend(on_circle(c.c, c.r, 165.0, 180.0, 10));
        let cov = arc_coverage(&c, start, PI, &clumps);
        assert!(cov <= 0.3, "{cov}");
        // the same points swept the other way round lie off the arc but for its two ends
        let cov = arc_coverage(&c, start, -PI, &clumps);
        assert!(cov <= 0.2, "{cov}");
        // a sweep over more than half a turn
        let along = on_circle(c.c, c.r, 0.0, 270.0, 100);
        assert_eq!(arc_coverage(&c, start, 1.5 * PI, &along), 1.0);
        assert_eq!(arc_coverage(&c, start, 0.0, &along), 0.0);
    }

    /// An arc of the outline (R 0.2 m, bowing 6.8 cm inward over 0.3 m, where the floor in front of
    /// the wall was unseen) over wall points on a straight line: the piece becomes that line. Over
    /// wall points on its circle it stays the arc.
    #[test]
    fn an_arc_over_a_straight_wall_is_the_wall() {
        let c = Circle {
            c: [0.15, -0.132],
            r: 0.2,
        };
        let a0 = (0.0f64 - c.c[1]).atan2(0.0 - c.c[0]);
        let a1 = (0.0f64 - c.c[1]).atan2(0.3 - c.c[0]);
        let l = on_circle(c.c, c.r, a0.to_degrees(), a1.to_degrees(), 9);
        let arc = |support: Vec<[f64; 2]>| Prim {
            s: 0,
            len: 8,
            geom: Geom::Arc(c, false),
            walls: support.len(),
            seen: support.len(),
            support,
            fillet: false,
        };
        let wall: Vec<[f64; 2]> = (0..60).map(|k| [0.005 * k as f64, jitter(k)]).collect();
        let mut p = arc(wall);
        refit_one(&mut p, &l);
        let Geom::Line(line) = p.geom else {
            panic!("still an arc: {:?}", p.geom)
        };
        assert!(
            line.d[1].abs() < 0.01 && line.side([0.15, 0.0]).abs() < 0.002,
            "{line:?}"
        );
        let curved: Vec<[f64; 2]> = on_circle(c.c, c.r, a0.to_degrees(), a1.to_degrees(), 60)
            .into_iter()
            .enumerate()
            .map(|(k, q)| [q[0], q[1] + jitter(k)])
            .collect();
        let mut p = arc(curved);
        refit_one(&mut p, &l);
        assert!(matches!(p.geom, Geom::Arc(..)), "{:?}", p.geom);
    }

    #[test]
    fn a_chord_has_its_points_on_its_neighbours() {
        // two walls meeting at (1, 1); the chord across the corner holds the ends of both
        let a = line_prim([1.0, -1.0], [1.0, 0.8], 200);
        let mut chord = line_prim([1.0, 0.8], [0.8, 1.0], 20);
        chord.support = (0..10)
            .map(|k| [1.0 + jitter(k), 0.8 + 0.02 * k as f64])
            .chain((0..10).map(|k| [0.8 + 0.02 * k as f64, 1.0 + jitter(k)]))
            .collect();
        let b = line_prim([0.8, 1.0], [-1.0, 1.0], 200);
        let prims = vec![a, chord, b];
        assert!(own_share(&prims, 1) < 0.1, "{}", own_share(&prims, 1));
    }

    #[test]
    fn a_neighbour_on_the_same_line_does_not_make_a_chord() {
        // a long wall, a piece of the same wall beyond a notch, and a wall at a right angle
        let wall = line_prim([-1.0, 1.0], [0.5, 1.0], 300);
        let beyond = line_prim([0.6, 1.0], [0.9, 1.0], 20);
        let side = line_prim([1.0, 1.0], [1.0, -1.0], 200);
        let prims = vec![beyond, wall, side];
        assert_eq!(own_share(&prims, 1), 1.0);
        // ... but a neighbour at an angle to it still takes its points
        let across = line_prim([-1.0, 1.0], [0.5, 1.15], 300);
        let prims = vec![prims[0].clone(), across, prims[2].clone()];
        assert!(own_share(&prims, 1) < 1.0);
    }

    /// A sharp corner at the origin between walls along y = 0 (`la`, arriving from −x) and x = 0
    /// (`lb`), with a 0.30 m fillet drawn in front of it by clutter in the turn (60k corner-s105).
    #[test]
    fn one_wall_seen_to_the_corner_shows_it_sharp() {
        let la = Line {
            p: [-1.0, 0.0],
            d: [1.0, 0.0],
        };
        let lb = Line {
            p: [0.0, 0.0],
            d: [0.0, -1.0],
        };
        let c = Circle {
            c: [-0.3, -0.3],
            r: 0.3,
        };
        let (t1, t2) = ([-0.3, 0.0], [0.0, -0.3]);
        let off = 0.012;
        let density = 400.0;
        let seen =
            |walls: &[[f64; 2]]| sharp_point_seen(&la, &lb, [0.0, 0.0], (&c, t1, t2), off, walls, density);
        // lb seen all the way (4 mm spacing) from its tangent point to the corner
        let lb_wall: Vec<[f64; 2]> = (1..=75).map(|k| [jitter(k), -0.004 * k as f64]).collect();
        // la shadowed by a bracket but for its last centimetre at the corner
        let la_end: Vec<[f64; 2]> = (0..6).map(|k| [-0.002 * (k + 1) as f64, jitter(k)]).collect();
        // la seen at the same density all along
        let la_wall: Vec<[f64; 2]> = (1..=75).map(|k| [-0.004 * k as f64, jitter(k)]).collect();
        let join = |a: &[[f64; 2]], b: &[[f64; 2]]| a.iter().chain(b).copied().collect::<Vec<_>>();
        assert!(seen(&join(&lb_wall, &la_end)));
        assert!(seen(&join(&lb_wall, &la_wall)));
        // behind a real fillet neither wall has points
        assert!(!seen(&[]));
        // lb alone: only its own point at the corner within the band of la
        assert!(!seen(&lb_wall));
        // neither at a wall's density: two clumps at the corner
        let lb_end: Vec<[f64; 2]> = (0..6).map(|k| [jitter(k), -0.002 * (k + 1) as f64]).collect();
        assert!(!seen(&join(&lb_end, &la_end)));
    }

    /// Three walls of a square seen well, and the fourth (y = 1) seen on its first 0.7 m with a
    /// bracket 2.5 cm in front of its unseen far end: its own line through both is turned by
    /// 1.1°; squared, it is the wall's. A wall that really is 2° off keeps its line.
    #[test]
    fn square_walls_turn_a_tilted_line_back_and_keep_a_skew_one() {
        let square = vec![
            line_prim([0.0, 0.0], [2.0, 0.0], 3000),
            line_prim([2.0, 0.0], [2.0, 1.0], 3000),
            line_prim([0.0, 1.0], [0.0, 0.0], 3000),
        ];
        let mut prims = square.clone();
        let mut far = line_prim([2.0, 1.0], [0.0, 1.0], 140);
        far.support = (0..100)
            .map(|k| [0.007 * k as f64, 1.0 + jitter(k)])
            .chain((0..40).map(|k| [1.5 + 0.005 * k as f64, 0.975 + jitter(k)]))
            .collect();
        let (a, b) = ([1.6, 0.975], [0.35, 1.0]);
        let d = sub(b, a);
        let tilted = Line {
            p: a,
            d: [d[0] / norm(d), d[1] / norm(d)],
        };
        far.geom = Geom::Line(tilted);
        far.walls = far.support.len();
        prims.push(far);
        let skew_d = [(-2.0f64).to_radians().cos(), (-2.0f64).to_radians().sin()];
        let mut skew = line_prim([0.0, 3.0], [2.0 * skew_d[0], 3.0 + 2.0 * skew_d[1]], 300);
        skew.walls = skew.support.len();
        let skew_before = skew.geom;
        square_up(&mut prims);
        let Geom::Line(wall) = prims[3].geom else {
            panic!("a line stays a line")
        };
        let turn = cross(wall.d, [-1.0, 0.0]).asin().to_degrees().abs();
        assert!(turn < 0.05, "turned {turn}°");
        assert!(dot(wall.d, [-1.0, 0.0]) > 0.0, "the wall keeps its way round");
        for x in [0.0, 1.0, 2.0] {
            let off = wall.side([x, 1.0]).abs();
            assert!(off < 0.002, "{off} m off the wall at x = {x}");
        }
        // a sparse wall's line 4.5° off (60k corner-s411: 4.1°, from 52 points in clumps)
        let mut far = line_prim([2.0, 1.0], [0.0, 1.0], 60);
        let t = (180f64 + 4.5).to_radians();
        far.geom = Geom::Line(Line {
            p: [1.0, 1.0],
            d: [t.cos(), t.sin()],
        });
        let mut prims = square.clone();
        prims.push(far);
        square_up(&mut prims);
        let Geom::Line(wall) = prims[3].geom else {
            panic!("a line stays a line")
        };
        assert!(
            cross(wall.d, [-1.0, 0.0]).abs() < 0.05f64.to_radians().sin(),
            "{wall:?}"
        );
        let mut prims = square;
        prims.push(skew);
        square_up(&mut prims);
        assert!(matches!((prims[3].geom, skew_before), (Geom::Line(p), Geom::Line(q)) if p == q));
    }

    /// A tee's step: walls A (y = 0, x −1 → 0) and C (y = 0.6, x 0 → 1) are parallel, the 0.6 m
    /// step B between them (x = 0) has a jagged outline that the segmentation cut into four pieces
    /// of 12–18 cm, each tilted 3° its own way (60k tee-s62 at 5 mm noise). They are one wall, and
    /// chords of a rounded end between two parallel walls are not.
    #[test]
    fn a_step_in_fragments_between_parallel_walls_is_one_wall() {
        let corners = [
            [-1.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.6],
            [1.0, 0.6],
            [1.0, 2.0],
            [-1.0, 2.0],
        ];
        let (mut l, starts) = outline_of(&corners);
        // B's outline zigzags by a centimetre into the chamber
        for (k, q) in l.iter_mut().enumerate().take(starts[2]).skip(starts[1] + 1) {
            q[0] -= if k % 2 == 0 { 0.01 } else { 0.0 };
        }
        let piece = |s: usize, len: usize, tilt_deg: f64| -> Prim {
            let (a, b) = (l[s], l[(s + len) % l.len()]);
            let d = sub(b, a);
            let n = (norm(d) / 0.004).round() as usize;
            let (u, v) = (
                [d[0] / norm(d), d[1] / norm(d)],
                [-d[1] / norm(d), d[0] / norm(d)],
            );
            // wall points on the straight wall (B's on x = 0, not on its zigzag)
            let support: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let t = (k as f64 + 0.5) / n as f64;
                    let on = [a[0] + t * d[0], a[1] + t * d[1]];
                    let on = if (1..2).contains(&starts.iter().filter(|&&x| x <= s).count().saturating_sub(1))
                    {
                        [0.0, on[1]]
                    } else {
                        on
                    };
                    [on[0] + jitter(k) * v[0], on[1] + jitter(k) * v[1]]
                })
                .collect();
            let t = tilt_deg.to_radians();
            let dir = [u[0] * t.cos() - u[1] * t.sin(), u[0] * t.sin() + u[1] * t.cos()];
            Prim {
                s,
                len,
                geom: Geom::Line(Line {
                    p: support[n / 2],
                    d: dir,
                }),
                walls: support.len(),
                seen: support.len(),
                support,
                fillet: false,
            }
        };
        let b0 = starts[1];
        let mut prims = vec![piece(0, starts[1], 0.0)];
        for (s, len, tilt) in [
            (b0, 6, 3.0),
            (b0 + 6, 8, -3.0),
            (b0 + 14, 7, 3.0),
            (b0 + 21, 9, -3.0),
        ] {
            prims.push(piece(s, len, tilt));
        }
        for k in 2..corners.len() {
            prims.push(piece(starts[k], starts[k + 1] - starts[k], 0.0));
        }
        // the piece with the most wall points, where the join starts, has its line pointing back
        // against the outline (a short piece's fit can: 60k cross-s643)
        if let Geom::Line(ref mut seed) = prims[4].geom {
            seed.d = [-seed.d[0], -seed.d[1]];
        }
        let lens: Vec<f64> = prims.iter().map(|p| rough_len(p, &l)).collect();
        assert!(lens[1..5].iter().all(|x| *x < LONG), "{lens:?}");
        assert!(parallel_walls(&prims, 0, 5));
        let mut joined = prims.clone();
        join_step_fragments(&mut joined, &l, 1.0);
        assert_eq!(joined.len(), prims.len() - 3);
        let step: Vec<&Prim> = joined.iter().filter(|p| p.s == b0).collect();
        assert_eq!(step.len(), 1);
        let Geom::Line(line) = step[0].geom else {
            panic!("the step is a line")
        };
        assert_eq!(step[0].len, 30);
        assert!(
            cross(line.d, [0.0, 1.0]).abs() < 0.2f64.to_radians().sin(),
            "{:?}",
            line.d
        );
        // ... and the joined wall's line points the way the outline runs (up the step), which
        // the corners' turn reads
        assert!(line.d[1] > 0.0, "{:?}", line.d);
        assert!(line.side([0.0, 0.3]).abs() < 0.002);
        // four chords of a 0.3 m half circle in B's place (a rounded turn, not a straight wall)
        // stay as they are
        let c = [0.0, 0.3];
        let arc_pts = |from: f64, to: f64| -> Vec<[f64; 2]> {
            (0..40)
                .map(|k| {
                    let t = (from + (to - from) * k as f64 / 39.0).to_radians();
                    [
                        c[0] + (0.3 + jitter(k)) * t.cos(),
                        c[1] + (0.3 + jitter(k)) * t.sin(),
                    ]
                })
                .collect()
        };
        let mut rounded = prims.clone();
        for (k, (from, to)) in [(-90.0, -45.0), (-45.0, 0.0), (0.0, 45.0), (45.0, 90.0)]
            .iter()
            .enumerate()
        {
            let p = &mut rounded[1 + k];
            p.support = arc_pts(*from, *to);
            p.walls = p.support.len();
            let (a, b) = (p.support[0], p.support[39]);
            let d = sub(b, a);
            p.geom = Geom::Line(Line {
                p: a,
                d: [d[0] / norm(d), d[1] / norm(d)],
            });
        }
        let before = rounded.len();
        join_step_fragments(&mut rounded, &l, 1.0);
        assert_eq!(rounded.len(), before);
    }

    /// An outline along `corners` (closed) in 2 cm steps, and the index where each side starts.
    fn outline_of(corners: &[[f64; 2]]) -> (Vec<[f64; 2]>, Vec<usize>) {
        let mut l = Vec::new();
        let mut starts = Vec::new();
        for k in 0..corners.len() {
            let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
            let n = (metrics::dist(a, b) / 0.02).round().max(1.0) as usize;
            starts.push(l.len());
            l.extend((0..n).map(|j| {
                let t = j as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            }));
        }
        starts.push(l.len());
        (l, starts)
    }

    /// A line piece over `len` outline steps from `s`, supported by `n` wall points from `a` to
    /// `b` (±1 mm); its line runs through their middle point along `a`→`b` turned by `tilt_deg`.
    fn wall_piece(s: usize, len: usize, a: [f64; 2], b: [f64; 2], n: usize, tilt_deg: f64) -> Prim {
        let d = sub(b, a);
        let (u, v) = (
            [d[0] / norm(d), d[1] / norm(d)],
            [-d[1] / norm(d), d[0] / norm(d)],
        );
        let support: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = (k as f64 + 0.5) / n as f64;
                [
                    a[0] + t * d[0] + jitter(k) * v[0],
                    a[1] + t * d[1] + jitter(k) * v[1],
                ]
            })
            .collect();
        let t = tilt_deg.to_radians();
        let dir = [u[0] * t.cos() - u[1] * t.sin(), u[0] * t.sin() + u[1] * t.cos()];
        Prim {
            s,
            len,
            geom: Geom::Line(Line {
                p: support[n / 2],
                d: dir,
            }),
            walls: n,
            seen: n,
            support,
            fillet: false,
        }
    }

    /// 60k cross-s329: the last 0.28 m of a wall before a corner came out as a 9 cm stub (its
    /// points on 5 cm) and a 19 cm piece, too short for either to be a wall and 13.5° apart (the
    /// stub's 14 points give it no direction, though they lie on the other piece's line). A
    /// fillet tangent to the stub was 6.6 cm off. The stub's points decide: on its neighbour's
    /// line it joins it; on a line of its own (a chord of a rounded corner, 60k cross-s16 at 5 mm)
    /// it does not.
    #[test]
    fn a_stub_on_its_neighbours_line_joins_it() {
        let corners = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 0.26],
            [3.0, 0.26],
            [3.0, 1.5],
            [0.0, 1.5],
        ];
        let (l, st) = outline_of(&corners);
        let side = |k: usize, n: usize| {
            wall_piece(
                st[k],
                st[k + 1] - st[k],
                corners[k],
                corners[(k + 1) % corners.len()],
                n,
                0.0,
            )
        };
        // the wall x = 2 from y = 0 to 0.26: a 4-step stub (8 cm) and a 9-step piece (18 cm)
        let stub_len = 4;
        let make = |stub_on_line: bool| -> Vec<Prim> {
            let stub = if stub_on_line {
                wall_piece(st[1], stub_len, [2.0, 0.0], [2.0, 0.08], 14, 13.5)
            } else {
                // its points on a line 18° off the wall, as a chord of a rounded corner has them
                let t = 18f64.to_radians();
                wall_piece(
                    st[1],
                    stub_len,
                    [2.0, 0.0],
                    [2.0 - 0.08 * t.sin(), 0.08 * t.cos()],
                    14,
                    0.0,
                )
            };
            let rest = wall_piece(
                st[1] + stub_len,
                st[2] - st[1] - stub_len,
                [2.0, 0.08],
                [2.0, 0.26],
                60,
                0.0,
            );
            vec![side(0, 500), stub, rest, side(2, 250), side(3, 300), side(4, 750)]
        };
        let mut on = make(true);
        merge_consistent(&mut on, &l, 1.0);
        assert_eq!(on.len(), 5, "the stub joined the wall");
        let joined: Vec<&Prim> = on.iter().filter(|p| p.s == st[1]).collect();
        assert_eq!(joined.len(), 1);
        assert_eq!(joined[0].len, st[2] - st[1]);
        let Geom::Line(line) = joined[0].geom else {
            panic!("the wall is a line")
        };
        assert!(
            line.d[0].abs() < 0.01 && line.side([2.0, 0.14]).abs() < 0.002,
            "{line:?}"
        );
        let mut off = make(false);
        merge_consistent(&mut off, &l, 1.0);
        assert_eq!(off.len(), 6, "a stub on a line of its own stays");
    }

    /// 60k cross-s330: an arm's side wall whose last 0.43 m (to the arm's end wall) holds only 11
    /// points, all of them clutter 3 cm in front of it, the wall itself unseen there. That part
    /// was taken for a wall of its own, and the corner with the end wall was 3 cm in. Sparse,
    /// parallel and in front of a longer wall, it is that wall with clutter before it.
    #[test]
    fn a_thin_part_in_front_of_a_wall_is_that_wall() {
        let corners = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 0.97],
            [2.55, 0.97],
            [2.55, 1.0],
            [0.0, 1.0],
        ];
        let (l, st) = outline_of(&corners);
        let prims = vec![
            wall_piece(st[0], st[1] - st[0], [0.0, 0.0], [3.0, 0.0], 750, 0.0),
            wall_piece(st[1], st[2] - st[1], [3.0, 0.0], [3.0, 0.97], 250, 0.0),
            // 11 points of clutter 3 cm in front of the wall's last 0.45 m
            wall_piece(st[2], st[3] - st[2], [2.95, 0.97], [2.6, 0.97], 11, 0.0),
            wall_piece(st[3], st[5] - st[3], [2.55, 1.0], [0.0, 1.0], 640, 0.0),
            wall_piece(st[5], l.len() - st[5], [0.0, 1.0], [0.0, 0.0], 250, 0.0),
        ];
        assert_sharp_corner(prims, &l, [3.0, 1.0]);
    }

    /// Runs the corner pass and the build over `prims` (their wall points as all the wall
    /// points) and asserts that the outline has a vertex within 5 mm of `at`.
    fn assert_sharp_corner(prims: Vec<Prim>, l: &[[f64; 2]], at: [f64; 2]) {
        let walls: Vec<[f64; 2]> = prims.iter().flat_map(|p| p.support.iter().copied()).collect();
        let mut out = corners_pass(prims, l, &walls, 0.02, 1.0);
        let segs = build(&mut out, l, &walls, 0.02).expect("a closed outline");
        let corner = segs
            .iter()
            .map(|s| s.start())
            .min_by(|a, b| metrics::dist(*a, at).total_cmp(&metrics::dist(*b, at)))
            .unwrap();
        assert!(metrics::dist(corner, at) < 0.005, "{corner:?} in {segs:?}");
    }

    /// The pieces of the 3 × 1.5 m rectangle `l` (corners at `st`, as [`outline_of`] gives them),
    /// its right wall given in three `parts`, the other walls seen at 250 points per metre.
    fn framed_right_wall(l: &[[f64; 2]], st: &[usize], parts: [Prim; 3]) -> Vec<Prim> {
        let mut prims = vec![wall_piece(st[0], st[1] - st[0], [0.0, 0.0], [3.0, 0.0], 750, 0.0)];
        prims.extend(parts);
        prims.push(wall_piece(st[2], st[3] - st[2], [3.0, 1.5], [0.0, 1.5], 750, 0.0));
        prims.push(wall_piece(
            st[3],
            l.len() - st[3],
            [0.0, 1.5],
            [0.0, 0.0],
            375,
            0.0,
        ));
        prims
    }

    /// 5 mm tee-s424: an arm's end wall, well scanned in its middle, between a clump at the end of
    /// the long wall beside it and the end wall's far part; a line through those two passed 5 cm in
    /// front of the wall, and the notch rule skipped the wall between them as if it were a cable.
    /// Wall points behind the line make it no notch; in front of it (a cable, a bracket) they do.
    #[test]
    fn a_wall_behind_a_notch_is_no_notch() {
        let corners = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.5], [0.0, 1.5]];
        let (l, st) = outline_of(&corners);
        let (a_end, b_end) = (st[1] + 15, st[1] + 45);
        let make = |middle_x: f64| -> Vec<Prim> {
            framed_right_wall(
                &l,
                &st,
                [
                    wall_piece(st[1], a_end - st[1], [2.95, 0.0], [2.95, 0.3], 40, 0.0),
                    wall_piece(a_end, b_end - a_end, [middle_x, 0.3], [middle_x, 0.9], 150, 0.0),
                    wall_piece(b_end, st[2] - b_end, [2.95, 0.9], [2.95, 1.5], 80, 0.0),
                ],
            )
        };
        let mut behind = make(3.0);
        merge_consistent(&mut behind, &l, 1.0);
        assert_eq!(behind.len(), 6, "the wall behind the line stays a wall");
        let mut in_front = make(2.9);
        merge_consistent(&mut in_front, &l, 1.0);
        assert_eq!(in_front.len(), 4, "clutter in front is a notch: one wall");
        let joined = in_front.iter().find(|p| p.s == st[1]).expect("the joined wall");
        assert_eq!(joined.len, st[2] - st[1]);
    }

    /// A wall's points beside a rounded corner: 50 on the wall (±2 mm), 100 more on the first 30°
    /// of a 0.34 m fillet, which bends 4.6 cm away from the line to one side. The two-sided robust
    /// spread counts much of the fillet as noise; the clean side shows about the wall's own.
    #[test]
    fn clean_sigma_reads_the_side_without_the_fillet() {
        let noise = |k: usize| 0.002 * ((k * 37 % 19) as f64 / 9.0 - 1.0);
        let mut pts: Vec<[f64; 2]> = (0..50).map(|k| [-0.6 + k as f64 * 0.012, noise(k)]).collect();
        let fillet = on_circle([0.0, 0.34], 0.34, -90.0, -60.0, 100);
        pts.extend(
            fillet
                .iter()
                .enumerate()
                .map(|(k, q)| [q[0], q[1] + noise(k + 50)]),
        );
        let line = Line {
            p: [0.0, 0.0],
            d: [1.0, 0.0],
        };
        let (two, clean) = (spread_sigma(&line, &pts), clean_sigma(&line, &pts));
        assert!(two > 0.005, "{two}");
        assert!(clean < 0.0025, "{clean}");
        // Noise alone reads about the same both ways.
        let wall = &pts[..50];
        let (two, clean) = (spread_sigma(&line, wall), clean_sigma(&line, wall));
        assert!(clean > 0.75 * two && clean <= two, "{clean} {two}");
    }

    /// 5 mm corner-s414: a 0.23 m chord of a 0.34 m fillet, bent by 1.1 cm, too little for its own
    /// points to show it at that noise, stood as a wall between the two walls of the corner, with
    /// a sharp corner at each end. The fillet tangent to the two walls passes through its points:
    /// it is a part of that fillet. A chamfer (a straight wall across the corner) is not.
    #[test]
    fn a_chord_of_a_rounded_corner_is_no_wall() {
        let (c, r) = ([1.65, 1.65], 0.35);
        let arc = |from: f64, to: f64| on_circle(c, r, from, to, ((to - from) / 5.0) as usize + 1);
        let build_case = |chamfer: bool| {
            // the corner's outline: along the fillet, or along the chamfer from (2, 1.65) to (1.65, 2)
            let turn: Vec<[f64; 2]> = if chamfer {
                (0..=8)
                    .map(|k| [2.0 - 0.35 * k as f64 / 8.0, 1.65 + 0.35 * k as f64 / 8.0])
                    .collect()
            } else {
                arc(0.0, 90.0)
            };
            let mut corners = vec![[0.0, 0.0], [2.0, 0.0]];
            corners.extend(turn.iter().copied());
            corners.push([0.0, 2.0]);
            let (l, st) = outline_of(&corners);
            let (top, last) = (corners.len() - 2, corners.len() - 1);
            // pieces: bottom, right wall, the turn in three (the middle one long), top, left
            let (t1, t2) = if chamfer { (2 + 2, 2 + 6) } else { (2 + 6, 2 + 14) };
            let turn_piece = |from: usize, to: usize, n: usize| {
                let pts: Vec<[f64; 2]> = if chamfer {
                    let (a, b) = (corners[from], corners[to]);
                    (0..n)
                        .map(|k| {
                            let t = (k as f64 + 0.5) / n as f64;
                            let e = jitter(k) / std::f64::consts::SQRT_2;
                            [a[0] + t * (b[0] - a[0]) - e, a[1] + t * (b[1] - a[1]) - e]
                        })
                        .collect()
                } else {
                    let (fa, ta) = (5.0 * (from - 2) as f64, 5.0 * (to - 2) as f64);
                    on_circle(c, r, fa, ta, n)
                        .iter()
                        .enumerate()
                        .map(|(k, q)| {
                            let e = 1.0 + jitter(k) / r;
                            [c[0] + (q[0] - c[0]) * e, c[1] + (q[1] - c[1]) * e]
                        })
                        .collect()
                };
                let (line, _) = fit_line(&pts, None).unwrap();
                Prim {
                    s: st[from],
                    len: st[to] - st[from],
                    geom: Geom::Line(line),
                    walls: pts.len(),
                    seen: pts.len(),
                    support: pts,
                    fillet: false,
                }
            };
            let prims = vec![
                wall_piece(st[0], st[1] - st[0], [0.0, 0.0], [2.0, 0.0], 500, 0.0),
                wall_piece(st[1], st[2] - st[1], [2.0, 0.0], [2.0, 1.65], 410, 0.0),
                turn_piece(2, t1, 45),
                turn_piece(t1, t2, 60),
                turn_piece(t2, top, 30),
                wall_piece(st[top], st[last] - st[top], [1.65, 2.0], [0.0, 2.0], 410, 0.0),
                wall_piece(st[last], l.len() - st[last], [0.0, 2.0], [0.0, 0.0], 500, 0.0),
            ];
            let walls: Vec<[f64; 2]> = prims.iter().flat_map(|p| p.support.iter().copied()).collect();
            (corners_pass(prims, &l, &walls, 0.02, 1.0), walls)
        };
        let (rounded, _) = build_case(false);
        let fillets: Vec<&Prim> = rounded.iter().filter(|p| p.fillet).collect();
        assert_eq!(fillets.len(), 1, "{rounded:?}");
        let Geom::Arc(fc, _) = fillets[0].geom else {
            panic!("a fillet is an arc")
        };
        assert!(
            (fc.r - r).abs() < 0.01 && metrics::dist(fc.c, c) < 0.015,
            "{fc:?}"
        );
        let (chamfered, _) = build_case(true);
        assert!(chamfered.iter().all(|p| !p.fillet), "{chamfered:?}");
        assert_eq!(chamfered.len(), 5, "{chamfered:?}");
    }

    /// 60k 5 mm cross-s528: a far wall's last clump (19 points, on the wall's line) held 10 points of
    /// the end wall across its far end, 2-3 cm in front of its line at the corner; with 66 % of
    /// its points on the line through both parts it did not join the wall's other part across a
    /// clump of clutter, and the wall came out as two lines and an arc, 12.1 cm off. Points on the
    /// line of the wall across are not the part's own; the same points elsewhere in front are.
    #[test]
    fn a_corner_of_the_wall_across_does_not_keep_a_part_apart() {
        let corners = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.5], [0.0, 1.5]];
        let (l, st) = outline_of(&corners);
        let (a_end, b_end) = (st[1] + 30, st[1] + 45);
        let make = |extra_y: f64| -> Vec<Prim> {
            let mut a = wall_piece(st[1], a_end - st[1], [3.0, 0.0], [3.0, 0.6], 19, 0.0);
            a.support
                .extend((0..10).map(|k| [2.97 + 0.001 * k as f64, extra_y + jitter(k)]));
            a.walls = a.support.len();
            a.seen = a.walls;
            framed_right_wall(
                &l,
                &st,
                [
                    a,
                    wall_piece(a_end, b_end - a_end, [2.95, 0.6], [2.95, 0.9], 18, 0.0),
                    wall_piece(b_end, st[2] - b_end, [3.0, 0.9], [3.0, 1.5], 100, 0.0),
                ],
            )
        };
        let mut at_corner = make(0.0);
        merge_consistent(&mut at_corner, &l, 1.0);
        assert_eq!(at_corner.len(), 4, "one wall");
        let joined = at_corner.iter().find(|p| p.s == st[1]).expect("the joined wall");
        assert_eq!(joined.len, st[2] - st[1]);
        let mut mid_wall = make(0.3);
        merge_consistent(&mut mid_wall, &l, 1.0);
        assert_eq!(mid_wall.len(), 6, "in front of the part");
    }

    /// A rounded reflex corner whose fillet the outline cuts by a chord holding a clump of the
    /// fillet's wall points (a stretch of 17° of its 90°), the rest in no piece: fitted to the
    /// pieces' points, the 0.2 m fillet came out 0.34 m. All the wall points in the turn are the
    /// fillet's evidence.
    #[test]
    fn a_reflex_fillet_is_fitted_to_all_wall_points_in_its_turn() {
        let (c, r) = ([1.7, 1.2], 0.2);
        let corners = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [1.7, 1.0],
            [1.5, 1.2],
            [1.5, 2.0],
            [0.0, 2.0],
        ];
        let (l, st) = outline_of(&corners);
        let side = |k: usize, n: usize| {
            let to = st.get(k + 1).copied().filter(|&e| e < l.len()).unwrap_or(l.len());
            wall_piece(
                st[k],
                to - st[k],
                corners[k],
                corners[(k + 1) % corners.len()],
                n,
                0.0,
            )
        };
        let arc: Vec<[f64; 2]> = on_circle(c, r, 180.0, 270.0, 60)
            .into_iter()
            .enumerate()
            .map(|(k, q)| {
                let e = jitter(k);
                [q[0] + e * (q[0] - c[0]) / r, q[1] + e * (q[1] - c[1]) / r]
            })
            .collect();
        // the chord piece holds 12 points of the fillet's middle stretch (222°-240°)
        let mut chord = side(3, 2);
        chord.support = arc[28..40].to_vec();
        chord.walls = chord.support.len();
        chord.seen = chord.walls;
        let prims = vec![
            side(0, 750),
            side(1, 250),
            side(2, 325),
            chord,
            side(4, 200),
            side(5, 375),
            side(6, 500),
        ];
        let walls: Vec<[f64; 2]> = prims
            .iter()
            .flat_map(|p| p.support.iter().copied())
            .chain(arc.iter().copied())
            .collect();
        let out = corners_pass(prims, &l, &walls, 0.02, 1.0);
        let fillets: Vec<Circle> = out
            .iter()
            .filter_map(|p| match p.geom {
                Geom::Arc(fc, _) if p.fillet => Some(fc),
                _ => None,
            })
            .collect();
        assert_eq!(fillets.len(), 1, "{out:?}");
        let f = fillets[0];
        assert!((f.r - r).abs() < 0.005 && metrics::dist(f.c, c) < 0.005, "{f:?}");
    }

    /// 60k straight-s614 at 3 mm: a wall's last 0.3 m before an unseen corner, with clutter 1 cm in
    /// front of it and a few points of the wall across at its end (up to 5.5 cm in front of the
    /// wall), its line 12° off the wall's and its outline a chord reaching the wall across 5 cm in
    /// front of the corner. Its points on the wall across are that wall's; the rest is clutter in
    /// front of the wall, and the corner is sharp where the walls meet.
    #[test]
    fn a_thin_part_ending_on_the_wall_across_is_its_wall() {
        let corners = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.2], [2.95, 1.5], [0.0, 1.5]];
        let (l, st) = outline_of(&corners);
        let mut part = wall_piece(st[2], st[3] - st[2], [2.99, 1.22], [2.99, 1.4], 15, 0.0);
        part.support
            .extend(wall_piece(0, 1, [2.975, 1.5], [2.945, 1.5], 10, 0.0).support);
        part.walls = part.support.len();
        part.seen = part.walls;
        let t = 12f64.to_radians();
        part.geom = Geom::Line(Line {
            p: [2.97, 1.35],
            d: [-t.sin(), t.cos()],
        });
        let prims = vec![
            wall_piece(st[0], st[1] - st[0], [0.0, 0.0], [3.0, 0.0], 750, 0.0),
            wall_piece(st[1], st[2] - st[1], [3.0, 0.0], [3.0, 1.2], 300, 0.0),
            part,
            wall_piece(st[3], st[4] - st[3], [2.95, 1.5], [0.0, 1.5], 735, 0.0),
            wall_piece(st[4], l.len() - st[4], [0.0, 1.5], [0.0, 0.0], 375, 0.0),
        ];
        assert_sharp_corner(prims, &l, [3.0, 1.5]);
    }
}
