//! The well kind from the outline's corners.
//!
//! The outline's long walls (lines of at least 10 cm and 1.5 % of the perimeter) are taken in order; the
//! turn between consecutive long walls (through any fillet arcs or short pieces between them) is a
//! corner, convex when it turns left (the outline is counter-clockwise), reflex when it turns right.
//! Turns under 25° are not corners; a turn counts as `round(|turn| / 90°)` corners (at least one),
//! so a semicircular end counts as two. A path between two long walls that turns at least 60° one
//! way and as far back, with the second wall at least 0.3 m that way off the first one's line, is
//! a step (a short arm wall the vectoriser cut into arcs and chords): two corners, one each way.
//! Then:
//!
//! | reflex | convex | kind |
//! |---|---|---|
//! | 0 | 4, all 90° ± 12° | straight |
//! | 1 | 5 | corner |
//! | 2 | 6, reflex corners 2 convex apart (the stem's end) | tee |
//! | 4 | 8, reflex corners 2 convex apart all round | cross |
//! | otherwise | | irregular |

use super::metrics;
use crate::pipeline::types::Segment;
use crate::types::WellKind;

/// A corner of the outline between two long walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Where the two walls meet (their intersection; the midpoint of the path between them when
    /// they are parallel).
    pub at: [f64; 2],
    /// Signed turn (radians): positive convex, negative reflex.
    pub turn: f64,
}

fn tangents(s: &Segment) -> ([f64; 2], [f64; 2]) {
    match s {
        Segment::Line { start, end } => {
            let d = [end[0] - start[0], end[1] - start[1]];
            let n = d[0].hypot(d[1]).max(1e-300);
            ([d[0] / n, d[1] / n], [d[0] / n, d[1] / n])
        }
        Segment::Arc {
            start,
            end,
            center,
            ccw,
            ..
        } => {
            let t = |p: &[f64; 2]| {
                let (x, y) = (p[0] - center[0], p[1] - center[1]);
                let n = x.hypot(y).max(1e-300);
                if *ccw {
                    [-y / n, x / n]
                } else {
                    [y / n, -x / n]
                }
            };
            (t(start), t(end))
        }
    }
}

fn angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1])
}

/// The corners between the long walls of a closed outline, in order.
pub fn corners(segments: &[Segment]) -> Vec<Corner> {
    corners_with(segments, KIND_WALL_SHARE)
}

