//! Voxel (octree-leaf) downsampling: one centroid per occupied cubic leaf.

use super::estimate_spacing;
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// Options of [`voxel_downsample`].
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelOptions {
    /// Leaf edge length in metres; `None` derives it from the measured spacing
    /// (`leaf_factor × spacing`, clamped to `[min_leaf, max_leaf]`).
    pub leaf: Option<f64>,
    pub leaf_factor: f64,
    pub min_leaf: f64,
    pub max_leaf: f64,
}

impl Default for VoxelOptions {
    fn default() -> Self {
        VoxelOptions {
            leaf: None,
            leaf_factor: 1.5,
            min_leaf: 0.01,
            max_leaf: 0.04,
        }
    }
}

/// The downsampled cloud and the way back to the input points.
#[derive(Debug)]
pub struct Downsampled {
    /// One point per occupied leaf: the centroid of the input points in it.
    pub cloud: PointCloud,
    /// The leaf edge length used (metres).
    pub leaf: f64,
    /// For every input point, the index of its leaf (= its point in `cloud`).
    pub leaf_of: Vec<u32>,
    /// Input points of leaf `l`: `members[offsets[l]..offsets[l + 1]]`.
    pub offsets: Vec<u32>,
    pub members: Vec<u32>,
}

impl Downsampled {
    /// The input points that were merged into leaf `l`.
    pub fn members_of(&self, l: usize) -> &[u32] {
        &self.members[self.offsets[l] as usize..self.offsets[l + 1] as usize]
    }

    /// Number of input points in leaf `l`.
    pub fn count(&self, l: usize) -> usize {
        (self.offsets[l + 1] - self.offsets[l]) as usize
    }
}

const BITS: u32 = 21;
const MAX_CELLS: i64 = 1 << BITS;

