//! `wellbim info`: what a point-cloud file holds, with a density estimate.

use super::{read, Format, ReadOptions, ScanInfo};
use crate::cloud::{Bounds, PointCloud};
use crate::error::{Error, Result};
use crate::rng::Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// How dense a cloud is, estimated on a seeded random subsample with the k-d tree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Density {
    /// Points in the subsample.
    pub sample: usize,
    /// Median distance from a point to its nearest neighbour (metres).
    pub median_spacing: f64,
    /// Median points per square metre of scanned surface: neighbours within `radius`, divided by
    /// the disc area π·radius² (the surface is locally a plane at that scale).
    pub points_per_m2: f64,
    /// The radius used for `points_per_m2`: four median spacings.
    pub radius: f64,
}

/// The summary of a file.
#[derive(Debug, Clone, Serialize)]
pub struct Info {
    pub path: PathBuf,
    pub format: Format,
    pub file_bytes: u64,
    pub points: usize,
    pub bounds: Option<Bounds>,
    /// Per-point attributes present (`x y z`, `intensity`, `red green blue`, `scan_id`, extras).
    pub attributes: Vec<String>,
    /// E57 scans with their point counts and poses.
    pub scans: Vec<ScanInfo>,
    /// Format-specific header facts (version, scale/offset, encoding, ...).
    pub header: serde_json::Map<String, serde_json::Value>,
    /// `None` for fewer than two points or when all points coincide.
    pub density: Option<Density>,
}

/// Points in the density subsample.
pub const DENSITY_SAMPLE: usize = 2000;

/// Estimates point spacing and areal density from a seeded subsample of at most `sample` points.
pub fn density(cloud: &PointCloud, sample: usize, seed: u64) -> Option<Density> {
    let n = cloud.len();
    if n < 2 || sample == 0 {
        return None;
    }
    let picks: Vec<usize> = if n <= sample {
        (0..n).collect()
    } else {
        let mut rng = Rng::new(seed);
        (0..sample).map(|_| rng.below(n)).collect()
    };
    let index = cloud.index();
    let mut nn: Vec<f64> = picks
        .par_iter()
        .filter_map(|&i| index.nearest(&cloud.positions[i], 2).get(1).map(|&(_, d)| d))
        .collect();
    if nn.is_empty() {
        return None;
    }
    let median_spacing = median(&mut nn);
    if median_spacing <= 0.0 || !median_spacing.is_finite() {
        return None;
    }
    let radius = 4.0 * median_spacing;
    let area = std::f64::consts::PI * radius * radius;
    let mut per: Vec<f64> = picks
        .par_iter()
        .map(|&i| index.count_within(&cloud.positions[i], radius) as f64 / area)
        .collect();
    let points_per_m2 = median(&mut per);
    Some(Density {
        sample: picks.len(),
        median_spacing,
        points_per_m2,
        radius,
    })
}

fn median(v: &mut [f64]) -> f64 {
    let m = v.len() / 2;
    let (_, x, _) = v.select_nth_unstable_by(m, |a, b| a.total_cmp(b));
    *x
}

/// Reads a file and summarises it.
pub fn info(path: &Path, opts: &ReadOptions) -> Result<Info> {
    let scan = read(path, opts)?;
    let file_bytes = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    let cloud = &scan.cloud;
    Ok(Info {
        path: path.to_path_buf(),
        format: scan.meta.format,
        file_bytes,
        points: cloud.len(),
        bounds: cloud.bounds(),
        attributes: cloud.attribute_names(),
        scans: scan.meta.scans.clone(),
        header: scan.meta.header.clone(),
        density: density(cloud, DENSITY_SAMPLE, 0x05ee_d1f0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_of_a_regular_grid() {
        // 1 cm grid on a plane: spacing 0.01 m, 10 000 points per m².
        let mut pts = Vec::new();
        for i in 0..200 {
            for j in 0..200 {
                pts.push([i as f64 * 0.01, j as f64 * 0.01, 0.5]);
            }
        }
        let c = PointCloud::from_positions(pts);
        let d = density(&c, 500, 1).unwrap();
        assert!((d.median_spacing - 0.01).abs() < 1e-9, "{d:?}");
        assert!((d.points_per_m2 - 10_000.0).abs() < 1_000.0, "{d:?}");
        assert!(density(&PointCloud::from_positions(vec![[0.0; 3]]), 10, 1).is_none());
    }
}