/// [`corners`] with long walls of at least `share` of the perimeter.
fn corners_with(segments: &[Segment], share: f64) -> Vec<Corner> {
    let n = segments.len();
    if n < 2 {
        return Vec::new();
    }
    let perim: f64 = segments.iter().map(|s| s.length()).sum();
    let min_len = long_wall_length(perim, share);
    let long: Vec<usize> = (0..n)
        .filter(|i| matches!(segments[*i], Segment::Line { .. }) && segments[*i].length() >= min_len)
        .collect();
    if long.len() < 2 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for w in 0..long.len() {
        let (a, b) = (long[w], long[(w + 1) % long.len()]);
        // Turn from the end of a to the start of b, through what lies between, with where the
        // running turn peaks either way (and the point there).
        // Pieces shorter than TINY_PIECE carry no direction (the vectoriser's leftovers where an
        // outline zigzags at a fillet's end): the turn goes from the last piece that has one
        // straight to the next.
        let mut turn = 0.0;
        let mut hi = (0.0, segments[a].end());
        let mut lo = (0.0, segments[a].end());
        let mut k = a;
        let mut next = a;
        loop {
            next = (next + 1) % n;
            if next != b && segments[next].length() < TINY_PIECE {
                continue;
            }
            turn += angle(tangents(&segments[k]).1, tangents(&segments[next]).0);
            if next == b {
                break;
            }
            turn += segments[next].sweep();
            if turn > hi.0 {
                hi = (turn, segments[next].end());
            }
            if turn < lo.0 {
                lo = (turn, segments[next].end());
            }
            k = next;
        }
        // A step between two long walls: the path turns one way and then back, through short
        // pieces only (a short arm wall cut into arcs and chords), and b lies that way off a's
        // line by at least STEP_RISE. That is two corners, not the small net turn. (A wiggle of
        // a garbled stretch also turns and turns back, but leaves b within centimetres of a's
        // line: 0.1 m and less on the samples, against 0.8 m for a real arm wall.)
        let step = STEP_TURN.to_radians();
        let rise = {
            let (ea, sb) = (segments[a].end(), segments[b].start());
            let d = tangents(&segments[a]).1;
            d[0] * (sb[1] - ea[1]) - d[1] * (sb[0] - ea[0])
        };
        let split = if hi.0 >= step && hi.0 - turn >= step && rise >= STEP_RISE {
            Some((hi.0, hi.1))
        } else if lo.0 <= -step && turn - lo.0 >= step && rise <= -STEP_RISE {
            Some((lo.0, lo.1))
        } else {
            None
        };
        if let Some((first, at)) = split {
            out.push(Corner { at, turn: first });
            out.push(Corner {
                at,
                turn: turn - first,
            });
            continue;
        }
        let (sa, ea) = (segments[a].start(), segments[a].end());
        let (sb, eb) = (segments[b].start(), segments[b].end());
        let la = super::fit::Line {
            p: sa,
            d: tangents(&segments[a]).0,
        };
        let lb = super::fit::Line {
            p: sb,
            d: tangents(&segments[b]).0,
        };
        let at = la
            .intersect(&lb, 0.1)
            .filter(|p| metrics::dist(*p, ea) < 2.0 * metrics::dist(sa, ea).max(metrics::dist(sb, eb)))
            .unwrap_or([(ea[0] + sb[0]) / 2.0, (ea[1] + sb[1]) / 2.0]);
        out.push(Corner { at, turn });
    }
    out
}

/// Pieces of an outline shorter than this (metres) are passed over when [`corners_with`] follows
/// the turn between two long walls.
const TINY_PIECE: f64 = 0.025;

/// Between two long walls, a running turn that goes this far one way (degrees) and at least as
/// far back is two corners (see [`corners_with`]).
const STEP_TURN: f64 = 60.0;
/// ... when the second wall lies at least this far (metres) that way off the first wall's line.
const STEP_RISE: f64 = 0.3;

/// Douglas–Peucker tolerance (metres) of the simplified outline [`classify_kind`] reads when the
/// pieces do not describe the walls.
pub const KIND_SIMPLIFY: f64 = 0.04;

/// Share of the perimeter that must be long walls for the pieces to be read as they are.
pub const KIND_MIN_WALL_SHARE: f64 = 0.6;

/// Share of the perimeter a line needs to be a long wall (with at least 10 cm). The short side
/// walls of a cross's stub arm, shortened further by the fillets at its foot, are 2 % of a cross's
/// perimeter on the samples (0.56 m of 27 m).
const KIND_WALL_SHARE: f64 = 0.015;

/// The same for the edges of a simplified polygon (the jagged-outline path of [`classify_kind`]),
/// whose short edges are what is left of the jaggedness.
const POLYGON_WALL_SHARE: f64 = 0.03;

/// The shortest line that is a long wall of an outline of perimeter `perim`: 10 cm and `share` of
/// it.
fn long_wall_length(perim: f64, share: f64) -> f64 {
    (share * perim).max(0.10)
}

/// The share of the outline's length in long walls (lines of at least 10 cm and 3 % of the
/// perimeter).
fn long_wall_share(segments: &[Segment]) -> f64 {
    let perim: f64 = segments.iter().map(|s| s.length()).sum();
    if perim <= 0.0 {
        return 0.0;
    }
    let min_len = long_wall_length(perim, POLYGON_WALL_SHARE);
    let long: f64 = segments
        .iter()
        .filter(|s| matches!(s, Segment::Line { .. }) && s.length() >= min_len)
        .map(|s| s.length())
        .sum();
    long / perim
}

