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

mod outlier;
mod voxel;

pub use outlier::{
    radius_outlier, statistical_outlier, OutlierResult, RadiusOutlierOptions, StatisticalOutlierOptions,
};
pub use voxel::{voxel_downsample, Downsampled, VoxelOptions};

use crate::cloud::PointCloud;
use crate::rng::Rng;
use rayon::prelude::*;

/// The median distance from a point to its nearest other point, over a seeded sample of up to
/// `sample` points (all points when there are fewer). Coincident duplicates are skipped so that a
/// scan with repeated points still gives the spacing of distinct positions. `None` for fewer than
/// two distinct points.
pub fn estimate_spacing(cloud: &PointCloud, sample: usize) -> Option<f64> {
    let n = cloud.len();
    if n < 2 {
        return None;
    }
    let index = cloud.index();
    let picks: Vec<usize> = if n <= sample {
        (0..n).collect()
    } else {
        let mut rng = Rng::new(0x5ACE);
        (0..sample).map(|_| rng.below(n)).collect()
    };
    let mut d: Vec<f64> = picks
        .par_iter()
        .filter_map(|&i| {
            // Ask for a few neighbours so that exact duplicates do not hide the real spacing.
            index
                .nearest(&cloud.positions[i], 6)
                .into_iter()
                .map(|(_, d)| d)
                .find(|&d| d > 1e-9)
        })
        .collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    d.select_nth_unstable_by(mid, f64::total_cmp);
    Some(d[mid])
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
    }
}
