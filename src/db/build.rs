//! From a reconstruction in the scanner frame to georeferenced assets: footprint, closed shell,
//! cables and their wall ports, all in the project CRS.

use super::assets::{CableAsset, NeckAsset, PortAsset, WellAsset};
use super::bundle::{finish_turn, follow_bundle, Route};
use super::geom::{closed, Ring};
use crate::error::{Error, Result};
use crate::georef::{Crs, Residual, Transform};
use crate::pipeline::types::Reconstruction;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a scan was placed in the CRS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Georef {
    /// "control-points" or "origin-yaw".
    pub method: String,
    pub transform: Transform,
    /// RMS of the control-point residuals (metres), for "control-points".
    pub rms: Option<f64>,
    pub residuals: Vec<Residual>,
}

/// Everything `Database::import` needs for one well.
#[derive(Debug, Clone)]
pub struct WellInput {
    pub id: String,
    pub reconstruction: Reconstruction,
    pub crs: Crs,
    pub georef: Georef,
    /// ISO 8601 date of the survey.
    pub surveyed: String,
    pub source_file: String,
    pub attrs: BTreeMap<String, String>,
    /// Reconstruction parameters used (stored as JSON).
    pub params: serde_json::Value,
}

/// A well's rows, ready to be written.
#[derive(Debug, Clone, PartialEq)]
pub struct WellRecord {
    pub well: WellAsset,
    pub perimeter: f64,
    /// Closed-solid faces (each a polygon: exterior ring, then holes), outward oriented.
    pub shell: Vec<Vec<Ring>>,
    pub volume: f64,
    pub cables: Vec<CableAsset>,
    /// Parallel to `ports`: (end index, wall segment index).
    pub port_ends: Vec<(usize, Option<usize>)>,
    pub ports: Vec<PortAsset>,
}

/// Ends within this distance of the outline become ports where they are.
pub const PORT_MAX_WALL_DISTANCE: f64 = 0.25;
/// A cable end farther from the outline (the scan did not see the cable's last stretch into its
/// duct, e.g. deep in an arm) becomes a port where its straight continuation meets a wall, when that
/// is at most [`PORT_EXTRAPOLATION`] or, farther, at most [`EXTRAPOLATION_PER_STRAIGHT`] times the
/// straight stretch seen before the end, and never more than this (plan metres).
pub const PORT_MAX_EXTRAPOLATION: f64 = 3.6;
/// A continuation this long (plan metres) needs no more straight evidence than the chord.
pub const PORT_EXTRAPOLATION: f64 = 2.5;
/// Arc length of the centreline's last stretch whose chord gives the continuation's direction.
const EXTRAPOLATION_CHORD: f64 = 0.6;
/// A continuation longer than [`PORT_EXTRAPOLATION`] is at most this many times as long as the
/// straight stretch seen before the end (the centreline within [`STRAIGHT_TOLERANCE`] of the end's
/// chord line): a short straight piece says little about where the cable goes farther on.
const EXTRAPOLATION_PER_STRAIGHT: f64 = 3.0;
/// Off-line distance (m) that ends the straight stretch before a cable end.
const STRAIGHT_TOLERANCE: f64 = 0.05;
/// A continuation longer than this (plan metres) must meet its wall within [`OBLIQUE_DEG`] of
/// square to make a port.
const OBLIQUE_UNSEEN: f64 = 1.0;
const OBLIQUE_DEG: f64 = 30.0;
/// Share of two cables' radii their ports' axes must be apart not to overlap (a little under 1 for
/// the radii's and positions' errors).
const OVERLAP_SHARE: f64 = 0.9;

/// First crossing of the ray p + t·d (t > 0, plan, d unit) with the closed polygon: t.
pub(crate) fn ray_to_boundary(poly: &[[f64; 2]], p: [f64; 2], d: [f64; 2]) -> Option<f64> {
    ray_hit(poly, p, d).map(|(t, _)| t)
}

/// First crossing of the ray p + t·d (t > 0, plan, d unit) with the closed polygon: t and the
/// index i of the edge poly[i] → poly[i + 1] it crosses.
fn ray_hit(poly: &[[f64; 2]], p: [f64; 2], d: [f64; 2]) -> Option<(f64, usize)> {
    let n = poly.len();
    let mut best: Option<(f64, usize)> = None;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let w = [a[0] - p[0], a[1] - p[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        if t > 1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s) && best.is_none_or(|x| t < x.0) {
            best = Some((t, i));
        }
    }
    best
}

/// The centreline's points starting at its end `end` (0: first, else last).
pub(crate) fn from_end(centerline: &[[f64; 3]], end: usize) -> Vec<[f64; 3]> {
    if end == 0 {
        centerline.to_vec()
    } else {
        centerline.iter().rev().copied().collect()
    }
}

/// The point at arc length `s` along the polyline `pts` (interpolated); None beyond its end.
pub(super) fn point_along(pts: &[[f64; 3]], s: f64) -> Option<[f64; 3]> {
    let mut acc = 0.0;
    for w in pts.windows(2) {
        let l = norm3([w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]]);
        if acc + l >= s && l > 0.0 {
            let f = (s - acc) / l;
            return Some([
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
                w[0][2] + f * (w[1][2] - w[0][2]),
            ]);
        }
        acc += l;
    }
    None
}

/// The continuation of a cable end into its wall: the direction of the chord over the centreline's
/// last [`EXTRAPOLATION_CHORD`] metres (less noisy than a local tangent), oriented like `dir`.
fn end_chord(centerline: &[[f64; 3]], end: usize, dir: [f64; 3]) -> Option<[f64; 3]> {
    let pts = from_end(centerline, end);
    let p0 = *pts.first()?;
    let mut acc = 0.0;
    let mut far = None;
    for w in pts.windows(2) {
        acc +=
            ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2)).sqrt();
        if acc >= EXTRAPOLATION_CHORD {
            far = Some(w[1]);
            break;
        }
    }
    let q = far?;
    let c = [p0[0] - q[0], p0[1] - q[1], p0[2] - q[2]];
    let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    if l < 0.5 * EXTRAPOLATION_CHORD {
        return None;
    }
    let c = [c[0] / l, c[1] / l, c[2] / l];
    // the chord must agree with the end's own direction (within 20°)
    (c[0] * dir[0] + c[1] * dir[1] + c[2] * dir[2] >= 20f64.to_radians().cos() * norm3(dir)).then_some(c)
}

/// Distance of `q` from the line through `b` along the unit vector `u`.
fn off_line(q: [f64; 3], b: [f64; 3], u: [f64; 3]) -> f64 {
    let v = [q[0] - b[0], q[1] - b[1], q[2] - b[2]];
    let along = v[0] * u[0] + v[1] * u[1] + v[2] * u[2];
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - along * along)
        .max(0.0)
        .sqrt()
}

