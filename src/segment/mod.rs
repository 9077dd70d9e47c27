//! Segmentation of the chamber: local normals, PCA main axes and alignment, RANSAC floor, ceiling and
//! wall planes with least-squares refinement, the wall footprint (curved parts included), the neck
//! shaft, and the shell/interior labelling of every point.
//!
//! The scan is expected levelled (z up), as terrestrial scanners deliver it; the floor and ceiling
//! planes may tilt up to `horizontal_plane_angle`. See docs/algorithms/filter-segment.md.

#![allow(clippy::needless_range_loop)] // small fixed-size coordinate loops read best indexed

mod circle;
pub mod footprint;
pub(crate) mod linalg;
mod normals;
mod pca;
mod ransac;
mod walls;

pub use circle::{fit_circle, CircleFit};
pub use footprint::{footprint, Footprint, FootprintParams};
pub use normals::{estimate_normals, LocalSurface};
pub use pca::{principal_axes, wall_yaw, Alignment};
pub use ransac::{fit_plane, least_squares_plane, Orientation, Plane, PlaneFit, RansacOptions};
pub use walls::{wall_grid, WallGrid, WallGridParams};

use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use crate::filter::Downsampled;
use crate::pipeline::types::StageTiming;
use crate::types::Neck;
use rayon::prelude::*;
use std::time::Instant;

/// What a point is, after segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum SurfaceClass {
    Floor = 0,
    Ceiling = 1,
    Wall = 2,
    Neck = 3,
    /// Inside the chamber and not on its shell: cables, brackets, ladder, clutter, mist.
    Interior = 10,
    /// Outside the chamber: below the floor, above the ceiling away from the neck.
    Outside = 11,
}

impl SurfaceClass {
    /// Floor, ceiling, walls and neck form the chamber's shell.
    pub fn is_shell(&self) -> bool {
        matches!(
            self,
            SurfaceClass::Floor | SurfaceClass::Ceiling | SurfaceClass::Wall | SurfaceClass::Neck
        )
    }
}

/// Options of [`segment`].
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentOptions {
    /// Neighbours for the local normals.
    pub normal_k: usize,
    /// A point whose normal is within this angle (radians) of z lies on a horizontal surface.
    pub horizontal_angle: f64,
    /// A point whose normal is within this angle of the xy plane lies on a vertical surface.
    pub vertical_angle: f64,
    /// Largest tilt of the floor and ceiling planes (radians).
    pub horizontal_plane_angle: f64,
    /// RANSAC settings for all planes (the seed is varied per plane).
    pub ransac: RansacOptions,
    /// Horizontal planes tried, largest first.
    pub max_horizontal_planes: usize,
    /// A floor or ceiling plane must cover at least this share of the plan area (occupied 10 cm
    /// cells) of the largest horizontal plane.
    pub min_plane_share: f64,
    /// Least chamber height (metres).
    pub min_height: f64,
    /// Points within this distance (metres) of the floor or ceiling plane belong to it.
    pub surface_band: f64,
    /// Plan cell of the wall footprint grid; `None` = max(2 × leaf, 2 cm).
    pub wall_cell: Option<f64>,
    /// Height bins of a wall column.
    pub wall_bins: usize,
    /// Share of the height bins a wall column must cover.
    pub wall_coverage: f64,
    /// Share a cell next to a wall cell must cover to join it (noise across the cell border).
    pub wall_weak_coverage: f64,
    /// Wall components smaller than this (bounding-box diagonal, metres) are not walls (ladder rails).
    pub wall_min_extent: f64,
    /// Vertical RANSAC planes tried on the wall footprint.
    pub max_wall_planes: usize,
    /// Minimum inliers of a wall plane.
    pub min_wall_plane_points: usize,
    /// Neck: least number of shaft points above the ceiling.
    pub neck_min_points: usize,
    /// Plan cell (metres) for thinning the wall points handed to the contour; `None` = leaf / 2.
    pub wall_thin_cell: Option<f64>,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            normal_k: 10,
            horizontal_angle: 25f64.to_radians(),
            vertical_angle: 25f64.to_radians(),
            horizontal_plane_angle: 10f64.to_radians(),
            ransac: RansacOptions::default(),
            max_horizontal_planes: 6,
            min_plane_share: 0.2,
            min_height: 0.5,
            surface_band: 0.02,
            wall_cell: None,
            wall_bins: 24,
            wall_coverage: 0.35,
            wall_weak_coverage: 0.12,
            wall_min_extent: 0.4,
            max_wall_planes: 16,
            min_wall_plane_points: 40,
            neck_min_points: 30,
            wall_thin_cell: None,
        }
    }
}

