//! A sorted uniform grid for fixed-radius neighbour queries.
//!
//! Points are sorted by a packed cell key whose lowest bits are the z cell, so all points of a
//! vertical run of cells `(ix, iy, iz0..=iz1)` form one contiguous slice: a neighbourhood is found by
//! two binary searches per column of cells. Radius outlier removal and spacing estimation use this
//! instead of the k-d tree: they ask about a fixed radius, can stop at the k-th neighbour, and are
//! immune to the k-d tree's slow case (cyclic splits on axis-aligned planar surfaces — floors and
//! walls are exactly that).

use rayon::prelude::*;
use std::borrow::Cow;

const BITS: u32 = 21;
const MAX_CELLS: i64 = 1 << BITS;
const MASK: u64 = (1 << BITS) - 1;

pub(crate) struct PointGrid {
    pub cell: f64,
    origin: [f64; 3],
    /// Distinct cell keys, ascending.
    keys: Vec<u64>,
    /// `starts[c]..starts[c + 1]` are the sorted points of cell `keys[c]`.
    starts: Vec<u32>,
    /// Input index of each sorted point.
    pub order: Vec<u32>,
    /// Positions in sorted order.
    pub pos: Vec<[f64; 3]>,
}

impl PointGrid {
    /// `None` when the grid would need more than 2^21 cells along an axis (cell too small for the
    /// extent) or there are no points.
    pub fn new(positions: &[[f64; 3]], cell: f64) -> Option<PointGrid> {
        if positions.is_empty() || cell.is_nan() || cell <= 0.0 || positions.len() > u32::MAX as usize {
            return None;
        }
        let mut lo = positions[0];
        let mut hi = positions[0];
        for p in positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        for k in 0..3 {
            if ((hi[k] - lo[k]) / cell).ceil() as i64 + 4 >= MAX_CELLS {
                return None;
            }
        }
        // Two cells of margin so that neighbour offsets never underflow.
        let origin = [lo[0] - 2.0 * cell, lo[1] - 2.0 * cell, lo[2] - 2.0 * cell];
        let inv = 1.0 / cell;
        let key_of = |p: &[f64; 3]| -> u64 {
            let c = |k: usize| (((p[k] - origin[k]) * inv).floor() as i64).clamp(0, MAX_CELLS - 1) as u64;
            (c(0) << (2 * BITS)) | (c(1) << BITS) | c(2)
        };
        let tagged = sort_by_key(positions.par_iter().map(key_of).collect());
        let mut keys = Vec::new();
        let mut starts = Vec::new();
        for (j, t) in tagged.iter().enumerate() {
            if j == 0 || t.0 != tagged[j - 1].0 {
                keys.push(t.0);
                starts.push(j as u32);
            }
        }
        starts.push(tagged.len() as u32);
        let order: Vec<u32> = tagged.iter().map(|t| t.1).collect();
        let pos: Vec<[f64; 3]> = order.par_iter().map(|&i| positions[i as usize]).collect();
        Some(PointGrid {
            cell,
            origin,
            keys,
            starts,
            order,
            pos,
        })
    }

    pub fn cells(&self) -> usize {
        self.keys.len()
    }

    /// Sorted-point range of cell number `c`.
    pub fn cell_points(&self, c: usize) -> std::ops::Range<usize> {
        self.starts[c] as usize..self.starts[c + 1] as usize
    }

    pub fn decode(&self, c: usize) -> [i64; 3] {
        let k = self.keys[c];
        [
            (k >> (2 * BITS)) as i64,
            ((k >> BITS) & MASK) as i64,
            (k & MASK) as i64,
        ]
    }

    pub fn cell_coords(&self, p: &[f64; 3]) -> [i64; 3] {
        let c = |k: usize| ((p[k] - self.origin[k]) / self.cell).floor() as i64;
        [c(0), c(1), c(2)]
    }

    /// Sorted-point range of the cells `(ix, iy, iz0..=iz1)` (contiguous by construction).
    pub fn column(&self, ix: i64, iy: i64, iz0: i64, iz1: i64) -> std::ops::Range<usize> {
        if ix < 0 || iy < 0 || ix >= MAX_CELLS || iy >= MAX_CELLS {
            return 0..0;
        }
        let iz0 = iz0.clamp(0, MAX_CELLS - 1) as u64;
        let iz1 = iz1.clamp(0, MAX_CELLS - 1) as u64;
        let base = ((ix as u64) << (2 * BITS)) | ((iy as u64) << BITS);
        let a = self.keys.partition_point(|&k| k < base | iz0);
        let b = self.keys.partition_point(|&k| k <= base | iz1);
        self.starts[a] as usize..self.starts[b] as usize
    }