/// Length of the straight stretch before a cable end: how far back along the chord line `c` (unit,
/// pointing out of the end) the centreline stays within [`STRAIGHT_TOLERANCE`] of that line.
fn straight_before_end(centerline: &[[f64; 3]], end: usize, c: [f64; 3]) -> f64 {
    let pts = from_end(centerline, end);
    let Some(&p0) = pts.first() else {
        return 0.0;
    };
    let mut back = 0.0;
    for q in &pts[1..] {
        if off_line(*q, p0, c) > STRAIGHT_TOLERANCE {
            break;
        }
        let along = (q[0] - p0[0]) * c[0] + (q[1] - p0[1]) * c[1] + (q[2] - p0[2]) * c[2];
        back = f64::max(back, -along);
    }
    back
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The length of a cable end's continuation to its wall that the pipeline added unseen
/// ([`crate::pipeline::types::CableEnd::unseen`]; 0 when not given).
fn seen_unseen(e: &crate::pipeline::types::CableEnd) -> f64 {
    if e.unseen.is_finite() {
        e.unseen.max(0.0)
    } else {
        0.0
    }
}

/// Where a cable end meets the wall: the end itself when it is near the outline (or attributed to
/// a wall by the pipeline and no wall is within reach of its continuation), else the continuation's
/// crossing with the outline within [`PORT_MAX_EXTRAPOLATION`]. None: not a port. With the
/// position, the length of the cable's continuation to it that the scan did not see (the
/// pipeline's own extension to the wall plus this continuation), and the port's outward direction
/// (the end's, or the cable's before an S-bend it was lost in, see [`s_bend_direction`]).
fn port_position(
    contour: &[[f64; 2]],
    centerline: &[[f64; 3]],
    end: usize,
    e: &crate::pipeline::types::CableEnd,
) -> Option<PortAt> {
    if let Some(port) = unhooked_port(contour, centerline, end) {
        return Some(port);
    }
    let p = e.point;
    let seen_unseen = seen_unseen(e);
    if boundary_distance(contour, [p[0], p[1]]) <= PORT_MAX_WALL_DISTANCE {
        return Some((p, seen_unseen, e.direction));
    }
    let extrapolated = point_in_polygon(contour, [p[0], p[1]])
        .then(|| end_chord(centerline, end, e.direction))
        .flatten()
        .and_then(|d| {
            let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if h < 0.5 {
                return None; // mostly vertical: not heading for a wall
            }
            let straight = straight_before_end(centerline, end, d);
            let reach =
                (EXTRAPOLATION_PER_STRAIGHT * straight).clamp(PORT_EXTRAPOLATION, PORT_MAX_EXTRAPOLATION);
            let dh = [d[0] / h, d[1] / h];
            let (t, edge) = ray_hit(contour, [p[0], p[1]], dh)?;
            let slope = (d[2] / h).clamp(-0.15, 0.15);
            let port = |u: [f64; 2], t: f64, dir: [f64; 3]| {
                (
                    [p[0] + u[0] * t, p[1] + u[1] * t, p[2] + slope * t],
                    seen_unseen + t * slope.hypot(1.0),
                    dir,
                )
            };
            let square_dir = s_bend_direction(contour, centerline, end, straight, [p[0], p[1]], dh, edge);
            let dir = square_dir.map_or(e.direction, |u| [u[0], u[1], 0.0]);
            // Ducts leave their walls square: a long continuation meeting its wall far off square
            // (and not an S-bend's diagonal, whose cable turns back square before its duct) is a
            // cable that turns somewhere unseen before its duct (round a bend, on from a lane
            // change seen too little to tell), and where it enters the scan does not say.
            let oblique = square_dir.is_none()
                && t > OBLIQUE_UNSEEN
                && squareness(contour, dh, edge) < OBLIQUE_DEG.to_radians().cos();
            (t <= reach && !oblique).then(|| port(dh, t, dir))
        });
    extrapolated.or(e.wall.map(|_| (p, seen_unseen, e.direction)))
}

/// Straight stretch (m of centreline) a hooked end must have been seen along before its hook.
const HOOK_STRAIGHT: f64 = 1.0;
/// Longest and shortest hook (m of centreline back from the end) [`unhooked_port`] looks for.
const HOOK_SPAN: [f64; 2] = [0.1, 0.8];
/// Off-line distance (m) the straight stretch before a hook stays within.
const HOOK_STRAIGHTNESS: f64 = 0.03;
/// A hook's tip lies at least this far (m) off the straight stretch's line.
const HOOK_OFFSET: f64 = 0.08;
/// Plan turn (degrees) of a hook off the straight stretch: a trace gone astray onto a bracket arm
/// or a crossing cable, not a cable bending round into a duct (up to 60°, then it is a bend).
const HOOK_TURN: [f64; 2] = [20.0, 60.0];
/// The continuation's line runs through the straight stretch from this far (m) back from its
/// start: the start may lie a step into the hook.
const HOOK_ANCHOR: f64 = 0.2;
/// The straight stretch meets its wall within this angle of square (degrees).
const HOOK_SQUARE_DEG: f64 = 15.0;

/// A cable seen straight for [`HOOK_STRAIGHT`] m towards a wall it meets square, whose trace then
/// turns off over its last [`HOOK_SPAN`] m — sideways by more than [`HOOK_OFFSET`], 20°–60° — just
/// before that wall (the line, from [`HOOK_ANCHOR`] back along the straight stretch, reaches the
/// wall within the hook's length + 0.5 m): the
/// trace went astray at the end (onto a bracket arm under the cable, onto a crossing cable), and
/// the cable goes on straight into its duct. The port is where the straight line meets the wall,
/// facing square, at the straight stretch's height; its unseen length is that continuation.
fn unhooked_port(contour: &[[f64; 2]], centerline: &[[f64; 3]], end: usize) -> Option<PortAt> {
    let pts = from_end(centerline, end);
    let tip = *pts.first()?;
    let mut s = vec![0.0; pts.len()];
    for i in 1..pts.len() {
        s[i] = s[i - 1]
            + norm3([
                pts[i][0] - pts[i - 1][0],
                pts[i][1] - pts[i - 1][1],
                pts[i][2] - pts[i - 1][2],
            ]);
    }
    for i in 1..pts.len() {
        let h = s[i];
        if h < HOOK_SPAN[0] {
            continue;
        }
        if h > HOOK_SPAN[1] {
            return None;
        }
        let base = pts[i];
        let far = point_along(&pts, h + HOOK_STRAIGHT)?;
        let v = [base[0] - far[0], base[1] - far[1], base[2] - far[2]];
        let l = norm3(v);
        if l < 0.9 * HOOK_STRAIGHT {
            continue;
        }
        let u = [v[0] / l, v[1] / l, v[2] / l];
        let straight = pts[i..]
            .iter()
            .zip(&s[i..])
            .take_while(|(_, &sj)| sj <= h + HOOK_STRAIGHT)
            .all(|(q, _)| off_line(*q, base, u) <= HOOK_STRAIGHTNESS);
        if !straight {
            continue;
        }
        // the first stretch back from the end that is straight: the end either lies on its line
        // (no hook) or is a hook
        if off_line(tip, base, u) < HOOK_OFFSET {
            return None;
        }
        // the line from the stretch's part away from the hook (its start may lie a step into it)
        let anchor = point_along(&pts, h + HOOK_ANCHOR)?;
        let v = [anchor[0] - far[0], anchor[1] - far[1], anchor[2] - far[2]];
        let l = norm3(v);
        let u = [v[0] / l, v[1] / l, v[2] / l];
        let uhl = u[0].hypot(u[1]);
        let kv = [tip[0] - base[0], tip[1] - base[1]];
        let kl = kv[0].hypot(kv[1]);
        if uhl < 0.9 || kl < 1e-6 {
            return None;
        }
        let uh = [u[0] / uhl, u[1] / uhl];
        let turn = ((uh[0] * kv[0] + uh[1] * kv[1]) / kl)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        if !(HOOK_TURN[0]..=HOOK_TURN[1]).contains(&turn) {
            return None;
        }
        let a2 = [anchor[0], anchor[1]];
        if !point_in_polygon(contour, a2) {
            return None;
        }
        let (t, edge) = ray_hit(contour, a2, uh)?;
        if t > h + HOOK_ANCHOR + 0.3 || squareness(contour, uh, edge) < HOOK_SQUARE_DEG.to_radians().cos() {
            return None;
        }
        let slope = (u[2] / uhl).clamp(-0.15, 0.15);
        return Some((
            [
                anchor[0] + uh[0] * t,
                anchor[1] + uh[1] * t,
                anchor[2] + slope * t,
            ],
            (t - HOOK_ANCHOR).max(0.0) * slope.hypot(1.0),
            [uh[0], uh[1], 0.0],
        ));
    }
    None
}

/// The stretch (m of centreline) before a short straight end piece whose direction tells an S-bend.
const S_BEND_SPAN: f64 = 0.8;
/// Turns (degrees) between that stretch and the end piece that make an S-bend's diagonal: a lane
/// change, not a corner.
const S_BEND_TURN: [f64; 2] = [10.0, 40.0];

/// A cable lost on the diagonal of an S-bend (a lane change: its last straight stretch shorter
/// than [`super::bundle::MIN_GUIDE_STRAIGHT`], turned 10°–40° from the [`S_BEND_SPAN`] before it)
/// turns back to its earlier direction before its duct: the earlier direction, when the wall it
/// leads to is met more squarely than the one the diagonal leads to (ducts leave walls square).
/// `dh`: the diagonal's plan direction from `p`, meeting the outline's edge `edge`.
fn s_bend_direction(
    contour: &[[f64; 2]],
    centerline: &[[f64; 3]],
    end: usize,
    straight: f64,
    p: [f64; 2],
    dh: [f64; 2],
    edge: usize,
) -> Option<[f64; 2]> {
    if straight >= super::bundle::MIN_GUIDE_STRAIGHT {
        return None;
    }
    let pts = from_end(centerline, end);
    // the points at arc length `straight` and `straight + S_BEND_SPAN` back from the end
    let at = |s_back: f64| point_along(&pts, s_back).map(|q| [q[0], q[1]]);
    let (a0, a1) = (at(straight)?, at(straight + S_BEND_SPAN)?);
    let v = [a0[0] - a1[0], a0[1] - a1[1]];
    let l = v[0].hypot(v[1]);
    if l < 0.5 * S_BEND_SPAN {
        return None;
    }
    let u = [v[0] / l, v[1] / l];
    let turn = (u[0] * dh[0] + u[1] * dh[1]).clamp(-1.0, 1.0).acos().to_degrees();
    if !(S_BEND_TURN[0]..=S_BEND_TURN[1]).contains(&turn) {
        return None;
    }
    // A lane change leaves a straight lane: where the scan saw the stretch before that one, it
    // goes the same way. Turning on (the middle of a corner's bend, its chord 10°–40° off the end)
    // the cable is finishing a turn, not coming back to its lane.
    if let Some(a2) = at(straight + 2.0 * S_BEND_SPAN) {
        let w = [a1[0] - a2[0], a1[1] - a2[1]];
        let wl = w[0].hypot(w[1]);
        if wl >= 0.5 * S_BEND_SPAN && (u[0] * w[0] + u[1] * w[1]) / wl < S_BEND_TURN[0].to_radians().cos() {
            return None;
        }
    }
    let (_, edge0) = ray_hit(contour, p, u)?;
    (squareness(contour, u, edge0) > squareness(contour, dh, edge) + 1e-9).then_some(u)
}

/// |cos| of the angle between the plan direction `d` (unit) and the normal of the outline's edge
/// `i`: 1 for a direction square to that wall.
fn squareness(contour: &[[f64; 2]], d: [f64; 2], i: usize) -> f64 {
    let (a, b) = (contour[i], contour[(i + 1) % contour.len()]);
    let e = [b[0] - a[0], b[1] - a[1]];
    let el = e[0].hypot(e[1]).max(1e-12);
    (d[0] * e[1] - d[1] * e[0]).abs() / el
}
const NECK_SEGMENTS: usize = 32;

fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let a = p[i];
            let b = p[(i + 1) % n];
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Distance from `q` to the closed polygon boundary `poly`.
pub fn boundary_distance(poly: &[[f64; 2]], q: [f64; 2]) -> f64 {
    let n = poly.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        best = best.min(seg_dist(poly[i], poly[(i + 1) % n], q));
    }
    best
}