/// The well kind from the outline (straight / corner / tee / cross, irregular when none fits).
/// `segments` may be empty: the contour's edges are used then.
///
/// When less than [`KIND_MIN_WALL_SHARE`] of the outline is long walls, the pieces do not
/// describe the walls — a contour the vectoriser could not split into lines and arcs comes as a
/// polygon of a hundred short edges — and the contour simplified by Douglas–Peucker at
/// [`KIND_SIMPLIFY`], with vertices turning by less than 10° dropped, is read instead. A jagged
/// polygon of a right outline then reads as its kind (unit test: every sample shape with a vertex
/// every 2 cm, ±8 mm off the wall). Measured on the 12 eval samples: a vectorised outline has
/// 84–96 % in long walls; the one polygon fallback (cross-s1, 148 vertices) 36 % — its pieces
/// read as a corner, simplified it reads as irregular, because one of its arms is garbled (21 cm
/// Hausdorff), not just jagged.
pub fn classify_kind(contour: &[[f64; 2]], segments: &[Segment]) -> WellKind {
    let owned: Vec<Segment>;
    let segs = if segments.is_empty() {
        owned = edges(contour);
        &owned
    } else {
        segments
    };
    if contour.len() >= 8 && long_wall_share(segs) < KIND_MIN_WALL_SHARE {
        let keep = super::vectorize::dp_closed(contour, KIND_SIMPLIFY);
        let simple = merge_straight(keep.iter().map(|&i| contour[i]).collect());
        if simple.len() >= 4 && simple.len() < contour.len() {
            return classify_pieces(&edges(&simple), POLYGON_WALL_SHARE);
        }
    }
    classify_pieces(segs, KIND_WALL_SHARE)
}

/// Drops vertices of a closed polygon where it turns by less than 10° (flattest first): a wall
/// with a notch where a cable meets it is one wall.
fn merge_straight(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let flat = 10f64.to_radians();
    while p.len() > 4 {
        let n = p.len();
        let turn = |i: usize| {
            let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
            angle([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]).abs()
        };
        let Some((i, t)) = (0..n).map(|i| (i, turn(i))).min_by(|x, y| x.1.total_cmp(&y.1)) else {
            break;
        };
        if t >= flat {
            break;
        }
        p.remove(i);
    }
    p
}

/// The closed polygon's edges as line pieces.
fn edges(contour: &[[f64; 2]]) -> Vec<Segment> {
    (0..contour.len())
        .map(|i| Segment::Line {
            start: contour[i],
            end: contour[(i + 1) % contour.len()],
        })
        .collect()
}

