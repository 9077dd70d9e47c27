//! Cleaning a scan before segmentation: outlier removal and voxel (octree-leaf) downsampling.
//!
//! * [`radius_outlier`] — the paper's rule: a point with fewer than `min_neighbors` **other** points
//!   within `radius` is noise (the point itself does not count). Parallel over the k-d tree.
//! * [`statistical_outlier`] — the classic alternative: a point whose mean distance to its `k` nearest
//!   neighbours exceeds the global mean by more than `std_ratio` standard deviations is noise.
//! * [`voxel_downsample`] — one centroid per occupied cubic leaf, with a map from every input point
//!   to its leaf so later stages can go back to full resolution.
//! * [`estimate_spacing`] — the typical distance between neighbouring points, which the defaults of
//!   all three derive from.

#![allow(clippy::needless_range_loop)] // small fixed-size coordinate loops read best indexed

pub(crate) mod grid;
mod outlier;
mod voxel;

pub use outlier::{
    radius_outlier, statistical_outlier, OutlierResult, RadiusOutlierOptions, StatisticalOutlierOptions,
};
pub use voxel::{voxel_downsample, Downsampled, VoxelOptions};

use crate::cloud::{PointCloud, SpatialIndex};
use rayon::prelude::*;

/// The median distance from a point to its nearest other point, over a seeded sample of up to
/// `sample` points (all points when there are fewer). Coincident duplicates are skipped so that a
/// scan with repeated points still gives the spacing of distinct positions. `None` for fewer than
/// two distinct points.
pub fn estimate_spacing(cloud: &PointCloud, sample: usize) -> Option<f64> {
    grid::median_spacing(&cloud.positions, sample)
}

/// A k-d tree over the positions turned by a fixed generic rotation. Distances are unchanged, but
/// floors and walls are no longer perpendicular to the tree's split axes: the tree cycles its split
/// dimension, and an axis-aligned planar surface makes every query visit both sides of each split
/// across its thin direction (measured ~8× slower on a flat 1M-point cloud).
pub struct RotatedIndex {
    index: SpatialIndex,
}

const ROT: [[f64; 3]; 3] = rotation();

const fn rotation() -> [[f64; 3]; 3] {
    // The rotation by 60° about (1, 1, 1): it maps each coordinate axis (floor and ceiling normals,
    // axis-aligned wall normals) to a direction with no component above 2/3.
    const A: f64 = 2.0 / 3.0;
    const B: f64 = 1.0 / 3.0;
    [[A, -B, A], [A, A, -B], [-B, A, A]]
}

fn rotate(p: &[f64; 3]) -> [f64; 3] {
    [
        ROT[0][0] * p[0] + ROT[0][1] * p[1] + ROT[0][2] * p[2],
        ROT[1][0] * p[0] + ROT[1][1] * p[1] + ROT[1][2] * p[2],
        ROT[2][0] * p[0] + ROT[2][1] * p[1] + ROT[2][2] * p[2],
    ]
}

impl RotatedIndex {
    pub fn new(positions: &[[f64; 3]]) -> Self {
        let r: Vec<[f64; 3]> = positions.par_iter().map(rotate).collect();
        RotatedIndex {
            index: SpatialIndex::new(&r),
        }
    }

    /// The `k` nearest points as (index, distance), nearest first.
    pub fn nearest(&self, q: &[f64; 3], k: usize) -> Vec<(usize, f64)> {
        self.index.nearest(&rotate(q), k)
    }

    /// Indices of all points within `radius` of `q`.
    pub fn within(&self, q: &[f64; 3], radius: f64) -> Vec<usize> {
        self.index.within(&rotate(q), radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_a_regular_grid() {
        let mut pts = Vec::new();
        for i in 0..50 {
            for j in 0..50 {
                pts.push([i as f64 * 0.01, j as f64 * 0.01, 0.0]);
            }
        }
        let c = PointCloud::from_positions(pts);
        let s = estimate_spacing(&c, 1000).unwrap();
        assert!((s - 0.01).abs() < 1e-9, "{s}");
        assert!(estimate_spacing(&PointCloud::from_positions(vec![[0.0; 3]; 5]), 100).is_none());
        assert!(estimate_spacing(&PointCloud::from_positions(vec![[0.0; 3]]), 100).is_none());
        for i in 0..3 {
            let r = rotate(&ROT[i]);
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((r[j] - want).abs() < 1e-12, "rotation is not orthonormal: {r:?}");
            }
        }
    }
}
