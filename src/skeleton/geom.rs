//! Small vector helpers, 3×3 symmetric eigen-decomposition and 2-D circle fits used by the cable
//! stage.

pub type V3 = [f64; 3];

#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub fn dist(a: V3, b: V3) -> f64 {
    norm(sub(a, b))
}
/// Length of the 2-D vector (x, y); plain `sqrt` (libm's `hypot` guards against overflow that
/// metre-scale values never reach, and costs several times as much in the per-point loops).
#[inline]
pub fn norm2d(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}
#[inline]
pub fn dist2(a: V3, b: V3) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}
/// Unit vector, or `None` for a (near) zero vector.
#[inline]
pub fn unit(a: V3) -> Option<V3> {
    let n = norm(a);
    (n > 1e-12 && n.is_finite()).then(|| scale(a, 1.0 / n))
}
#[inline]
pub fn lerp(a: V3, b: V3, t: f64) -> V3 {
    add(a, scale(sub(b, a), t))
}

/// Two unit vectors completing `d` (unit) to a right-handed orthonormal basis.
pub fn basis(d: V3) -> (V3, V3) {
    let helper = if d[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else if d[1].abs() < 0.6 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let u = unit(cross(d, helper)).unwrap_or([0.0, 0.0, 1.0]);
    let v = cross(d, u);
    (u, v)
}

/// Eigen-decomposition of a symmetric 3×3 matrix (given as its 6 upper entries
/// `[xx, xy, xz, yy, yz, zz]`): eigenvalues descending with their unit eigenvectors (orthonormal).
///
/// Closed form, about 5× cheaper than an iterative solver (it runs per seed and per L1 sample and
/// iteration): eigenvalues by the trigonometric method, the eigenvector of the eigenvalue farther
/// from the other two from rows of M − λI, the other two by the exact 2×2 problem in the plane
/// normal to it (stable when those two eigenvalues are close, as across a tube).
pub fn sym_eigen(m: [f64; 6]) -> ([f64; 3], [V3; 3]) {
    const AXES: [V3; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let s = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(s > 0.0 && s.is_finite()) {
        return ([0.0; 3], AXES);
    }
    let a = m.map(|v| v / s);
    let l = crate::segment::linalg::eigenvalues(&a);
    let (gap_lo, gap_hi) = (l[1] - l[0], l[2] - l[1]);
    if gap_lo.max(gap_hi) < 1e-12 {
        return ([l[2] * s, l[1] * s, l[0] * s], AXES);
    }
    let mv = |x: V3| -> V3 {
        [
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2],
            a[1] * x[0] + a[3] * x[1] + a[4] * x[2],
            a[2] * x[0] + a[4] * x[1] + a[5] * x[2],
        ]
    };
    let lone = if gap_hi >= gap_lo { l[2] } else { l[0] };
    let e = crate::segment::linalg::eigenvector(&a, lone);
    let (u, v) = basis(e);
    let (mu, mvv) = (mv(u), mv(v));
    let (auu, auv, avv) = (dot(u, mu), dot(u, mvv), dot(v, mvv));
    let theta = 0.5 * (2.0 * auv).atan2(auu - avv);
    let (sn, cs) = theta.sin_cos();
    let p = add(scale(u, cs), scale(v, sn));
    let q = sub(scale(v, cs), scale(u, sn));
    let mut pairs = [(dot(e, mv(e)), e), (dot(p, mv(p)), p), (dot(q, mv(q)), q)];
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
    (
        [pairs[0].0 * s, pairs[1].0 * s, pairs[2].0 * s],
        [pairs[0].1, pairs[1].1, pairs[2].1],
    )
}

/// Accumulates a (weighted) covariance matrix.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cov {
    w: f64,
    s: V3,
    ss: [f64; 6],
}

