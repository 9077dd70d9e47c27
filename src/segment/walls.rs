//! Wall footprint in plan: cells whose column of vertical-surface points covers most of the chamber
//! height. Works for straight and curved walls alike; cables, brackets and clutter cover only a small
//! part of a column's height, ladder rails form small components that are dropped.

/// A regular plan grid in the aligned frame marking wall cells.
#[derive(Debug, Clone)]
pub struct WallGrid {
    pub origin: [f64; 2],
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// Fraction of the height bins occupied, per cell (row-major, x fastest).
    pub coverage: Vec<f32>,
    /// Wall cells after dropping small components.
    pub wall: Vec<bool>,
}

/// Parameters of [`wall_grid`].
#[derive(Debug, Clone, Copy)]
pub struct WallGridParams {
    pub cell: f64,
    /// Height bins between `z_lo` and `z_hi` (at most 64).
    pub bins: usize,
    pub z_lo: f64,
    pub z_hi: f64,
    /// Minimum coverage of a wall cell.
    pub coverage: f64,
    /// Components whose bounding-box diagonal is shorter than this (metres) are dropped.
    pub min_extent: f64,
}

impl WallGrid {
    pub fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let ix = ((p[0] - self.origin[0]) / self.cell).floor();
        let iy = ((p[1] - self.origin[1]) / self.cell).floor();
        if ix < 0.0 || iy < 0.0 || ix >= self.nx as f64 || iy >= self.ny as f64 {
            return None;
        }
        Some(iy as usize * self.nx + ix as usize)
    }

    /// True when `p` is in a wall cell, or next to one (4-neighbourhood) in a cell that has at least
    /// `weak` coverage (the noise tail of a wall that straddles a cell border).
    pub fn is_wall(&self, p: [f64; 2], weak: f64) -> bool {
        let Some(c) = self.cell_of(p) else { return false };
        if self.wall[c] {
            return true;
        }
        if (self.coverage[c] as f64) < weak {
            return false;
        }
        let (ix, iy) = (c % self.nx, c / self.nx);
        (ix > 0 && self.wall[c - 1])
            || (ix + 1 < self.nx && self.wall[c + 1])
            || (iy > 0 && self.wall[c - self.nx])
            || (iy + 1 < self.ny && self.wall[c + self.nx])
    }
}

/// Builds the grid from vertical-surface points (aligned plan xy and z). `None` when there are no
/// points in the height band or the grid would be unreasonably large.
pub fn wall_grid(xy: &[[f64; 2]], z: &[f64], p: &WallGridParams) -> Option<WallGrid> {
    let bins = p.bins.clamp(4, 64);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut any = false;
    for (q, &zz) in xy.iter().zip(z) {
        if zz < p.z_lo || zz > p.z_hi {
            continue;
        }
        any = true;
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    if !any || p.z_hi <= p.z_lo || p.cell <= 0.0 {
        return None;
    }
    let origin = [lo[0] - p.cell, lo[1] - p.cell];
    let nx = ((hi[0] - origin[0]) / p.cell).ceil() as usize + 2;
    let ny = ((hi[1] - origin[1]) / p.cell).ceil() as usize + 2;
    if nx.saturating_mul(ny) > 16_000_000 {
        return None;
    }
    let mut masks = vec![0u64; nx * ny];
    let scale = bins as f64 / (p.z_hi - p.z_lo);
    for (q, &zz) in xy.iter().zip(z) {
        if zz < p.z_lo || zz > p.z_hi {
            continue;
        }
        let ix = ((q[0] - origin[0]) / p.cell) as usize;
        let iy = ((q[1] - origin[1]) / p.cell) as usize;
        let b = (((zz - p.z_lo) * scale) as usize).min(bins - 1);
        masks[iy * nx + ix] |= 1u64 << b;
    }
    let coverage: Vec<f32> = masks
        .iter()
        .map(|m| m.count_ones() as f32 / bins as f32)
        .collect();
    let mut wall: Vec<bool> = coverage.iter().map(|&c| c as f64 >= p.coverage).collect();

    // Connected components (8-neighbourhood); drop small ones.
    let mut comp = vec![u32::MAX; nx * ny];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    for start in 0..nx * ny {
        if !wall[start] || comp[start] != u32::MAX {
            continue;
        }
        members.clear();
        stack.push(start);
        comp[start] = start as u32;
        let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
        while let Some(c) = stack.pop() {
            members.push(c);
            let (ix, iy) = (c % nx, c / nx);
            x0 = x0.min(ix);
            x1 = x1.max(ix);
            y0 = y0.min(iy);
            y1 = y1.max(iy);
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (jx, jy) = (ix as i64 + dx, iy as i64 + dy);
                    if jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                        continue;
                    }
                    let n = jy as usize * nx + jx as usize;
                    if wall[n] && comp[n] == u32::MAX {
                        comp[n] = start as u32;
                        stack.push(n);
                    }
                }
            }
        }
        let diag = p.cell * (((x1 - x0 + 1).pow(2) + (y1 - y0 + 1).pow(2)) as f64).sqrt();
        if diag < p.min_extent {
            for &c in &members {
                wall[c] = false;
            }
        }
    }
    Some(WallGrid {
        origin,
        cell: p.cell,
        nx,
        ny,
        coverage,
        wall,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_height_columns_are_walls_short_ones_are_not() {
        let mut xy = Vec::new();
        let mut z = Vec::new();
        // A 2 m wall along x at y = 0, points every 1 cm up to 2 m.
        for i in 0..200 {
            for k in 0..100 {
                xy.push([i as f64 * 0.01, 0.001]);
                z.push(k as f64 * 0.02);
            }
        }
        // A cable: a horizontal run at z = 1 m, y = 0.5, covering 5 cm of height.
        for i in 0..200 {
            for k in 0..5 {
                xy.push([i as f64 * 0.01, 0.5]);
                z.push(1.0 + k as f64 * 0.01);
            }
        }
        // A ladder rail: full height but 2 cm wide.
        for k in 0..100 {
            xy.push([1.0, 1.0]);
            z.push(k as f64 * 0.02);
        }
        let g = wall_grid(
            &xy,
            &z,
            &WallGridParams {
                cell: 0.02,
                bins: 40,
                z_lo: 0.05,
                z_hi: 1.95,
                coverage: 0.45,
                min_extent: 0.4,
            },
        )
        .unwrap();
        assert!(g.is_wall([1.0, 0.001], 0.15));
        assert!(!g.is_wall([1.0, 0.5], 0.15));
        assert!(!g.is_wall([1.0, 1.0], 0.15));
    }
}
