//! Robust circle fit in plan (the neck shaft).

/// A circle fitted to plan points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleFit {
    pub center: [f64; 2],
    pub radius: f64,
    /// RMS of the radial residuals of the inliers.
    pub rms: f64,
    pub inliers: usize,
}

/// Algebraic (Kåsa) fit, then Gauss–Newton on the geometric distance, then trimming of points further
/// than `3 × 1.4826 × MAD` (at least `min_band`) from the circle, repeated a few times.
pub fn fit_circle(pts: &[[f64; 2]], min_band: f64) -> Option<CircleFit> {
    if pts.len() < 3 {
        return None;
    }
    let mut use_pts: Vec<[f64; 2]> = pts.to_vec();
    let mut fit = None;
    for _ in 0..4 {
        let (c, r) = kasa(&use_pts)?;
        let (c, r) = gauss_newton(&use_pts, c, r);
        let mut res: Vec<f64> = pts
            .iter()
            .map(|p| ((p[0] - c[0]).hypot(p[1] - c[1]) - r).abs())
            .collect();
        let mut sorted = res.clone();
        let mid = sorted.len() / 2;
        sorted.select_nth_unstable_by(mid, f64::total_cmp);
        let band = (3.0 * 1.4826 * sorted[mid]).max(min_band);
        let next: Vec<[f64; 2]> = pts
            .iter()
            .zip(res.iter_mut())
            .filter(|(_, e)| **e <= band)
            .map(|(p, _)| *p)
            .collect();
        if next.len() < 3 {
            break;
        }
        let rms = (next
            .iter()
            .map(|p| ((p[0] - c[0]).hypot(p[1] - c[1]) - r).powi(2))
            .sum::<f64>()
            / next.len() as f64)
            .sqrt();
        let done = next.len() == use_pts.len();
        fit = Some(CircleFit {
            center: c,
            radius: r,
            rms,
            inliers: next.len(),
        });
        use_pts = next;
        if done {
            break;
        }
    }
    fit
}

fn kasa(pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p[0]).sum::<f64>() / n,
        pts.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    // Centred: solve [suu suv; suv svv] [a b] = 0.5 [suuu + suvv; svvv + svuu].
    let (mut suu, mut suv, mut svv, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in pts {
        let (u, v) = (p[0] - mx, p[1] - my);
        suu += u * u;
        suv += u * v;
        svv += v * v;
        r1 += u * (u * u + v * v);
        r2 += v * (u * u + v * v);
    }
    let det = suu * svv - suv * suv;
    if det.abs() <= 1e-18 * (suu * svv).max(1e-300) || !(det.is_finite()) {
        return None;
    }
    let a = 0.5 * (r1 * svv - r2 * suv) / det;
    let b = 0.5 * (suu * r2 - suv * r1) / det;
    let r = (a * a + b * b + (suu + svv) / n).sqrt();
    let c = [mx + a, my + b];
    (r.is_finite() && c[0].is_finite() && c[1].is_finite()).then_some((c, r))
}

fn gauss_newton(pts: &[[f64; 2]], mut c: [f64; 2], mut r: f64) -> ([f64; 2], f64) {
    for _ in 0..10 {
        // Residual e_i = |p - c| - r; Jacobian rows [-(dx)/d, -(dy)/d, -1].
        let mut jtj = [[0.0f64; 3]; 3];
        let mut jte = [0.0f64; 3];
        for p in pts {
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            let d = dx.hypot(dy);
            if d < 1e-12 {
                continue;
            }
            let j = [-dx / d, -dy / d, -1.0];
            let e = d - r;
            for a in 0..3 {
                jte[a] += j[a] * e;
                for b in 0..3 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        let Some(step) = solve3(jtj, jte) else { break };
        c = [c[0] - step[0], c[1] - step[1]];
        r -= step[2];
        if step.iter().map(|s| s.abs()).fold(0.0, f64::max) < 1e-9 {
            break;
        }
    }
    (c, r.abs())
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(&m) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn circle_with_noise_and_clutter() {
        let mut rng = Rng::new(9);
        let mut pts = Vec::new();
        for _ in 0..500 {
            let t = rng.range(0.0, std::f64::consts::TAU);
            let r = 0.35 + rng.gauss(0.0, 0.003);
            pts.push([1.0 + r * t.cos(), -2.0 + r * t.sin()]);
        }
        for _ in 0..60 {
            pts.push([1.0 + rng.range(-0.2, 0.2), -2.0 + rng.range(-0.2, 0.2)]);
            // a ladder inside
        }
        let f = fit_circle(&pts, 0.01).unwrap();
        assert!((f.radius - 0.35).abs() < 0.002, "{f:?}");
        assert!((f.center[0] - 1.0).abs() < 0.002 && (f.center[1] + 2.0).abs() < 0.002);
        assert!(fit_circle(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], 0.01).is_none());
    }
}