/// A vertical wall plane and the plan extent of its inliers along it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WallPlane {
    pub plane: Plane,
    pub inliers: usize,
    pub rms: f64,
    /// Ends of the inliers' extent along the wall, in plan (input frame).
    pub start: [f64; 2],
    pub end: [f64; 2],
}

/// The result of segmentation.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// One class per point of the cloud given to [`segment`].
    pub labels: Vec<SurfaceClass>,
    /// One class per point of the downsampled cloud.
    pub down_labels: Vec<SurfaceClass>,
    pub alignment: Alignment,
    pub floor: Plane,
    pub ceiling: Plane,
    pub floor_rms: f64,
    pub ceiling_rms: f64,
    /// Floor and ceiling elevations at the floor's centroid.
    pub floor_z: f64,
    pub ceiling_z: f64,
    pub height: f64,
    pub walls: Vec<WallPlane>,
    pub neck: Option<Neck>,
    /// Plan xy (input frame) of the floor points of the downsampled cloud.
    pub floor_xy: Vec<[f64; 2]>,
    /// Plan xy (input frame) of the wall points, thinned to one mean per small plan cell.
    pub wall_xy: Vec<[f64; 2]>,
    /// Median distance between neighbouring floor points (metres).
    pub spacing: f64,
    /// Sub-stage timings (points in/out per sub-stage).
    pub stages: Vec<StageTiming>,
}

impl Segmentation {
    /// Indices of the points of the chamber's shell (floor, ceiling, walls, neck).
    pub fn shell_indices(&self) -> Vec<usize> {
        (0..self.labels.len())
            .filter(|&i| self.labels[i].is_shell())
            .collect()
    }

    /// Indices of the interior points (everything inside the chamber that is not shell).
    pub fn interior_indices(&self) -> Vec<usize> {
        (0..self.labels.len())
            .filter(|&i| self.labels[i] == SurfaceClass::Interior)
            .collect()
    }

    /// Number of points per class.
    pub fn count(&self, class: SurfaceClass) -> usize {
        self.labels.iter().filter(|&&c| c == class).count()
    }
}

fn timing(name: &str, t0: Instant, points_in: usize, points_out: usize) -> StageTiming {
    StageTiming {
        name: name.to_string(),
        ms: t0.elapsed().as_secs_f64() * 1e3,
        points_in,
        points_out,
    }
}

struct HorizontalPlanes {
    floor: PlaneFit,
    ceiling: PlaneFit,
}

