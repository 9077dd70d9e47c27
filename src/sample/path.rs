//! Smooth paths: polylines whose corners are replaced by circular arcs of a given radius (in plan,
//! and in the (arc length, height) profile plane), sampled densely.

use super::geom::{v2, V2, V3};

/// Samples the polyline `ctrl` with each interior corner `i` (1..n-1) rounded by an arc of radius
/// `radii[i - 1]`, at spacing ≤ `step`. `None` when the arcs do not fit between the corners.
pub fn fillet(ctrl: &[V2], radii: &[f64], step: f64) -> Option<Vec<V2>> {
    let n = ctrl.len();
    if n < 2 {
        return None;
    }
    // Tangent distances.
    let mut tan_in = vec![0.0; n];
    // Per corner: tangent points, centre, radius, signed sweep.
    type Arc = (V2, V2, V2, f64, f64);
    let mut arcs: Vec<Option<Arc>> = vec![None; n];
    for i in 1..n - 1 {
        let e1 = (ctrl[i] - ctrl[i - 1]).unit();
        let e2 = (ctrl[i + 1] - ctrl[i]).unit();
        let theta = e1.dot(e2).clamp(-1.0, 1.0).acos();
        if theta < 1e-9 {
            continue;
        }
        if theta > std::f64::consts::PI - 1e-3 {
            return None;
        }
        let r = radii[i - 1];
        let t = r * (0.5 * theta).tan();
        tan_in[i] = t;
        let t1 = ctrl[i] - e1 * t;
        let t2 = ctrl[i] + e2 * t;
        let left = e1.cross(e2) > 0.0;
        let c = if left {
            t1 + e1.perp() * r
        } else {
            t1 - e1.perp() * r
        };
        let sweep = if left { theta } else { -theta };
        arcs[i] = Some((t1, t2, c, r, sweep));
    }
    for i in 0..n - 1 {
        let len = (ctrl[i + 1] - ctrl[i]).norm();
        if tan_in[i] + tan_in[i + 1] > len + 1e-12 {
            return None;
        }
    }
    let mut out = vec![ctrl[0]];
    let push_line = |out: &mut Vec<V2>, a: V2, b: V2| {
        let l = (b - a).norm();
        let m = (l / step).ceil().max(1.0) as usize;
        for k in 1..=m {
            out.push(a + (b - a) * (k as f64 / m as f64));
        }
    };
    let mut cur = ctrl[0];
    #[allow(clippy::needless_range_loop)]
    for i in 1..n {
        match arcs.get(i).copied().flatten() {
            Some((t1, t2, c, r, sweep)) if i < n - 1 => {
                if (t1 - cur).norm() > 1e-12 {
                    push_line(&mut out, cur, t1);
                }
                let a0 = (t1.y - c.y).atan2(t1.x - c.x);
                let m = ((r * sweep.abs()) / step).ceil().max(1.0) as usize;
                for k in 1..=m {
                    let a = a0 + sweep * k as f64 / m as f64;
                    out.push(v2(c.x + r * a.cos(), c.y + r * a.sin()));
                }
                // Snap the arc end onto the exact tangent point.
                if let Some(last) = out.last_mut() {
                    *last = t2;
                }
                cur = t2;
            }
            _ => {
                if (ctrl[i] - cur).norm() > 1e-12 {
                    push_line(&mut out, cur, ctrl[i]);
                }
                cur = ctrl[i];
            }
        }
    }
    Some(out)
}

/// Cumulative arc lengths of a plan polyline.
pub fn arc_lengths2(p: &[V2]) -> Vec<f64> {
    let mut s = Vec::with_capacity(p.len());
    let mut acc = 0.0;
    for i in 0..p.len() {
        if i > 0 {
            acc += (p[i] - p[i - 1]).norm();
        }
        s.push(acc);
    }
    s
}

/// Cumulative arc lengths of a 3-D polyline.
pub fn arc_lengths3(p: &[V3]) -> Vec<f64> {
    let mut s = Vec::with_capacity(p.len());
    let mut acc = 0.0;
    for i in 0..p.len() {
        if i > 0 {
            acc += (p[i] - p[i - 1]).norm();
        }
        s.push(acc);
    }
    s
}

/// A function z(s) given as a densely sampled profile (s increasing): linear interpolation, clamped.
pub struct Profile {
    pts: Vec<V2>,
}

impl Profile {
    /// `None` unless s increases strictly along the samples.
    pub fn new(pts: Vec<V2>) -> Option<Profile> {
        if pts.len() < 2 || pts.windows(2).any(|w| w[1].x <= w[0].x) {
            return None;
        }
        Some(Profile { pts })
    }

    pub fn z(&self, s: f64) -> f64 {
        let p = &self.pts;
        if s <= p[0].x {
            return p[0].y;
        }
        if s >= p[p.len() - 1].x {
            return p[p.len() - 1].y;
        }
        let i = p.partition_point(|q| q.x <= s);
        let (a, b) = (p[i - 1], p[i]);
        a.y + (b.y - a.y) * (s - a.x) / (b.x - a.x)
    }
}

/// Smallest radius of curvature along a dense 3-D polyline, from circumcircles of points about
/// `span` apart in arc length.
pub fn min_bend_radius(p: &[V3], s: &[f64], span: f64) -> f64 {
    let mut best = f64::INFINITY;
    let n = p.len();
    let mut j = 0;
    let mut k = 0;
    for i in 0..n {
        while j < i && s[i] - s[j] > span {
            j += 1;
        }
        if k < i {
            k = i;
        }
        while k + 1 < n && s[k] - s[i] < span {
            k += 1;
        }
        if j >= i || k <= i || s[i] - s[j] < 0.5 * span || s[k] - s[i] < 0.5 * span {
            continue;
        }
        let a = p[j] - p[i];
        let b = p[k] - p[i];
        let c = p[k] - p[j];
        let cr = a.cross(b).norm();
        if cr < 1e-15 {
            continue;
        }
        let r = a.norm() * b.norm() * c.norm() / (2.0 * cr);
        best = best.min(r);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fillet_right_angle_has_the_radius() {
        let ctrl = [v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 2.0)];
        let p = fillet(&ctrl, &[0.5], 0.005).unwrap();
        let p3: Vec<V3> = p.iter().map(|q| q.with_z(0.0)).collect();
        let s = arc_lengths3(&p3);
        let r = min_bend_radius(&p3, &s, 0.05);
        assert!((r - 0.5).abs() < 1e-3, "{r}");
        let total = s[s.len() - 1];
        let expect = 1.5 + 1.5 + std::f64::consts::FRAC_PI_2 * 0.5;
        assert!((total - expect).abs() < 1e-4, "{total} {expect}");
        assert!(fillet(&ctrl, &[2.5], 0.005).is_none());
    }
}
