//! Cable ends: each end is extended along its outward tangent to the chamber wall it enters (the floor
//! contour), which is the duct entry point, and the wall piece (index into the vectorised outline's
//! segments) is recorded.

use super::geom::*;
use crate::pipeline::types::Segment;

/// Where a ray from `o` (plan) along `d` (plan, unit) first meets the closed polygon: distance.
pub fn ray_polygon(o: [f64; 2], d: [f64; 2], poly: &[[f64; 2]]) -> Option<f64> {
    let n = poly.len();
    if n < 3 {
        return None;
    }
    let mut best: Option<f64> = None;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let w = [a[0] - o[0], a[1] - o[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        if t >= -1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s) && best.is_none_or(|b| t < b) {
            best = Some(t.max(0.0));
        }
    }
    best
}

/// Distance in plan from `p` to a vectorised outline piece.
pub fn segment_distance(p: [f64; 2], s: &Segment) -> f64 {
    let seg =
        |a: [f64; 2], b: [f64; 2]| point_segment([p[0], p[1], 0.0], [a[0], a[1], 0.0], [b[0], b[1], 0.0]).0;
    match s {
        Segment::Line { start, end } => seg(*start, *end),
        Segment::Arc {
            start,
            end,
            center,
            radius,
            ccw,
        } => {
            let ang = |q: [f64; 2]| (q[1] - center[1]).atan2(q[0] - center[0]);
            let (a0, a1, ap) = (ang(*start), ang(*end), ang(p));
            let tau = std::f64::consts::TAU;
            let sweep = |from: f64, to: f64| (to - from).rem_euclid(tau);
            let within = if *ccw {
                sweep(a0, ap) <= sweep(a0, a1)
            } else {
                sweep(ap, a0) <= sweep(a1, a0)
            };
            if within {
                ((p[0] - center[0]).hypot(p[1] - center[1]) - radius).abs()
            } else {
                let ds = (p[0] - start[0]).hypot(p[1] - start[1]);
                let de = (p[0] - end[0]).hypot(p[1] - end[1]);
                ds.min(de)
            }
        }
    }
}

/// Index of the outline piece nearest to `p`.
pub fn nearest_segment(p: [f64; 2], segments: &[Segment]) -> Option<usize> {
    segments
        .iter()
        .enumerate()
        .map(|(i, s)| (i, segment_distance(p, s)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// An extended end: the wall point (or the end itself), wall index, outward direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndInfo {
    pub point: V3,
    pub wall: Option<usize>,
    pub direction: V3,
    /// Whether the end was moved to the wall.
    pub extended: bool,
}

/// Extends one end (position `e`, outward unit tangent `t`) to the contour if the wall is within
/// `max_extend` (3-D length) along it.
pub fn extend_end(
    e: V3,
    t: V3,
    contour: &[[f64; 2]],
    segments: &[Segment],
    max_extend: f64,
    z_range: [f64; 2],
) -> EndInfo {
    let th = (t[0] * t[0] + t[1] * t[1]).sqrt();
    let none = EndInfo {
        point: e,
        wall: None,
        direction: t,
        extended: false,
    };
    if th < 0.25 || contour.len() < 3 {
        return none;
    }
    let d2 = [t[0] / th, t[1] / th];
    let Some(s) = ray_polygon([e[0], e[1]], d2, contour) else {
        return none;
    };
    let l = s / th;
    if l > max_extend {
        return none;
    }
    let mut p = add(e, scale(t, l));
    p[2] = p[2].clamp(z_range[0], z_range[1]);
    EndInfo {
        point: p,
        wall: nearest_segment([p[0], p[1]], segments),
        direction: t,
        extended: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_hit_the_right_wall() {
        let poly = [[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]];
        assert!((ray_polygon([1.0, 1.0], [1.0, 0.0], &poly).unwrap() - 2.0).abs() < 1e-12);
        let segs: Vec<Segment> = (0..4)
            .map(|i| Segment::Line {
                start: poly[i],
                end: poly[(i + 1) % 4],
            })
            .collect();
        let e = extend_end([2.8, 1.0, 0.5], [1.0, 0.0, 0.0], &poly, &segs, 0.5, [0.0, 2.0]);
        assert_eq!(e.wall, Some(1));
        assert!((e.point[0] - 3.0).abs() < 1e-12);
        let far = extend_end([1.0, 1.0, 0.5], [1.0, 0.0, 0.0], &poly, &segs, 0.5, [0.0, 2.0]);
        assert_eq!(far.wall, None);
        let arc = Segment::Arc {
            start: [1.0, 0.0],
            end: [0.0, 1.0],
            center: [0.0, 0.0],
            radius: 1.0,
            ccw: true,
        };
        assert!((segment_distance([0.5, 0.5], &arc) - (1.0 - 0.5f64.sqrt())).abs() < 1e-12);
        assert!((segment_distance([-1.0, 0.0], &arc) - 2f64.sqrt()).abs() < 1e-12);
    }
}