/// Segments a cleaned cloud given its voxel downsampling (`down` must come from `cloud`).
pub fn segment(cloud: &PointCloud, down: &Downsampled, opts: &SegmentOptions) -> Result<Segmentation> {
    let pts = &down.cloud.positions;
    if pts.len() < 10 || down.leaf_of.len() != cloud.len() {
        return Err(Error::stage(
            "normals",
            format!("{} distinct positions are too few to find surfaces", pts.len()),
        ));
    }
    let mut stages = Vec::new();

    // 1. Normals.
    let t0 = Instant::now();
    let normals = estimate_normals(&down.cloud, opts.normal_k, 2.0 * down.leaf);
    let cos_h = opts.horizontal_angle.cos();
    let sin_v = opts.vertical_angle.sin();
    let horizontal: Vec<usize> = (0..pts.len())
        .filter(|&i| normals[i].normal[2].abs() >= cos_h)
        .collect();
    let vertical: Vec<usize> = (0..pts.len())
        .filter(|&i| normals[i].normal[2].abs() <= sin_v)
        .collect();
    stages.push(timing("normals", t0, pts.len(), pts.len()));

    // 2. Floor and ceiling.
    let t0 = Instant::now();
    let hp = floor_and_ceiling(pts, &normals, &horizontal, &vertical, opts)?;
    let (floor, ceiling) = (hp.floor.plane, hp.ceiling.plane);
    let (mut fx, mut fy) = (0.0, 0.0);
    for &i in &hp.floor.inliers {
        fx += pts[i][0];
        fy += pts[i][1];
    }
    let nf = hp.floor.inliers.len() as f64;
    let (fx, fy) = (fx / nf, fy / nf);
    let floor_z = floor.z_at(fx, fy);
    let ceiling_z = ceiling.z_at(fx, fy);
    let height = ceiling_z - floor_z;
    stages.push(timing(
        "floor_ceiling",
        t0,
        horizontal.len(),
        hp.floor.inliers.len() + hp.ceiling.inliers.len(),
    ));

    // 3. PCA main axes and alignment.
    let t0 = Instant::now();
    let band_lo = floor_z + opts.surface_band;
    let band_hi = ceiling_z - opts.surface_band;
    let inside: Vec<[f64; 3]> = pts
        .iter()
        .filter(|p| p[2] > band_lo && p[2] < band_hi)
        .copied()
        .collect();
    let (centroid, variances, axes) = principal_axes(&inside)
        .or_else(|| principal_axes(pts))
        .ok_or_else(|| Error::stage("pca_align", "no points between floor and ceiling"))?;
    let major = axes[2];
    let pca_angle = major[1].atan2(major[0]);
    let vnormals: Vec<[f64; 2]> = vertical
        .iter()
        .filter(|&&i| pts[i][2] > band_lo && pts[i][2] < band_hi)
        .map(|&i| [normals[i].normal[0], normals[i].normal[1]])
        .collect();
    let yaw = wall_yaw(&vnormals, pca_angle);
    let alignment = Alignment {
        centroid,
        variances,
        axes,
        yaw,
    };
    stages.push(timing("pca_align", t0, inside.len(), inside.len()));

    // 4. Walls: footprint grid + vertical planes.
    let t0 = Instant::now();
    let margin = (2.0 * opts.surface_band).max(0.04);
    let z_lo = floor_z + margin;
    let z_hi = ceiling_z - margin;
    let cell = opts.wall_cell.unwrap_or((2.0 * down.leaf).max(0.02));
    let vxy: Vec<[f64; 2]> = vertical
        .iter()
        .map(|&i| alignment.to_aligned([pts[i][0], pts[i][1]]))
        .collect();
    let vz: Vec<f64> = vertical.iter().map(|&i| pts[i][2]).collect();
    let grid = wall_grid(
        &vxy,
        &vz,
        &WallGridParams {
            cell,
            bins: opts.wall_bins,
            z_lo,
            z_hi,
            coverage: opts.wall_coverage,
            min_extent: opts.wall_min_extent,
        },
    )
    .ok_or_else(|| {
        Error::stage(
            "walls",
            format!(
                "no vertical surface between the floor (z = {floor_z:.3}) and the ceiling (z = {ceiling_z:.3})"
            ),
        )
    })?;
    let mut is_wall = vec![false; pts.len()];
    let mut wall_idx = Vec::new();
    for (k, &i) in vertical.iter().enumerate() {
        let z = pts[i][2];
        if z > z_lo - margin * 0.5 && z < z_hi + margin * 0.5 && grid.is_wall(vxy[k], opts.wall_weak_coverage)
        {
            is_wall[i] = true;
            wall_idx.push(i);
        }
    }
    let min_wall = (opts.min_wall_plane_points).max(20);
    if wall_idx.len() < min_wall * 2 {
        return Err(Error::stage(
            "walls",
            format!(
                "found {} wall points: no walls rising from the floor (z = {floor_z:.3}) to the ceiling \
                 (z = {ceiling_z:.3})",
                wall_idx.len()
            ),
        ));
    }
    let wall_planes = wall_planes(
        pts,
        &normals,
        &wall_idx,
        &vertical,
        &mut is_wall,
        z_lo,
        z_hi,
        opts,
    );
    let n_wall = is_wall.iter().filter(|&&w| w).count();
    stages.push(timing("walls", t0, vertical.len(), n_wall));

    // 5. Neck.
    let t0 = Instant::now();
    let neck = find_neck(pts, &normals, &ceiling, floor_z, ceiling_z, opts);
    stages.push(timing("neck", t0, pts.len(), usize::from(neck.is_some())));

    // 6. Labels.
    let t0 = Instant::now();
    let classify = |p: &[f64; 3], wall: bool| -> SurfaceClass {
        let df = floor.signed_distance(p);
        let dc = ceiling.signed_distance(p);
        if df.abs() <= opts.surface_band {
            SurfaceClass::Floor
        } else if df < 0.0 {
            SurfaceClass::Outside
        } else if dc.abs() <= opts.surface_band {
            match neck {
                Some(n) if (p[0] - n.center[0]).hypot(p[1] - n.center[1]) < n.radius - opts.surface_band => {
                    SurfaceClass::Neck
                }
                _ => SurfaceClass::Ceiling,
            }
        } else if dc > 0.0 {
            match neck {
                Some(n) if (p[0] - n.center[0]).hypot(p[1] - n.center[1]) <= n.radius + 0.1 => {
                    SurfaceClass::Neck
                }
                _ => SurfaceClass::Outside,
            }
        } else if wall {
            SurfaceClass::Wall
        } else {
            SurfaceClass::Interior
        }
    };
    let down_labels: Vec<SurfaceClass> = pts
        .par_iter()
        .zip(is_wall.par_iter())
        .map(|(p, &w)| classify(p, w))
        .collect();
    let labels: Vec<SurfaceClass> = cloud
        .positions
        .par_iter()
        .zip(down.leaf_of.par_iter())
        .with_min_len(1024)
        .map(|(p, &l)| classify(p, is_wall[l as usize]))
        .collect();

    let floor_xy: Vec<[f64; 2]> = (0..pts.len())
        .filter(|&i| down_labels[i] == SurfaceClass::Floor)
        .map(|i| [pts[i][0], pts[i][1]])
        .collect();
    if floor_xy.len() < 10 {
        return Err(Error::stage("floor_ceiling", "fewer than 10 floor points"));
    }
    let wall_pts: Vec<[f64; 2]> = (0..pts.len())
        .filter(|&i| down_labels[i] == SurfaceClass::Wall)
        .map(|i| [pts[i][0], pts[i][1]])
        .collect();
    let wall_xy = thin_plan(&wall_pts, opts.wall_thin_cell.unwrap_or(down.leaf * 0.5));
    let spacing = plan_spacing(&floor_xy).unwrap_or(down.leaf);
    stages.push(timing(
        "shell_interior",
        t0,
        cloud.len(),
        labels.iter().filter(|c| c.is_shell()).count(),
    ));

    Ok(Segmentation {
        labels,
        down_labels,
        alignment,
        floor,
        ceiling,
        floor_rms: hp.floor.rms,
        ceiling_rms: hp.ceiling.rms,
        floor_z,
        ceiling_z,
        height,
        walls: wall_planes,
        neck,
        floor_xy,
        wall_xy,
        spacing,
        stages,
    })
}

