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

/// Normals of every point of `cloud` from its `k` nearest neighbours (itself included), found in a
/// sorted grid of cell `cell` (the 3×3×3 block around the point; exact when the k-th neighbour is
/// closer than `cell`, the k nearest of the block otherwise). Pass about twice the point spacing.
pub fn estimate_normals(cloud: &PointCloud, k: usize, cell: f64) -> Vec<LocalSurface> {
    let k = k.max(3);
    let flat = LocalSurface {
        normal: [0.0, 0.0, 1.0],
        variation: 1.0 / 3.0,
    };
    let Some(grid) = crate::filter::grid::PointGrid::new(&cloud.positions, cell) else {
        return vec![flat; cloud.len()];
    };
    let mut sorted_out: Vec<LocalSurface> = vec![flat; cloud.len()];
    let per_cell: Vec<(usize, Vec<LocalSurface>)> = (0..grid.cells())
        .into_par_iter()
        .with_min_len(32)
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ranges, cand): &mut (Vec<std::ops::Range<usize>>, Vec<(f64, usize)>), c| {
                let own = grid.cell_points(c);
                grid.neighbourhood(grid.decode(c), 1, ranges);
                let res = own
                    .clone()
                    .map(|i| {
                        let p = grid.pos[i];
                        cand.clear();
                        for r in ranges.iter() {
                            for j in r.clone() {
                                let q = grid.pos[j];
                                let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                                cand.push((d, j));
                            }
                        }
                        if cand.len() > k {
                            cand.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
                            cand.truncate(k);
                        }
                        if cand.len() < 3 {
                            return flat;
                        }
                        let Some((_, m)) = covariance(cand.iter().map(|&(_, j)| grid.pos[j])) else {
                            return flat;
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
                    .collect();
                (own.start, res)
            },
        )
        .collect();
    for (start, v) in per_cell {
        for (o, s) in v.into_iter().enumerate() {
            sorted_out[grid.order[start + o] as usize] = s;
        }
    }
    sorted_out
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
        let n = estimate_normals(&c, 10, 0.02);
        let want = [1.0 / 1.04f64.sqrt(), -0.2 / 1.04f64.sqrt(), 0.0];
        for s in &n {
            let d = (s.normal[0] * want[0] + s.normal[1] * want[1] + s.normal[2] * want[2]).abs();
            assert!(d > 0.999, "{:?}", s.normal);
            assert!(s.variation < 1e-6);
        }
    }
}
