//! Radius and statistical outlier removal.

use super::estimate_spacing;
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// Options of [`radius_outlier`].
#[derive(Debug, Clone, PartialEq)]
pub struct RadiusOutlierOptions {
    /// Search radius in metres; `None` derives it from the measured spacing
    /// (`radius_factor × spacing`, at least `min_radius`).
    pub radius: Option<f64>,
    /// Multiple of the median point spacing used when `radius` is `None`.
    pub radius_factor: f64,
    /// Lower bound of the derived radius (metres).
    pub min_radius: f64,
    /// A point needs at least this many *other* points within the radius to be kept. The paper calls a
    /// point that "does not have more than 2 adjacent points" noise, hence 3.
    pub min_neighbors: usize,
}

impl Default for RadiusOutlierOptions {
    fn default() -> Self {
        RadiusOutlierOptions {
            radius: None,
            radius_factor: 5.0,
            min_radius: 0.01,
            min_neighbors: 3,
        }
    }
}

/// Which points an outlier filter kept, and the parameters it used.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlierResult {
    /// One entry per input point: true = kept.
    pub keep: Vec<bool>,
    /// Number of points removed.
    pub removed: usize,
    /// The radius used (radius filter) or the distance threshold (statistical filter), metres.
    pub threshold: f64,
}

impl OutlierResult {
    /// Indices of the kept points.
    pub fn kept_indices(&self) -> Vec<usize> {
        self.keep
            .iter()
            .enumerate()
            .filter_map(|(i, &k)| k.then_some(i))
            .collect()
    }
}

/// Radius outlier removal: a point with fewer than `min_neighbors` other points within `radius` is
/// noise. The point itself is not counted (coincident duplicates are, being other points).
pub fn radius_outlier(cloud: &PointCloud, opts: &RadiusOutlierOptions) -> Result<OutlierResult> {
    const STAGE: &str = "radius_outlier";
    if cloud.len() < opts.min_neighbors + 1 {
        return Err(Error::stage(
            STAGE,
            format!(
                "the scan has {} points; a point needs {} neighbours to be kept",
                cloud.len(),
                opts.min_neighbors
            ),
        ));
    }
    let radius = match opts.radius {
        Some(r) if r.is_finite() && r > 0.0 => r,
        Some(r) => {
            return Err(Error::Invalid(format!(
                "radius outlier removal: radius {r} must be > 0"
            )))
        }
        None => {
            let s = estimate_spacing(cloud, 4000).ok_or_else(|| {
                Error::stage(
                    STAGE,
                    "all points are at the same position; there is no surface to clean",
                )
            })?;
            (opts.radius_factor * s).max(opts.min_radius)
        }
    };
    let index = cloud.index();
    let k = opts.min_neighbors + 1; // the query point is in the index
    let keep: Vec<bool> = cloud
        .positions
        .par_iter()
        .with_min_len(1024)
        .map(|p| index.has_at_least(p, radius, k))
        .collect();
    let removed = keep.iter().filter(|&&k| !k).count();
    Ok(OutlierResult {
        keep,
        removed,
        threshold: radius,
    })
}

/// Options of [`statistical_outlier`].
#[derive(Debug, Clone, PartialEq)]
pub struct StatisticalOutlierOptions {
    /// Neighbours per point for the mean distance.
    pub k: usize,
    /// Points whose mean neighbour distance exceeds `mean + std_ratio × std` are removed.
    pub std_ratio: f64,
}

impl Default for StatisticalOutlierOptions {
    fn default() -> Self {
        StatisticalOutlierOptions { k: 8, std_ratio: 2.5 }
    }
}