/// Sequential RANSAC over the horizontal-surface points; floor = the lowest large plane, ceiling =
/// the highest large plane at least `min_height` above it.
fn floor_and_ceiling(
    pts: &[[f64; 3]],
    normals: &[LocalSurface],
    horizontal: &[usize],
    vertical: &[usize],
    opts: &SegmentOptions,
) -> Result<HorizontalPlanes> {
    const STAGE: &str = "floor_ceiling";
    if horizontal.len() < 30 {
        return Err(Error::stage(
            STAGE,
            format!(
                "no floor: only {} points lie on horizontal surfaces (of {})",
                horizontal.len(),
                pts.len()
            ),
        ));
    }
    let orient = Orientation::Horizontal {
        max_angle: opts.horizontal_plane_angle,
    };
    let min_inliers = 30usize.max(horizontal.len() / 100);
    let mut remaining: Vec<usize> = horizontal.to_vec();
    let mut planes: Vec<PlaneFit> = Vec::new();
    for k in 0..opts.max_horizontal_planes {
        let ro = RansacOptions {
            seed: opts.ransac.seed.wrapping_add(k as u64 * 7919),
            ..opts.ransac.clone()
        };
        let Some(fit) = fit_plane(pts, &remaining, Some(normals), orient, &ro) else {
            break;
        };
        if fit.inliers.len() < min_inliers {
            break;
        }
        let pl = fit.plane;
        let t2 = 2.0 * opts.ransac.threshold;
        remaining.retain(|&i| pl.signed_distance(&pts[i]).abs() > t2);
        planes.push(fit);
        if remaining.len() < min_inliers {
            break;
        }
    }
    if planes.is_empty() {
        return Err(Error::stage(STAGE, "no floor: no horizontal plane found"));
    }
    // Size by plan area covered (occupied 10 cm cells), not by point count: the scanner sees the
    // floor at grazing angles, often with a fraction of the ceiling's density.
    let cells_of = |f: &PlaneFit| {
        let mut set = std::collections::HashSet::new();
        for &i in &f.inliers {
            set.insert(((pts[i][0] / 0.1).floor() as i64, (pts[i][1] / 0.1).floor() as i64));
        }
        set.len()
    };
    let sized: Vec<(usize, PlaneFit)> = planes.into_iter().map(|f| (cells_of(&f), f)).collect();
    let largest = sized.iter().map(|p| p.0).max().unwrap_or(0);
    let z_of = |f: &PlaneFit| {
        let n = f.inliers.len() as f64;
        let (x, y) = f
            .inliers
            .iter()
            .fold((0.0, 0.0), |a, &i| (a.0 + pts[i][0] / n, a.1 + pts[i][1] / n));
        f.plane.z_at(x, y)
    };
    let extent_ok = |f: &PlaneFit| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &i in &f.inliers {
            for k in 0..2 {
                lo[k] = lo[k].min(pts[i][k]);
                hi[k] = hi[k].max(pts[i][k]);
            }
        }
        hi[0] - lo[0] >= 0.3 && hi[1] - lo[1] >= 0.3
    };
    let mut sized: Vec<(usize, f64, PlaneFit)> = sized
        .into_iter()
        .filter(|(_, f)| extent_ok(f))
        .map(|(cells, f)| (cells, z_of(&f), f))
        .collect();
    sized.sort_by(|a, b| a.1.total_cmp(&b.1));
    let share = |c: usize| c as f64 / largest.max(1) as f64;
    let big_enough = |c: usize| share(c) >= opts.min_plane_share;
    // A floor mostly hidden under cables, clutter and their shadows can cover less than the share of
    // the ceiling's area; when only one level is large, the lowest plane well below it that is still
    // half a square metre (50 cells) and half the share counts as the floor.
    let levels = sized.iter().filter(|p| big_enough(p.0)).map(|p| p.1);
    let (lo, hi) = levels.fold((f64::INFINITY, f64::NEG_INFINITY), |a, z| {
        (a.0.min(z), a.1.max(z))
    });
    let hidden_floor = (hi - lo < opts.min_height)
        .then(|| {
            sized.iter().position(|p| {
                p.1 < hi - opts.min_height && p.0 >= 50 && share(p.0) >= 0.5 * opts.min_plane_share
            })
        })
        .flatten();
    let mut big: Vec<(f64, PlaneFit)> = sized
        .into_iter()
        .enumerate()
        .filter(|(k, p)| big_enough(p.0) || Some(*k) == hidden_floor)
        .map(|(_, p)| (p.1, p.2))
        .collect();
    if big.is_empty() {
        return Err(Error::stage(
            STAGE,
            "no floor: no horizontal plane at least 0.3 m wide",
        ));
    }
    let floor_z = big[0].0;
    let top = big.len() - 1;
    if big[top].0 - floor_z < opts.min_height {
        // One level only: is it a floor (walls above) or a ceiling (walls below)?
        let (mut above, mut below) = (0usize, 0usize);
        for &i in vertical {
            if pts[i][2] > floor_z + opts.surface_band {
                above += 1;
            } else if pts[i][2] < floor_z - opts.surface_band {
                below += 1;
            }
        }
        let msg = if below > above && below > 50 {
            format!(
                "no floor: the only horizontal surface (z = {floor_z:.3}) has the walls below it, so it is \
                 a ceiling"
            )
        } else if above < 50 {
            format!(
                "only one horizontal surface (z = {floor_z:.3}) and nothing standing on it: a single plane \
                 or a bare floor is not a well"
            )
        } else {
            format!(
                "no ceiling: the floor is at z = {floor_z:.3} but no large horizontal plane lies {:.2} m or \
                 more above it",
                opts.min_height
            )
        };
        return Err(Error::stage(STAGE, msg));
    }
    let ceiling = big.swap_remove(top).1;
    let floor = big.swap_remove(0).1;
    Ok(HorizontalPlanes { floor, ceiling })
}

