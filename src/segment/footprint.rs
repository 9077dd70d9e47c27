//! The chamber's footprint in plan: the region its walls enclose.
//!
//! Every point the scanner returns from inside the chamber (floor, ceiling, walls, cables, brackets,
//! dust, mixed pixels) projects into the footprint, and the walls are its outer envelope. Far arms
//! are seen at grazing angles and sparsely, cables shadow the floor, brackets hide the walls: the
//! plan occupancy of the points is full of gaps. So the occupancy (a fine grid) is closed
//! morphologically (dilate by `r`, flood fill from outside, erode by `r`), for a ladder of radii
//! `r`; the smallest radius whose footprint has (nearly) the area of the largest one wins — a
//! smaller radius leaks through a gap into the interior and loses part of the chamber, a larger one
//! only rounds concave corners more. The largest connected region is the footprint.
//!
//! Distances on the grid are exact Euclidean distance transforms (Felzenszwalb–Huttenlocher, two
//! 1-D passes of lower envelopes of parabolas), so dilation and erosion are by discs.

use crate::cloud::grid_cell;
use rayon::prelude::*;

/// Parameters of [`footprint`].
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintParams {
    /// Grid cell (metres).
    pub cell: f64,
    /// Closing radii tried, increasing (metres).
    pub radii: Vec<f64>,
    /// The chosen radius is the smallest whose footprint area is at least this share of the
    /// footprint area at the largest radius.
    pub area_share: f64,
}

impl Default for FootprintParams {
    fn default() -> Self {
        FootprintParams {
            cell: 0.02,
            radii: vec![0.04, 0.06, 0.09, 0.13, 0.18, 0.25],
            area_share: 0.985,
        }
    }
}

/// A footprint raster.
#[derive(Debug, Clone)]
pub struct Footprint {
    pub origin: [f64; 2],
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// Footprint cells (row-major, x fastest).
    pub inside: Vec<bool>,
    /// Distance (metres) from each inside cell's centre to the nearest outside cell centre; 0
    /// outside.
    pub depth: Vec<f32>,
    /// The closing radius used (metres).
    pub radius: f64,
    /// Area (m²).
    pub area: f64,
}

impl Footprint {
    pub fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let ix = grid_cell(p[0] - self.origin[0], self.cell);
        let iy = grid_cell(p[1] - self.origin[1], self.cell);
        if !(ix >= 0.0 && iy >= 0.0 && ix < self.nx as f64 && iy < self.ny as f64) {
            return None;
        }
        Some(iy as usize * self.nx + ix as usize)
    }

    /// Depth of `p` inside the footprint (metres; 0 outside or off the grid).
    pub fn depth_at(&self, p: [f64; 2]) -> f64 {
        self.cell_of(p).map_or(0.0, |c| self.depth[c] as f64)
    }

    pub fn center(&self, c: usize) -> [f64; 2] {
        [
            self.origin[0] + ((c % self.nx) as f64 + 0.5) * self.cell,
            self.origin[1] + ((c / self.nx) as f64 + 0.5) * self.cell,
        ]
    }

    /// Centres of the inside cells, every `step`-th cell in x and y.
    pub fn samples(&self, step: usize) -> Vec<[f64; 2]> {
        let step = step.max(1);
        let mut out = Vec::new();
        for iy in (0..self.ny).step_by(step) {
            for ix in (0..self.nx).step_by(step) {
                let c = iy * self.nx + ix;
                if self.inside[c] {
                    out.push(self.center(c));
                }
            }
        }
        out
    }
}

const BIG: f64 = 1e20;

/// 1-D squared distance transform of `f` into `d` (Felzenszwalb & Huttenlocher 2012).
fn dt1(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola is lower everywhere left of z[0] = -inf: replace.
                v[0] = q;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *dq = (q as f64 - p as f64).powi(2) + f[p];
    }
}

