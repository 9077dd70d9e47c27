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
    /// Where the closing filled reflex corners that the tightest radius of the ladder follows;
    /// `None` when the tightest radius was chosen or the closing filled no such corner.
    pub reflex: Option<ReflexFill>,
}

/// A closing of radius r fills a reflex corner sharper than r (the walls turn into the chamber):
/// the wall points there lie up to (√2 − 1) r inside the footprint at a right angle. The tightest
/// closing of the ladder follows the walls into the corner. Of the regions of cells the chosen
/// closing adds to it, those at such corners are shallow (no deeper than r/2 + a cell), small (no
/// more than r²) and have a concave mouth; deeper or larger ones are where the tight closing leaked
/// through a wall gap into the chamber, and those with a straight mouth are bays of unseen floor
/// at a wall. Only the first are reflex fills.
#[derive(Debug, Clone)]
pub struct ReflexFill {
    /// Depth (metres) of each cell inside the tightest closing; 0 outside it.
    pub tight_depth: Vec<f32>,
    /// Distance (metres) from each cell's centre to the nearest reflex-fill cell.
    pub fill_distance: Vec<f32>,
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

    /// True when `p` lies inside the tightest closing, at most `band` from its edge, and within
    /// `band` of a reflex fill ([`ReflexFill`]): a wall point of a reflex corner the chosen closing
    /// filled, however deep inside the footprint it lies.
    pub fn at_reflex_fill(&self, p: [f64; 2], band: f64) -> bool {
        let (Some(r), Some(c)) = (&self.reflex, self.cell_of(p)) else {
            return false;
        };
        // Only a closing that fills a right angle deeper than the band hides wall points from it.
        if (std::f64::consts::SQRT_2 - 1.0) * self.radius <= band {
            return false;
        }
        let d = r.tight_depth[c] as f64;
        d > 0.0
            && d <= band
            && r.fill_distance[c] as f64 <= band
            && self.depth[c] as f64 <= 0.5 * self.radius + 2.0 * self.cell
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

/// The 4-connected regions of `mask`: each cell's region (`u32::MAX` outside the mask) and each
/// region's size, regions numbered in the order of their first cell.
fn label_regions(mask: &[bool], nx: usize, ny: usize) -> (Vec<u32>, Vec<usize>) {
    let mut label = vec![u32::MAX; nx * ny];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for s in 0..nx * ny {
        if !mask[s] || label[s] != u32::MAX {
            continue;
        }
        let next = sizes.len() as u32;
        label[s] = next;
        stack.push(s);
        let mut n = 0usize;
        while let Some(c) = stack.pop() {
            n += 1;
            let (ix, iy) = (c % nx, c / nx);
            let mut go = |j: usize, stack: &mut Vec<usize>| {
                if mask[j] && label[j] == u32::MAX {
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
        sizes.push(n);
    }
    (label, sizes)
}

/// Keeps the largest 4-connected region of `inside` (the first of equal ones).
fn largest_region(inside: &mut [bool], nx: usize, ny: usize) {
    let (label, sizes) = label_regions(inside, nx, ny);
    let mut best = (0usize, u32::MAX);
    for (l, &n) in sizes.iter().enumerate() {
        if n > best.0 {
            best = (n, l as u32);
        }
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
    // The tightest closing (the first radius tried), when a larger one is chosen.
    let mut tightest: Option<Vec<bool>> = None;
    for &r in radii.iter().filter(|&&r| r < rmax) {
        let (inside, count) = close(r);
        if count as f64 >= p.area_share * max_count as f64 {
            chosen = (r, inside, count);
            break;
        }
        if tightest.is_none() {
            tightest = Some(inside);
        }
    }
    let (radius, inside, count) = chosen;
    let depth = depth_map(&inside, nx, ny, cell);
    let reflex = tightest.and_then(|t| reflex_fill(&inside, &depth, &t, radius, nx, ny, cell));
    Some(Footprint {
        origin,
        cell,
        nx,
        ny,
        inside,
        depth,
        radius,
        area: count as f64 * cell * cell,
        reflex,
    })
}

/// Depth (metres) of each cell of `inside` below its edge: the distance from its centre to the
/// nearest outside cell centre; 0 outside.
fn depth_map(inside: &[bool], nx: usize, ny: usize, cell: f64) -> Vec<f32> {
    let outside: Vec<bool> = inside.iter().map(|v| !v).collect();
    edt(&outside, nx, ny)
        .iter()
        .zip(inside)
        .map(|(&d2, &i)| if i { (d2.sqrt() * cell) as f32 } else { 0.0 })
        .collect()
}

/// The reflex fills ([`ReflexFill`]) of the closing `inside` (radius `radius`, cell depths `depth`)
/// against the tightest closing `tight`; `None` when there are none.
fn reflex_fill(
    inside: &[bool],
    depth: &[f32],
    tight: &[bool],
    radius: f64,
    nx: usize,
    ny: usize,
    cell: f64,
) -> Option<ReflexFill> {
    let added: Vec<bool> = inside.iter().zip(tight).map(|(&i, &t)| i && !t).collect();
    let (label, sizes) = label_regions(&added, nx, ny);
    let mut deepest = vec![(0.0f32, 0usize); sizes.len()];
    for (c, (&l, &d)) in label.iter().zip(depth).enumerate() {
        if l != u32::MAX && d > deepest[l as usize].0 {
            deepest[l as usize] = (d, c);
        }
    }
    // A right-angled reflex corner's fill is (√2 − 1) r deep and (1 − π/4) r² in area; a fill
    // deeper than r/2 + a cell or larger than r² is the tight closing's leak into the chamber or
    // a bay of unseen floor at a wall gap.
    let limit = (0.5 * radius + cell) as f32;
    let max_cells = (radius / cell).powi(2).max(1.0) as usize;
    // The closing rounds a reflex corner by an arc of radius r, concave seen from the chamber:
    // beside the fill's mouth (the edge point nearest its deepest cell) less of a disc of radius
    // r lies outside the footprint than the half a straight edge leaves (0.39 at a right angle).
    // A bay at a straight wall has a straight mouth.
    let concave = |c: usize| -> bool {
        let (cx, cy) = ((c % nx) as i64, (c / nx) as i64);
        let w = (depth[c] as f64 / cell).ceil() as i64 + 2;
        let mut mouth: Option<(i64, i64, i64)> = None;
        for y in (cy - w).max(0)..=(cy + w).min(ny as i64 - 1) {
            for x in (cx - w).max(0)..=(cx + w).min(nx as i64 - 1) {
                let d2 = (x - cx).pow(2) + (y - cy).pow(2);
                if !inside[y as usize * nx + x as usize] && mouth.is_none_or(|m| d2 < m.2) {
                    mouth = Some((x, y, d2));
                }
            }
        }
        let Some((mx, my, _)) = mouth else {
            return false;
        };
        let rc = (radius / cell).round() as i64;
        let (mut all, mut out) = (0usize, 0usize);
        for y in (my - rc).max(0)..=(my + rc).min(ny as i64 - 1) {
            for x in (mx - rc).max(0)..=(mx + rc).min(nx as i64 - 1) {
                if (x - mx).pow(2) + (y - my).pow(2) <= rc * rc {
                    all += 1;
                    out += !inside[y as usize * nx + x as usize] as usize;
                }
            }
        }
        (out as f64) < 0.45 * all as f64
    };
    let keep: Vec<bool> = deepest
        .iter()
        .zip(&sizes)
        .map(|(&(d, c), &n)| d <= limit && n <= max_cells && concave(c))
        .collect();
    let fill: Vec<bool> = label.iter().map(|&l| l != u32::MAX && keep[l as usize]).collect();
    if !fill.contains(&true) {
        return None;
    }
    let fill_distance = edt(&fill, nx, ny)
        .iter()
        .map(|&d2| (d2.sqrt() * cell) as f32)
        .collect();
    Some(ReflexFill {
        tight_depth: depth_map(tight, nx, ny, cell),
        fill_distance,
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

    /// An L whose far arm is so sparse that the closing needs a big radius, which fills the L's
    /// reflex corner, rounded by an 8 cm fillet: the fillet's wall points lie deeper inside the
    /// footprint than a wall band, and the reflex fill finds them, not points inside the chamber,
    /// nor those at the back of a bay of unseen floor behind a wall gap.
    #[test]
    fn a_filled_reflex_corner_keeps_its_wall_points() {
        let mut r = Rng::new(7);
        let (c, rf) = (1.2, 0.08);
        // The L's straight walls, sampled every centimetre; the fillet replaces the corner.
        let straight: [([f64; 2], [f64; 2]); 6] = [
            ([0.0, 0.0], [4.0, 0.0]),
            ([4.0, 0.0], [4.0, c]),
            ([4.0, c], [c + rf, c]),
            ([c, c + rf], [c, 3.0]),
            ([c, 3.0], [0.0, 3.0]),
            ([0.0, 3.0], [0.0, 0.0]),
        ];
        let mut walls = Vec::new();
        for (a, b) in straight {
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            for k in 0..(len / 0.01) as usize {
                let t = k as f64 * 0.01 / len;
                walls.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        // The fillet: a quarter circle about (c + rf, c + rf), bulging into the chamber.
        let arc = |deg: f64| {
            let t = deg.to_radians();
            [c + rf - rf * t.cos(), c + rf - rf * t.sin()]
        };
        walls.extend((0..=20).map(|k| arc(k as f64 * 4.5)));
        // A bay of unseen floor behind a 30 cm gap in the first wall.
        let bay = |q: &[f64; 2]| (0.4..0.7).contains(&q[0]) && q[1] < 0.08;
        let mut pts: Vec<[f64; 2]> = walls
            .iter()
            // The far arm's walls seen in patches 0.5 m apart.
            .filter(|q| q[0] <= 2.5 || (q[0] * 2.0).fract() <= 0.1)
            .filter(|q| !bay(q))
            .map(|q| [q[0] + r.gauss(0.0, 0.003), q[1] + r.gauss(0.0, 0.003)])
            .collect();
        for _ in 0..20_000 {
            let q = [r.range(0.0, 4.0), r.range(0.0, 3.0)];
            if (q[1] <= c || q[0] <= c) && (q[0] <= 2.5 || r.chance(0.01)) && !bay(&q) {
                pts.push(q);
            }
        }
        let f = footprint(&pts, &FootprintParams::default()).unwrap();
        assert!(f.radius >= 0.13, "closing radius {}", f.radius);
        let apex = arc(45.0);
        assert!(
            f.depth_at(apex) > 0.045,
            "the fillet's apex lies {} m inside",
            f.depth_at(apex)
        );
        for deg in [10.0, 30.0, 45.0, 60.0, 80.0] {
            assert!(
                f.at_reflex_fill(arc(deg), 0.045),
                "the fillet at {deg}° is a wall point"
            );
        }
        assert!(f.depth_at([0.55, 0.09]) > 0.045, "the bay is closed");
        for q in [
            [1.1, 1.1],
            [0.6, 0.6],
            [2.0, 1.1],
            [1.1, 2.0],
            [3.5, 0.6],
            [0.55, 0.09],
            [0.42, 0.05],
        ] {
            assert!(!f.at_reflex_fill(q, 0.045), "{q:?} is inside the chamber");
        }
        assert!(f.depth_at([0.0, 1.5]) <= 0.045, "a straight wall is at the edge");
    }
}