/// Vertical RANSAC planes over the wall footprint points; points of the vertical-surface set that lie
/// on a found plane within its extent join the walls (shadowed or sparse stretches).
#[allow(clippy::too_many_arguments)]
fn wall_planes(
    pts: &[[f64; 3]],
    normals: &[LocalSurface],
    wall_idx: &[usize],
    vertical: &[usize],
    is_wall: &mut [bool],
    z_lo: f64,
    z_hi: f64,
    opts: &SegmentOptions,
) -> Vec<WallPlane> {
    let orient = Orientation::Vertical {
        max_angle: 5f64.to_radians(),
    };
    let mut remaining = wall_idx.to_vec();
    let mut out = Vec::new();
    let t = opts.ransac.threshold;
    for k in 0..opts.max_wall_planes {
        if remaining.len() < opts.min_wall_plane_points {
            break;
        }
        let ro = RansacOptions {
            seed: opts.ransac.seed.wrapping_add(1_000_003 + k as u64 * 104_729),
            ..opts.ransac.clone()
        };
        let Some(fit) = fit_plane(pts, &remaining, Some(normals), orient, &ro) else {
            break;
        };
        if fit.inliers.len() < opts.min_wall_plane_points {
            break;
        }
        // Extent along the wall (in plan).
        let n = fit.plane.normal;
        let dir = {
            let l = n[0].hypot(n[1]).max(1e-12);
            [-n[1] / l, n[0] / l]
        };
        let origin = pts[fit.inliers[0]];
        let along = |p: &[f64; 3]| (p[0] - origin[0]) * dir[0] + (p[1] - origin[1]) * dir[1];
        let mut us: Vec<f64> = fit.inliers.iter().map(|&i| along(&pts[i])).collect();
        us.sort_by(f64::total_cmp);
        let (u0, u1) = (us[0], us[us.len() - 1]);
        if u1 - u0 < 0.2 {
            let pl = fit.plane;
            remaining.retain(|&i| pl.signed_distance(&pts[i]).abs() > t);
            continue;
        }
        let cos_n = opts.ransac.normal_angle.cos();
        for &i in vertical {
            if is_wall[i] {
                continue;
            }
            let p = &pts[i];
            if p[2] < z_lo || p[2] > z_hi || fit.plane.signed_distance(p).abs() > t * 0.7 {
                continue;
            }
            let u = along(p);
            if u < u0 || u > u1 {
                continue;
            }
            if linalg::dot(normals[i].normal, n).abs() >= cos_n {
                is_wall[i] = true;
            }
        }
        let pl = fit.plane;
        remaining.retain(|&i| pl.signed_distance(&pts[i]).abs() > t);
        let o2 = [origin[0], origin[1]];
        out.push(WallPlane {
            plane: fit.plane,
            inliers: fit.inliers.len(),
            rms: fit.rms,
            start: [o2[0] + dir[0] * u0, o2[1] + dir[1] * u0],
            end: [o2[0] + dir[0] * u1, o2[1] + dir[1] * u1],
        });
    }
    out
}