pub fn seg_dist(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = [a[0] + t * d[0] - q[0], a[1] + t * d[1] - q[1]];
    (p[0] * p[0] + p[1] * p[1]).sqrt()
}

/// Even-odd point in polygon.
pub fn point_in_polygon(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Distance from `q` to the polygon area (0 inside).
pub fn polygon_distance(poly: &[[f64; 2]], q: [f64; 2]) -> f64 {
    if point_in_polygon(poly, q) {
        0.0
    } else {
        boundary_distance(poly, q)
    }
}

pub fn centroid(poly: &[[f64; 2]]) -> [f64; 2] {
    let a = signed_area(poly);
    let n = poly.len();
    if a.abs() < 1e-12 {
        let s = poly.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        return [s[0] / n.max(1) as f64, s[1] / n.max(1) as f64];
    }
    // Relative to the first vertex for precision with large coordinates.
    let o = poly[0];
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..n {
        let p = [poly[i][0] - o[0], poly[i][1] - o[1]];
        let q = [poly[(i + 1) % n][0] - o[0], poly[(i + 1) % n][1] - o[1]];
        let c = p[0] * q[1] - q[0] * p[1];
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    [o[0] + cx / (6.0 * a), o[1] + cy / (6.0 * a)]
}

/// The closed chamber solid in the scan frame: floor (facing down), ceiling with the neck
/// opening, walls, and the neck shaft with its top — all faces outward.
fn shell_faces(
    contour: &[[f64; 2]],
    floor: f64,
    ceil: f64,
    neck: Option<&crate::types::Neck>,
) -> Vec<Vec<Ring>> {
    let n = contour.len();
    let mut faces = Vec::with_capacity(n + NECK_SEGMENTS + 3);
    // floor: reversed (clockwise seen from above = normal down)
    let floor_ring: Vec<[f64; 3]> = contour.iter().rev().map(|p| [p[0], p[1], floor]).collect();
    faces.push(vec![closed(&floor_ring)]);
    let ceil_ring: Vec<[f64; 3]> = contour.iter().map(|p| [p[0], p[1], ceil]).collect();
    let neck_ring: Option<Vec<[f64; 2]>> = neck.and_then(|nk| {
        let ring: Vec<[f64; 2]> = (0..NECK_SEGMENTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / NECK_SEGMENTS as f64;
                [
                    nk.center[0] + nk.radius * a.cos(),
                    nk.center[1] + nk.radius * a.sin(),
                ]
            })
            .collect();
        let fits = nk.radius > 0.0
            && nk.top_z > ceil
            && ring
                .iter()
                .all(|p| point_in_polygon(contour, *p) && boundary_distance(contour, *p) > 1e-3);
        fits.then_some(ring)
    });
    match (&neck_ring, neck) {
        (Some(ring), Some(nk)) => {
            // ceiling with the opening as a hole (clockwise)
            let hole: Vec<[f64; 3]> = ring.iter().rev().map(|p| [p[0], p[1], ceil]).collect();
            faces.push(vec![closed(&ceil_ring), closed(&hole)]);
            for k in 0..NECK_SEGMENTS {
                let a = ring[k];
                let b = ring[(k + 1) % NECK_SEGMENTS];
                faces.push(vec![closed(&[
                    [a[0], a[1], ceil],
                    [b[0], b[1], ceil],
                    [b[0], b[1], nk.top_z],
                    [a[0], a[1], nk.top_z],
                ])]);
            }
            let top: Vec<[f64; 3]> = ring.iter().map(|p| [p[0], p[1], nk.top_z]).collect();
            faces.push(vec![closed(&top)]);
        }
        _ => faces.push(vec![closed(&ceil_ring)]),
    }
    for i in 0..n {
        let a = contour[i];
        let b = contour[(i + 1) % n];
        faces.push(vec![closed(&[
            [a[0], a[1], floor],
            [b[0], b[1], floor],
            [b[0], b[1], ceil],
            [a[0], a[1], ceil],
        ])]);
    }
    faces
}

/// A port's position, the unseen length of its cable's continuation to it, its outward direction.
type PortAt = ([f64; 3], f64, [f64; 3]);

/// A cable end's port in the scan frame (see [`scan_ports`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPort {
    /// Index of the cable in the reconstruction.
    pub cable: usize,
    /// Index of the end in the cable's `ends` (0: first point, 1: last).
    pub end: usize,
    pub position: [f64; 3],
    /// Outward unit direction.
    pub direction: [f64; 3],
    /// Length of the cable's continuation to the port that the scan did not see (m).
    pub unseen: f64,
    /// The other end of the port's height range (see [`crate::db::assets::PortAsset::level`]).
    pub level: Option<f64>,
}

