//! Preprocessing: voxel downsampling (the cost of everything after it is then bounded by the surface
//! area, not by the scan's density) and per-point normals by k-nearest-neighbour PCA.

use super::geom::*;
use crate::cloud::SpatialIndex;
use rayon::prelude::*;

/// Groups points into cubic voxels of edge `size`. Returns, per occupied voxel, the indices of its
/// points (in input order), voxels in a deterministic order.
pub fn voxel_groups(points: &[V3], size: f64) -> Vec<Vec<usize>> {
    if points.is_empty() || size.is_nan() || size <= 0.0 {
        return Vec::new();
    }
    let b = match crate::Bounds::of(points) {
        Some(b) => b,
        None => return Vec::new(),
    };
    let key = |p: &V3| -> u64 {
        let k = |a: usize| (((p[a] - b.min[a]) / size).floor().max(0.0) as u64).min((1 << 21) - 1);
        (k(0) << 42) | (k(1) << 21) | k(2)
    };
    let mut keyed: Vec<(u64, usize)> = points.par_iter().enumerate().map(|(i, p)| (key(p), i)).collect();
    keyed.par_sort_unstable();
    let mut groups = Vec::new();
    let mut cur: Vec<usize> = Vec::new();
    let mut cur_key = u64::MAX;
    for (k, i) in keyed {
        if k != cur_key && !cur.is_empty() {
            groups.push(std::mem::take(&mut cur));
        }
        cur_key = k;
        cur.push(i);
    }
    if !cur.is_empty() {
        groups.push(cur);
    }
    groups
}

/// Voxel-grid downsampling to the centroid of each occupied voxel.
pub fn voxel_centroids(points: &[V3], size: f64) -> Vec<V3> {
    voxel_groups(points, size)
        .par_iter()
        .map(|g| {
            let mut s = [0.0; 3];
            for &i in g {
                s = add(s, points[i]);
            }
            scale(s, 1.0 / g.len() as f64)
        })
        .collect()
}

/// One representative per voxel: the member closest to the voxel's centroid.
pub fn voxel_representatives(points: &[V3], size: f64) -> Vec<usize> {
    voxel_groups(points, size)
        .par_iter()
        .map(|g| {
            let mut s = [0.0; 3];
            for &i in g {
                s = add(s, points[i]);
            }
            let c = scale(s, 1.0 / g.len() as f64);
            *g.iter()
                .min_by(|&&a, &&b| dist2(points[a], c).total_cmp(&dist2(points[b], c)))
                .unwrap_or(&g[0])
        })
        .collect()
}

/// Median distance to the nearest neighbour over a deterministic subsample (at most 2000 points).
pub fn measure_spacing(points: &[V3], index: &SpatialIndex) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let step = (points.len() / 2000).max(1);
    let picks: Vec<usize> = (0..points.len()).step_by(step).collect();
    let mut d: Vec<f64> = picks
        .par_iter()
        .filter_map(|&i| index.nearest(&points[i], 2).get(1).map(|n| n.1))
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let m = d.len() / 2;
    d.select_nth_unstable_by(m, f64::total_cmp);
    d[m]
}

/// Quantiles `qs` (each in [0, 1]: the value at sorted position ⌊q n⌋) of the distance to the
/// `k`-th nearest neighbour over a deterministic subsample (≤ 2000 points); zeros when there are
/// no more than `k` points.
pub fn kth_neighbour_quantiles(points: &[V3], index: &SpatialIndex, k: usize, qs: &[f64]) -> Vec<f64> {
    if points.len() <= k {
        return vec![0.0; qs.len()];
    }
    let step = (points.len() / 2000).max(1);
    let picks: Vec<usize> = (0..points.len()).step_by(step).collect();
    let mut d: Vec<f64> = picks
        .par_iter()
        .filter_map(|&i| index.nearest(&points[i], k + 1).last().map(|n| n.1))
        .collect();
    if d.is_empty() {
        return vec![0.0; qs.len()];
    }
    d.sort_unstable_by(f64::total_cmp);
    qs.iter()
        .map(|q| d[((q.clamp(0.0, 1.0) * d.len() as f64) as usize).min(d.len() - 1)])
        .collect()
}

/// Per-point unit normal (unoriented) and local thickness (RMS distance of the neighbours to their
/// best-fit plane) from the `k` nearest neighbours.
pub fn normals(points: &[V3], index: &SpatialIndex, k: usize) -> Vec<(V3, f64)> {
    points
        .par_iter()
        .map(|p| {
            let nb = index.nearest(p, k);
            if nb.len() < 4 {
                return ([0.0, 0.0, 0.0], f64::INFINITY);
            }
            let mut cov = Cov::default();
            for (j, _) in &nb {
                cov.add(sub(points[*j], *p), 1.0);
            }
            let (vals, vecs) = sym_eigen(cov.central());
            (vecs[2], vals[2].max(0.0).sqrt())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxels_and_normals() {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                pts.push([i as f64 * 0.01, j as f64 * 0.01, 0.5]);
            }
        }
        let c = voxel_centroids(&pts, 0.02);
        assert_eq!(c.len(), 400);
        let reps = voxel_representatives(&pts, 0.1);
        assert_eq!(reps.len(), 16);
        let idx = SpatialIndex::new(&pts);
        assert!((measure_spacing(&pts, &idx) - 0.01).abs() < 1e-9);
        let n = normals(&pts, &idx, 10);
        assert!(n.iter().all(|(n, t)| n[2].abs() > 0.999 && *t < 1e-9));
    }
}