/// The neck shaft: vertical-surface points above the ceiling, a robust circle in plan.
fn find_neck(
    pts: &[[f64; 3]],
    normals: &[LocalSurface],
    ceiling: &Plane,
    floor_z: f64,
    ceiling_z: f64,
    opts: &SegmentOptions,
) -> Option<Neck> {
    let sin_v = opts.vertical_angle.sin();
    let above: Vec<usize> = (0..pts.len())
        .filter(|&i| ceiling.signed_distance(&pts[i]) > 2.0 * opts.surface_band)
        .collect();
    let shaft: Vec<[f64; 2]> = above
        .iter()
        .filter(|&&i| normals[i].normal[2].abs() <= sin_v)
        .map(|&i| [pts[i][0], pts[i][1]])
        .collect();
    if shaft.len() < opts.neck_min_points {
        return None;
    }
    let fit = fit_circle(&shaft, 0.01)?;
    let plausible = fit.radius >= 0.1
        && fit.radius <= 0.5 * (ceiling_z - floor_z).max(1.5)
        && fit.rms <= 0.05
        && fit.inliers * 2 >= shaft.len();
    if !plausible {
        return None;
    }
    // Top: a high quantile of the shaft points near the circle (robust to a stray point).
    let band = (3.0 * fit.rms).max(0.02);
    let mut zs: Vec<f64> = above
        .iter()
        .filter(|&&i| {
            let d = (pts[i][0] - fit.center[0]).hypot(pts[i][1] - fit.center[1]);
            (d - fit.radius).abs() <= band
        })
        .map(|&i| pts[i][2])
        .collect();
    if zs.is_empty() {
        return None;
    }
    zs.sort_by(f64::total_cmp);
    let k = ((zs.len() as f64 * 0.995) as usize).min(zs.len() - 1);
    Some(Neck {
        center: fit.center,
        radius: fit.radius,
        top_z: zs[k],
    })
}

/// One mean point per occupied plan cell of size `cell`.
fn thin_plan(xy: &[[f64; 2]], cell: f64) -> Vec<[f64; 2]> {
    use std::collections::HashMap;
    if xy.is_empty() || cell <= 0.0 {
        return xy.to_vec();
    }
    let mut acc: HashMap<(i64, i64), ([f64; 2], u32)> = HashMap::with_capacity(xy.len());
    for p in xy {
        let key = ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        let e = acc.entry(key).or_insert(([0.0, 0.0], 0));
        e.0[0] += p[0];
        e.0[1] += p[1];
        e.1 += 1;
    }
    let mut out: Vec<((i64, i64), [f64; 2])> = acc
        .into_iter()
        .map(|(k, (s, n))| (k, [s[0] / n as f64, s[1] / n as f64]))
        .collect();
    out.sort_by_key(|a| a.0);
    out.into_iter().map(|(_, p)| p).collect()
}

/// Median nearest-neighbour distance of plan points (2-D, via a flat 3-D index).
fn plan_spacing(xy: &[[f64; 2]]) -> Option<f64> {
    let c = PointCloud::from_positions(xy.iter().map(|p| [p[0], p[1], 0.0]).collect());
    crate::filter::estimate_spacing(&c, 2000)
}

#[cfg(test)]
pub(crate) mod testwell {
    //! A small synthetic well for unit tests: a rotated rectangular room with a neck, a cable, a
    //! ladder rail, noise and outliers.
    use crate::rng::Rng;