/// Plan directions within [`super::bundle::AGREEMENT_DEG`] of each other.
fn same_heading(a: [f64; 3], b: [f64; 3]) -> bool {
    let (ha, hb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    ha > 0.0
        && hb > 0.0
        && (a[0] * b[0] + a[1] * b[1]) / (ha * hb) >= super::bundle::AGREEMENT_DEG.to_radians().cos()
}

/// A lost end's straight continuation must meet the wall within this (m, in plan) of a port of the
/// bundle it goes on with: the two enter the same duct bank.
const BANK_WIDTH: f64 = 0.8;
/// ... and head the same way as that port within this (degrees).
const STRAIGHT_BUNDLE_DEG: f64 = 5.0;

/// An end lost where its bundle goes on straight (a long arm running away from the station, whose
/// cables are sparse at range), too far from its wall for its own straight continuation (which
/// reaches 3 × the straight stretch seen): continued straight to the wall, up to
/// [`PORT_MAX_EXTRAPOLATION`], when another cable's port (at its wall or continued straight
/// to it) faces the same way within [`STRAIGHT_BUNDLE_DEG`] and lies within [`BANK_WIDTH`] of where
/// the continuation meets the wall: the same duct bank. `ports`: the other cables' ports (as
/// [`port_position`] gives them: position, unseen length, direction). The height is kept (cables keep their rack level). Returns the port as
/// [`port_position`] does.
fn go_on_with_bundle(
    contour: &[[f64; 2]],
    e: &crate::pipeline::types::CableEnd,
    ports: &[PortAt],
) -> Option<PortAt> {
    let p = [e.point[0], e.point[1]];
    let h = e.direction[0].hypot(e.direction[1]);
    if h < 0.5 * norm3(e.direction) || !point_in_polygon(contour, p) {
        return None;
    }
    let dh = [e.direction[0] / h, e.direction[1] / h];
    let (t, _) = ray_hit(contour, p, dh).filter(|(t, _)| *t <= PORT_MAX_EXTRAPOLATION)?;
    let hit = [p[0] + dh[0] * t, p[1] + dh[1] * t];
    let cos_max = STRAIGHT_BUNDLE_DEG.to_radians().cos();
    let guide = ports.iter().find_map(|&(q, unseen, d)| {
        // the guide was seen further along the route than the lost cable
        if unseen >= t {
            return None;
        }
        let hd = d[0].hypot(d[1]);
        let heads = hd > 0.0 && (d[0] * dh[0] + d[1] * dh[1]) / hd >= cos_max;
        let ahead = (q[0] - p[0]) * dh[0] + (q[1] - p[1]) * dh[1] > 0.0;
        let close = (q[0] - hit[0]).hypot(q[1] - hit[1]) <= BANK_WIDTH;
        (heads && ahead && close).then_some(d)
    })?;
    Some(([hit[0], hit[1], e.point[2]], seen_unseen(e) + t, guide))
}

/// The port id of end `end` of the cable `cable_id`: `CABLE:a` (first end), `CABLE:b` (last).
pub fn port_name(cable_id: &str, end: usize) -> String {
    match end {
        0 => format!("{cable_id}:a"),
        1 => format!("{cable_id}:b"),
        k => format!("{cable_id}:{k}"),
    }
}

/// Where the cables of a well meet its walls, in the scan frame: a port per cable end that is at a
/// wall, or whose cable can be continued to one — along the cables it runs with when the scan lost
/// sight of it ([`super::bundle`]), else straight ([`port_position`]). `contour`: the floor outline
/// (either orientation).
pub fn scan_ports(contour: &[[f64; 2]], cables: &[crate::pipeline::types::Cable]) -> Vec<ScanPort> {
    let mut contour = contour.to_vec();
    if signed_area(&contour) < 0.0 {
        contour.reverse();
    }
    let usable = |c: &crate::pipeline::types::Cable| {
        c.centerline.len() >= 2 && c.centerline.iter().flatten().all(|v| v.is_finite())
    };
    let usable_end = |e: &crate::pipeline::types::CableEnd| {
        let dn = norm3(e.direction);
        dn.is_finite() && dn > 0.0 && e.point.iter().all(|v| v.is_finite())
    };
    // the ports each end gives by itself (at the wall, or continued straight to it)
    let direct: Vec<Vec<Option<PortAt>>> = cables
        .iter()
        .map(|c| {
            c.ends
                .iter()
                .enumerate()
                .map(|(k, e)| {
                    (usable(c) && usable_end(e))
                        .then(|| port_position(&contour, &c.centerline, k, e))
                        .flatten()
                })
                .collect()
        })
        .collect();
    // each cable's route through the well to its ports
    let routes: Vec<Route> = cables
        .iter()
        .zip(&direct)
        .map(|(c, direct)| {
            // only ports the scan saw the cable reach, or continued from a long straight stretch: a
            // continuation of a short piece (an S-bend's diagonal) is a guess
            let port = |k: usize| {
                direct
                    .get(k)
                    .copied()
                    .flatten()
                    .filter(|(_, unseen, _)| {
                        *unseen <= super::bundle::MAX_GUIDE_UNSEEN
                            || end_chord(&c.centerline, k, c.ends[k].direction).is_some_and(|d| {
                                straight_before_end(&c.centerline, k, d) >= super::bundle::MIN_GUIDE_STRAIGHT
                            })
                    })
                    .map(|(p, _, d)| (p, d))
            };
            let mut points = c.centerline.clone();
            let (a, b) = (port(0), port(1));
            if let Some((p, _)) = a {
                points.insert(0, p);
            }
            if let Some((p, _)) = b {
                points.push(p);
            }
            Route {
                points,
                start_port: a.map(|(_, d)| d),
                end_port: b.map(|(_, d)| d),
            }
        })
        .collect();
    let mut out = Vec::new();
    for (ci, c) in cables.iter().enumerate() {
        if !usable(c) {
            continue;
        }
        for (k, e) in c.ends.iter().enumerate() {
            if !usable_end(e) {
                continue;
            }
            let mut port = direct[ci][k].map(|(p, unseen, d)| (p, d, unseen));
            if k < 2 && boundary_distance(&contour, [e.point[0], e.point[1]]) > PORT_MAX_WALL_DISTANCE {
                let others: Vec<&Route> = routes
                    .iter()
                    .enumerate()
                    .filter(|(j, r)| *j != ci && r.points.len() >= 2)
                    .map(|(_, r)| r)
                    .collect();
                // Going on straight leads where another cable goes (a bundle splitting at a
                // tee): the end's own continuation (or none, when the straight stretch seen is
                // too short to continue that far) stands, as it does where the bundle goes on
                // straight.
                let other_ports: Vec<PortAt> = direct
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != ci)
                    .flat_map(|(_, d)| d.iter().flatten().copied())
                    .collect();
                let straight_is_a_route = other_ports.iter().any(|(_, _, d)| same_heading(*d, e.direction));
                let followed = (!straight_is_a_route)
                    .then(|| follow_bundle(&contour, &others, &c.centerline, k, e.point, e.direction))
                    .flatten()
                    .filter(|f| !same_heading(f.direction, e.direction))
                    .or_else(|| {
                        // lost in a bend: it finishes the turn into a duct bank's direction
                        let headings: Vec<[f64; 3]> = others
                            .iter()
                            .flat_map(|r| [r.start_port, r.end_port])
                            .flatten()
                            .collect();
                        port.is_none()
                            .then(|| {
                                finish_turn(
                                    &contour,
                                    &c.centerline,
                                    k,
                                    e.point,
                                    e.direction,
                                    &headings,
                                    PORT_EXTRAPOLATION,
                                )
                            })
                            .flatten()
                    });
                if let Some(f) = followed {
                    port = Some((f.position, f.direction, seen_unseen(e) + f.length));
                } else if port.is_none() && straight_is_a_route {
                    port = go_on_with_bundle(&contour, e, &other_ports).map(|(p, unseen, d)| (p, d, unseen));
                }
            }
            if let Some((position, direction, unseen)) = port {
                out.push(ScanPort {
                    cable: ci,
                    end: k,
                    position,
                    direction,
                    unseen,
                    level: level_left(c, position[2], unseen),
                });
            }
        }
    }
    drop_overlapping_guesses(cables, out)
}