impl Cov {
    pub fn add(&mut self, p: V3, w: f64) {
        self.w += w;
        self.s = add(self.s, scale(p, w));
        self.ss[0] += w * p[0] * p[0];
        self.ss[1] += w * p[0] * p[1];
        self.ss[2] += w * p[0] * p[2];
        self.ss[3] += w * p[1] * p[1];
        self.ss[4] += w * p[1] * p[2];
        self.ss[5] += w * p[2] * p[2];
    }
    pub fn weight(&self) -> f64 {
        self.w
    }
    pub fn mean(&self) -> V3 {
        scale(self.s, 1.0 / self.w.max(1e-300))
    }
    /// The covariance about the mean.
    pub fn central(&self) -> [f64; 6] {
        let w = self.w.max(1e-300);
        let m = self.mean();
        [
            self.ss[0] / w - m[0] * m[0],
            self.ss[1] / w - m[0] * m[1],
            self.ss[2] / w - m[0] * m[2],
            self.ss[3] / w - m[1] * m[1],
            self.ss[4] / w - m[1] * m[2],
            self.ss[5] / w - m[2] * m[2],
        ]
    }
    /// The second moment about the origin (for direction tensors).
    pub fn raw(&self) -> [f64; 6] {
        let w = self.w.max(1e-300);
        [
            self.ss[0] / w,
            self.ss[1] / w,
            self.ss[2] / w,
            self.ss[3] / w,
            self.ss[4] / w,
            self.ss[5] / w,
        ]
    }
}

/// A circle in a 2-D cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub c: [f64; 2],
    pub r: f64,
}

/// `hypot(x, y)` when it lies in `[r_lo, r_hi]`, else `None`: the radius of a circle whose centre
/// is `(x, y)` from a point on it. Rejected on the squared radius first (most sampled circles are
/// implausible, and `hypot` costs several times the rest); x² + y² is within a few ulps of hypot²,
/// so the margin of 1e-9 never rejects a radius in range.
pub fn radius_in(x: f64, y: f64, r_lo: f64, r_hi: f64) -> Option<f64> {
    let r2 = x * x + y * y;
    if r2 < r_lo * r_lo * (1.0 - 1e-9) || r2 > r_hi * r_hi * (1.0 + 1e-9) {
        return None;
    }
    let r = x.hypot(y);
    if r < r_lo || r > r_hi {
        return None;
    }
    Some(r)
}

/// Points per chunk of [`fit_circle_geometric`]'s branch-free passes.
const FIT_CHUNK: usize = 32;

