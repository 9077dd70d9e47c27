//! Main axes of the chamber (PCA) and the yaw that makes its arms follow x and y.

use super::linalg::{covariance, eigenvalues, eigenvector};
use serde::{Deserialize, Serialize};

/// The chamber's principal axes and the plan rotation that aligns it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Alignment {
    /// Centroid of the points the axes were computed from.
    pub centroid: [f64; 3],
    /// PCA eigenvalues (variances), ascending.
    pub variances: [f64; 3],
    /// PCA eigenvectors, one per eigenvalue (unit, same order).
    pub axes: [[f64; 3]; 3],
    /// Angle (radians, counter-clockwise from +x) of the well's aligned x axis in the input frame;
    /// in [-π/4, π/4) because a wall direction is only known modulo 90°.
    pub yaw: f64,
}

impl Alignment {
    /// Input-frame plan point → aligned frame (rotated by −yaw about the centroid).
    pub fn to_aligned(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p[0] - self.centroid[0], p[1] - self.centroid[1]);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// Aligned-frame plan point → input frame.
    pub fn from_aligned(&self, q: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        [
            self.centroid[0] + c * q[0] - s * q[1],
            self.centroid[1] + s * q[0] + c * q[1],
        ]
    }
}

/// 3-D PCA of the points (the paper's main-axis step). `None` for no points.
/// Centroid, eigenvalues (ascending) and eigenvectors of a point set.
pub type Axes = ([f64; 3], [f64; 3], [[f64; 3]; 3]);

pub fn principal_axes(points: &[[f64; 3]]) -> Option<Axes> {
    let (c, m) = covariance(points.iter().copied())?;
    let l = eigenvalues(&m);
    let axes = [
        eigenvector(&m, l[0]),
        eigenvector(&m, l[1]),
        eigenvector(&m, l[2]),
    ];
    Some((c, l, axes))
}

/// The yaw of the walls, modulo 90°, from the horizontal directions of wall normals: a weighted
/// histogram of 4·θ (so that θ, θ+90°, θ+180°, θ+270° vote together), its peak refined by the circular
/// mean of the votes near it. `fallback` (the PCA major axis angle) is used when there are no normals.
/// Returns an angle in [-π/4, π/4).
pub fn wall_yaw(normals_xy: &[[f64; 2]], fallback: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_4, PI, TAU};
    const BINS: usize = 180;
    let mut hist = [0.0f64; BINS];
    let mut angles = Vec::with_capacity(normals_xy.len());
    for n in normals_xy {
        let w = (n[0] * n[0] + n[1] * n[1]).sqrt();
        if w < 0.5 {
            continue;
        }
        let a4 = (4.0 * n[1].atan2(n[0])).rem_euclid(TAU);
        angles.push((a4, w));
        let b = ((a4 / TAU * BINS as f64) as usize).min(BINS - 1);
        hist[b] += w;
    }
    let norm = |a: f64| {
        let mut y = (a / 4.0).rem_euclid(PI / 2.0);
        if y >= FRAC_PI_4 {
            y -= PI / 2.0;
        }
        y
    };
    if angles.len() < 10 {
        return norm(4.0 * fallback);
    }
    // Smooth circularly (±3 bins) and take the peak.
    let mut best = (0usize, -1.0);
    for b in 0..BINS {
        let s: f64 = (0..7).map(|k| hist[(b + BINS + k - 3) % BINS]).sum();
        if s > best.1 {
            best = (b, s);
        }
    }
    let peak = (best.0 as f64 + 0.5) / BINS as f64 * TAU;
    // Circular mean of votes within ±20° (of 4θ, i.e. ±5° of θ) of the peak.
    let (mut sx, mut sy) = (0.0, 0.0);
    for &(a, w) in &angles {
        let d = (a - peak + PI).rem_euclid(TAU) - PI;
        if d.abs() < 20f64.to_radians() {
            sx += w * a.cos();
            sy += w * a.sin();
        }
    }
    norm(sy.atan2(sx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_from_normals_modulo_90() {
        let yaw = 0.3f64;
        let mut ns = Vec::new();
        for k in 0..4 {
            let a = yaw + k as f64 * std::f64::consts::FRAC_PI_2;
            for j in 0..100 {
                let e = (j as f64 - 50.0) * 1e-4;
                ns.push([(a + e).cos(), (a + e).sin()]);
            }
        }
        let got = wall_yaw(&ns, 0.0);
        assert!((got - 0.3).abs() < 1e-3, "{got}");
        let al = Alignment {
            centroid: [1.0, 2.0, 0.0],
            variances: [0.0; 3],
            axes: [[0.0; 3]; 3],
            yaw: got,
        };
        let q = al.to_aligned([3.0, -1.0]);
        let p = al.from_aligned(q);
        assert!((p[0] - 3.0).abs() < 1e-12 && (p[1] + 1.0).abs() < 1e-12);
        // 60° walls are 60 - 90 = -30° modulo 90°.
        let ns: Vec<[f64; 2]> = (0..50)
            .map(|_| [60f64.to_radians().cos(), 60f64.to_radians().sin()])
            .collect();
        assert!((wall_yaw(&ns, 0.0) + 30f64.to_radians()).abs() < 1e-6);
    }
}