/// A port's height range is wider than this (m), or none.
const LEVEL_SPAN: f64 = 0.05;
/// A continuation longer than this (m) may hide a cable's way back down to its duct level.
const LEVEL_UNSEEN: f64 = 1.0;
/// Steepest descent (height per metre of unseen continuation) a cable coming back down to its
/// duct level is given.
const LEVEL_SLOPE: f64 = 0.5;

/// The height a cable lost out of sight above its lowest seen point rose from: for a port continued
/// over more than [`LEVEL_UNSEEN`] at height `z`, the lowest height of its
/// centreline when that is more than [`LEVEL_SPAN`] below. Its duct lies between the two: a cable
/// climbing when it was lost (or lost at the top of a rise) may go on up to another rack, or come
/// back down to its duct level after passing over other cables, as cables cross over the others
/// (a cable on a rack has nothing to pass under). The demo's W-001/c2:b was lost at the top of such
/// a rise, 0.3 m over its duct, and its slope carried 3.4 m to the wall put its port 0.7 m above.
/// None for a port at or below its cable's lowest seen point.
fn level_left(c: &crate::pipeline::types::Cable, z: f64, unseen: f64) -> Option<f64> {
    if unseen <= LEVEL_UNSEEN {
        return None;
    }
    let low = c.centerline.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    // coming down takes room: no steeper than LEVEL_SLOPE over the unseen stretch
    let low = low.max(z - LEVEL_SLOPE * unseen);
    (z - low > LEVEL_SPAN).then_some(low)
}

/// Two cables cannot enter a wall with their axes closer than their two radii. Where two ports
/// overlap so, the one continued farther over cable the scan did not see (more than
/// [`super::bundle::MAX_GUIDE_UNSEEN`]) is the wrong guess — a cable lost where it rose over
/// another, continued at that height into the other's duct — and two ports the scan saw both stay.
/// A wrong guess with a height range ([`level_left`]) has come back down after the rise: it goes
/// to the height it rose from, unless it overlaps another port there too; any other is dropped.
fn drop_overlapping_guesses(cables: &[crate::pipeline::types::Cable], ports: Vec<ScanPort>) -> Vec<ScanPort> {
    let overlaps = |a: &ScanPort, b: &ScanPort| {
        a.cable != b.cable
            && crate::skeleton::geom::dist(a.position, b.position)
                < OVERLAP_SHARE * (cables[a.cable].radius + cables[b.cable].radius)
    };
    let wrong = |a: &ScanPort| {
        a.unseen > super::bundle::MAX_GUIDE_UNSEEN
            && ports
                .iter()
                .any(|b| overlaps(a, b) && (b.unseen, b.cable, b.end) < (a.unseen, a.cable, a.end))
    };
    ports
        .iter()
        .filter_map(|a| {
            if !wrong(a) {
                return Some(*a);
            }
            let down = ScanPort {
                position: [a.position[0], a.position[1], a.level?],
                level: None,
                ..*a
            };
            (!ports.iter().any(|b| overlaps(&down, b))).then_some(down)
        })
        .collect()
}