/// Geometric (orthogonal distance) circle fit by Gauss–Newton with Tukey-style down-weighting of
/// residuals beyond `clip`, starting from `init`. `fixed_r` keeps the radius fixed (centre-only fit).
/// Returns the circle and the RMS residual of the points within `clip`, or `None` when the system
/// degenerates.
pub fn fit_circle_geometric(
    pts: &[[f64; 2]],
    init: Circle,
    clip: f64,
    fixed_r: Option<f64>,
    iters: usize,
) -> Option<(Circle, f64, usize)> {
    let mut c = init;
    if let Some(r) = fixed_r {
        c.r = r;
    }
    for _ in 0..iters {
        // Normal equations for (cx, cy, r): residual e = |p - c| - r, J = [-(p-c)/|p-c|, -1].
        // Points outside the band r ± clip have weight 0: rejected on the squared distance,
        // before the square root.
        let (lo2, hi2) = if c.r > clip {
            ((c.r - clip).powi(2), (c.r + clip).powi(2))
        } else {
            (0.0, (c.r + clip).powi(2))
        };
        let (mut axx, mut axy, mut axr, mut ayy, mut ayr, mut arr) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut bx, mut by, mut br) = (0.0f64, 0.0, 0.0);
        let inv_clip = 1.0 / clip;
        let mut n = 0usize;
        // Per chunk of points: first every point's weight and Jacobian, branch-free (so the square
        // roots and divisions run two or four at a time), then the sums in point order, over the
        // points in the band only — the same operations in the same order as one loop.
        let mut wt = [0.0f64; FIT_CHUNK];
        let mut jxs = [0.0f64; FIT_CHUNK];
        let mut jys = [0.0f64; FIT_CHUNK];
        let mut es = [0.0f64; FIT_CHUNK];
        let mut ok = [false; FIT_CHUNK];
        for chunk in pts.chunks(FIT_CHUNK) {
            for (k, p) in chunk.iter().enumerate() {
                let dx = p[0] - c.c[0];
                let dy = p[1] - c.c[1];
                let d2 = dx * dx + dy * dy;
                let d = d2.sqrt();
                let e = d - c.r;
                let u = e * inv_clip;
                let inv_d = 1.0 / d;
                ok[k] = !(d2 <= lo2 || d2 >= hi2 || d2 < 1e-18) & (u.abs() < 1.0);
                wt[k] = (1.0 - u * u).powi(2);
                jxs[k] = -dx * inv_d;
                jys[k] = -dy * inv_d;
                es[k] = e;
            }
            for k in 0..chunk.len() {
                if !ok[k] {
                    continue;
                }
                let (w, jx, jy, e) = (wt[k], jxs[k], jys[k], es[k]);
                axx += w * jx * jx;
                axy += w * jx * jy;
                ayy += w * jy * jy;
                bx -= w * jx * e;
                by -= w * jy * e;
                if fixed_r.is_none() {
                    // The radius' rows and column (unused by the centre-only step).
                    axr -= w * jx;
                    ayr -= w * jy;
                    arr += w;
                    br += w * e;
                }
                n += 1;
            }
        }
        let a = [[axx, axy, axr], [axy, ayy, ayr], [axr, ayr, arr]];
        let b = [bx, by, br];
        if n < 3 {
            return None;
        }
        let step = if fixed_r.is_some() {
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            if det.abs() < 1e-18 {
                return None;
            }
            [
                (b[0] * a[1][1] - b[1] * a[0][1]) / det,
                (a[0][0] * b[1] - a[1][0] * b[0]) / det,
                0.0,
            ]
        } else {
            solve3(a, b)?
        };
        c.c[0] += step[0];
        c.c[1] += step[1];
        c.r += step[2];
        if !(c.r > 0.0 && c.r.is_finite()) {
            return None;
        }
        if step[0].abs() + step[1].abs() + step[2].abs() < 1e-7 {
            break;
        }
    }
    let mut ss = 0.0;
    let mut n = 0usize;
    let mut es = [0.0f64; FIT_CHUNK];
    for chunk in pts.chunks(FIT_CHUNK) {
        for (k, p) in chunk.iter().enumerate() {
            let (dx, dy) = (p[0] - c.c[0], p[1] - c.c[1]);
            es[k] = ((dx * dx + dy * dy).sqrt() - c.r).abs();
        }
        for &e in &es[..chunk.len()] {
            if e < clip {
                ss += e * e;
                n += 1;
            }
        }
    }
    if n < 3 {
        return None;
    }
    Some((c, (ss / n as f64).sqrt(), n))
}

/// Solves a 3×3 linear system by Cramer's rule; `None` when singular.
pub fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale_ = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if d.is_nan() || d.abs() <= 1e-12 * scale_.powi(3).max(1e-300) {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *o = det(m) / d;
    }
    Some(out)
}

/// Algebraic (Kåsa) circle fit; a starting point for the geometric fit.
pub fn fit_circle_algebraic(pts: &[[f64; 2]]) -> Option<Circle> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for p in pts {
        let x = p[0] - mx;
        let y = p[1] - my;
        let z = x * x + y * y;
        let row = [x, y, 1.0];
        for r in 0..3 {
            for s in 0..3 {
                a[r][s] += row[r] * row[s];
            }
            b[r] += row[r] * z;
        }
    }
    let s = solve3(a, b)?;
    let cx = s[0] / 2.0;
    let cy = s[1] / 2.0;
    let r2 = s[2] + cx * cx + cy * cy;
    (r2 > 0.0).then(|| Circle {
        c: [cx + mx, cy + my],
        r: r2.sqrt(),
    })
}

/// Distance from `p` to the segment `a`–`b`, and the parameter (0..1) of the closest point.
pub fn point_segment(p: V3, a: V3, b: V3) -> (f64, f64) {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (dist(p, add(a, scale(ab, t))), t)
}

