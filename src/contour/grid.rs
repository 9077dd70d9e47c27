//! Input preparation: finite checks, a local origin (UTM-sized coordinates lose nothing), the neck's
//! shaft removed from the wall points, and a grid downsampling of floor + wall points (one centroid
//! per occupied cell) so the triangulation stays small whatever the scan's density.

use super::{ContourInput, ContourOptions, STAGE};
use crate::cloud::grid_cell;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// The stage's working set, in local coordinates (`p - origin`).
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    pub origin: [f64; 2],
    /// Grid centroids of floor + wall points: what is triangulated.
    pub pts: Vec<[f64; 2]>,
    /// Whether the cell of each of `pts` holds wall points.
    pub is_wall: Vec<bool>,
    /// All wall points (minus the neck shaft), full resolution: what lines and arcs are fitted to.
    pub walls: Vec<[f64; 2]>,
    /// The grid cell (metres).
    pub cell: f64,
}

fn finite(p: &[f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// The value at quantile `q` of `v` (reorders `v`).
pub(crate) fn quantile(v: &mut [f64], q: f64) -> f64 {
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    let (_, x, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *x
}

impl Prepared {
    pub fn new(input: &ContourInput, opts: &ContourOptions) -> Result<Prepared> {
        let n = input.floor.len() + input.walls.len();
        if n < 3 {
            return Err(Error::stage(
                STAGE,
                format!("an outline needs at least 3 floor or wall points, got {n}"),
            ));
        }
        if let Some(i) = input.floor.iter().position(|p| !finite(p)) {
            return Err(Error::stage(STAGE, format!("floor point {i} is not finite")));
        }
        if let Some(i) = input.walls.iter().position(|p| !finite(p)) {
            return Err(Error::stage(STAGE, format!("wall point {i} is not finite")));
        }
        let all = || input.floor.iter().chain(input.walls.iter());
        // Local origin: the first point rounded to a metre (keeps the output's digits tidy).
        let first = all().next().copied().unwrap_or([0.0, 0.0]);
        let origin = [first[0].round(), first[1].round()];
        let mut xs: Vec<f64> = all().map(|p| p[0] - origin[0]).collect();
        let mut ys: Vec<f64> = all().map(|p| p[1] - origin[1]).collect();
        let (x0, x1) = (quantile(&mut xs, 0.005), quantile(&mut xs, 0.995));
        let (y0, y1) = (quantile(&mut ys, 0.005), quantile(&mut ys, 0.995));
        let robust_area = ((x1 - x0) * (y1 - y0)).max(0.0);
        let spacing = if input.spacing.is_finite() && input.spacing > 0.0 {
            input.spacing
        } else {
            (robust_area / n as f64).sqrt().max(1e-3)
        };
        let cell = match opts.grid {
            Some(g) => g,
            None => spacing
                .max((robust_area / opts.target_points.max(100) as f64).sqrt())
                .clamp(1e-4, 0.05)
                .max(spacing.min(0.25)),
        };

        let neck = input
            .neck
            .filter(|k| k.radius.is_finite() && k.radius > 0.0 && finite(&k.center));
        let neck_band = (3.0 * spacing).max(0.03);
        let walls: Vec<[f64; 2]> = input
            .walls
            .iter()
            .filter(|p| match neck {
                Some(k) => {
                    let d = ((p[0] - k.center[0]).powi(2) + (p[1] - k.center[1]).powi(2)).sqrt();
                    (d - k.radius).abs() > neck_band
                }
                None => true,
            })
            .map(|p| [p[0] - origin[0], p[1] - origin[1]])
            .collect();
        let floor = input
            .floor
            .iter()
            .map(|p| ([p[0] - origin[0], p[1] - origin[1]], false));
        let (pts, is_wall) = downsample(floor.chain(walls.iter().map(|p| (*p, true))), cell);
        if pts.len() < 3 {
            return Err(Error::stage(
                STAGE,
                format!(
                    "the floor and wall points cover only {} distinct place(s) of {:.3} m; an outline needs an area",
                    pts.len(),
                    cell
                ),
            ));
        }
        Ok(Prepared {
            origin,
            pts,
            is_wall,
            walls,
            cell,
        })
    }
}

/// One centroid per occupied grid cell, in a deterministic order (by cell), and whether the cell
/// holds any wall point (items are `(position, is_wall)`).
fn downsample(
    points: impl Iterator<Item = ([f64; 2], bool)> + Clone,
    cell: f64,
) -> (Vec<[f64; 2]>, Vec<bool>) {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for (p, _) in points.clone() {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let nx = ((x1 - x0) / cell).floor() as u64 + 1;
    let ny = ((y1 - y0) / cell).floor() as u64 + 1;
    let key = |p: &[f64; 2]| {
        let ix = (grid_cell(p[0] - x0, cell) as u64).min(nx - 1);
        let iy = (grid_cell(p[1] - y0, cell) as u64).min(ny - 1);
        (ix, iy)
    };
    // Per cell: sum x, sum y, count, wall count.
    let mut acc: Vec<[f64; 4]> = Vec::new();
    let add = |a: &mut [f64; 4], p: [f64; 2], w: bool| {
        a[0] += p[0];
        a[1] += p[1];
        a[2] += 1.0;
        if w {
            a[3] += 1.0;
        }
    };
    let order: Vec<usize> = if nx.saturating_mul(ny) <= 2_000_000 {
        let mut slot = vec![u32::MAX; (nx * ny) as usize];
        for (p, w) in points {
            let (ix, iy) = key(&p);
            let s = &mut slot[(iy * nx + ix) as usize];
            if *s == u32::MAX {
                *s = acc.len() as u32;
                acc.push([0.0; 4]);
            }
            add(&mut acc[*s as usize], p, w);
        }
        slot.iter()
            .filter(|s| **s != u32::MAX)
            .map(|s| *s as usize)
            .collect()
    } else {
        let mut map: HashMap<(u64, u64), usize> = HashMap::new();
        for (p, w) in points {
            let k = key(&p);
            let i = *map.entry(k).or_insert_with(|| {
                acc.push([0.0; 4]);
                acc.len() - 1
            });
            add(&mut acc[i], p, w);
        }
        let mut keys: Vec<((u64, u64), usize)> = map.into_iter().collect();
        keys.sort_unstable();
        keys.into_iter().map(|(_, i)| i).collect()
    };
    order
        .into_iter()
        .map(|i| {
            let a = acc[i];
            ([a[0] / a[2], a[1] / a[2]], a[3] > 0.0)
        })
        .unzip()
}