/// Builds the georeferenced records of one well.
pub fn georeference(input: &WellInput) -> Result<WellRecord> {
    let r = &input.reconstruction;
    let ch = &r.chamber;
    let bad = |m: String| {
        Error::Invalid(format!(
            "well {}: reconstruction of {}: {m}",
            input.id, r.source.path
        ))
    };
    if ch.contour.len() < 3 {
        return Err(bad(format!(
            "floor contour has {} points, at least 3 are needed",
            ch.contour.len()
        )));
    }
    if ch.ceiling_z.is_nan() || ch.floor_z.is_nan() || ch.ceiling_z <= ch.floor_z {
        return Err(bad(format!(
            "ceiling z {} is not above floor z {}",
            ch.ceiling_z, ch.floor_z
        )));
    }
    if ch.contour.iter().flatten().any(|v| !v.is_finite()) {
        return Err(bad("floor contour has non-finite coordinates".into()));
    }
    let t = &input.georef.transform;
    let mut contour = ch.contour.clone();
    if signed_area(&contour) < 0.0 {
        contour.reverse();
    }
    let c_scan = centroid(&contour);
    let footprint: Vec<[f64; 2]> = contour.iter().map(|p| t.apply_plan(*p, ch.floor_z)).collect();
    let floor_elevation = t.apply_point([c_scan[0], c_scan[1], ch.floor_z])[2];
    let ceiling_elevation = t.apply_point([c_scan[0], c_scan[1], ch.ceiling_z])[2];
    let s = t.scale;
    let area = signed_area(&contour) * s * s;
    let perimeter: f64 = (0..contour.len())
        .map(|i| {
            let a = contour[i];
            let b = contour[(i + 1) % contour.len()];
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
        })
        .sum::<f64>()
        * s;
    let neck = ch.neck.as_ref().map(|nk| {
        let c = t.apply_point([nk.center[0], nk.center[1], ch.ceiling_z]);
        NeckAsset {
            center: [c[0], c[1]],
            radius: nk.radius * s,
            top_elevation: t.apply_point([nk.center[0], nk.center[1], nk.top_z])[2],
        }
    });
    let shell: Vec<Vec<Ring>> = shell_faces(&contour, ch.floor_z, ch.ceiling_z, ch.neck.as_ref())
        .into_iter()
        .map(|face| {
            face.into_iter()
                .map(|ring| ring.into_iter().map(|p| t.apply_point(p)).collect())
                .collect()
        })
        .collect();
    let mut volume = area * (ceiling_elevation - floor_elevation);
    if let Some(nk) = &neck {
        volume +=
            std::f64::consts::PI * nk.radius * nk.radius * (nk.top_elevation - ceiling_elevation).max(0.0);
    }
    let mut quality = BTreeMap::new();
    quality.insert("points".to_string(), r.source.points as f64);
    quality.insert("perimeter".to_string(), perimeter);
    quality.insert("cables".to_string(), r.cables.len() as f64);
    quality.insert("alpha_boundary_check".to_string(), ch.alpha.boundary_check);
    quality.insert(
        "reconstruction_ms".to_string(),
        r.stages.iter().map(|s| s.ms).sum(),
    );
    if let Some(rms) = input.georef.rms {
        quality.insert("georef_rms".to_string(), rms);
    }
    quality.insert("georef_tilt_deg".to_string(), t.tilt_deg());
    let well = WellAsset {
        id: input.id.clone(),
        kind: ch.kind,
        footprint,
        floor_elevation,
        ceiling_elevation,
        height: ceiling_elevation - floor_elevation,
        area,
        neck,
        wall_thickness: ch.wall_thickness.map(|w| w * s),
        surveyed: input.surveyed.clone(),
        source_file: input.source_file.clone(),
        source_sha256: r.source.sha256.clone(),
        alpha: ch.alpha.chosen,
        quality,
        attrs: input.attrs.clone(),
    };
    let mut cables = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for c in &r.cables {
        if !seen.insert(c.id.clone()) {
            return Err(bad(format!("cable id `{}` appears twice", c.id)));
        }
        if c.centerline.len() < 2 || c.centerline.iter().flatten().any(|v| !v.is_finite()) {
            return Err(bad(format!("cable `{}` has an unusable centreline", c.id)));
        }
        cables.push(CableAsset {
            id: format!("{}/{}", input.id, c.id),
            well_id: input.id.clone(),
            radius: c.radius * s,
            length: c.length * s,
            centerline: c.centerline.iter().map(|p| t.apply_point(*p)).collect(),
            run_id: None,
        });
    }
    let mut ports = Vec::new();
    let mut port_ends = Vec::new();
    for sp in scan_ports(&contour, &r.cables) {
        let c = &r.cables[sp.cable];
        let cable_id = cables[sp.cable].id.clone();
        ports.push(PortAsset {
            id: port_name(&cable_id, sp.end),
            well_id: input.id.clone(),
            cable_id,
            position: t.apply_point(sp.position),
            direction: t.apply_direction(sp.direction),
            radius: c.radius * s,
            unseen: sp.unseen * s,
            level: sp
                .level
                .map(|z| t.apply_point([sp.position[0], sp.position[1], z])[2]),
        });
        port_ends.push((sp.end, c.ends[sp.end].wall));
    }
    Ok(WellRecord {
        well,
        perimeter,
        shell,
        volume,
        cables,
        port_ends,
        ports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::bundle::tests::{line as along, L};
    use crate::pipeline::types::CableEnd;

    /// One arm of a well, 1.4 m wide, its end walls at y = ±4 (CCW).
    const ARM: [[f64; 2]; 4] = [[-0.7, -4.0], [0.7, -4.0], [0.7, 4.0], [-0.7, 4.0]];

    /// A centreline along +y at x = 0.2 from y0 to y1, after `lead` m coming in along +x.
    fn cable(lead: f64, y0: f64, y1: f64) -> Vec<[f64; 3]> {
        let mut c: Vec<[f64; 3]> = (0..=(lead / 0.05).round() as usize)
            .map(|i| [0.2 - lead + i as f64 * 0.05, y0, -0.5])
            .collect();
        let n = ((y1 - y0) / 0.05).round() as usize;
        c.extend((1..=n).map(|i| [0.2, y0 + i as f64 * 0.05, -0.5]));
        c
    }

    fn b_end(c: &[[f64; 3]]) -> CableEnd {
        CableEnd {
            point: *c.last().unwrap(),
            wall: None,
            direction: [0.0, 1.0, 0.0],
            unseen: 0.0,
        }
    }

    #[test]
    fn a_long_straight_cable_is_continued_to_its_far_wall() {
        // 3 m short of the wall after 3 m of straight cable: continued, the 3 m unseen
        let c = cable(0.0, -2.0, 1.0);
        let (p, unseen, _) = port_position(&ARM, &c, 1, &b_end(&c)).unwrap();
        assert!((p[0] - 0.2).abs() < 1e-9 && (p[1] - 4.0).abs() < 1e-9 && (p[2] + 0.5).abs() < 1e-9);
        assert!((unseen - 3.0).abs() < 1e-9, "{unseen}");
        // beyond the longest continuation: no port
        let c = cable(0.0, -3.9, 0.3);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_none());
    }

    /// A cable seen straight up the arm at x = 0.2 to y = `y_bend`, then turned `turn_deg` towards
    /// +x over `hook` m (dropping 1 cm per 5 cm): its end.
    fn hooked(y_bend: f64, turn_deg: f64, hook: f64) -> (Vec<[f64; 3]>, CableEnd) {
        let mut c: Vec<[f64; 3]> = (0..=((y_bend - 1.0) / 0.05).round() as usize)
            .map(|i| [0.2, 1.0 + 0.05 * i as f64, -0.5])
            .collect();
        let a = turn_deg.to_radians();
        let n = (hook / 0.05).round() as usize;
        c.extend((1..=n).map(|i| {
            let s = 0.05 * i as f64;
            [0.2 + s * a.sin(), y_bend + s * a.cos(), -0.5 - 0.2 * s]
        }));
        let e = CableEnd {
            point: *c.last().unwrap(),
            wall: None,
            direction: [a.sin(), a.cos(), -0.2],
            unseen: 0.0,
        };
        (c, e)
    }

    /// A trace that went astray over its last 45 cm (onto a bracket arm: 35° sideways and down,
    /// 1M network seed 1 W-002 C6) just before the wall its straight stretch meets square: the
    /// port is where the straight line meets the wall, facing square, at the cable's height.
    #[test]
    fn a_hooked_end_before_its_wall_gets_its_port_on_the_straight_line() {
        let (c, e) = hooked(3.55, 35.0, 0.45);
        assert!(boundary_distance(&ARM, [e.point[0], e.point[1]]) < PORT_MAX_WALL_DISTANCE);
        let (p, unseen, d) = port_position(&ARM, &c, 1, &e).unwrap();
        assert!((p[0] - 0.2).abs() < 0.02 && (p[1] - 4.0).abs() < 1e-9, "{p:?}");
        assert!((p[2] + 0.5).abs() < 0.01, "{p:?}");
        assert!(d[1] > 0.999 && d[2] == 0.0, "{d:?}");
        assert!((0.35..0.5).contains(&unseen), "{unseen}");
        // the same end seen straight (no hook): the port is the end itself
        let (c, e) = hooked(3.9, 0.0, 0.0);
        let (p, unseen, _) = port_position(&ARM, &c, 1, &e).unwrap();
        assert_eq!((p, unseen), (e.point, 0.0));
    }

    /// A cable bending round (more than 60°) into a duct in the side wall is not a hook: its port
    /// stays at its end; nor is a hook far from the wall its straight stretch meets.
    #[test]
    fn a_bend_into_a_side_duct_or_a_turn_far_from_the_wall_is_no_hook() {
        let (c, e) = hooked(3.0, 80.0, 0.45);
        let (p, _, d) = port_position(&ARM, &c, 1, &e).unwrap();
        assert_eq!((p, d), (e.point, e.direction));
        let (c, e) = hooked(2.0, 35.0, 0.45);
        assert_eq!(unhooked_port(&ARM, &c, 1), None);
        assert!(port_position(&ARM, &c, 1, &e).is_none_or(|(p, _, _)| p[0] > 0.3));
    }

    #[test]
    fn a_short_straight_piece_after_a_bend_is_continued_only_the_usual_reach() {
        // 0.7 m straight after a bend: 2.4 m to the wall is within the usual reach ...
        let c = cable(0.8, 0.9, 1.6);
        let (p, unseen, _) = port_position(&ARM, &c, 1, &b_end(&c)).unwrap();
        assert!((p[1] - 4.0).abs() < 1e-9 && (unseen - 2.4).abs() < 1e-9);
        // ... 3 m is not (it would need 1 m of straight cable seen)
        let c = cable(0.8, 0.3, 1.0);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_none());
        // the same 3 m after 1.2 m of straight cable is
        let c = cable(0.8, -0.2, 1.0);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_some());
    }

    #[test]
    fn a_cable_lost_on_an_s_bends_diagonal_enters_its_wall_square() {
        // along x = -0.3 up the arm to y = 1.5, then a lane change at 25° for 0.45 m, lost there
        let a = 25f64.to_radians();
        let mut c: Vec<[f64; 3]> = (0..=40).map(|i| [-0.3, -0.5 + 0.05 * i as f64, -0.5]).collect();
        c.extend((1..=9).map(|i| {
            [
                -0.3 + 0.05 * i as f64 * a.sin(),
                1.5 + 0.05 * i as f64 * a.cos(),
                -0.5,
            ]
        }));
        let e = CableEnd {
            point: *c.last().unwrap(),
            wall: None,
            direction: [a.sin(), a.cos(), 0.0],
            unseen: 0.0,
        };
        let (p, unseen, d) = port_position(&ARM, &c, 1, &e).unwrap();
        // continued along the diagonal to the wall, but facing the wall square, as ducts do
        assert!((p[1] - 4.0).abs() < 1e-9 && p[0] > e.point[0] + 0.5, "{p:?}");
        assert!(unseen > 2.0);
        assert!(
            d[0].abs() < 5f64.to_radians().sin() && d[1] > 0.99,
            "within 5° of square: {d:?}"
        );
        // a long straight diagonal is no S-bend: its own direction stands (it meets the end wall
        // 25° off square)
        let diagonal = |y0: f64| {
            let mut c: Vec<[f64; 3]> = (0..=20).map(|i| [-0.6, y0 + 0.05 * i as f64, -0.5]).collect();
            // (up to y0 + 1, then 1.2 m of diagonal)
            let start = *c.last().unwrap();
            c.extend((1..=24).map(|i| {
                [
                    start[0] + 0.05 * i as f64 * a.sin(),
                    start[1] + 0.05 * i as f64 * a.cos(),
                    -0.5,
                ]
            }));
            c
        };
        let c = diagonal(0.5);
        let e = CableEnd {
            point: *c.last().unwrap(),
            ..e
        };
        let (p, _, d) = port_position(&ARM, &c, 1, &e).unwrap();
        assert!((p[1] - 4.0).abs() < 1e-9, "{p:?}");
        assert_eq!(d, e.direction);
        // The same diagonal 2.5 m lower down the arm would meet the side wall 65° off square,
        // 1.9 m on: a cable that must turn again before its duct, somewhere unseen. No port.
        let c = diagonal(-2.0);
        let e = CableEnd {
            point: *c.last().unwrap(),
            ..e
        };
        assert_eq!(port_position(&ARM, &c, 1, &e), None);
    }

    #[test]
    fn a_cable_lost_halfway_round_a_corner_is_no_s_bend() {
        // 1M network seed 3 W-001, a corner well: along the first arm (+x) for 2 m, then round a
        // 1.2 m bend towards the second (+y), lost 65° into it. The chord over the stretch before
        // its last straight-looking piece is 10°-40° off the end, as on an S-bend's diagonal, and
        // meets the outer wall more squarely; but the cable was turning before that too: it is
        // finishing a turn, and its own direction stands.
        let room = [
            [-3.0, -1.6],
            [1.6, -1.6],
            [1.6, 3.0],
            [0.4, 3.0],
            [0.4, -0.4],
            [-3.0, -0.4],
        ];
        let mut c: Vec<[f64; 3]> = (0..=40).map(|i| [-2.0 + 0.05 * i as f64, -1.0, -0.5]).collect();
        c.extend((1..=26).map(|i| {
            let t = (2.5 * i as f64).to_radians();
            [1.2 * t.sin(), -1.0 + 1.2 * (1.0 - t.cos()), -0.5]
        }));
        let t = 65f64.to_radians();
        let e = CableEnd {
            point: *c.last().unwrap(),
            wall: None,
            direction: [t.cos(), t.sin(), 0.0],
            unseen: 0.0,
        };
        let (_, _, d) = port_position(&room, &c, 1, &e).unwrap();
        assert_eq!(d, e.direction);
    }

    fn cable_of(id: &str, pts: &[[f64; 3]], da: [f64; 3], db: [f64; 3]) -> crate::pipeline::types::Cable {
        let end = |p: [f64; 3], d: [f64; 3]| CableEnd {
            point: p,
            wall: None,
            direction: d,
            unseen: 0.0,
        };
        crate::pipeline::types::Cable {
            id: id.into(),
            radius: 0.03,
            length: 1.0,
            centerline: pts.to_vec(),
            ends: vec![end(pts[0], da), end(*pts.last().unwrap(), db)],
        }
    }

    #[test]
    fn a_guess_in_another_cables_duct_is_dropped() {
        // 1M network seed 1 W-001: a 21 mm cable lost where it rose over a 27 mm one, continued
        // 3 m at that height, lands 4 cm from the other's port: axes closer than the two radii.
        let seen = cable_of(
            "C1",
            &[[0.2, 0.0, -0.6], [0.2, 3.9, -0.6]],
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let lost = crate::pipeline::types::Cable {
            radius: 0.021,
            ..cable_of(
                "C2",
                &[[0.3, -3.9, -0.9], [0.3, 0.9, -0.6]],
                [0.0, -1.0, 0.0],
                [0.0, 1.0, 0.0],
            )
        };
        let at = |cable, end, x: f64, y: f64, z, unseen| ScanPort {
            cable,
            end,
            position: [x, y, z],
            direction: [0.0, if y > 0.0 { 1.0 } else { -1.0 }, 0.0],
            unseen,
            level: None,
        };
        let ports = vec![
            at(0, 0, 0.2, -4.0, -0.6, 0.1),
            at(0, 1, 0.2, 4.0, -0.6, 1.1),
            at(1, 0, 0.3, -4.0, -0.9, 0.1),
            at(1, 1, 0.232, 4.0, -0.576, 3.0),
        ];
        let kept = drop_overlapping_guesses(&[seen.clone(), lost.clone()], ports.clone());
        assert_eq!(kept, [ports[0], ports[1], ports[2]]);
        // with the height it rose from (-0.9, the 1M network seed 1 case): it came back down
        // there after the rise, and stays, at that height; not where that overlaps a port too
        let mut ranged = ports.clone();
        ranged[3].level = Some(-0.9);
        let down = ScanPort {
            position: [0.232, 4.0, -0.9],
            level: None,
            ..ranged[3]
        };
        assert_eq!(
            drop_overlapping_guesses(&[seen.clone(), lost.clone()], ranged.clone()),
            [ports[0], ports[1], ports[2], down]
        );
        ranged[3].level = Some(-0.59);
        assert_eq!(
            drop_overlapping_guesses(&[seen.clone(), lost.clone()], ranged),
            [ports[0], ports[1], ports[2]]
        );
        // 6 cm apart (more than 30 + 21 mm) both stay; and so do two the scan saw reach the wall
        let mut apart = ports.clone();
        apart[3].position = [0.26, 4.0, -0.6];
        assert_eq!(
            drop_overlapping_guesses(&[seen.clone(), lost.clone()], apart.clone()),
            apart
        );
        let mut both_seen = ports.clone();
        both_seen[1].unseen = 0.05;
        both_seen[3].unseen = 0.3;
        assert_eq!(
            drop_overlapping_guesses(&[seen, lost], both_seen.clone()),
            both_seen
        );
    }

    /// A cable level at -0.9 from its wall to y = -1, then climbing at 13 % (over others) up to
    /// y = `lost`, where the scan lost it: continued to the wall at y = 4, its port may lie
    /// anywhere down to the height it rose from, as far as a 50 % descent over the unseen stretch
    /// allows. A level cable and a short continuation get no range.
    #[test]
    fn a_cable_lost_climbing_gets_the_height_it_rose_from() {
        let climbing = |lost: f64, slope: f64| {
            let mut pts: Vec<[f64; 3]> = (0..=58).map(|i| [0.2, -3.9 + 0.05 * i as f64, -0.9]).collect();
            let n = ((lost + 1.0) / 0.05).round() as usize;
            pts.extend((1..=n).map(|i| {
                let s = 0.05 * i as f64;
                [0.2, -1.0 + s, -0.9 + slope * s]
            }));
            let h = slope.hypot(1.0);
            cable_of("C1", &pts, [0.0, -1.0, 0.0], [0.0, 1.0 / h, slope / h])
        };
        let port_b = |c: &crate::pipeline::types::Cable| {
            scan_ports(&ARM, std::slice::from_ref(c))
                .into_iter()
                .find(|p| p.end == 1)
                .unwrap()
        };
        let p = port_b(&climbing(1.0, 0.13));
        assert!(
            (p.position[1] - 4.0).abs() < 1e-9 && (p.unseen - 3.0).abs() < 0.05,
            "{p:?}"
        );
        assert!((p.position[2] - (-0.9 + 0.13 * 5.0)).abs() < 0.01, "{p:?}");
        assert_eq!(p.level, Some(-0.9), "{p:?}");
        // the seen end at its wall gets none
        let a = scan_ports(&ARM, &[climbing(1.0, 0.13)]);
        assert!(a.iter().any(|p| p.end == 0 && p.level.is_none()), "{a:?}");
        // lost 1.5 m before its wall, after a short climb: no more than 0.75 m down
        let p = port_b(&climbing(2.5, 0.4));
        assert!(
            (p.level.unwrap() - (p.position[2] - 0.5 * p.unseen)).abs() < 1e-9,
            "{p:?}"
        );
        // level: no range; seen to within 0.8 m of its wall: none either
        assert_eq!(port_b(&climbing(1.0, 0.0)).level, None);
        assert_eq!(port_b(&climbing(3.2, 0.13)).level, None);
    }

    #[test]
    fn a_cable_lost_before_a_corner_gets_its_port_where_its_bundle_goes() {
        // an L: an arm along y (end wall y = -3) turning into one along +x (end wall x = 3)
        let l = L;
        let guide = cable_of(
            "C1",
            &along(&[[0.5, -3.0], [0.5, 0.5], [1.0, 0.75], [3.0, 0.75]], -0.4),
            [0.0, -1.0, 0.0],
            [1.0, 0.0, 0.0],
        );
        let lost = cable_of(
            "C2",
            &along(&[[0.25, -3.0], [0.25, -0.5]], -0.7),
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let ports = scan_ports(&l, &[guide.clone(), lost.clone()]);
        let b = ports.iter().find(|p| p.cable == 1 && p.end == 1).unwrap();
        // not straight on into the corner's outer wall (y = 1.5), but round the bend
        assert!(
            (b.position[0] - 3.0).abs() < 1e-9 && (b.position[1] - 1.0).abs() < 1e-9,
            "{b:?}"
        );
        assert_eq!(b.direction, [1.0, 0.0, 0.0]);
        assert!(b.unseen > 3.0, "{b:?}");
        // the end at the wall stays where it is
        let a = ports.iter().find(|p| p.cable == 1 && p.end == 0).unwrap();
        assert_eq!(a.position, lost.centerline[0]);
        // with a cable seen going on straight to that wall, straight on is a route: kept
        let straight = cable_of(
            "C3",
            &along(&[[0.0, -3.0], [0.0, 1.5]], -0.4),
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let ports = scan_ports(&l, &[guide, lost, straight]);
        let b = ports.iter().find(|p| p.cable == 1 && p.end == 1).unwrap();
        assert!(
            (b.position[0] - 0.25).abs() < 1e-9 && (b.position[1] - 1.5).abs() < 1e-9,
            "{b:?}"
        );
        assert_eq!(b.direction, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn a_cable_lost_in_a_long_straight_bundle_goes_on_to_its_wall() {
        // two cables up the arm towards its wall at y = 4: one seen straight for 5 m, 3 m short of
        // the wall (continued by itself); the other seen straight for only 0.8 m after a bend and
        // lost 3.2 m short: too far for its own straight continuation (3 × 0.8 m)
        let seen = cable_of(
            "C1",
            &along(&[[0.2, -4.0], [0.2, 1.0]], -0.5),
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let lost = cable_of(
            "C2",
            &along(&[[-0.6, -0.4], [-0.2, 0.0], [-0.2, 0.8]], -0.8),
            [-0.7, -0.7, 0.0],
            [0.0, 1.0, 0.0],
        );
        assert!(port_position(&ARM, &lost.centerline, 1, &lost.ends[1]).is_none());
        let ports = scan_ports(&ARM, &[seen.clone(), lost.clone()]);
        let b = ports.iter().find(|p| p.cable == 1 && p.end == 1).unwrap();
        assert!(
            (b.position[0] + 0.2).abs() < 1e-9
                && (b.position[1] - 4.0).abs() < 1e-9
                && (b.position[2] + 0.8).abs() < 1e-9,
            "{b:?}"
        );
        assert_eq!(b.direction, [0.0, 1.0, 0.0]);
        assert!((b.unseen - 3.2).abs() < 1e-9, "{b:?}");
        // a bundle heading elsewhere (8° off) is no guide
        let a = 8f64.to_radians();
        let skew = cable_of(
            "C1",
            &along(
                &[
                    [0.2, -4.0],
                    [0.2, -1.0],
                    [0.2 - 2.0 * a.sin(), -1.0 + 2.0 * a.cos()],
                ],
                -0.5,
            ),
            [0.0, -1.0, 0.0],
            [-a.sin(), a.cos(), 0.0],
        );
        let ports = scan_ports(&ARM, &[skew, lost.clone()]);
        assert!(!ports.iter().any(|p| p.cable == 1 && p.end == 1), "{ports:?}");
        // nor one seen less far along the route than the lost cable
        let short = cable_of(
            "C1",
            &along(&[[0.2, -4.0], [0.2, 0.7]], -0.5),
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let ports = scan_ports(&ARM, &[short, lost.clone()]);
        assert!(ports.iter().any(|p| p.cable == 0 && p.end == 1), "{ports:?}");
        assert!(!ports.iter().any(|p| p.cable == 1 && p.end == 1), "{ports:?}");
        // nor one whose port is more than a duct bank away from where the end meets the wall
        let wide: [[f64; 2]; 4] = [[-1.0, -4.0], [1.0, -4.0], [1.0, 4.0], [-1.0, 4.0]];
        let far = cable_of(
            "C1",
            &along(&[[0.6, -4.0], [0.6, 1.0]], -0.5),
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        let lost_far = cable_of(
            "C2",
            &along(&[[-0.9, -0.4], [-0.5, 0.0], [-0.5, 0.8]], -0.8),
            [-0.7, -0.7, 0.0],
            [0.0, 1.0, 0.0],
        );
        let ports = scan_ports(&wide, &[far, lost_far]);
        assert!(!ports.iter().any(|p| p.cable == 1 && p.end == 1), "{ports:?}");
    }
}
