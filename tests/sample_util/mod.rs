//! Shared helpers of the sample tests: distances from points to the truth geometry.
#![allow(dead_code)]

use wellbim::sample::{Sample, TruthCable};

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Distance from a plan point to the outline polygon's edges.
pub fn outline_distance(outline: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = outline.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = outline[i];
        let b = outline[(i + 1) % n];
        let ab = [b[0] - a[0], b[1] - a[1]];
        let ap = [p[0] - a[0], p[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 > 0.0 {
            ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = ((ap[0] - t * ab[0]).powi(2) + (ap[1] - t * ab[1]).powi(2)).sqrt();
        best = best.min(d);
    }
    best
}

/// Distance from a point to a centreline and the arc length of the closest centreline point.
pub fn centerline_distance(c: &TruthCable, p: [f64; 3]) -> (f64, f64) {
    let mut best = (f64::INFINITY, 0.0);
    let mut s = 0.0;
    for w in c.centerline.windows(2) {
        let ab = sub(w[1], w[0]);
        let l = norm(ab);
        let t = if l > 0.0 {
            (dot(sub(p, w[0]), ab) / (l * l)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [w[0][0] + t * ab[0], w[0][1] + t * ab[1], w[0][2] + t * ab[2]];
        let d = norm(sub(p, q));
        if d < best.0 {
            best = (d, s + t * l);
        }
        s += l;
    }
    best
}

pub fn labels(s: &Sample) -> (Vec<u8>, Vec<i32>) {
    let l = s.cloud.extra("label").expect("label attribute");
    let i = s.cloud.extra("instance").expect("instance attribute");
    (
        l.iter().map(|&v| v as u8).collect(),
        i.iter().map(|&v| v as i32).collect(),
    )
}

pub fn cable_length(c: &TruthCable) -> f64 {
    c.centerline.windows(2).map(|w| norm(sub(w[1], w[0]))).sum()
}