/// Downsamples to one centroid per occupied leaf of a regular grid anchored at the cloud's minimum
/// corner (the leaves of an octree of that leaf size). Leaves are ordered by their grid key, so the
/// result does not depend on the input order or the thread count.
pub fn voxel_downsample(cloud: &PointCloud, opts: &VoxelOptions) -> Result<Downsampled> {
    const STAGE: &str = "voxel_downsample";
    let bounds = cloud
        .bounds()
        .ok_or_else(|| Error::stage(STAGE, "the cloud is empty"))?;
    if cloud.len() > u32::MAX as usize {
        return Err(Error::stage(STAGE, "more than 4 billion points"));
    }
    let leaf = match opts.leaf {
        Some(l) if l.is_finite() && l > 0.0 => l,
        Some(l) => {
            return Err(Error::Invalid(format!(
                "voxel downsampling: leaf size {l} must be > 0"
            )))
        }
        None => {
            let s = estimate_spacing(cloud, 4000)
                .ok_or_else(|| Error::stage(STAGE, "all points are at the same position"))?;
            (opts.leaf_factor * s).clamp(opts.min_leaf, opts.max_leaf)
        }
    };
    let size = bounds.size();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        if (size[k] / leaf).ceil() as i64 >= MAX_CELLS {
            return Err(Error::stage(
                STAGE,
                format!(
                    "the scan spans {:.1} m in {axis}: too many {leaf} m leaves; use a larger leaf",
                    size[k]
                ),
            ));
        }
    }
    let min = bounds.min;
    let inv = 1.0 / leaf;
    let key_of = |p: &[f64; 3]| -> u64 {
        let mut key = 0u64;
        for k in 0..3 {
            let c = (((p[k] - min[k]) * inv).floor() as i64).clamp(0, MAX_CELLS - 1) as u64;
            key = (key << BITS) | c;
        }
        key
    };
    let sorted = super::grid::sort_by_key(cloud.positions.par_iter().map(key_of).collect());

    // Run boundaries of equal keys.
    let mut offsets: Vec<u32> = Vec::with_capacity(cloud.len() / 4 + 1);
    for (j, t) in sorted.iter().enumerate() {
        if j == 0 || t.0 != sorted[j - 1].0 {
            offsets.push(j as u32);
        }
    }
    offsets.push(sorted.len() as u32);
    let n_leaves = offsets.len() - 1;
    let order: Vec<u32> = sorted.par_iter().map(|t| t.1).collect();
    drop(sorted);

    let positions: Vec<[f64; 3]> = (0..n_leaves)
        .into_par_iter()
        .map(|l| {
            let m = &order[offsets[l] as usize..offsets[l + 1] as usize];
            // Centroid relative to the first member, for precision far from the origin.
            let o = cloud.positions[m[0] as usize];
            let mut s = [0.0; 3];
            for &i in m {
                let p = cloud.positions[i as usize];
                for k in 0..3 {
                    s[k] += p[k] - o[k];
                }
            }
            let n = m.len() as f64;
            [o[0] + s[0] / n, o[1] + s[1] / n, o[2] + s[2] / n]
        })
        .collect();

    let mut leaf_of = vec![0u32; cloud.len()];
    for l in 0..n_leaves {
        for &i in &order[offsets[l] as usize..offsets[l + 1] as usize] {
            leaf_of[i as usize] = l as u32;
        }
    }
    Ok(Downsampled {
        cloud: PointCloud::from_positions(positions),
        leaf,
        leaf_of,
        offsets,
        members: order,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn centroids_and_map_back() {
        let mut rng = Rng::new(11);
        let pts: Vec<[f64; 3]> = (0..20_000)
            .map(|_| [rng.range(0.0, 1.0), rng.range(0.0, 1.0), rng.range(0.0, 0.05)])
            .collect();
        let c = PointCloud::from_positions(pts.clone());
        let d = voxel_downsample(
            &c,
            &VoxelOptions {
                leaf: Some(0.1),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(d.cloud.len(), 100);
        let mut total = 0;
        for l in 0..d.cloud.len() {
            let m = d.members_of(l);
            total += m.len();
            let mut s = [0.0; 3];
            for &i in m {
                assert_eq!(d.leaf_of[i as usize] as usize, l);
                for k in 0..3 {
                    s[k] += pts[i as usize][k];
                }
            }
            for k in 0..3 {
                assert!((s[k] / m.len() as f64 - d.cloud.positions[l][k]).abs() < 1e-12);
            }
            // Every member lies in the leaf cube of its centroid's cell.
            let b = c.bounds().unwrap().min;
            let cell = |p: &[f64; 3]| (((p[0] - b[0]) / 0.1).floor(), ((p[1] - b[1]) / 0.1).floor());
            assert!(m
                .iter()
                .all(|&i| cell(&pts[i as usize]) == cell(&pts[m[0] as usize])));
        }
        assert_eq!(total, pts.len());
    }

    #[test]
    fn default_leaf_follows_density() {
        let mut pts = Vec::new();
        for i in 0..200 {
            for j in 0..200 {
                pts.push([i as f64 * 0.005, j as f64 * 0.005, 0.0]);
            }
        }
        let d = voxel_downsample(&PointCloud::from_positions(pts), &VoxelOptions::default()).unwrap();
        assert!((d.leaf - 0.01).abs() < 1e-9, "{}", d.leaf); // 1.5 × 5 mm, clamped up to 1 cm
        assert!(d.cloud.len() >= 100 * 100 && d.cloud.len() <= 101 * 101);
    }

    #[test]
    fn bad_inputs() {
        assert!(voxel_downsample(&PointCloud::new(), &VoxelOptions::default()).is_err());
        let same = PointCloud::from_positions(vec![[1.0; 3]; 10]);
        assert!(voxel_downsample(&same, &VoxelOptions::default()).is_err());
        let d = voxel_downsample(
            &same,
            &VoxelOptions {
                leaf: Some(0.01),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(d.cloud.len(), 1);
        let far = PointCloud::from_positions(vec![[0.0; 3], [1e6, 0.0, 0.0]]);
        assert!(voxel_downsample(
            &far,
            &VoxelOptions {
                leaf: Some(0.01),
                ..Default::default()
            }
        )
        .is_err());
    }
}