    /// Sorted-point ranges of the (2·reach + 1)² columns around cell `c`, its own column first.
    pub fn neighbourhood(&self, c: [i64; 3], reach: i64, out: &mut Vec<std::ops::Range<usize>>) {
        out.clear();
        out.push(self.column(c[0], c[1], c[2] - reach, c[2] + reach));
        for dx in -reach..=reach {
            for dy in -reach..=reach {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let r = self.column(c[0] + dx, c[1] + dy, c[2] - reach, c[2] + reach);
                if !r.is_empty() {
                    out.push(r);
                }
            }
        }
    }
}

/// `(key, index)` for every key, sorted by key and, for equal keys, by index (the order
/// `par_sort_unstable` of the pairs gives), in linear time plus small sorts. Keys are cell keys packed
/// as three 21-bit fields (x high, z low), as [`PointGrid`] and voxel downsampling build them. One
/// counting pass distributes the pairs into buckets by the high bits of the *compacted* key (each
/// field minus its minimum, packed with just the bits its range needs — an order-preserving map, so
/// the buckets are slabs in x, y and z however small the cloud is against the 2^21-cell key space);
/// it is stable, so indices stay ascending within a bucket; then the buckets — a few dozen pairs each
/// on average — are sorted in parallel. A comparison sort of 10M pairs was half the CPU time of a
/// 10M-point reconstruction.
pub(crate) fn sort_by_key(keys: Vec<u64>) -> Vec<(u64, u32)> {
    let n = keys.len();
    assert!(n <= u32::MAX as usize, "too many points for one grid");
    if n < 1 << 14 {
        let mut t: Vec<(u64, u32)> = keys.into_iter().enumerate().map(|(i, k)| (k, i as u32)).collect();
        t.sort_unstable();
        return t;
    }
    let field = |k: u64, f: u32| (k >> (BITS * (2 - f))) & MASK;
    let none = || ([u64::MAX; 3], [0u64; 3]);
    let (lo, hi) = keys
        .par_iter()
        .fold(none, |(mut lo, mut hi), &k| {
            for f in 0..3 {
                lo[f] = lo[f].min(field(k, f as u32));
                hi[f] = hi[f].max(field(k, f as u32));
            }
            (lo, hi)
        })
        .reduce(none, |mut x, y| {
            for f in 0..3 {
                x.0[f] = x.0[f].min(y.0[f]);
                x.1[f] = x.1[f].max(y.1[f]);
            }
            x
        });
    let width: Vec<u32> = (0..3).map(|f| 64 - (hi[f] - lo[f]).leading_zeros()).collect();
    let compact = |k: u64| -> u64 {
        ((field(k, 0) - lo[0]) << (width[1] + width[2]))
            | ((field(k, 1) - lo[1]) << width[2])
            | (field(k, 2) - lo[2])
    };
    let range_bits = width[0] + width[1] + width[2];
    // About 64 pairs per bucket, between 2^8 and 2^20 buckets.
    let bucket_bits = (usize::BITS - n.leading_zeros()).saturating_sub(6).clamp(8, 20);
    let shift = range_bits.saturating_sub(bucket_bits);
    let n_buckets = (compact((hi[0] << (2 * BITS)) | (hi[1] << BITS) | hi[2]) >> shift) as usize + 1;
    let bucket = |k: u64| (compact(k) >> shift) as usize;
    // Histograms per chunk in parallel, summed in chunk order.
    let chunk = n.div_ceil(rayon::current_num_threads().max(1) * 4).max(1 << 16);
    let hists: Vec<Vec<u32>> = keys
        .par_chunks(chunk)
        .map(|c| {
            let mut h = vec![0u32; n_buckets];
            for &k in c {
                h[bucket(k)] += 1;
            }
            h
        })
        .collect();
    let mut start = vec![0u32; n_buckets + 1];
    for h in &hists {
        for (b, &c) in h.iter().enumerate() {
            start[b + 1] += c;
        }
    }
    for b in 0..n_buckets {
        start[b + 1] += start[b];
    }
    drop(hists);
    let mut next = start.clone();
    let mut out = vec![(0u64, 0u32); n];
    for (i, &k) in keys.iter().enumerate() {
        let b = bucket(k);
        out[next[b] as usize] = (k, i as u32);
        next[b] += 1;
    }
    drop(keys);
    out.par_chunk_by_mut(|a, b| bucket(a.0) == bucket(b.0))
        .for_each(|c| {
            if c.len() > 1 {
                c.sort_unstable();
            }
        });
    out
}

fn d2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

