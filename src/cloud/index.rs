//! A k-d tree (kiddo) over f64 positions with the queries the stages need.

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use std::num::NonZero;

/// A static 3-D k-d tree over a slice of positions; items are indices into that slice.
pub struct SpatialIndex {
    tree: ImmutableKdTree<f64, u32, 3, 32>,
    len: usize,
}

impl std::fmt::Debug for SpatialIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SpatialIndex({} points)", self.len)
    }
}

impl SpatialIndex {
    /// Builds the tree. Positions must be finite (readers reject NaN/inf). At most u32::MAX points.
    pub fn new(positions: &[[f64; 3]]) -> Self {
        assert!(
            positions.len() <= u32::MAX as usize,
            "too many points for one index"
        );
        SpatialIndex {
            tree: ImmutableKdTree::new_from_slice(positions),
            len: positions.len(),
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Indices of all points within `radius` of `q` (inclusive), unsorted, the query point included
    /// when it is in the set.
    pub fn within(&self, q: &[f64; 3], radius: f64) -> Vec<usize> {
        if self.len == 0 {
            return Vec::new();
        }
        self.tree
            .within_unsorted::<SquaredEuclidean>(q, radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }

    /// How many points lie within `radius` of `q` (inclusive), the query point included.
    pub fn count_within(&self, q: &[f64; 3], radius: f64) -> usize {
        if self.len == 0 {
            return 0;
        }
        self.tree
            .within_unsorted::<SquaredEuclidean>(q, radius * radius)
            .len()
    }

    /// True when at least `k` points lie within `radius` of `q` (the query point included), without
    /// collecting more than `k` of them: the cheap test for radius outlier removal.
    pub fn has_at_least(&self, q: &[f64; 3], radius: f64, k: usize) -> bool {
        let Some(k1) = NonZero::new(k) else {
            return true;
        };
        if self.len < k {
            return false;
        }
        self.tree
            .nearest_n_within::<SquaredEuclidean>(q, radius * radius, k1, false)
            .len()
            >= k
    }

    /// The `k` nearest points as (index, distance), nearest first.
    pub fn nearest(&self, q: &[f64; 3], k: usize) -> Vec<(usize, f64)> {
        let Some(k) = NonZero::new(k.min(self.len)) else {
            return Vec::new();
        };
        self.tree
            .nearest_n::<SquaredEuclidean>(q, k)
            .into_iter()
            .map(|n| (n.item as usize, n.distance.sqrt()))
            .collect()
    }

    /// The nearest point as (index, distance), `None` for an empty index.
    pub fn nearest_one(&self, q: &[f64; 3]) -> Option<(usize, f64)> {
        if self.len == 0 {
            return None;
        }
        let n = self.tree.nearest_one::<SquaredEuclidean>(q);
        Some((n.item as usize, n.distance.sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_match_brute_force() {
        let pts: Vec<[f64; 3]> = (0..500)
            .map(|i| {
                let t = i as f64;
                [(t * 0.37).sin() * 3.0, (t * 0.11).cos() * 2.0, (t * 0.07).sin()]
            })
            .collect();
        let idx = SpatialIndex::new(&pts);
        let q = [0.1, 0.2, 0.0];
        let mut got = idx.within(&q, 0.8);
        got.sort();
        let want: Vec<usize> = (0..pts.len())
            .filter(|&i| {
                let d: f64 = (0..3).map(|k| (pts[i][k] - q[k]).powi(2)).sum();
                d <= 0.64
            })
            .collect();
        assert_eq!(got, want);
        assert_eq!(idx.count_within(&q, 0.8), want.len());
        assert!(idx.has_at_least(&q, 0.8, want.len()));
        assert!(!idx.has_at_least(&q, 0.8, want.len() + 1));
        let nn = idx.nearest(&q, 5);
        assert_eq!(nn.len(), 5);
        assert!(nn.windows(2).all(|w| w[0].1 <= w[1].1));
        assert_eq!(idx.nearest_one(&q).unwrap().0, nn[0].0);
        let dup = SpatialIndex::new(&vec![[1.0, 1.0, 1.0]; 1000]);
        assert_eq!(dup.count_within(&[1.0, 1.0, 1.0], 0.0), 1000);
    }
}
