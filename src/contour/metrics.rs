//! Plane geometry measures used by the stage and by the accuracy tests / evaluation: areas, lengths,
//! simplicity, distances between outlines, and intersection over union.

use crate::pipeline::types::Segment;
use geo::{Area, BooleanOps, Coord, LineString, Polygon};

pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Distance from `q` to the segment `a`–`b`.
pub fn point_segment_dist(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(q, [a[0] + t * dx, a[1] + t * dy])
}

/// Signed area of a closed polygon (positive when counter-clockwise). Computed relative to the first
/// vertex, so UTM-sized coordinates keep their precision.
pub fn area(p: &[[f64; 2]]) -> f64 {
    if p.len() < 3 {
        return 0.0;
    }
    let o = p[0];
    let mut s = 0.0;
    for i in 1..p.len() - 1 {
        let (a, b) = (p[i], p[i + 1]);
        s += (a[0] - o[0]) * (b[1] - o[1]) - (b[0] - o[0]) * (a[1] - o[1]);
    }
    s / 2.0
}

/// Perimeter of a closed polygon.
pub fn perimeter(p: &[[f64; 2]]) -> f64 {
    (0..p.len()).map(|i| dist(p[i], p[(i + 1) % p.len()])).sum()
}

/// Total length of lines and arcs.
pub fn perimeter_of_segments(s: &[Segment]) -> f64 {
    s.iter().map(|s| s.length()).sum()
}

/// Drops consecutive vertices closer than `eps` (and a last vertex repeating the first).
pub fn dedup_closed(p: &mut Vec<[f64; 2]>, eps: f64) {
    p.dedup_by(|a, b| dist(*a, *b) <= eps);
    while p.len() > 1 && dist(p[0], p[p.len() - 1]) <= eps {
        p.pop();
    }
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn on_segment(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> bool {
    q[0] >= a[0].min(b[0]) && q[0] <= a[0].max(b[0]) && q[1] >= a[1].min(b[1]) && q[1] <= a[1].max(b[1])
}

/// Whether segments `a`–`b` and `c`–`d` share a point.
pub fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// Whether the closed polygon is simple: no two non-adjacent edges touch, no repeated vertex.
pub fn is_simple(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    if n < 3 {
        return false;
    }
    let o = p[0];
    let q: Vec<[f64; 2]> = p.iter().map(|v| [v[0] - o[0], v[1] - o[1]]).collect();
    // Bounding boxes sorted by min x: sweep to skip far pairs.
    let mut edges: Vec<(f64, f64, usize)> = (0..n)
        .map(|i| {
            let (a, b) = (q[i], q[(i + 1) % n]);
            (a[0].min(b[0]), a[0].max(b[0]), i)
        })
        .collect();
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    for x in 0..n {
        let (_, xmax, i) = edges[x];
        for &(ymin, _, j) in &edges[x + 1..] {
            if ymin > xmax {
                break;
            }
            let adjacent = (i + 1) % n == j || (j + 1) % n == i;
            let (a, b, c, d) = (q[i], q[(i + 1) % n], q[j], q[(j + 1) % n]);
            if adjacent {
                // Adjacent edges may only share their common vertex: fold-backs are not simple.
                let (shared, u, v) = if (i + 1) % n == j { (b, a, d) } else { (a, b, c) };
                if orient(shared, u, v) == 0.0
                    && ((u[0] - shared[0]) * (v[0] - shared[0]) + (u[1] - shared[1]) * (v[1] - shared[1]))
                        > 0.0
                {
                    return false;
                }
                continue;
            }
            if segments_intersect(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

/// Points along the closed polygon, at most `step` apart, vertices included.
pub fn densify(p: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        let k = (dist(a, b) / step).ceil().max(1.0) as usize;
        for j in 0..k {
            let t = j as f64 / k as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// Distance from `q` to the closed polyline `p`.
pub fn dist_to_polygon(q: [f64; 2], p: &[[f64; 2]]) -> f64 {
    (0..p.len())
        .map(|i| point_segment_dist(q, p[i], p[(i + 1) % p.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// Largest distance from a point of `a` (densified at `step`) to the outline `b`.
pub fn directed_hausdorff(a: &[[f64; 2]], b: &[[f64; 2]], step: f64) -> f64 {
    densify(a, step)
        .iter()
        .map(|q| dist_to_polygon(*q, b))
        .fold(0.0, f64::max)
}

/// Symmetric Hausdorff distance between two closed outlines (sampled at `step`).
pub fn hausdorff(a: &[[f64; 2]], b: &[[f64; 2]], step: f64) -> f64 {
    directed_hausdorff(a, b, step).max(directed_hausdorff(b, a, step))
}

/// Share of the vertices of `a` within `tol` of the outline `b`.
pub fn vertices_within(a: &[[f64; 2]], b: &[[f64; 2]], tol: f64) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().filter(|q| dist_to_polygon(**q, b) <= tol).count() as f64 / a.len() as f64
}

/// Share of the length of outline `a` (sampled at `step`) within `tol` of outline `b`.
pub fn length_within(a: &[[f64; 2]], b: &[[f64; 2]], tol: f64, step: f64) -> f64 {
    let s = densify(a, step);
    if s.is_empty() {
        return 0.0;
    }
    s.iter().filter(|q| dist_to_polygon(**q, b) <= tol).count() as f64 / s.len() as f64
}

fn polygon(p: &[[f64; 2]], o: [f64; 2]) -> Polygon<f64> {
    let ring: Vec<Coord<f64>> = p
        .iter()
        .map(|v| Coord {
            x: v[0] - o[0],
            y: v[1] - o[1],
        })
        .collect();
    Polygon::new(LineString::from(ring), vec![])
}

/// Intersection over union of the areas enclosed by two closed outlines.
pub fn iou(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    if a.len() < 3 || b.len() < 3 {
        return 0.0;
    }
    let o = a[0];
    let (pa, pb) = (polygon(a, o), polygon(b, o));
    let inter = pa.intersection(&pb).unsigned_area();
    let uni = pa.union(&pb).unsigned_area();
    if uni > 0.0 {
        inter / uni
    } else {
        0.0
    }
}