/// For every input point: does it have at least `k` other points within `radius`? Cells have edge
/// `radius / √3`, so points sharing a cell are always neighbours (the fast path for dense surfaces).
pub(crate) fn has_k_neighbours(positions: &[[f64; 3]], radius: f64, k: usize) -> Option<Vec<bool>> {
    let grid = PointGrid::new(positions, radius / 3f64.sqrt())?;
    let r2 = radius * radius;
    // Cells with more than k points keep all of them (the common case on dense surfaces): only the
    // other cells produce a result, so the fast path allocates nothing.
    let mut keep_sorted = vec![true; grid.pos.len()];
    // Work per cell, in parallel. Columns are looked up ring by ring (own column, the 8 around it,
    // the 16 around those) and only while some point of the cell still lacks neighbours.
    let per_cell: Vec<(usize, Vec<bool>)> = (0..grid.cells())
        .into_par_iter()
        .with_min_len(64)
        .filter(|&c| grid.cell_points(c).len() <= k)
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ranges, counts): &mut (Vec<std::ops::Range<usize>>, Vec<usize>), c| {
                let own = grid.cell_points(c);
                let cc = grid.decode(c);
                counts.clear();
                counts.resize(own.len(), 0);
                for ring in 0..=2i64 {
                    ranges.clear();
                    for dx in -ring..=ring {
                        for dy in -ring..=ring {
                            if dx.abs().max(dy.abs()) != ring {
                                continue;
                            }
                            let r = grid.column(cc[0] + dx, cc[1] + dy, cc[2] - 2, cc[2] + 2);
                            if !r.is_empty() {
                                ranges.push(r);
                            }
                        }
                    }
                    let mut all = true;
                    for (o, i) in own.clone().enumerate() {
                        if counts[o] >= k {
                            continue;
                        }
                        let p = &grid.pos[i];
                        'search: for r in ranges.iter() {
                            for j in r.clone() {
                                if j != i && d2(p, &grid.pos[j]) <= r2 {
                                    counts[o] += 1;
                                    if counts[o] >= k {
                                        break 'search;
                                    }
                                }
                            }
                        }
                        all &= counts[o] >= k;
                    }
                    if all {
                        break;
                    }
                }
                (own.start, counts.iter().map(|&n| n >= k).collect())
            },
        )
        .collect();
    for (start, flags) in per_cell {
        keep_sorted[start..start + flags.len()].copy_from_slice(&flags);
    }
    let mut keep = vec![false; positions.len()];
    for (j, &i) in grid.order.iter().enumerate() {
        keep[i as usize] = keep_sorted[j];
    }
    Some(keep)
}

/// A hasher for cell keys (already well spread integers): one multiply, no SipHash.
#[derive(Default)]
struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(self.0 ^ u64::from(b));
        }
    }
    fn write_u64(&mut self, k: u64) {
        self.0 = (k ^ (k >> 31)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

type KeySet = std::collections::HashSet<u64, std::hash::BuildHasherDefault<KeyHasher>>;

/// The positions lying in the 3×3×3 blocks of cells (edge `cell`, anchored at `lo`) around the
/// points `picks`; `None` when the extent needs more than 2^21 cells along an axis.
fn near_cells<'a>(
    positions: &'a [[f64; 3]],
    picks: &[usize],
    lo: [f64; 3],
    hi: [f64; 3],
    cell: f64,
) -> Option<Cow<'a, [[f64; 3]]>> {
    for k in 0..3 {
        if cell.is_nan() || cell <= 0.0 || ((hi[k] - lo[k]) / cell).ceil() as i64 + 4 >= MAX_CELLS {
            return None;
        }
    }
    let inv = 1.0 / cell;
    // +1 so that the block around cell 0 has no negative coordinate.
    let coords = |p: &[f64; 3]| -> [u64; 3] {
        let c = |k: usize| (((p[k] - lo[k]) * inv).floor() as i64 + 1).clamp(0, MAX_CELLS - 1) as u64;
        [c(0), c(1), c(2)]
    };
    let pack = |c: [u64; 3]| (c[0] << (2 * BITS)) | (c[1] << BITS) | c[2];
    if picks.len() * 27 >= positions.len() / 2 {
        // A small cloud: the blocks would hold most of it anyway.
        return Some(Cow::Borrowed(positions));
    }
    let mut set = KeySet::default();
    for &i in picks {
        let c = coords(&positions[i]);
        for dx in 0..3 {
            for dy in 0..3 {
                for dz in 0..3 {
                    set.insert(pack([c[0] + dx - 1, c[1] + dy - 1, c[2] + dz - 1]));
                }
            }
        }
    }
    if set.len() as f64 > 0.5 * positions.len() as f64 {
        return Some(Cow::Borrowed(positions));
    }
    Some(Cow::Owned(
        positions
            .par_iter()
            .with_min_len(4096)
            .filter(|p| set.contains(&pack(coords(p))))
            .copied()
            .collect(),
    ))
}