/// Squared Euclidean distance (in cells) from every cell to the nearest `seed` cell.
///
/// The first 1-D pass runs along the columns: for a binary image it is the distance to the nearest
/// seed above or below, which two sweeps over the rows give (contiguous, no transpose). The second
/// pass is the 1-D transform of each row, in parallel. Every distance is an exact integer, so the
/// result is the same whichever axis goes first. Cells of a grid without any seed get about `BIG`.
fn edt(seed: &[bool], nx: usize, ny: usize) -> Vec<f64> {
    const NONE: u32 = u32::MAX;
    let mut cols = vec![BIG; nx * ny];
    // Rows from a seed: downwards, then upwards (the smaller of the two).
    let mut run = vec![NONE; nx];
    for (srow, grow) in seed.chunks_exact(nx).zip(cols.chunks_exact_mut(nx)) {
        for ((r, &sd), g) in run.iter_mut().zip(srow).zip(grow.iter_mut()) {
            *r = if sd { 0 } else { r.saturating_add(1) };
            if *r != NONE {
                *g = (*r as f64) * (*r as f64);
            }
        }
    }
    run.fill(NONE);
    for (srow, grow) in seed.chunks_exact(nx).zip(cols.chunks_exact_mut(nx)).rev() {
        for ((r, &sd), g) in run.iter_mut().zip(srow).zip(grow.iter_mut()) {
            *r = if sd { 0 } else { r.saturating_add(1) };
            if *r != NONE {
                *g = g.min((*r as f64) * (*r as f64));
            }
        }
    }
    let mut out = vec![0.0; nx * ny];
    out.par_chunks_mut(nx).zip(cols.par_chunks(nx)).for_each_init(
        || (vec![0usize; nx], vec![0.0; nx + 1]),
        |(v, z): &mut (Vec<usize>, Vec<f64>), (d, f): (&mut [f64], &[f64])| dt1(f, d, v, z),
    );
    out
}

/// Cells reachable from the grid border through cells where `open` is true (4-neighbourhood).
fn flood_from_border(open: &[bool], nx: usize, ny: usize) -> Vec<bool> {
    let mut out = vec![false; nx * ny];
    let mut stack = Vec::new();
    let push = |c: usize, out: &mut Vec<bool>, stack: &mut Vec<usize>| {
        if open[c] && !out[c] {
            out[c] = true;
            stack.push(c);
        }
    };
    for ix in 0..nx {
        push(ix, &mut out, &mut stack);
        push((ny - 1) * nx + ix, &mut out, &mut stack);
    }
    for iy in 0..ny {
        push(iy * nx, &mut out, &mut stack);
        push(iy * nx + nx - 1, &mut out, &mut stack);
    }
    while let Some(c) = stack.pop() {
        let (ix, iy) = (c % nx, c / nx);
        if ix > 0 {
            push(c - 1, &mut out, &mut stack);
        }
        if ix + 1 < nx {
            push(c + 1, &mut out, &mut stack);
        }
        if iy > 0 {
            push(c - nx, &mut out, &mut stack);
        }
        if iy + 1 < ny {
            push(c + nx, &mut out, &mut stack);
        }
    }
    out
}

/// Keeps the largest 4-connected region of `inside`.
fn largest_region(inside: &mut [bool], nx: usize, ny: usize) {
    let mut label = vec![u32::MAX; nx * ny];
    let mut best = (0usize, u32::MAX);
    let mut stack = Vec::new();
    let mut next = 0u32;
    for s in 0..nx * ny {
        if !inside[s] || label[s] != u32::MAX {
            continue;
        }
        label[s] = next;
        stack.push(s);
        let mut n = 0usize;
        while let Some(c) = stack.pop() {
            n += 1;
            let (ix, iy) = (c % nx, c / nx);
            let mut go = |j: usize, stack: &mut Vec<usize>| {
                if inside[j] && label[j] == u32::MAX {
                    label[j] = next;
                    stack.push(j);
                }
            };
            if ix > 0 {
                go(c - 1, &mut stack);
            }
            if ix + 1 < nx {
                go(c + 1, &mut stack);
            }
            if iy > 0 {
                go(c - nx, &mut stack);
            }
            if iy + 1 < ny {
                go(c + nx, &mut stack);
            }
        }
        if n > best.0 {
            best = (n, next);
        }
        next += 1;
    }
    for (v, l) in inside.iter_mut().zip(&label) {
        *v = *v && *l == best.1;
    }
}