/// The kind from the corners between the long walls of `segs`.
fn classify_pieces(segs: &[Segment], share: f64) -> WellKind {
    let cs = corners_with(segs, share);
    let min_turn = 25f64.to_radians();
    let quarter = std::f64::consts::FRAC_PI_2;
    // (convex?, units, turn)
    let units: Vec<(bool, usize, f64)> = cs
        .iter()
        .filter(|c| c.turn.abs() >= min_turn)
        .map(|c| {
            (
                c.turn > 0.0,
                ((c.turn.abs() / quarter).round() as usize).max(1),
                c.turn,
            )
        })
        .collect();
    let convex: usize = units.iter().filter(|u| u.0).map(|u| u.1).sum();
    let reflex: usize = units.iter().filter(|u| !u.0).map(|u| u.1).sum();
    // Convex units between consecutive reflex corners, in order.
    let gaps = || -> Vec<usize> {
        let r: Vec<usize> = (0..units.len()).filter(|i| !units[*i].0).collect();
        (0..r.len())
            .map(|w| {
                let (a, b) = (r[w], r[(w + 1) % r.len()]);
                let mut k = (a + 1) % units.len();
                let mut s = 0;
                while k != b {
                    s += units[k].1;
                    k = (k + 1) % units.len();
                }
                s
            })
            .collect()
    };
    match (reflex, convex) {
        (0, 4) => {
            let square =
                units.len() == 4 && units.iter().all(|u| (u.2 - quarter).abs() <= 12f64.to_radians());
            if square {
                WellKind::Straight
            } else {
                WellKind::Irregular
            }
        }
        (1, 5) => WellKind::Corner,
        (2, 6) if units.iter().all(|u| u.1 == 1) => {
            let mut g = gaps();
            g.sort_unstable();
            if g == [2, 4] {
                WellKind::Tee
            } else {
                WellKind::Irregular
            }
        }
        (4, 8) if units.iter().all(|u| u.1 == 1) && gaps().iter().all(|g| *g == 2) => WellKind::Cross,
        _ => WellKind::Irregular,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::synth::{rounded_polygon, shape, shape_kind};
    use crate::rng::Rng;

    /// An outline as the polygon fallback gives it: every 2 cm a vertex, ±8 mm off the wall, so no
    /// edge is a long wall.
    fn jagged(kind: &str) -> Vec<[f64; 2]> {
        let (v, r) = shape(kind).unwrap();
        let mut rng = Rng::new(17);
        rounded_polygon(&v, &r, 0.02)
            .into_iter()
            .map(|p| {
                let u = rng.range(-0.008, 0.008);
                [p[0] + u, p[1] - u]
            })
            .collect()
    }

    /// A corner well whose short arm wall (0.6 m) came out as four short chords, none a long wall:
    /// between the two long walls beside it the outline turns 90° one way and 90° back. That is a
    /// convex and a reflex corner (corner-s14 at 1M read as straight before); a wiggle that leaves
    /// the next wall on the first one's line is not.
    #[test]
    fn a_step_through_short_pieces_is_two_corners() {
        let step = |rise: f64| -> Vec<Segment> {
            let mut v = vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [1.6, 3.0]];
            // the short wall down from (1.6, 3) by `rise`, in four chords zigzagging by 1 cm
            for k in 1..=3 {
                let x = 1.6 + if k % 2 == 1 { 0.01 } else { -0.01 };
                v.push([x, 3.0 - rise * k as f64 / 4.0]);
            }
            v.push([1.6, 3.0 - rise]);
            v.push([0.0, 3.0 - rise]);
            v.push([0.0, 0.0]);
            v.dedup();
            v.pop();
            edges(&v)
        };
        assert_eq!(classify_kind(&[], &step(0.6)), WellKind::Corner);
        // the same chords over a 0.1 m rise: a notch in one wall, whose two sides are one wall
        assert_eq!(classify_kind(&[], &step(0.1)), WellKind::Straight);
    }

    /// A step (a reflex and a convex corner) whose short wall came out as three chords with a
    /// 1.3 cm leftover after the first, turned 67° off the wall (cross-s24 at 60k: such leftovers at
    /// a reflex fillet's end made the running turn peak at -189° and the kind irregular). The
    /// leftover has no direction; the step is two quarter turns.
    #[test]
    fn a_leftover_piece_at_a_step_has_no_direction() {
        let v = [
            [0.0, 0.0],
            [6.0, 0.0],
            [6.0, 3.0],
            [3.6, 3.0],
            [3.6, 3.25],
            [3.612, 3.255],
            [3.6, 3.5],
            [3.6, 3.6],
            [0.0, 3.6],
        ];
        assert_eq!(classify_kind(&[], &edges(&v)), WellKind::Corner);
    }

    #[test]
    fn a_jagged_polygon_outline_is_still_its_kind() {
        for kind in ["straight", "corner", "tee", "cross"] {
            let c = jagged(kind);
            assert!(c.len() > 100);
            // the pieces alone see too few long walls
            assert!(long_wall_share(&edges(&c)) < KIND_MIN_WALL_SHARE, "{kind}");
            assert_eq!(classify_kind(&c, &[]), shape_kind(kind), "{kind}");
        }
        // a pentagon with 108° corners stays irregular however it is sampled
        let penta: Vec<[f64; 2]> = (0..5)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 5.0;
                [1.5 * a.cos(), 1.5 * a.sin()]
            })
            .collect();
        let fine = rounded_polygon(&penta, &[0.0; 5], 0.02);
        assert_eq!(classify_kind(&fine, &[]), WellKind::Irregular);
    }
}