/// Median distance to the nearest non-coincident other point over a seeded sample (grid search).
pub(crate) fn median_spacing(positions: &[[f64; 3]], sample: usize) -> Option<f64> {
    let n = positions.len();
    if n < 2 {
        return None;
    }
    let mut lo = positions[0];
    let mut hi = positions[0];
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let ext: Vec<f64> = (0..3).map(|k| (hi[k] - lo[k]).max(0.0)).collect();
    let diag = (ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]).sqrt();
    if diag <= 1e-9 {
        return None;
    }
    // Start with a cell of about the spacing of the points spread through the bounding volume (an
    // upper bound of a surface scan's spacing) divided by 2, and grow it: each try is one pass
    // over the cloud plus a grid of the few points near the samples.
    let vol: f64 = ext.iter().map(|e| e.max(diag * 1e-3)).product();
    let mut cell = (vol / n as f64).cbrt().max(diag * 1e-6) * 0.5;
    let picks: Vec<usize> = if n <= sample {
        (0..n).collect()
    } else {
        let mut rng = crate::rng::Rng::new(0x5ACE);
        (0..sample).map(|_| rng.below(n)).collect()
    };
    for _ in 0..9 {
        // Only the points in the 3×3×3 cells around a sampled point can be its nearest within one
        // cell: the grid is built over those (a hash-set pass instead of sorting the whole cloud).
        let Some(near) = near_cells(positions, &picks, lo, hi, cell) else {
            cell *= 4.0;
            continue;
        };
        let Some(grid) = PointGrid::new(&near, cell) else {
            cell *= 4.0;
            continue;
        };
        let found: Vec<Option<f64>> = picks
            .par_iter()
            .map_init(Vec::new, |ranges, &i| {
                let p = &positions[i];
                grid.neighbourhood(grid.cell_coords(p), 1, ranges);
                let mut best = f64::INFINITY;
                for r in ranges.iter() {
                    for j in r.clone() {
                        let d = d2(p, &grid.pos[j]);
                        if d > 1e-18 && d < best {
                            best = d;
                        }
                    }
                }
                // Exact only when the nearest is closer than one cell (else a closer one could be
                // outside the searched block).
                let b = best.sqrt();
                (b <= grid.cell).then_some(b)
            })
            .collect();
        // The samples not found have their nearest beyond one cell, farther than every one found:
        // when more than half are found, the median of all is the `mid`-th smallest found, exactly.
        let mut d: Vec<f64> = found.into_iter().flatten().collect();
        let mid = picks.len() / 2;
        if d.len() > mid {
            d.select_nth_unstable_by(mid, f64::total_cmp);
            return Some(d[mid]);
        }
        if d.is_empty() && cell > diag {
            return None;
        }
        cell *= 3.0;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn bucket_sort_matches_a_comparison_sort() {
        let mut r = Rng::new(9);
        for n in [0usize, 1, 100, 20_000, 150_000] {
            // Clustered keys with many duplicates, like cell keys of a surface scan.
            let keys: Vec<u64> = (0..n)
                .map(|_| {
                    let base = (r.below(50) as u64) << 42;
                    base | ((r.below(300) as u64) << 21) | r.below(40) as u64
                })
                .collect();
            let mut want: Vec<(u64, u32)> = keys.iter().enumerate().map(|(i, &k)| (k, i as u32)).collect();
            want.sort_unstable();
            assert_eq!(sort_by_key(keys), want, "n = {n}");
        }
        let same = vec![7u64; 40_000];
        assert!(sort_by_key(same)
            .iter()
            .enumerate()
            .all(|(i, t)| t.1 as usize == i));
    }

    #[test]
    fn neighbour_counts_match_brute_force() {
        let mut r = Rng::new(4);
        let pts: Vec<[f64; 3]> = (0..3000)
            .map(|_| [r.range(0.0, 1.0), r.range(0.0, 1.0), r.range(0.0, 0.1)])
            .collect();
        for k in [1, 3, 6] {
            let got = has_k_neighbours(&pts, 0.04, k).unwrap();
            for (i, p) in pts.iter().enumerate() {
                let n = pts
                    .iter()
                    .enumerate()
                    .filter(|&(j, q)| j != i && d2(p, q) <= 0.0016)
                    .count();
                assert_eq!(got[i], n >= k, "point {i}, k {k}, {n} neighbours");
            }
        }
        let s = median_spacing(&pts, 3000).unwrap();
        let mut nn: Vec<f64> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                pts.iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, q)| d2(p, q).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        nn.sort_by(f64::total_cmp);
        assert!(
            (s - nn[nn.len() / 2]).abs() < 1e-12,
            "{s} vs {}",
            nn[nn.len() / 2]
        );
    }
}