    pub struct Well {
        pub points: Vec<[f64; 3]>,
        /// Aligned-frame half sizes, yaw, centre.
        pub half: [f64; 2],
        pub yaw: f64,
        pub center: [f64; 2],
        pub floor_z: f64,
        pub ceiling_z: f64,
        pub neck_center: [f64; 2],
        pub neck_radius: f64,
        pub neck_top: f64,
        /// Index range of the cable points.
        pub cable: std::ops::Range<usize>,
    }

    pub fn well(seed: u64, noise: f64) -> Well {
        let mut r = Rng::new(seed);
        let (hx, hy) = (1.6, 0.75);
        let (fz, cz) = (-1.2, 0.8);
        let (nc, nr, nt) = ([0.5, 0.1], 0.35, 1.3);
        let yaw = 0.4f64;
        let center = [0.3, -0.2];
        let mut a: Vec<[f64; 3]> = Vec::new();
        let dens = 2500.0; // points per m²
        let area = |a: &mut Vec<[f64; 3]>, r: &mut Rng, n: f64, f: &dyn Fn(&mut Rng) -> Option<[f64; 3]>| {
            for _ in 0..(n * dens) as usize {
                if let Some(p) = f(r) {
                    a.push(p);
                }
            }
        };
        let cable_r = 0.03;
        // Floor, with the cable's shadow line missing.
        area(&mut a, &mut r, 4.0 * hx * hy, &|r| {
            let (x, y) = (r.range(-hx, hx), r.range(-hy, hy));
            Some([x, y, fz])
        });
        // Ceiling with the neck opening.
        area(&mut a, &mut r, 4.0 * hx * hy, &|r| {
            let (x, y) = (r.range(-hx, hx), r.range(-hy, hy));
            ((x - nc[0]).hypot(y - nc[1]) > nr).then_some([x, y, cz])
        });
        // Walls.
        for (len, fixed, along_x) in [
            (2.0 * hx, -hy, true),
            (2.0 * hx, hy, true),
            (2.0 * hy, -hx, false),
            (2.0 * hy, hx, false),
        ] {
            area(&mut a, &mut r, len * (cz - fz), &|r| {
                let u = r.range(-len / 2.0, len / 2.0);
                let z = r.range(fz, cz);
                Some(if along_x { [u, fixed, z] } else { [fixed, u, z] })
            });
        }
        // Neck shaft.
        area(&mut a, &mut r, std::f64::consts::TAU * nr * (nt - cz), &|r| {
            let t = r.range(0.0, std::f64::consts::TAU);
            Some([nc[0] + nr * t.cos(), nc[1] + nr * t.sin(), r.range(cz, nt)])
        });
        // Ladder rail (vertical cylinder, radius 1.5 cm) under the neck.
        area(&mut a, &mut r, 0.1 * (cz - fz), &|r| {
            let t = r.range(0.0, std::f64::consts::TAU);
            Some([
                nc[0] + 0.015 * t.cos(),
                nc[1] + 0.2 + 0.015 * t.sin(),
                r.range(fz, cz),
            ])
        });
        let c0 = a.len();
        // A cable along x at y = 0.3, z = -0.6 (upper half seen).
        area(
            &mut a,
            &mut r,
            2.0 * hx * std::f64::consts::PI * cable_r * 3.0,
            &|r| {
                let t = r.range(0.0, std::f64::consts::PI);
                Some([
                    r.range(-hx, hx),
                    0.3 + cable_r * t.cos(),
                    -0.6 + cable_r * t.sin(),
                ])
            },
        );
        let c1 = a.len();
        // Noise, rotation, outliers.
        let (s, c) = yaw.sin_cos();
        let mut pts: Vec<[f64; 3]> = a
            .iter()
            .map(|p| {
                let q = [
                    p[0] + r.gauss(0.0, noise),
                    p[1] + r.gauss(0.0, noise),
                    p[2] + r.gauss(0.0, noise),
                ];
                [
                    center[0] + c * q[0] - s * q[1],
                    center[1] + s * q[0] + c * q[1],
                    q[2],
                ]
            })
            .collect();
        for _ in 0..300 {
            pts.push([r.range(-3.0, 3.0), r.range(-3.0, 3.0), r.range(-1.5, 1.5)]);
        }
        let nc_in = [
            center[0] + c * nc[0] - s * nc[1],
            center[1] + s * nc[0] + c * nc[1],
        ];
        Well {
            points: pts,
            half: [hx, hy],
            yaw,
            center,
            floor_z: fz,
            ceiling_z: cz,
            neck_center: nc_in,
            neck_radius: nr,
            neck_top: nt,
            cable: c0..c1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::{radius_outlier, voxel_downsample, RadiusOutlierOptions, VoxelOptions};

    fn run(points: Vec<[f64; 3]>) -> Result<(PointCloud, Segmentation)> {
        let raw = PointCloud::from_positions(points);
        let ror = radius_outlier(&raw, &RadiusOutlierOptions::default())?;
        let clean = raw.filter_mask(&ror.keep);
        let down = voxel_downsample(&clean, &VoxelOptions::default())?;
        let seg = segment(&clean, &down, &SegmentOptions::default())?;
        Ok((clean, seg))
    }

    #[test]
    fn box_room_heights_walls_neck_and_labels() {
        let w = testwell::well(1, 0.003);
        let (clean, seg) = run(w.points.clone()).unwrap();
        assert!((seg.floor_z - w.floor_z).abs() < 0.003, "floor {}", seg.floor_z);
        assert!(
            (seg.ceiling_z - w.ceiling_z).abs() < 0.003,
            "ceiling {}",
            seg.ceiling_z
        );
        let yaw_err = (seg.alignment.yaw - w.yaw).abs();
        assert!(
            yaw_err < 0.5f64.to_radians(),
            "yaw {} vs {}",
            seg.alignment.yaw,
            w.yaw
        );
        let neck = seg.neck.expect("neck");
        assert!((neck.radius - w.neck_radius).abs() < 0.01, "{neck:?}");
        assert!((neck.center[0] - w.neck_center[0]).hypot(neck.center[1] - w.neck_center[1]) < 0.01);
        assert!((neck.top_z - w.neck_top).abs() < 0.02, "{neck:?}");
        assert!(seg.walls.len() >= 4, "{} wall planes", seg.walls.len());
        // Wall points sit on the outline of the room.
        let al = Alignment {
            yaw: w.yaw,
            centroid: [w.center[0], w.center[1], 0.0],
            ..seg.alignment
        };
        let mut off = 0;
        for p in &seg.wall_xy {
            let q = al.to_aligned(*p);
            let d = (q[0].abs() - w.half[0]).abs().min((q[1].abs() - w.half[1]).abs());
            if d > 0.02 {
                off += 1;
            }
        }
        assert!(
            off * 100 <= seg.wall_xy.len(),
            "{off} of {} wall points off the outline",
            seg.wall_xy.len()
        );
        // Wall footprint complete: every 5 cm of the perimeter has wall points.
        let mut covered = 0;
        let mut total = 0;
        let (hx, hy) = (w.half[0], w.half[1]);
        let mut samples = Vec::new();
        for k in 0..(2.0 * hx / 0.05) as usize {
            let x = -hx + 0.025 + k as f64 * 0.05;
            samples.push([x, -hy]);
            samples.push([x, hy]);
        }
        for k in 0..(2.0 * hy / 0.05) as usize {
            let y = -hy + 0.025 + k as f64 * 0.05;
            samples.push([-hx, y]);
            samples.push([hx, y]);
        }
        for s in &samples {
            total += 1;
            if seg.wall_xy.iter().any(|p| {
                let q = al.to_aligned(*p);
                (q[0] - s[0]).hypot(q[1] - s[1]) < 0.04
            }) {
                covered += 1;
            }
        }
        assert!(
            covered * 100 >= total * 98,
            "{covered}/{total} of the perimeter has wall points"
        );
        // The cable is interior.
        let cable_pts: Vec<usize> = (0..clean.len())
            .filter(|&i| {
                let p = al.to_aligned([clean.positions[i][0], clean.positions[i][1]]);
                (p[1] - 0.3).abs() < 0.04
                    && (clean.positions[i][2] + 0.6).abs() < 0.04
                    && p[0].abs() < w.half[0] - 0.1
            })
            .collect();
        let interior = cable_pts
            .iter()
            .filter(|&&i| seg.labels[i] == SurfaceClass::Interior)
            .count();
        assert!(
            interior as f64 >= 0.97 * cable_pts.len() as f64,
            "{interior}/{}",
            cable_pts.len()
        );
        assert!(seg.count(SurfaceClass::Floor) > 5000);
        assert!(seg.count(SurfaceClass::Neck) > 500);
        assert_eq!(seg.labels.len(), clean.len());
        let _ = w.cable;
    }

    #[test]
    fn repeatable() {
        let w = testwell::well(2, 0.004);
        let a = run(w.points.clone()).unwrap().1;
        let b = run(w.points).unwrap().1;
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.floor, b.floor);
        assert_eq!(a.wall_xy, b.wall_xy);
    }
}