/// The footprint of plan points `xy`. `None` when there are fewer than 3 finite points or the
/// grid would be unreasonably large (more than 16 million cells).
pub fn footprint(xy: &[[f64; 2]], p: &FootprintParams) -> Option<Footprint> {
    let cell = p.cell;
    if !(cell.is_finite() && cell > 0.0) || p.radii.is_empty() {
        return None;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut n = 0usize;
    for q in xy.iter().filter(|q| q[0].is_finite() && q[1].is_finite()) {
        n += 1;
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    if n < 3 {
        return None;
    }
    let rmax = p.radii.iter().cloned().fold(0.0, f64::max);
    let pad = rmax + 3.0 * cell;
    let origin = [lo[0] - pad, lo[1] - pad];
    let nx = ((hi[0] + pad - origin[0]) / cell).ceil() as usize + 1;
    let ny = ((hi[1] + pad - origin[1]) / cell).ceil() as usize + 1;
    if nx.saturating_mul(ny) > 16_000_000 || nx < 3 || ny < 3 {
        return None;
    }
    let mut occ = vec![false; nx * ny];
    for q in xy.iter().filter(|q| q[0].is_finite() && q[1].is_finite()) {
        let ix = grid_cell(q[0] - origin[0], cell) as usize;
        let iy = grid_cell(q[1] - origin[1], cell) as usize;
        occ[iy * nx + ix] = true;
    }
    // Squared distance (cells²) to the nearest occupied cell: dilation by r is `d_occ <= r²`.
    let d_occ = edt(&occ, nx, ny);
    let close = |r: f64| -> (Vec<bool>, usize) {
        let r2 = (r / cell).powi(2);
        let open: Vec<bool> = d_occ.iter().map(|&d| d > r2).collect();
        let outside = flood_from_border(&open, nx, ny);
        // Erode the filled dilation by r: inside = farther than r from every outside cell.
        let d_out = edt(&outside, nx, ny);
        let mut inside: Vec<bool> = d_out.iter().map(|&d| d > r2).collect();
        largest_region(&mut inside, nx, ny);
        let count = inside.iter().filter(|&&v| v).count();
        (inside, count)
    };
    // The largest radius sets the reference area; then the radii from the smallest up until one
    // reaches (nearly) that area.
    let mut radii = p.radii.clone();
    radii.sort_by(f64::total_cmp);
    let (big_inside, max_count) = close(rmax);
    if max_count == 0 {
        return None;
    }
    let mut chosen = (rmax, big_inside, max_count);
    for &r in radii.iter().filter(|&&r| r < rmax) {
        let (inside, count) = close(r);
        if count as f64 >= p.area_share * max_count as f64 {
            chosen = (r, inside, count);
            break;
        }
    }
    let (radius, inside, count) = chosen;
    let outside: Vec<bool> = inside.iter().map(|v| !v).collect();
    let d = edt(&outside, nx, ny);
    let depth: Vec<f32> = d
        .iter()
        .zip(&inside)
        .map(|(&d2, &i)| if i { (d2.sqrt() * cell) as f32 } else { 0.0 })
        .collect();
    Some(Footprint {
        origin,
        cell,
        nx,
        ny,
        inside,
        depth,
        radius,
        area: count as f64 * cell * cell,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The transform as it was before the column sweeps (rows, transpose, columns, transpose):
    /// the new one must give the same bits.
    fn edt_rows_then_cols(seed: &[bool], nx: usize, ny: usize) -> Vec<f64> {
        // Rows, then columns (on the transposed grid, so both passes read and write contiguous rows);
        // every row is independent, so both passes run in parallel.
        let pass = |input: &[f64], w: usize, out: &mut [f64]| {
            out.par_chunks_mut(w).zip(input.par_chunks(w)).for_each_init(
                || (vec![0usize; w], vec![0.0; w + 1]),
                |(v, z): &mut (Vec<usize>, Vec<f64>), (d, f): (&mut [f64], &[f64])| dt1(f, d, v, z),
            );
        };
        let f: Vec<f64> = seed.iter().map(|&s| if s { 0.0 } else { BIG }).collect();
        let mut rows = vec![0.0; nx * ny];
        pass(&f, nx, &mut rows);
        let mut t = vec![0.0; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                t[ix * ny + iy] = rows[iy * nx + ix];
            }
        }
        let mut cols = vec![0.0; nx * ny];
        pass(&t, ny, &mut cols);
        let mut g = rows;
        for ix in 0..nx {
            for iy in 0..ny {
                g[iy * nx + ix] = cols[ix * ny + iy];
            }
        }
        g
    }

    #[test]
    fn edt_is_bit_identical_to_rows_then_columns() {
        let mut r = Rng::new(11);
        for (nx, ny, p) in [
            (40, 31, 0.02),
            (7, 64, 0.1),
            (64, 5, 0.01),
            (33, 33, 0.5),
            (50, 20, 0.0005),
        ] {
            let mut seed: Vec<bool> = (0..nx * ny).map(|_| r.chance(p)).collect();
            seed[(nx * ny) / 3] = true;
            let a = edt(&seed, nx, ny);
            let b = edt_rows_then_cols(&seed, nx, ny);
            for c in 0..nx * ny {
                assert_eq!(
                    a[c].to_bits(),
                    b[c].to_bits(),
                    "{nx}x{ny} cell {c}: {} vs {}",
                    a[c],
                    b[c]
                );
            }
        }
    }

    #[test]
    fn edt_matches_brute_force() {
        let (nx, ny) = (23, 17);
        let mut r = Rng::new(3);
        let seed: Vec<bool> = (0..nx * ny).map(|_| r.chance(0.05)).collect();
        let g = edt(&seed, nx, ny);
        for c in 0..nx * ny {
            let (x, y) = ((c % nx) as f64, (c / nx) as f64);
            let b = (0..nx * ny)
                .filter(|&s| seed[s])
                .map(|s| ((s % nx) as f64 - x).powi(2) + ((s / nx) as f64 - y).powi(2))
                .fold(BIG, f64::min);
            assert!((g[c] - b).abs() < 1e-9, "cell {c}: {} vs {b}", g[c]);
        }
    }

    /// An L-shaped room: walls dense, a far arm sparse (points every 12 cm), the floor with a
    /// shadow band; the footprint is the L within a few centimetres.
    #[test]
    fn sparse_arm_and_shadow_are_closed() {
        let mut r = Rng::new(5);
        let l: [[f64; 2]; 6] = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 1.2],
            [1.2, 1.2],
            [1.2, 3.0],
            [0.0, 3.0],
        ];
        let mut pts = Vec::new();
        for i in 0..6 {
            let (a, b) = (l[i], l[(i + 1) % 6]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let far = a[0] > 2.5 || b[0] > 2.5;
            let step = if far { 0.12 } else { 0.01 };
            let n = (len / step) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                pts.push([
                    a[0] + t * (b[0] - a[0]) + r.gauss(0.0, 0.003),
                    a[1] + t * (b[1] - a[1]) + r.gauss(0.0, 0.003),
                ]);
            }
        }
        for _ in 0..20_000 {
            let q = [r.range(0.0, 4.0), r.range(0.0, 3.0)];
            let in_l = q[1] <= 1.2 || q[0] <= 1.2;
            let shadow = (q[1] - 0.6).abs() < 0.1;
            let far = q[0] > 2.5;
            if in_l && !shadow && (!far || r.chance(0.05)) {
                pts.push(q);
            }
        }
        let f = footprint(&pts, &FootprintParams::default()).unwrap();
        let truth = 4.0 * 1.2 + 1.2 * 1.8;
        assert!(
            (f.area - truth).abs() < 0.03 * truth,
            "area {} vs {truth}",
            f.area
        );
        assert!(f.depth_at([0.6, 0.6]) > 0.5);
        assert!(f.depth_at([3.5, 0.6]) > 0.5, "the sparse arm is inside");
        assert_eq!(f.depth_at([3.0, 2.5]), 0.0, "the notch of the L is outside");
    }
}
