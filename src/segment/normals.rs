//! Local surface normals from the k nearest neighbours (PCA of the neighbourhood).

use super::linalg::{covariance, eigenvalues, eigenvector};
use crate::cloud::PointCloud;
use rayon::prelude::*;

/// A point's local surface: unit normal (sign arbitrary, z ≥ 0 when not horizontal) and how flat
/// the neighbourhood is (smallest eigenvalue over the sum: 0 = a perfect plane, 1/3 = isotropic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalSurface {
    pub normal: [f64; 3],
    pub variation: f64,
}

/// Normals of every point of `cloud` from its `k` nearest neighbours (itself included).
pub fn estimate_normals(cloud: &PointCloud, k: usize) -> Vec<LocalSurface> {
    let index = cloud.index();
    let k = k.max(3);
    cloud
        .positions
        .par_iter()
        .with_min_len(256)
        .map(|p| {
            let nn = index.nearest(p, k);
            let pts = nn.iter().map(|&(i, _)| cloud.positions[i]);
            let Some((_, m)) = covariance(pts) else {
                return LocalSurface {
                    normal: [0.0, 0.0, 1.0],
                    variation: 1.0 / 3.0,
                };
            };
            let l = eigenvalues(&m);
            let sum = l[0] + l[1] + l[2];
            let mut n = eigenvector(&m, l[0]);
            if n[2] < 0.0 {
                n = [-n[0], -n[1], -n[2]];
            }
            LocalSurface {
                normal: n,
                variation: if sum > 0.0 {
                    (l[0] / sum).max(0.0)
                } else {
                    1.0 / 3.0
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_normals() {
        let mut pts = Vec::new();
        for i in 0..30 {
            for j in 0..30 {
                // Vertical plane x = 0.2 y.
                let y = i as f64 * 0.01;
                pts.push([0.2 * y, y, j as f64 * 0.01]);
            }
        }
        let c = PointCloud::from_positions(pts);
        let n = estimate_normals(&c, 10);
        let want = [1.0 / 1.04f64.sqrt(), -0.2 / 1.04f64.sqrt(), 0.0];
        for s in &n {
            let d = (s.normal[0] * want[0] + s.normal[1] * want[1] + s.normal[2] * want[2]).abs();
            assert!(d > 0.999, "{:?}", s.normal);
            assert!(s.variation < 1e-6);
        }
    }
}
