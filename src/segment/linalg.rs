//! Small closed-form linear algebra for 3×3 symmetric matrices (covariances of point neighbourhoods).

/// Covariance (not normalised by n) and centroid of a set of points.
pub fn covariance<I: IntoIterator<Item = [f64; 3]> + Clone>(pts: I) -> Option<([f64; 3], [f64; 6])> {
    let mut n = 0usize;
    let mut c = [0.0; 3];
    for p in pts.clone() {
        for k in 0..3 {
            c[k] += p[k];
        }
        n += 1;
    }
    if n == 0 {
        return None;
    }
    for v in &mut c {
        *v /= n as f64;
    }
    let mut m = [0.0; 6]; // xx, xy, xz, yy, yz, zz
    for p in pts {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        m[0] += d[0] * d[0];
        m[1] += d[0] * d[1];
        m[2] += d[0] * d[2];
        m[3] += d[1] * d[1];
        m[4] += d[1] * d[2];
        m[5] += d[2] * d[2];
    }
    let inv = 1.0 / n as f64;
    for v in &mut m {
        *v *= inv;
    }
    Some((c, m))
}

/// Eigenvalues of a symmetric 3×3 matrix (xx, xy, xz, yy, yz, zz), ascending (trigonometric method).
pub fn eigenvalues(m: &[f64; 6]) -> [f64; 3] {
    let [a, b, c, d, e, f] = *m;
    let p1 = b * b + c * c + e * e;
    if p1 <= 1e-30 * (a * a + d * d + f * f).max(1e-300) {
        let mut v = [a, d, f];
        v.sort_by(f64::total_cmp);
        return v;
    }
    let q = (a + d + f) / 3.0;
    let p2 = (a - q).powi(2) + (d - q).powi(2) + (f - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let inv = 1.0 / p;
    let (ba, bd, bf) = ((a - q) * inv, (d - q) * inv, (f - q) * inv);
    let (bb, bc, be) = (b * inv, c * inv, e * inv);
    let det = ba * (bd * bf - be * be) - bb * (bb * bf - be * bc) + bc * (bb * be - bd * bc);
    let r = (det / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let l3 = q + 2.0 * p * phi.cos();
    let l1 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let l2 = 3.0 * q - l1 - l3;
    [l1, l2, l3]
}

/// A unit eigenvector of `m` for eigenvalue `l` (from the largest cross product of two rows of m − lI).
pub fn eigenvector(m: &[f64; 6], l: f64) -> [f64; 3] {
    let r0 = [m[0] - l, m[1], m[2]];
    let r1 = [m[1], m[3] - l, m[4]];
    let r2 = [m[2], m[4], m[5] - l];
    let cands = [cross(r0, r1), cross(r0, r2), cross(r1, r2)];
    let mut best = cands[0];
    let mut bn = norm2(best);
    for c in &cands[1..] {
        let n = norm2(*c);
        if n > bn {
            best = *c;
            bn = n;
        }
    }
    if bn <= 0.0 {
        return [0.0, 0.0, 1.0];
    }
    let s = 1.0 / bn.sqrt();
    [best[0] * s, best[1] * s, best[2] * s]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn norm2(a: [f64; 3]) -> f64 {
    dot(a, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_known_matrices() {
        let m = [2.0, 0.0, 0.0, 3.0, 0.0, 1.0];
        assert_eq!(eigenvalues(&m), [1.0, 2.0, 3.0]);
        // Rotated diag(1, 4, 9) about z by 30°.
        let (s, c) = (0.5f64, 0.75f64.sqrt());
        let m = [
            c * c * 1.0 + s * s * 4.0,
            c * s * (1.0 - 4.0),
            0.0,
            s * s * 1.0 + c * c * 4.0,
            0.0,
            9.0,
        ];
        let l = eigenvalues(&m);
        assert!((l[0] - 1.0).abs() < 1e-9 && (l[1] - 4.0).abs() < 1e-9 && (l[2] - 9.0).abs() < 1e-9);
        let v = eigenvector(&m, l[0]);
        assert!(
            (v[0].abs() - c).abs() < 1e-9 && (v[1].abs() - s).abs() < 1e-9,
            "{v:?}"
        );
    }
}