/// Length of a polyline.
pub fn polyline_length(pl: &[V3]) -> f64 {
    pl.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Resamples a polyline at (about) `step` spacing, keeping both ends.
pub fn resample(pl: &[V3], step: f64) -> Vec<V3> {
    if pl.len() < 2 || step <= 0.0 {
        return pl.to_vec();
    }
    let total = polyline_length(pl);
    let n = ((total / step).ceil() as usize).max(1);
    let h = total / n as f64;
    let mut out = Vec::with_capacity(n + 1);
    out.push(pl[0]);
    let mut seg = 0usize;
    let mut seg_start = 0.0;
    for k in 1..n {
        let s = k as f64 * h;
        while seg + 1 < pl.len() - 1 && seg_start + dist(pl[seg], pl[seg + 1]) < s {
            seg_start += dist(pl[seg], pl[seg + 1]);
            seg += 1;
        }
        let l = dist(pl[seg], pl[seg + 1]);
        let t = if l > 0.0 {
            ((s - seg_start) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(lerp(pl[seg], pl[seg + 1], t));
    }
    out.push(pl[pl.len() - 1]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_fits_recover_a_half_circle() {
        let pts: Vec<[f64; 2]> = (0..50)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / 49.0;
                [0.3 + 0.04 * a.cos(), -0.2 + 0.04 * a.sin()]
            })
            .collect();
        let alg = fit_circle_algebraic(&pts).unwrap();
        assert!((alg.r - 0.04).abs() < 1e-9);
        let init = Circle {
            c: [0.31, -0.18],
            r: 0.03,
        };
        let (c, rms, n) = fit_circle_geometric(&pts, init, 0.05, None, 30).unwrap();
        assert_eq!(n, 50);
        assert!(rms < 1e-9 && (c.r - 0.04).abs() < 1e-9 && (c.c[0] - 0.3).abs() < 1e-9);
        let (c2, _, _) = fit_circle_geometric(&pts, init, 0.05, Some(0.04), 30).unwrap();
        assert!((c2.c[1] + 0.2).abs() < 1e-9);
    }

    #[test]
    fn closed_form_eigen_matches_an_iterative_solver() {
        let mut rng = crate::rng::Rng::new(7);
        for case in 0..2000 {
            // Random rotations of diag(l1, l2, l3), including (near) repeated eigenvalues.
            let mut l = [rng.f64(), rng.f64(), rng.f64()];
            if case % 3 == 1 {
                l[1] = l[0] * (1.0 + 1e-7 * rng.f64());
            }
            if case % 5 == 2 {
                l[2] = 0.0;
            }
            let ax = unit([rng.normal(), rng.normal(), rng.normal()]).unwrap();
            let (u, v) = basis(ax);
            let r = [ax, u, v];
            let mut m = [0.0; 6];
            let idx = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
            for (k, &(i, j)) in idx.iter().enumerate() {
                m[k] = (0..3).map(|t| l[t] * r[t][i] * r[t][j]).sum::<f64>() * 1e-3;
            }
            let (vals, vecs) = sym_eigen(m);
            let mat = nalgebra::Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]);
            let mut want: Vec<f64> = nalgebra::SymmetricEigen::new(mat)
                .eigenvalues
                .iter()
                .copied()
                .collect();
            want.sort_by(|a, b| b.total_cmp(a));
            for k in 0..3 {
                assert!(
                    (vals[k] - want[k]).abs() < 1e-12,
                    "case {case}: {vals:?} vs {want:?}"
                );
                assert!((norm(vecs[k]) - 1.0).abs() < 1e-9);
                let x = vecs[k];
                let mx = [
                    m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
                    m[1] * x[0] + m[3] * x[1] + m[4] * x[2],
                    m[2] * x[0] + m[4] * x[1] + m[5] * x[2],
                ];
                let res = norm(sub(mx, scale(x, vals[k])));
                assert!(res < 1e-9, "case {case} vector {k}: residual {res}");
                for j in 0..k {
                    assert!(dot(vecs[j], vecs[k]).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn eigen_sorted_descending() {
        let (vals, vecs) = sym_eigen([3.0, 0.0, 0.0, 1.0, 0.0, 2.0]);
        assert_eq!(vals, [3.0, 2.0, 1.0]);
        assert!((vecs[1][2].abs() - 1.0).abs() < 1e-12);
        let r = resample(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]], 0.1);
        assert_eq!(r.len(), 21);
        assert!(dist(r[10], [1.0, 0.0, 0.0]) < 1e-9);
    }
}