/// Statistical outlier removal over the mean distance to the `k` nearest other points.
pub fn statistical_outlier(cloud: &PointCloud, opts: &StatisticalOutlierOptions) -> Result<OutlierResult> {
    const STAGE: &str = "statistical_outlier";
    if opts.k == 0 {
        return Err(Error::Invalid(
            "statistical outlier removal: k must be at least 1".into(),
        ));
    }
    if cloud.len() < opts.k + 1 {
        return Err(Error::stage(
            STAGE,
            format!(
                "the scan has {} points, fewer than k + 1 = {}",
                cloud.len(),
                opts.k + 1
            ),
        ));
    }
    let index = cloud.index();
    let mean_d: Vec<f64> = cloud
        .positions
        .par_iter()
        .with_min_len(512)
        .map(|p| {
            let nn = index.nearest(p, opts.k + 1);
            // The nearest is the point itself (or a duplicate at distance 0): skip one.
            let s: f64 = nn.iter().skip(1).map(|&(_, d)| d).sum();
            s / (nn.len().saturating_sub(1).max(1)) as f64
        })
        .collect();
    let n = mean_d.len() as f64;
    let mean = mean_d.iter().sum::<f64>() / n;
    let var = mean_d.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n;
    let threshold = mean + opts.std_ratio * var.sqrt();
    let keep: Vec<bool> = mean_d.iter().map(|&d| d <= threshold).collect();
    let removed = keep.iter().filter(|&&k| !k).count();
    Ok(OutlierResult {
        keep,
        removed,
        threshold,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// A 1 m² plane at 1 cm spacing with noise, plus isolated outliers well away from it.
    fn plane_with_outliers() -> (PointCloud, usize) {
        let mut rng = Rng::new(3);
        let mut pts = Vec::new();
        for i in 0..100 {
            for j in 0..100 {
                pts.push([i as f64 * 0.01, j as f64 * 0.01, rng.gauss(0.0, 0.002)]);
            }
        }
        let n_plane = pts.len();
        for _ in 0..200 {
            pts.push([rng.range(-1.0, 2.0), rng.range(-1.0, 2.0), rng.range(0.3, 1.5)]);
        }
        (PointCloud::from_positions(pts), n_plane)
    }

    #[test]
    fn radius_filter_removes_isolated_points_only() {
        let (c, n_plane) = plane_with_outliers();
        let r = radius_outlier(&c, &RadiusOutlierOptions::default()).unwrap();
        let plane_kept = r.keep[..n_plane].iter().filter(|&&k| k).count();
        let out_kept = r.keep[n_plane..].iter().filter(|&&k| k).count();
        assert_eq!(plane_kept, n_plane, "plane points must all survive");
        assert!(out_kept <= 2, "{out_kept} outliers kept");
        assert!((r.threshold - 0.05).abs() < 0.01, "radius {}", r.threshold);
    }

    #[test]
    fn radius_filter_does_not_count_the_point_itself() {
        // Three points within 1 cm of each other: each has exactly 2 others.
        let c = PointCloud::from_positions(vec![[0.0, 0.0, 0.0], [0.005, 0.0, 0.0], [0.0, 0.005, 0.0]]);
        let two = RadiusOutlierOptions {
            radius: Some(0.01),
            min_neighbors: 2,
            ..Default::default()
        };
        assert!(radius_outlier(&c, &two).unwrap().keep.iter().all(|&k| k));
        let three = RadiusOutlierOptions {
            min_neighbors: 3,
            ..two.clone()
        };
        assert!(
            radius_outlier(&c, &three).is_err(),
            "3 points cannot have 3 neighbours each"
        );
        let mut c4 = c.clone();
        c4.positions.push([5.0, 5.0, 5.0]);
        let r = radius_outlier(&c4, &three).unwrap();
        assert!(r.keep.iter().all(|&k| !k));
    }

    #[test]
    fn degenerate_inputs_are_errors_not_panics() {
        let same = PointCloud::from_positions(vec![[1.0, 2.0, 3.0]; 50]);
        let e = radius_outlier(&same, &RadiusOutlierOptions::default()).unwrap_err();
        assert!(e.to_string().contains("radius_outlier"), "{e}");
        let two = PointCloud::from_positions(vec![[0.0; 3], [1.0; 3]]);
        assert!(radius_outlier(&two, &RadiusOutlierOptions::default()).is_err());
        let bad = RadiusOutlierOptions {
            radius: Some(-1.0),
            ..Default::default()
        };
        assert!(radius_outlier(&plane_with_outliers().0, &bad).is_err());
    }

    #[test]
    fn statistical_filter_removes_outliers() {
        let (c, n_plane) = plane_with_outliers();
        let r = statistical_outlier(&c, &StatisticalOutlierOptions::default()).unwrap();
        let plane_kept = r.keep[..n_plane].iter().filter(|&&k| k).count();
        let out_kept = r.keep[n_plane..].iter().filter(|&&k| k).count();
        assert!(plane_kept as f64 > 0.99 * n_plane as f64, "{plane_kept}");
        assert!(out_kept < 20, "{out_kept}");
    }
}
