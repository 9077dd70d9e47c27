//! Cable reconstruction: from the interior points of a well (everything that is not floor, ceiling,
//! walls or neck) to one ordered centreline and one radius per cable, each end extended to the wall
//! it enters.
//!
//! Stages (see `docs/algorithms/cables.md`):
//! 1. voxel downsampling, density measures ([`prep`]);
//! 2. a maximum inscribed circle per seed: local direction by PCA, the circle through the seed
//!    fitted to its cross-section by sampled hypotheses and a robust geometric fit ([`fit`]); planes, edges, blobs, thin rungs and wide
//!    drums give nothing, which is how ladder steps, brackets, boxes and mist are dropped by shape;
//! 3. the L1-medial skeleton of those medial points, direction-aware ([`l1`]);
//! 4. branches traced by position/direction/radius continuity and bridged across gaps ([`trace`]);
//! 5. cross-section circle fits on owned points put every vertex on the axis and give the radius
//!    ([`refine`]); 6. ladders (vertical members and the rungs between them) and short pieces are
//!    dropped; ends are extended to the walls ([`walls`]).

pub mod fit;
pub mod fit_dense;
pub mod geom;
pub mod grow;
pub mod l1;
pub mod pair;
pub mod prep;
pub mod refine;
pub mod synth;
pub mod trace;
pub mod walls;

use crate::cloud::{PointCloud, SpatialIndex};
use crate::deadline::Deadline;
use crate::error::{Error, Result};
use crate::pipeline::types::{Cable, CableEnd, Segment};
use crate::types::Neck;
use geom::*;
use rayon::prelude::*;

/// What the cable stage knows about the chamber (all in the input frame).
#[derive(Debug, Clone, Default)]
pub struct CableContext {
    pub floor_z: f64,
    pub ceiling_z: f64,
    /// Floor outline (inner wall faces), counter-clockwise.
    pub contour: Vec<[f64; 2]>,
    /// The outline vectorised; cable ends record an index into it.
    pub segments: Vec<Segment>,
    pub neck: Option<Neck>,
    /// Measured point spacing of the scan (metres); 0 or non-finite: measured here.
    pub spacing: f64,
}

/// Options of the cable stage. Every length that depends on the scan is derived from the measured
/// density unless set here.
#[derive(Debug, Clone, PartialEq)]
pub struct CableOptions {
    /// Smallest and largest plausible cable radius (metres).
    pub min_radius: f64,
    pub max_radius: f64,
    /// Voxel size of the working cloud; `None`: min_radius / 3.
    pub voxel: Option<f64>,
    /// Largest stretch of missing data bridged along a cable (metres).
    pub max_gap: f64,
    /// Cables shorter than this (after joining, before extension) are dropped.
    pub min_length: f64,
    /// Largest distance an end is extended along its direction to reach a wall.
    pub max_extension: f64,
    /// Standard cable diameters (metres) to snap radii to; empty: no snapping.
    pub standard_diameters: Vec<f64>,
    /// Snap only when the measured diameter is within this fraction of a standard one.
    pub snap_tolerance: f64,
    /// Output centreline vertex spacing (metres).
    pub output_step: f64,
    /// Track each cable further along its own axis (fixed-radius slab fits) before joining.
    pub grow: bool,
    /// Search a touching partner along every found cable (circles tangent to it among the points
    /// on no cable's tube) before growing.
    pub pairs: bool,
    /// Stop with a stage error once this has passed (checked between steps and inside the
    /// per-seed and per-iteration loops).
    pub deadline: Deadline,
}

impl Default for CableOptions {
    fn default() -> Self {
        CableOptions {
            min_radius: 0.015,
            max_radius: 0.08,
            voxel: None,
            max_gap: 0.4,
            min_length: 0.3,
            max_extension: 0.6,
            standard_diameters: Vec::new(),
            snap_tolerance: 0.15,
            output_step: 0.03,
            grow: true,
            pairs: true,
            deadline: Deadline::NONE,
        }
    }
}

/// The parameters actually used (derived from density), for reports and docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivedParams {
    pub spacing: f64,
    pub voxel: f64,
    pub eps: f64,
    pub seed_grid: f64,
    pub rho: f64,
    pub h: f64,
}

/// Cables and what the stage derived, for diagnostics.
#[derive(Debug, Clone)]
pub struct CableReport {
    pub cables: Vec<Cable>,
    pub params: Option<DerivedParams>,
    pub working_points: usize,
    pub medial_points: usize,
    pub skeleton_points: usize,
    pub branches: usize,
    /// Wall-clock milliseconds per step.
    pub timings: Vec<(&'static str, f64)>,
    /// Intermediate geometry, for diagnostics.
    pub debug: CableDebug,
}

/// Intermediate geometry of one run (medial points, traced branches, joined and refined cables).
#[derive(Debug, Clone, Default)]
pub struct CableDebug {
    pub medial: Vec<fit::AxisPoint>,
    pub branches: Vec<Vec<V3>>,
    pub joined: Vec<Vec<V3>>,
    /// Refined cables before the plausibility filters: centreline, radius, fitted fraction, support.
    pub refined: Vec<(Vec<V3>, f64, f64, usize)>,
}

fn validate(opts: &CableOptions) -> Result<()> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(opts.min_radius) || !pos(opts.max_radius) || opts.min_radius >= opts.max_radius {
        return Err(Error::Invalid(format!(
            "cable radius range must be 0 < min_radius < max_radius, got {} .. {}",
            opts.min_radius, opts.max_radius
        )));
    }
    if let Some(v) = opts.voxel {
        if !pos(v) {
            return Err(Error::Invalid(format!("cable voxel size must be > 0, got {v}")));
        }
    }
    for (name, v) in [
        ("max_gap", opts.max_gap),
        ("min_length", opts.min_length),
        ("max_extension", opts.max_extension),
        ("snap_tolerance", opts.snap_tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::Invalid(format!(
                "cable option {name} must be ≥ 0, got {v}"
            )));
        }
    }
    if !pos(opts.output_step) {
        return Err(Error::Invalid(format!(
            "cable output_step must be > 0, got {}",
            opts.output_step
        )));
    }
    if let Some(d) = opts.standard_diameters.iter().find(|d| !pos(**d)) {
        return Err(Error::Invalid(format!(
            "standard cable diameters must be > 0, got {d}"
        )));
    }
    Ok(())
}

/// Extracts the cables of a well interior. No cables (or nothing cable-like) gives an empty list.
pub fn extract_cables(interior: &PointCloud, ctx: &CableContext, opts: &CableOptions) -> Result<Vec<Cable>> {
    Ok(extract_cables_report(interior, ctx, opts)?.cables)
}

fn empty_report(params: Option<DerivedParams>, working: usize) -> CableReport {
    CableReport {
        cables: Vec::new(),
        params,
        working_points: working,
        medial_points: 0,
        skeleton_points: 0,
        branches: 0,
        timings: Vec::new(),
        debug: CableDebug::default(),
    }
}

/// [`extract_cables`] with the intermediate counts and derived parameters: [`prepare_cables`]
/// followed by [`CablePrep::complete`].
pub fn extract_cables_report(
    interior: &PointCloud,
    ctx: &CableContext,
    opts: &CableOptions,
) -> Result<CableReport> {
    prepare_cables(interior, ctx, opts)?.complete(&ctx.contour, &ctx.segments)
}

/// The cable stage up to the steps that need the chamber outline: steps 1–6 (working cloud, medial
/// circles, L1 skeleton, trace, refinement, the plausibility and ladder filters), which read only
/// the interior points and the context's `floor_z`, `ceiling_z` and `spacing`. The pipeline runs
/// it while the contour is extracted; [`CablePrep::complete`] then grows the cables within the
/// outline and extends their ends to the walls. The two together give exactly what
/// [`extract_cables_report`] gives.
#[derive(Debug)]
pub struct CablePrep(PrepState);

#[derive(Debug)]
enum PrepState {
    /// Nothing cable-like (too few points or medial points): the report is final.
    Done(Box<CableReport>),
    Ready(Box<Prepared>),
}

impl From<CableReport> for CablePrep {
    fn from(r: CableReport) -> Self {
        CablePrep(PrepState::Done(Box::new(r)))
    }
}

/// What steps 1–6 leave for the steps that need the outline.
#[derive(Debug)]
struct Prepared {
    opts: CableOptions,
    /// The context without outline (`contour` and `segments` empty).
    ctx: CableContext,
    timings: Vec<(&'static str, f64)>,
    /// Time since the last timing mark (the filters after refinement): counted into the next mark.
    pending: std::time::Duration,
    pts: Vec<V3>,
    index: SpatialIndex,
    keep: Vec<refine::Refined>,
    z_range: [f64; 2],
    eps: f64,
    h: f64,
    rp: refine::RefineParams,
    params: DerivedParams,
    medial_points: usize,
    skeleton_points: usize,
    branches: usize,
    debug: CableDebug,
}

/// Steps 1–6 of the cable stage (see [`CablePrep`]). `ctx.contour` and `ctx.segments` are not read
/// (they may be empty); the outline is handed to [`CablePrep::complete`].
pub fn prepare_cables(interior: &PointCloud, ctx: &CableContext, opts: &CableOptions) -> Result<CablePrep> {
    validate(opts)?;
    let mut timings: Vec<(&'static str, f64)> = Vec::new();
    let mut clock = std::time::Instant::now();
    let mut mark = |name: &'static str| {
        let now = std::time::Instant::now();
        timings.push((name, (now - clock).as_secs_f64() * 1000.0));
        clock = now;
    };
    let raw: Vec<V3> = interior
        .positions
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    if raw.len() < 30 {
        return Ok(empty_report(None, raw.len()).into());
    }
    // 1. Density and voxel downsampling.
    // Density probe on a fine working cloud: dense scans (about two dozen points within 5 cm) have
    // reliable normals and use the normal-based fits; sparse ones the normal-free fits. A scan is
    // dense when three quarters of its working points are: density falls with range, and a sparse
    // scan's interior can be half dense (the cables next to the scanner), where the normal-based
    // fits lose every distant cable (docs/algorithms/cables.md, step 1). The raw
    // spacing and the fine cloud (with its index and density) do not depend on each other: side
    // by side (the k-d tree builds are serial).
    let fine_voxel = opts.voxel.unwrap_or(opts.min_radius / 3.0);
    let (spacing, (fine, fine_index, d24, d24_q75)) = rayon::join(
        || {
            if ctx.spacing.is_finite() && ctx.spacing > 0.0 {
                ctx.spacing
            } else {
                let idx = SpatialIndex::new(&raw);
                prep::measure_spacing(&raw, &idx)
            }
        },
        || {
            let fine = prep::voxel_centroids(&raw, fine_voxel);
            if fine.len() < 30 {
                return (fine, None, 0.0, 0.0);
            }
            let fine_index = SpatialIndex::new(&fine);
            let q = prep::kth_neighbour_quantiles(&fine, &fine_index, 24, &[0.5, 0.75]);
            (fine, Some(fine_index), q[0], q[1])
        },
    );
    let Some(fine_index) = fine_index else {
        return Ok(empty_report(None, fine.len()).into());
    };
    let dense = d24_q75 <= DENSE_D24;
    let (voxel, pts, index) = if dense {
        let v = opts
            .voxel
            .unwrap_or_else(|| spacing.max(0.5 * opts.min_radius).max(1e-4));
        let p = prep::voxel_centroids(&raw, v);
        let i = SpatialIndex::new(&p);
        (v, p, i)
    } else {
        (fine_voxel, fine, fine_index)
    };
    if pts.len() < 30 {
        return Ok(empty_report(None, pts.len()).into());
    }
    mark("voxel");
    opts.deadline.check("cables")?;
    let (medial, eps, seed_grid, rho): (Vec<fit::AxisPoint>, f64, f64, f64) = if dense {
        let nrm = prep::normals(&pts, &index, 10);
        let mut thick: Vec<f64> = nrm.iter().map(|n| n.1).filter(|t| t.is_finite()).collect();
        let med_thick = if thick.is_empty() {
            voxel
        } else {
            let m = thick.len() / 2;
            thick.select_nth_unstable_by(m, f64::total_cmp);
            thick[m]
        };
        let eps = med_thick.max(0.3 * voxel).max(0.0015);
        let seed_grid = (3.0 * voxel).max(0.02);
        let rho = (4.0 * voxel).max(0.025).max(1.2 * opts.min_radius);
        let seeds = prep::voxel_representatives(&pts, seed_grid);
        let dp = fit_dense::DenseParams {
            rho,
            r_min: opts.min_radius,
            r_max: opts.max_radius,
            eps,
        };
        (
            fit_dense::axis_points(&pts, &nrm, &index, &seeds, &dp, &opts.deadline),
            eps,
            seed_grid,
            rho,
        )
    } else {
        // Neighbourhood radius from density: long enough along a cable for its direction and to
        // hold about two dozen points, within physical bounds.
        let rho = (1.2 * d24).clamp((2.0 * opts.min_radius).max(0.1), (2.5 * opts.max_radius).max(0.2));
        let seed_grid = (1.5 * voxel)
            .max(0.5 * spacing.min(0.03))
            .max(2.0 * opts.min_radius);
        // One seed per seed-grid cell, at least the smallest cable's diameter (2 r_min): two seeds
        // closer than that along a cable give nearly the same medial point, and seeding every
        // 1 cm point cost half as much again with no better cables (docs/algorithms/cables.md).
        let seeds: Vec<usize> = prep::voxel_representatives(&pts, seed_grid);
        let mut fp = fit::FitParams {
            rho,
            r_min: opts.min_radius,
            r_max: opts.max_radius,
            eps: 0.008,
            max_neighbours: 40,
            hypotheses: 32,
        };
        // Noise from a pilot run.
        let pilot: Vec<usize> = seeds
            .iter()
            .step_by((seeds.len() / 300).max(1))
            .copied()
            .collect();
        let mut pilot_rms: Vec<f64> = fit::axis_points(&pts, &index, &pilot, &fp, &opts.deadline)
            .into_iter()
            .map(|(_, r)| r)
            .collect();
        let sigma = if pilot_rms.len() >= 5 {
            let m = pilot_rms.len() / 2;
            pilot_rms.select_nth_unstable_by(m, f64::total_cmp);
            pilot_rms[m]
        } else {
            0.003
        };
        let eps = (2.5 * sigma).clamp(0.003, 0.012);
        fp.eps = eps;
        let medial = fit::axis_points(&pts, &index, &seeds, &fp, &opts.deadline)
            .into_iter()
            .map(|(a, _)| a)
            .collect();
        (medial, eps, seed_grid, rho)
    };
    mark("medial");
    opts.deadline.check("cables")?;
    let mut rs: Vec<f64> = medial.iter().map(|m| m.r).collect();
    let r_low = if rs.is_empty() {
        opts.min_radius
    } else {
        let k = rs.len() / 10;
        rs.select_nth_unstable_by(k, f64::total_cmp);
        rs[k]
    };
    let q: Vec<V3> = medial.iter().map(|m| m.p).collect();
    // One index of the medial points serves their spacing, the L1 contraction and the skeleton
    // radii below.
    let q_index = (q.len() >= 2).then(|| SpatialIndex::new(&q));
    let nn_m = match &q_index {
        Some(qi) => prep::measure_spacing(&q, qi),
        None => 0.0,
    };
    let h = if dense {
        (1.2 * r_low).clamp(0.025, 0.06).max(3.0 * voxel)
    } else {
        (1.2 * r_low)
            .max(2.5 * nn_m)
            .max(0.5 * d24)
            .clamp(0.025, 0.08)
            .max(3.0 * voxel)
    };
    let params = DerivedParams {
        spacing,
        voxel,
        eps,
        seed_grid,
        rho,
        h,
    };
    let (Some(q_index), true) = (q_index, medial.len() >= 5) else {
        return Ok(CableReport {
            medial_points: medial.len(),
            ..empty_report(Some(params), pts.len())
        }
        .into());
    };
    // 3. L1-medial skeleton of the medial points.
    let qd: Vec<V3> = medial.iter().map(|m| m.d).collect();
    let x0: Vec<V3> = prep::voxel_representatives(&q, 0.5 * h)
        .into_iter()
        .map(|i| q[i])
        .collect();
    let sk = l1::l1_medial_indexed(
        &q,
        &q_index,
        Some(&qd),
        x0,
        &l1::L1Options {
            h,
            dh: 0.25 * h,
            stages: 2,
            iterations: 4,
            mu: 0.35,
        },
        &opts.deadline,
    );
    mark("l1");
    opts.deadline.check("cables")?;
    let sk_r: Vec<f64> = sk
        .points
        .par_iter()
        .zip(&sk.dirs)
        .map(|(p, d)| {
            let nb = q_index.within(p, h);
            let mut s = 0.0;
            let mut w = 0.0;
            for j in nb {
                let c = dot(medial[j].d, *d).abs();
                if c > 0.9 {
                    s += medial[j].r * c;
                    w += c;
                }
            }
            if w > 0.0 {
                s / w
            } else {
                q_index
                    .nearest_one(p)
                    .map(|(j, _)| medial[j].r)
                    .unwrap_or(opts.min_radius)
            }
        })
        .collect();
    // 4. Branches, bridged into cables.
    let tp = trace::TraceParams {
        h,
        max_gap: opts.max_gap + 2.0 * h,
        sigma_start: 0.7,
        eps,
    };
    let branches = trace::trace(&sk.points, &sk.dirs, &sk.sigma, &sk_r, &tp);
    let joined = trace::join(&branches, &tp);
    mark("trace");
    opts.deadline.check("cables")?;
    let joined: Vec<trace::RawCable> = joined
        .into_iter()
        .filter(|c| polyline_length(&c.pts) >= 0.5 * opts.min_length)
        .collect();
    // 5. Cross-section refinement.
    let rp = refine::RefineParams {
        step: 0.02,
        eps,
        r_min: opts.min_radius,
        r_max: opts.max_radius,
        passes: 2,
    };
    let refined = refine::refine(&joined, &pts, &index, &rp);
    mark("refine");
    opts.deadline.check("cables")?;
    let debug = CableDebug {
        medial: medial.clone(),
        branches: branches.iter().map(|b| b.pts.clone()).collect(),
        joined: joined.iter().map(|c| c.pts.clone()).collect(),
        refined: refined
            .iter()
            .map(|c| (c.pts.clone(), c.radius, c.fitted_fraction, c.support))
            .collect(),
    };
    // 6. Plausibility, ladders, walls.
    let height = (ctx.ceiling_z - ctx.floor_z).abs();
    let plausible = |c: &refine::Refined| {
        polyline_length(&c.pts) >= opts.min_length
            && c.fitted_fraction >= 0.4
            && c.radius >= opts.min_radius
            && c.radius <= opts.max_radius
    };
    let mut keep: Vec<refine::Refined> = refined.into_iter().filter(plausible).collect();
    // A cable is hollow: its maximal inscribed spheres are empty, while a chance chain through
    // scattered points (mist, dust, pure noise) has as many points inside as on its surface.
    let hollow = |c: &refine::Refined| {
        let len = polyline_length(&c.pts).max(1e-9);
        let mut inside = 0usize;
        for k in 0..c.pts.len() {
            let a = c.pts[k.saturating_sub(1)];
            let b = c.pts[(k + 1).min(c.pts.len() - 1)];
            let Some(t) = unit(sub(b, a)) else { continue };
            let half = 0.25 * dist(a, b);
            inside += index
                .within(&c.pts[k], 0.6 * c.radius)
                .into_iter()
                .filter(|&i| dot(sub(pts[i], c.pts[k]), t).abs() <= half)
                .count();
        }
        (c.support as f64) / len >= 10.0 && 4 * inside <= c.support
    };
    keep.retain(hollow);
    drop_ladders(&mut keep, height, ctx.neck.as_ref());
    mark("filter");
    // 6b. Partners of touching pairs, refined together with every cable (so each point goes to
    // the tube it lies on) and held to the same plausibility tests.
    if opts.pairs && !keep.is_empty() {
        let pp = pair::PairParams {
            eps,
            r_min: opts.min_radius,
            r_max: opts.max_radius,
            ..pair::PairParams::default()
        };
        let partners = pair::find_partners(&keep, &pts, &index, &pp);
        if !partners.cables.is_empty() {
            let n_old = keep.len();
            let mut raw: Vec<trace::RawCable> = keep
                .iter()
                .zip(&partners.radius)
                .map(|(c, r)| trace::RawCable {
                    radius: r.unwrap_or(c.radius),
                    ..c.to_raw()
                })
                .collect();
            raw.extend(partners.cables);
            keep = refine::refine(&raw, &pts, &index, &refine::RefineParams { passes: 1, ..rp })
                .into_iter()
                .enumerate()
                .filter(|(i, c)| {
                    if *i < n_old {
                        c.radius >= opts.min_radius && c.radius <= opts.max_radius
                    } else {
                        plausible(c) && hollow(c)
                    }
                })
                .map(|(_, c)| c)
                .collect();
        }
    }
    mark("pairs");
    opts.deadline.check("cables")?;
    let z_range = if ctx.ceiling_z > ctx.floor_z {
        [ctx.floor_z, ctx.ceiling_z]
    } else {
        [f64::NEG_INFINITY, f64::INFINITY]
    };
    let pending = clock.elapsed();
    Ok(CablePrep(PrepState::Ready(Box::new(Prepared {
        opts: opts.clone(),
        ctx: CableContext {
            floor_z: ctx.floor_z,
            ceiling_z: ctx.ceiling_z,
            contour: Vec::new(),
            segments: Vec::new(),
            neck: ctx.neck,
            spacing: ctx.spacing,
        },
        timings,
        pending,
        pts,
        index,
        keep,
        z_range,
        eps,
        h,
        rp,
        params,
        medial_points: medial.len(),
        skeleton_points: sk.points.len(),
        branches: branches.len(),
        debug,
    }))))
}

impl CablePrep {
    /// Step 7 onwards, with the chamber outline (counter-clockwise floor contour and its
    /// vectorisation): growth within the outline, joining, and the ends extended to the walls.
    pub fn complete(self, contour: &[[f64; 2]], segments: &[Segment]) -> Result<CableReport> {
        let p = match self.0 {
            PrepState::Done(r) => return Ok(*r),
            PrepState::Ready(p) => *p,
        };
        complete_prepared(p, contour, segments)
    }
}

fn complete_prepared(p: Prepared, contour: &[[f64; 2]], segments: &[Segment]) -> Result<CableReport> {
    let Prepared {
        opts,
        ctx,
        mut timings,
        pending,
        pts,
        index,
        mut keep,
        z_range,
        eps,
        h,
        rp,
        params,
        medial_points,
        skeleton_points,
        branches,
        debug,
    } = p;
    let ctx = &CableContext {
        contour: contour.to_vec(),
        segments: segments.to_vec(),
        ..ctx
    };
    let opts = &opts;
    // The clock goes on from phase 1's last mark: its filters count into "grow", as before the split.
    let now = std::time::Instant::now();
    let mut clock = now.checked_sub(pending).unwrap_or(now);
    let mut mark = |name: &'static str| {
        let now = std::time::Instant::now();
        timings.push((name, (now - clock).as_secs_f64() * 1000.0));
        clock = now;
    };
    drop_in_wall(&mut keep, &ctx.contour);
    // 7. Growth along each cable's own axis, then one more refinement of the grown cables.
    if opts.grow {
        let gp = grow::GrowParams {
            eps,
            max_gap: opts.max_gap,
            ..grow::GrowParams::default()
        };
        grow::grow(
            &mut keep,
            &pts,
            &index,
            &grow::Bounds {
                contour: &ctx.contour,
                z_range,
            },
            &gp,
            &opts.deadline,
        )?;
        let raw: Vec<trace::RawCable> = keep.iter().map(refine::Refined::to_raw).collect();
        keep = refine::refine(&raw, &pts, &index, &refine::RefineParams { passes: 1, ..rp })
            .into_iter()
            .filter(|c| {
                // Bridged stretches count as unfitted, so the fitted share is not asked again.
                polyline_length(&c.pts) >= opts.min_length
                    && c.radius >= opts.min_radius
                    && c.radius <= opts.max_radius
            })
            .collect();
    }
    mark("grow");
    opts.deadline.check("cables")?;
    let mut keep = join_fragments(keep, opts, h, &ctx.contour);
    // Growth and joining can assemble a ladder rail from pieces each too short to be taken for
    // one before: the ladder test again on the final cables.
    drop_ladders(&mut keep, (ctx.ceiling_z - ctx.floor_z).abs(), ctx.neck.as_ref());
    drop_steep(&mut keep);
    let mut cables: Vec<Cable> = keep.into_iter().map(|c| finish(c, ctx, opts, z_range)).collect();
    cables.sort_by(|a, b| {
        let ka = a.centerline.first().map(|p| (p[0], p[1])).unwrap_or_default();
        let kb = b.centerline.first().map(|p| (p[0], p[1])).unwrap_or_default();
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    for (i, c) in cables.iter_mut().enumerate() {
        c.id = format!("C{}", i + 1);
    }
    mark("finish");
    Ok(CableReport {
        cables,
        params: Some(params),
        working_points: pts.len(),
        medial_points,
        skeleton_points,
        branches,
        timings,
        debug,
    })
}

/// A working point is dense when its 24th neighbour lies within this distance (metres); the scan
/// is dense when three quarters of its working points are (step 1).
const DENSE_D24: f64 = 0.05;

/// How far (metres, or this share of its radius when more) a tube may reach into the wall all along
/// its length and still be a cable: a cable lies against a wall at best, and its fitted radius and
/// the outline err by up to a centimetre or so (60k cross-s8: 1.3 cm), while a circle fitted to a
/// box on the wall has its axis about at the wall's face (1.8-3.3 cm in, half a radius or more).
const WALL_PENETRATION: [f64; 2] = [0.015, 0.5];

/// Drops pieces that lie in the wall all along their length (step 6c): at every centreline point
/// the axis' signed plan distance to the outline (positive inside) is less than the radius by more
/// than [`WALL_PENETRATION`]. A box or channel standing on a wall (a rack post) fits circles whose
/// axis is nearer the wall than their radius, and the normal-free fits of sparse scans take its
/// edge for an arc; a cable that enters its duct reaches into the wall at one end only.
fn drop_in_wall(cables: &mut Vec<refine::Refined>, contour: &[[f64; 2]]) {
    if contour.len() < 3 {
        return;
    }
    cables.retain(|c| {
        let limit = c.radius - WALL_PENETRATION[0].max(WALL_PENETRATION[1] * c.radius);
        c.pts.is_empty()
            || c.pts
                .iter()
                .any(|p| crate::model::polygon::signed_distance(contour, [p[0], p[1]]) >= limit)
    });
}

/// Least rise per length of a ladder member (0.85 ≈ 32° from vertical: ladders in wells lean, and a
/// trace may run from one rail's foot to the other's head).
const LADDER_STEEPNESS: f64 = 0.85;
/// Longest rung of a ladder (metres; cable-chamber ladders are 0.3–0.5 m wide).
const LADDER_RUNG: f64 = 0.5;

/// Plan margin (m) beyond the neck's radius within which a steep stretch counts as under the neck.
const NECK_MARGIN: f64 = 0.05;

/// A ladder is steep members plus short horizontal rungs between them: drop the steep pieces rising
/// more than 0.4 of the chamber height (also when a rung's length of it is not steep), the pieces
/// that climb that much under the neck (the entry shaft, where the ladder stands and no cable runs),
/// and every piece whose both ends touch such a member.
fn drop_ladders(cables: &mut Vec<refine::Refined>, height: f64, neck: Option<&crate::types::Neck>) {
    let under_neck = |p: V3| {
        neck.is_some_and(|n| (p[0] - n.center[0]).hypot(p[1] - n.center[1]) <= n.radius + NECK_MARGIN)
    };
    let vertical: Vec<bool> = cables
        .iter()
        .map(|c| {
            let (Some(a), Some(b)) = (c.pts.first(), c.pts.last()) else {
                return false;
            };
            let dz = (b[2] - a[2]).abs();
            let l = polyline_length(&c.pts);
            if l > 0.0 && dz / l > LADDER_STEEPNESS && (height <= 0.0 || dz > 0.4 * height) {
                return true;
            }
            // A rail traced on into a rung (1M straight-s4: 1.2 m down the rail, 0.3 m along the
            // lowest rung, 0.8 rise per length as a whole): its steep stretches rise more than 0.4
            // of the height and the rest is no longer than a rung. A cable climbing to its rack
            // runs on along the rack.
            // A rail under the neck traced on past its foot, into a bracket on the wall (60k
            // tee-s5: 1.4 m of rail, then 1 m down to a bracket), is as much a ladder member.
            let (mut rise, mut steep, mut shaft) = (0.0, 0.0, 0.0);
            for w in c.pts.windows(2) {
                let (sl, sz) = (dist(w[0], w[1]), (w[1][2] - w[0][2]).abs());
                if sz > LADDER_STEEPNESS * sl {
                    rise += sz;
                    steep += sl;
                    if under_neck(w[0]) && under_neck(w[1]) {
                        shaft += sz;
                    }
                }
            }
            height > 0.0 && (rise > 0.4 * height && l - steep < LADDER_RUNG || shaft > 0.4 * height)
        })
        .collect();
    let near_member = |p: V3| {
        cables.iter().zip(&vertical).any(|(m, v)| {
            *v && m
                .pts
                .windows(2)
                .any(|w| point_segment(p, w[0], w[1]).0 < 0.06 + m.radius)
        })
    };
    let rung: Vec<bool> = cables
        .iter()
        .zip(&vertical)
        .map(|(c, v)| {
            !*v && match (c.pts.first(), c.pts.last()) {
                (Some(a), Some(b)) => near_member(*a) && near_member(*b),
                _ => false,
            }
        })
        .collect();
    let mut i = 0;
    cables.retain(|_| {
        let k = !vertical[i] && !rung[i];
        i += 1;
        k
    });
}

/// Drops the final pieces that are steep as a whole (end-to-end rise per length above
/// [`LADDER_STEEPNESS`]) but too short to be a ladder member: a post or upright bar of a rack
/// traced as a tube. A cable climbing to its rack runs on along it, so after growth and joining
/// its steep stretch is part of a longer, flatter piece.
fn drop_steep(cables: &mut Vec<refine::Refined>) {
    cables.retain(|c| {
        let (Some(a), Some(b)) = (c.pts.first(), c.pts.last()) else {
            return true;
        };
        let l = polyline_length(&c.pts);
        !(l > 0.0 && (b[2] - a[2]).abs() / l > LADDER_STEEPNESS)
    });
}

/// Farthest a hidden corner may lie ahead of either end it joins (metres).
const CORNER_REACH: f64 = 1.5;
/// Range of a hidden corner's turn (degrees).
const CORNER_TURN: [f64; 2] = [30.0, 120.0];
/// Cost of a hidden-corner join per relative radius difference of its two pieces (radians of
/// end-tangent angle it is worth).
const CORNER_RADIUS_WEIGHT: f64 = 5.0;

/// Smallest radius (in cable radii) of the bend a hidden corner asks for: the turn must fit
/// between the corner and the nearer end. A corner a few centimetres ahead of one end and a metre
/// ahead of the other would need a kink, which a cable cannot make (60k cross-s35: two cables of one
/// radius, rays crossing 8 cm ahead of one of them).
const CORNER_MIN_BEND: f64 = 8.0;

/// Two ends whose straight continuations meet ahead of both: a bend hidden whole, straight to
/// arc to straight (a cable turning from one arm into another behind the cables in front of it,
/// 1M tee-s4: two 5 cm cables each seen before and after a 90° turn, 1.4 m apart, their end
/// tangents 64° and 16° from the chord, which the circular-bend test asks to be nearly equal).
/// Returns the corner, where the two continuations meet. The turn between the tangents is in
/// [`CORNER_TURN`], the corner lies within [`CORNER_REACH`] ahead of both ends and inside the
/// outline (more than `r` from it; not checked without an outline). One tangent steep (a cable
/// climbing from the floor, the 60k demo well straight-s1: seen along the floor and again 1.2 m
/// on, rising): the rays pass within 5 cm + 5 % of the way of each other in space. Both nearly
/// horizontal: the rays meet in plan and the ends' heights agree within 5 cm + 10 % of the way
/// (a cable sagging between its brackets, its ends sloping down); or else they meet in space as
/// above (a cable falling along its run as it turns, 1M corner-s10: 20° down, 24 cm lower after
/// the turn) and the turn fits between the corner and the nearer end at a bend radius of at
/// least [`CORNER_MIN_BEND`] `r`. Both steep: no corner.
fn hidden_corner(pa: V3, ta: V3, pb: V3, tb: V3, long: f64, r: f64, contour: &[[f64; 2]]) -> Option<Corner> {
    let steep = (ta[2].abs() > 0.5, tb[2].abs() > 0.5);
    if dist(pa, pb) > long || (steep.0 && steep.1) {
        return None;
    }
    let plan = grow::Bounds {
        contour,
        z_range: [f64::NEG_INFINITY, f64::INFINITY],
    };
    let in_chamber = |c: V3| grow::inside([c[0], c[1], 0.0], &plan, r);
    // Ahead of both ends (at s and t along their rays), within reach, a turn in range.
    let corner_ok = |s: f64, t: f64, cos: f64| {
        let turn = (-cos).clamp(-1.0, 1.0).acos();
        s > 0.0
            && t > 0.0
            && s <= CORNER_REACH
            && t <= CORNER_REACH
            && (CORNER_TURN[0]..=CORNER_TURN[1]).contains(&turn.to_degrees())
    };
    // The corner, s and t, where the rays pass closest.
    let in_space = || -> Option<(V3, f64, f64)> {
        let b = dot(ta, tb);
        let den = 1.0 - b * b;
        if den < 0.1 {
            return None;
        }
        let w = sub(pa, pb);
        let (d, e) = (dot(ta, w), dot(tb, w));
        let s = (b * e - d) / den;
        let t = (e - b * d) / den;
        if !corner_ok(s, t, b) {
            return None;
        }
        let (qa, qb) = (add(pa, scale(ta, s)), add(pb, scale(tb, t)));
        let mid = scale(add(qa, qb), 0.5);
        (dist(qa, qb) <= 0.05 + 0.05 * (s + t) && in_chamber(mid)).then_some((mid, s, t))
    };
    if steep.0 || steep.1 {
        return in_space().map(|(at, _, _)| Corner { at, in_plan: false });
    }
    let in_plan = || -> Option<V3> {
        let (ha, hb) = (ta[0].hypot(ta[1]), tb[0].hypot(tb[1]));
        let (ua, ub) = ([ta[0] / ha, ta[1] / ha], [tb[0] / hb, tb[1] / hb]);
        // pa + s·ua = pb + t·ub in plan
        let det = ub[0] * ua[1] - ua[0] * ub[1];
        if det.abs() < 0.3 {
            return None;
        }
        let w = [pb[0] - pa[0], pb[1] - pa[1]];
        let s = (ub[0] * w[1] - ub[1] * w[0]) / det;
        let t = (ua[0] * w[1] - ua[1] * w[0]) / det;
        if !corner_ok(s, t, ua[0] * ub[0] + ua[1] * ub[1]) {
            return None;
        }
        // The ends' heights, not their slopes carried on: a cable sags between its brackets.
        let z = pa[2] + (pb[2] - pa[2]) * s / (s + t);
        let c = [pa[0] + s * ua[0], pa[1] + s * ua[1], z];
        // The corner lies in the chamber, not beyond the wall an end runs into.
        (in_chamber(c) && (pa[2] - pb[2]).abs() <= 0.05 + 0.1 * (s + t)).then_some(c)
    };
    if let Some(at) = in_plan() {
        return Some(Corner { at, in_plan: true });
    }
    // The tangent length of a bend of radius R turning by φ is R tan(φ/2).
    let (at, s, t) = in_space()?;
    let turn = (-dot(ta, tb)).clamp(-1.0, 1.0).acos();
    (s.min(t) >= CORNER_MIN_BEND * r * (0.5 * turn).tan()).then_some(Corner { at, in_plan: false })
}

/// Where a hidden corner turns ([`hidden_corner`]), and whether it was found in plan (the bridge
/// then follows the ends' slopes in height) or in space (the bridge is rounded in the plane of
/// its two legs).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Corner {
    at: V3,
    in_plan: bool,
}

/// Second, stricter join on the refined (on-axis) cables: a cable hidden over more than the
/// skeleton bridge (behind another cable, out of the scanner's view) comes out in collinear pieces.
/// Pieces that retrace a longer one (a second trace along the same cable) are dropped first, and two
/// traces of one cable that overlap like an X are cut where they cross ([`cut_crossed_ends`]), and an
/// end hooked off the axis next to a coaxial end is cut back ([`trim_hooked_ends`]). Two
/// ends are joined when they face each other along a nearly straight chord (each end tangent within
/// 15° of it, and not offset like an S: cables lying side by side are), the radii agree, and the gap
/// is at most `4 · max_gap`; gaps up to the skeleton bridge length use the same circular-bend test
/// as the skeleton join, and ends whose straight continuations meet ahead of both a hidden-corner
/// test ([`hidden_corner`], inside `contour` when it is given; bridged along the bend,
/// [`trace::corner_bridge_points`], the others by a Hermite curve). Greedy by cost, no loops, one
/// partner per end.
fn join_fragments(
    cables: Vec<refine::Refined>,
    opts: &CableOptions,
    h: f64,
    contour: &[[f64; 2]],
) -> Vec<refine::Refined> {
    let mut cables = drop_duplicates(cables);
    cut_crossed_ends(&mut cables, opts.min_length);
    trim_hooked_ends(&mut cables);
    let n = cables.len();
    if n < 2 {
        return cables;
    }
    // A bend hidden over more than the skeleton bridge (a cable rising from the floor to its duct
    // behind another, seen before and after the bend) still passes the circular-bend test; up to
    // twice the gap the skeleton bridges (1M-point wells, seeds 1-3: 82 -> 80 cables of 75,
    // 9 -> 7 split; the 60k wells 12 -> 10 count error)
    let short = 2.0 * opts.max_gap + 2.0 * h;
    let long = 4.0 * opts.max_gap;
    let ends: Vec<[(V3, V3); 2]> = cables.iter().map(refine::Refined::ends).collect();
    let mut cands: Vec<(f64, usize, usize, usize, usize, Option<Corner>)> = Vec::new();
    for a in 0..n {
        for b in (a + 1)..n {
            let (ra, rb) = (cables[a].radius, cables[b].radius);
            if !radii_agree(ra, rb) {
                continue;
            }
            for ea in 0..2 {
                for eb in 0..2 {
                    let (pa, ta) = ends[a][ea];
                    let (pb, tb) = ends[b][eb];
                    let d = dist(pa, pb);
                    if d > LONG_COAXIAL * long || d < 1e-6 {
                        continue;
                    }
                    let u = scale(sub(pb, pa), 1.0 / d);
                    let a1 = dot(ta, u).clamp(-1.0, 1.0).acos();
                    let a2 = dot(tb, scale(u, -1.0)).clamp(-1.0, 1.0).acos();
                    // Offsets of each end from the other's tangent line: on one smooth bend they
                    // point the same way; opposite (an S) means two parallel cables side by side.
                    let w = sub(pb, pa);
                    let la = sub(w, scale(ta, dot(w, ta)));
                    let lb = sub(scale(w, -1.0), scale(tb, dot(scale(w, -1.0), tb)));
                    let s_shape = norm(la) > 0.03 && norm(lb) > 0.03 && dot(la, lb) < 0.0;
                    let r_big = ra.max(rb);
                    if d > long {
                        // Beyond the straight limit only ends on one straight line: a cable runs
                        // wall to wall, so two pieces of one radius, in line and facing each
                        // other, are one cable hidden between them (1M cross-s10, straight-s21:
                        // cables on the floor and on a rack under others, unseen over 1.7 m,
                        // ends 0.1-0.2 deg off the line joining them and 2-6 mm off each other's
                        // axis).
                        let coaxial = a1 < LONG_COAXIAL_ANGLE.to_radians()
                            && a2 < LONG_COAXIAL_ANGLE.to_radians()
                            && norm(la) < 0.5 * r_big
                            && norm(lb) < 0.5 * r_big;
                        if coaxial {
                            cands.push((d / long + a1 + a2, a, ea, b, eb, None));
                        }
                        continue;
                    }
                    if let Some(facing) = coaxial_ends(pa, ta, pb, tb, r_big) {
                        cands.push((d / long + facing, a, ea, b, eb, None));
                        continue;
                    }
                    let straight = a1 < 15f64.to_radians() && a2 < 15f64.to_radians() && !s_shape;
                    let bend = d <= short
                        && a1 < 60f64.to_radians()
                        && a2 < 60f64.to_radians()
                        && (a1 - a2).abs() < 25f64.to_radians();
                    if straight || bend {
                        cands.push((d / long + a1 + a2, a, ea, b, eb, None));
                    } else if let Some(corner) = hidden_corner(pa, ta, pb, tb, long, r_big, contour) {
                        // Cables side by side turn a hidden corner together: the ends of one are
                        // told from its neighbour's by their radius as well.
                        let dr = (ra - rb).abs() / r_big;
                        let cost = d / long + a1 + a2 + CORNER_RADIUS_WEIGHT * dr;
                        cands.push((cost, a, ea, b, eb, Some(corner)));
                    }
                }
            }
        }
    }
    if cands.is_empty() {
        return cables;
    }
    cands.sort_by(|x, y| {
        x.0.total_cmp(&y.0)
            .then((x.1, x.2, x.3, x.4).cmp(&(y.1, y.2, y.3, y.4)))
    });
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    // Per end: the other piece's index and end, and the hidden corner between them if any.
    type Link = Option<(usize, usize, Option<Corner>)>;
    let mut link: Vec<[Link; 2]> = vec![[None, None]; n];
    for (_, a, ea, b, eb, corner) in cands {
        if link[a][ea].is_some() || link[b][eb].is_some() {
            continue;
        }
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra == rb {
            continue;
        }
        parent[ra] = rb;
        link[a][ea] = Some((b, eb, corner));
        link[b][eb] = Some((a, ea, corner));
    }
    let mut visited = vec![false; n];
    let mut out = Vec::new();
    for start in 0..n {
        if visited[start] {
            continue;
        }
        let e_in = if link[start][0].is_none() {
            0
        } else if link[start][1].is_none() {
            1
        } else {
            continue;
        };
        let (mut pts, mut rl, mut fl, mut len, mut support) = (Vec::<V3>::new(), 0.0, 0.0, 0.0, 0usize);
        let (mut c, mut e) = (start, e_in);
        let mut corner: Option<Corner> = None;
        loop {
            visited[c] = true;
            let k = &cables[c];
            let seq: Vec<V3> = if e == 0 {
                k.pts.clone()
            } else {
                k.pts.iter().rev().copied().collect()
            };
            let mut seq = seq;
            if let Some(&last) = pts.last() {
                let t_prev = trace::end_tangent(&pts, false, 0.2);
                // Overlapping pieces: the next one starts where the previous one ends.
                let skip = seq
                    .iter()
                    .take_while(|q| dot(sub(**q, last), t_prev) < 0.01)
                    .count();
                if skip > 0 && skip + 2 <= seq.len() {
                    seq.drain(..skip);
                }
                let t_in = ends[c][e].1;
                pts.extend(match corner {
                    Some(k) if k.in_plan => {
                        trace::plan_corner_bridge_points(last, t_prev, k.at, seq[0], t_in, 0.02)
                    }
                    Some(k) => trace::corner_bridge_points(last, k.at, seq[0], 0.02),
                    None => trace::bridge_points(last, t_prev, seq[0], t_in, 0.02),
                });
            }
            let l = polyline_length(&seq).max(1e-3);
            rl += k.radius * l;
            fl += k.fitted_fraction * l;
            len += l;
            support += k.support;
            pts.extend(seq);
            match link[c][1 - e] {
                Some((c2, e2, k)) if !visited[c2] => {
                    c = c2;
                    e = e2;
                    corner = k;
                }
                _ => break,
            }
        }
        out.push(refine::Refined {
            pts,
            radius: rl / len,
            fitted_fraction: fl / len,
            support,
        });
    }
    out
}

/// How many times the straight join's reach (4 × `max_gap`) two pieces of one cable may be apart
/// when their ends lie on one line ([`join_fragments`]).
const LONG_COAXIAL: f64 = 2.0;
/// Largest angle (degrees) between either end's tangent and the line joining the two ends for
/// such a join.
const LONG_COAXIAL_ANGLE: f64 = 3.0;

/// Whether two pieces' radii are close enough for them to be one cable: within 20 % of the larger
/// plus 3 mm.
fn radii_agree(ra: f64, rb: f64) -> bool {
    (ra - rb).abs() <= 0.2 * ra.max(rb) + 0.003
}

/// Two pieces of one cable that meet or overlap a little (a growth stopped at the other's axis):
/// ends `pa`, `pb` (outward unit tangents `ta`, `tb`) within 15 cm, facing each other within 30°,
/// each within R/2 of the other's tangent line (side-by-side cables are offset), or within R when
/// the ends overlap (1M cross-s4: a 25 mm cable's pieces overlap 8 cm, one end veering 1.6 cm off
/// the axis). The angle between the facing tangents (radians) when they are.
fn coaxial_ends(pa: V3, ta: V3, pb: V3, tb: V3, r: f64) -> Option<f64> {
    let w = sub(pb, pa);
    let la = sub(w, scale(ta, dot(w, ta)));
    let lb = sub(scale(w, -1.0), scale(tb, dot(scale(w, -1.0), tb)));
    let facing = dot(ta, scale(tb, -1.0)).clamp(-1.0, 1.0).acos();
    // Ends that have run past each other lie on one cable while their axes are within R: two
    // cables are r1 + r2 apart. Ends with a gap between them may be two cables in line.
    let lat = if dot(w, ta) < 0.0 && dot(w, tb) > 0.0 {
        r
    } else {
        0.5 * r
    };
    (norm(w) < 0.15 && facing < 30f64.to_radians() && norm(la) < lat && norm(lb) < lat).then_some(facing)
}

/// How far back from its end (metres) a hooked end is cut for [`trim_hooked_ends`].
const HOOK_LENGTH: f64 = 0.12;

/// An end that hooks off the axis over its last centimetres (where it reached a crossing cable,
/// 1M cross-s6: the last 10 cm of a 35 mm cable's piece veer 5 cm sideways, 7 cm from the next
/// piece's end) is cut back by [`HOOK_LENGTH`] when that makes it coaxial with an end of another
/// piece of the same radius ([`coaxial_ends`]) and the cut vertices lie more than R/2 off the
/// kept end's tangent line; the coaxial join then meets the two ends. Without such a partner a
/// bending end is a bend and stays.
fn trim_hooked_ends(cables: &mut [refine::Refined]) {
    let n = cables.len();
    // the vertex count to keep when `pts` is cut back at its end `at_start`
    let cut = |pts: &[V3], at_start: bool| -> Option<usize> {
        let mut acc = 0.0;
        let m = pts.len();
        for k in 1..m {
            let (p, q) = if at_start {
                (pts[k - 1], pts[k])
            } else {
                (pts[m - k], pts[m - k - 1])
            };
            acc += dist(p, q);
            if acc >= HOOK_LENGTH {
                return (m - k >= 4).then_some(m - k);
            }
        }
        None
    };
    let tip = |pts: &[V3], at_start: bool| if at_start { pts[0] } else { pts[pts.len() - 1] };
    let end = |pts: &[V3], at_start: bool| (tip(pts, at_start), trace::end_tangent(pts, at_start, 0.2));
    for a in 0..n {
        for ea in [true, false] {
            let pts = &cables[a].pts;
            // a partner's end lies within the coaxial reach (15 cm) of the end cut back, which is
            // at most HOOK_LENGTH and one vertex step from the end: a cheap test first
            let near = (0..n).any(|b| {
                b != a
                    && !cables[b].pts.is_empty()
                    && [true, false]
                        .into_iter()
                        .any(|eb| dist(tip(&cables[b].pts, eb), tip(pts, ea)) < 2.0 * (0.15 + HOOK_LENGTH))
            });
            if !near {
                continue;
            }
            let Some(keep) = cut(pts, ea) else { continue };
            let kept: &[V3] = if ea {
                &pts[pts.len() - keep..]
            } else {
                &pts[..keep]
            };
            let (ka, kt) = end(kept, ea);
            let (oa, ot) = end(pts, ea);
            let cut_off: &[V3] = if ea {
                &pts[..pts.len() - keep]
            } else {
                &pts[keep..]
            };
            let hooked = cut_off.iter().any(|q| {
                let w = sub(*q, ka);
                norm(sub(w, scale(kt, dot(w, kt)))) > 0.5 * cables[a].radius
            });
            if !hooked {
                continue;
            }
            let partner = (0..n).any(|b| {
                let (ra, rb) = (cables[a].radius, cables[b].radius);
                b != a
                    && radii_agree(ra, rb)
                    && cables[b].pts.len() >= 2
                    && [true, false].into_iter().any(|eb| {
                        let (pb, tb) = end(&cables[b].pts, eb);
                        let r = ra.max(rb);
                        coaxial_ends(oa, ot, pb, tb, r).is_none() && coaxial_ends(ka, kt, pb, tb, r).is_some()
                    })
            });
            if partner {
                let m = cables[a].pts.len();
                if ea {
                    cables[a].pts.drain(..m - keep);
                } else {
                    cables[a].pts.truncate(keep);
                }
            }
        }
    }
}

/// How far from its end (metres) a piece's axis may cross another's for [`cut_crossed_ends`].
const CROSSED_END_REACH: f64 = 1.0;

/// Two traces of one cable that overlap like an X: each end veers off the axis (a few cm) where it
/// ran past the other trace, and the two axes cross on the cable's axis (1M tee-s8: a 2 cm cable in
/// two pieces, overlapping 1.5 m, 2–4 cm apart there except where they cross). Two distinct cables
/// cannot do that: their axes stay r1 + r2 apart. When an end stretch (within
/// [`CROSSED_END_REACH`]) of one piece passes within max(4 mm, R/4) of an end stretch of another of
/// the same radius, their outward tangents there facing each other within 30°, both are cut at the
/// crossing, so the coaxial join meets their new ends. Each keeps at least `min_length`.
fn cut_crossed_ends(cables: &mut [refine::Refined], min_length: f64) {
    let n = cables.len();
    for a in 0..n {
        for b in (a + 1)..n {
            let (ra, rb) = (cables[a].radius, cables[b].radius);
            if !radii_agree(ra, rb) {
                continue;
            }
            let tol = (0.25 * ra.min(rb)).max(0.004);
            let (lo, hi) = cables.split_at_mut(b);
            let (pa, pb) = (&mut lo[a].pts, &mut hi[0].pts);
            // every pair of ends: a's last vertices against b's first ones, the pieces turned
            for flip in 0..4 {
                if flip & 1 == 1 {
                    pa.reverse();
                }
                if flip & 2 == 2 {
                    pb.reverse();
                }
                let cut = crossing(pa, pb, tol, min_length);
                if let Some((i, j)) = cut {
                    // pa ends at the crossing, pb starts at its next vertex after it (not on
                    // it: the join takes two ends at one point for one piece's)
                    pa.truncate(i + 1);
                    pb.drain(..=j);
                    if pb.len() > 2 && dist(pb[0], pa[i]) < 1e-6 {
                        pb.remove(0);
                    }
                }
                if flip & 1 == 1 {
                    pa.reverse();
                }
                if flip & 2 == 2 {
                    pb.reverse();
                }
                if cut.is_some() {
                    break;
                }
            }
        }
    }
}

/// Where the axis of `pa` near its last vertex crosses the axis of `pb` near its first (see
/// [`cut_crossed_ends`]): the vertex of `pa` and the segment of `pb` to cut at.
fn crossing(pa: &[V3], pb: &[V3], tol: f64, min_length: f64) -> Option<(usize, usize)> {
    // both stretches reach at most CROSSED_END_REACH along their pieces from the two ends
    if pa.len() < 4 || pb.len() < 4 || dist(pa[pa.len() - 1], pb[0]) > 2.0 * CROSSED_END_REACH + tol {
        return None;
    }
    let arc = |pts: &[V3]| {
        let mut s = vec![0.0; pts.len()];
        for i in 1..pts.len() {
            s[i] = s[i - 1] + dist(pts[i - 1], pts[i]);
        }
        s
    };
    let (sa, sb) = (arc(pa), arc(pb));
    let (la, lb) = (sa[sa.len() - 1], sb[sb.len() - 1]);
    let mut best: Option<(f64, usize, usize)> = None;
    for i in 0..pa.len() {
        if la - sa[i] > CROSSED_END_REACH || sa[i] < min_length {
            continue;
        }
        for j in 0..pb.len() - 1 {
            if sb[j] > CROSSED_END_REACH || lb - sb[j] < min_length {
                break;
            }
            let (d, _) = point_segment(pa[i], pb[j], pb[j + 1]);
            if d < tol && best.is_none_or(|x| d < x.0) {
                best = Some((d, i, j));
            }
        }
    }
    let (_, i, j) = best?;
    // pa runs on past the crossing the way pb comes from: one cable when they agree
    let (ta, tb) = (refine::central_tangent(pa, i)?, refine::central_tangent(pb, j)?);
    (dot(ta, tb) >= 30f64.to_radians().cos() && la - sa[i] > 0.0 && sb[j] > 0.0).then_some((i, j))
}

/// Drops a piece when most of it (60 %) lies on a longer piece's axis: within max(1.5 cm, R/2)
/// when their radii agree, within 0.35 (R1 + R2) when they do not.
fn drop_duplicates(mut cables: Vec<refine::Refined>) -> Vec<refine::Refined> {
    cables.sort_by(|a, b| polyline_length(&b.pts).total_cmp(&polyline_length(&a.pts)));
    let mut kept: Vec<refine::Refined> = Vec::with_capacity(cables.len());
    for mut c in cables {
        let on_axis = |pts: &[V3], k: &refine::Refined, tol: f64| -> Vec<bool> {
            pts.iter()
                .map(|p| k.pts.windows(2).any(|w| point_segment(*p, w[0], w[1]).0 < tol))
                .collect()
        };
        let mut dup = false;
        for k in &kept {
            let agree = radii_agree(k.radius, c.radius);
            // Radii that disagree: still one cable when the axis runs inside the longer one's
            // body (two cables' axes are at least r1 + r2 apart; a touching partner is there, a
            // second trace of an envelope or of a partial arc is well inside).
            let tol = if agree {
                (0.5 * c.radius).max(0.015)
            } else {
                0.35 * (k.radius + c.radius)
            };
            let on = on_axis(&c.pts, k, tol);
            let n_on = on.iter().filter(|x| **x).count();
            if 10 * n_on >= 6 * c.pts.len() {
                dup = true;
                break;
            }
            if !agree {
                continue;
            }
            // A piece whose end runs along a longer one (two traces of one cable overlapping by
            // more than the coaxial join's reach): the overlap is cut down to one vertex, so the
            // join below meets coaxial ends.
            let lead = on.iter().take_while(|x| **x).count();
            let trail = on.iter().rev().take_while(|x| **x).count();
            let n = c.pts.len();
            if lead >= 3 && lead < n {
                c.pts.drain(..lead - 1);
            } else if trail >= 3 && trail < n {
                c.pts.truncate(n - trail + 1);
            }
        }
        if !dup && c.pts.len() >= 2 {
            kept.push(c);
        }
    }
    kept
}

fn snap_radius(r: f64, opts: &CableOptions) -> f64 {
    let d = 2.0 * r;
    opts.standard_diameters
        .iter()
        .map(|s| (*s, (s - d).abs() / s))
        .filter(|(_, rel)| *rel <= opts.snap_tolerance)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, _)| s / 2.0)
        .unwrap_or(r)
}

fn finish(c: refine::Refined, ctx: &CableContext, opts: &CableOptions, z_range: [f64; 2]) -> Cable {
    let mut pts = resample(&c.pts, opts.output_step);
    let t0 = trace::end_tangent(&pts, true, 0.15);
    let t1 = trace::end_tangent(&pts, false, 0.15);
    let fitted_ends = [pts[0], pts[pts.len() - 1]];
    let e0 = walls::extend_end(
        pts[0],
        t0,
        &ctx.contour,
        &ctx.segments,
        opts.max_extension,
        z_range,
    );
    let e1 = walls::extend_end(
        pts[pts.len() - 1],
        t1,
        &ctx.contour,
        &ctx.segments,
        opts.max_extension,
        z_range,
    );
    if e0.extended {
        let ext = resample(&[e0.point, pts[0]], opts.output_step);
        let mut v = ext[..ext.len() - 1].to_vec();
        v.extend_from_slice(&pts);
        pts = v;
    }
    if e1.extended {
        let ext = resample(&[pts[pts.len() - 1], e1.point], opts.output_step);
        pts.extend_from_slice(&ext[1..]);
    }
    let radius = snap_radius(c.radius, opts);
    Cable {
        id: String::new(),
        radius,
        length: polyline_length(&pts),
        centerline: pts,
        ends: [e0, e1]
            .iter()
            .zip(fitted_ends)
            .map(|(e, end)| CableEnd {
                point: e.point,
                wall: e.wall,
                direction: e.direction,
                // the continuation added above, from the last fitted point to the wall
                unseen: if e.extended { norm(sub(e.point, end)) } else { 0.0 },
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(x0: f64, x1: f64, y: f64, r: f64) -> refine::Refined {
        let n = ((x1 - x0) / 0.02).round() as usize;
        refine::Refined {
            pts: (0..=n)
                .map(|k| [x0 + (x1 - x0) * k as f64 / n as f64, y, 0.5])
                .collect(),
            radius: r,
            fitted_fraction: 1.0,
            support: 100,
        }
    }

    /// A piece along y at `x`, from `y0` to `y1`, at height 0.5.
    fn piece_y(x: f64, y0: f64, y1: f64, r: f64) -> refine::Refined {
        let mut p = piece(y0, y1, x, r);
        for q in p.pts.iter_mut() {
            *q = [q[1], q[0], q[2]];
        }
        p
    }

    /// A polyline through `corners`, vertices every 2 cm, as a refined piece of radius `r`.
    fn through(corners: &[V3], r: f64) -> refine::Refined {
        let mut pts = vec![corners[0]];
        for w in corners.windows(2) {
            let n = (dist(w[0], w[1]) / 0.02).round().max(1.0) as usize;
            pts.extend((1..=n).map(|k| add(w[0], scale(sub(w[1], w[0]), k as f64 / n as f64))));
        }
        refine::Refined {
            pts,
            radius: r,
            fitted_fraction: 1.0,
            support: 100,
        }
    }

    /// Two traces of one 2 cm cable along y = 0 that overlap like an X: the first veers 3 cm off
    /// over its last 0.4 m, the second comes onto the axis from 4 cm off. They are cut where they
    /// cross and joined into one cable on the axis. Two touching cables (axes 4 cm apart) whose
    /// ends overlap the same way keep their pieces.
    #[test]
    fn two_traces_of_one_cable_crossing_like_an_x_become_one() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [5.0, -1.0], [5.0, 1.0], [-1.0, 1.0]];
        let first = through(&[[0.0, 0.0, 0.5], [1.6, 0.0, 0.5], [2.0, 0.03, 0.5]], 0.02);
        let second = through(&[[1.0, -0.04, 0.5], [1.5, 0.0, 0.5], [3.5, 0.0, 0.5]], 0.02);
        let out = join_fragments(vec![first.clone(), second.clone()], &opts, 0.05, &room);
        assert_eq!(out.len(), 1);
        let c = &out[0].pts;
        assert!(c.iter().all(|p| p[1].abs() < 0.002), "off the axis: {c:?}");
        let xs = (c[0][0].min(c[c.len() - 1][0]), c[0][0].max(c[c.len() - 1][0]));
        assert!(xs.0.abs() < 1e-9 && (xs.1 - 3.5).abs() < 1e-9, "{xs:?}");
        // side by side: the second cable's axis 4 cm off the first's
        let mut beside = second;
        for p in beside.pts.iter_mut() {
            p[1] -= 0.04;
        }
        assert_eq!(join_fragments(vec![first, beside], &opts, 0.05, &room).len(), 2);
    }

    /// A 24 mm cable on the floor hidden under others over 1.7 m (1M cross-s10): its two pieces,
    /// in line, are one cable, beyond the straight join's 1.6 m. The same pieces 2 cm apart
    /// sideways (more than R/2), or turned 5 degrees, stay two beyond 1.6 m; a gap longer than
    /// twice that is not bridged.
    #[test]
    fn pieces_in_line_across_a_long_hidden_stretch_are_joined() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [9.0, -1.0], [9.0, 1.0], [-1.0, 1.0]];
        let r = 0.024;
        let first = through(&[[0.0, 0.0, 0.1], [1.0, 0.0, 0.1]], r);
        let second = through(&[[2.7, 0.003, 0.1], [4.5, 0.003, 0.1]], r);
        let out = join_fragments(vec![first.clone(), second.clone()], &opts, 0.05, &room);
        assert_eq!(out.len(), 1);
        let c = &out[0].pts;
        assert!(c.iter().all(|p| p[1].abs() < 0.004), "off the line: {c:?}");
        let mut aside = second.clone();
        for p in aside.pts.iter_mut() {
            p[1] += 0.02;
        }
        assert_eq!(
            join_fragments(vec![first.clone(), aside], &opts, 0.05, &room).len(),
            2
        );
        let turned = through(&[[2.7, 0.0, 0.1], [4.5, 1.8 * 5f64.to_radians().tan(), 0.1]], r);
        assert_eq!(
            join_fragments(vec![first.clone(), turned], &opts, 0.05, &room).len(),
            2
        );
        let far: refine::Refined = through(&[[4.3, 0.0, 0.1], [6.0, 0.0, 0.1]], r);
        assert_eq!(join_fragments(vec![first, far], &opts, 0.05, &room).len(), 2);
    }

    /// A 35 mm cable's piece whose last 10 cm hook 5 cm sideways where the next piece begins (1M
    /// cross-s6): cut back, it is coaxial with the next piece and the two join on the axis. Alone,
    /// the hooked piece keeps its end.
    #[test]
    fn a_hooked_end_next_to_a_coaxial_piece_is_cut_back_and_joined() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [4.0, -1.0], [4.0, 1.0], [-1.0, 1.0]];
        let hooked = through(&[[0.0, 0.0, 0.5], [0.9, 0.0, 0.5], [1.0, 0.05, 0.5]], 0.035);
        let next = through(&[[0.97, 0.0, 0.5], [2.5, 0.0, 0.5]], 0.035);
        let out = join_fragments(vec![hooked.clone(), next], &opts, 0.05, &room);
        assert_eq!(out.len(), 1);
        let c = &out[0].pts;
        assert!(c.iter().all(|p| p[1].abs() < 0.002), "off the axis: {c:?}");
        let alone = join_fragments(vec![hooked.clone()], &opts, 0.05, &room);
        assert_eq!(alone.len(), 1);
        assert_eq!(alone[0].pts, hooked.pts);
    }

    /// A ladder rail traced down 1.2 m and on along the lowest rung is dropped although it rises
    /// only 0.8 per length as a whole; a cable climbing as high and running on along its rack is
    /// kept, and so is a rail with more than a rung's length of it not steep.
    #[test]
    fn a_ladder_rail_traced_onto_a_rung_is_dropped() {
        let rail_and_rung = through(&[[0.0, 0.0, 1.0], [0.0, 0.0, -0.2], [0.3, 0.0, -0.2]], 0.02);
        let l = polyline_length(&rail_and_rung.pts);
        assert!(1.2 / l < LADDER_STEEPNESS);
        let climbing = through(&[[0.5, 0.5, -0.9], [0.5, 0.5, 0.3], [2.0, 0.5, 0.3]], 0.03);
        let longer_rest = through(&[[1.0, 0.0, 1.0], [1.0, 0.0, -0.2], [1.6, 0.0, -0.2]], 0.02);
        let mut v = vec![rail_and_rung, climbing.clone(), longer_rest.clone()];
        drop_ladders(&mut v, 2.0, None);
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].pts, climbing.pts);
        assert_eq!(v[1].pts, longer_rest.pts);
    }

    /// A rack post traced as a 0.6 m tube (60k and 1M sample wells: the bracket ghosts are upright
    /// pieces of 0.4–0.75 m) is dropped; a cable climbing 0.6 m to its rack and running on along
    /// it, and a cable sloping down to a duct at 40°, are kept.
    #[test]
    fn a_short_upright_piece_is_dropped() {
        let post = through(&[[0.0, 0.0, -0.7], [0.02, 0.01, -0.1]], 0.02);
        let climbing = through(&[[0.5, 0.5, -0.9], [0.5, 0.5, -0.3], [2.0, 0.5, -0.3]], 0.03);
        let sloping = through(&[[1.0, 0.0, 0.5], [1.6, 0.0, 0.0]], 0.025);
        let mut v = vec![post, climbing.clone(), sloping.clone()];
        drop_steep(&mut v);
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].pts, climbing.pts);
        assert_eq!(v[1].pts, sloping.pts);
    }

    /// A rail under the neck traced on past its foot and down to a bracket on the wall (60k tee-s5:
    /// 1.4 m of rail, then 1 m more) is a ladder member; the same piece away from the neck, a
    /// cable dropping from its rack to a duct low in the wall, is not.
    #[test]
    fn a_rail_under_the_neck_is_a_ladder_member_whatever_it_runs_on_into() {
        let neck = crate::types::Neck {
            center: [0.0, 0.0],
            radius: 0.35,
            top_z: 1.5,
        };
        let rail_on = |x: f64| {
            through(
                &[
                    [x + 0.2, 0.1, 1.0],
                    [x + 0.2, 0.1, -0.4],
                    [x + 0.1, 0.3, -0.6],
                    [x + 0.2, 0.9, -0.9],
                ],
                0.02,
            )
        };
        let mut v = vec![rail_on(0.0), rail_on(2.0)];
        drop_ladders(&mut v, 2.2, Some(&neck));
        assert_eq!(v.len(), 1);
        assert!((v[0].pts[0][0] - 2.2).abs() < 1e-9);
        // without a known neck both stay (more than a rung's length of each is not steep)
        let mut v = vec![rail_on(0.0), rail_on(2.0)];
        drop_ladders(&mut v, 2.2, None);
        assert_eq!(v.len(), 2);
    }

    /// Two pieces of one cable seen before and after a 90° turn: one along x ending at x = 1, one
    /// along y starting 1.2 m up the corner's other leg (end tangents 67° and 23° off the chord:
    /// no circular bend, a hidden corner).
    #[test]
    fn a_hidden_corner_joins_its_two_straight_pieces() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [3.0, -1.0], [3.0, 3.0], [-1.0, 3.0]];
        let pieces = || vec![piece(0.0, 1.0, 0.0, 0.04), piece_y(1.5, 1.2, 2.5, 0.04)];
        let out = join_fragments(pieces(), &opts, 0.05, &room);
        assert_eq!(out.len(), 1);
        let c = &out[0].pts;
        let (a, b) = (c[0], c[c.len() - 1]);
        assert!(dist(a, [0.0, 0.0, 0.5]) < 1e-9 || dist(b, [0.0, 0.0, 0.5]) < 1e-9);
        assert!(dist(a, [1.5, 2.5, 0.5]) < 1e-9 || dist(b, [1.5, 2.5, 0.5]) < 1e-9);
        // the corner (1.5, 0) beyond a wall at x = 1.3: two cables
        let narrow = [[-1.0, -1.0], [1.3, -1.0], [1.3, 3.0], [-1.0, 3.0]];
        assert_eq!(join_fragments(pieces(), &opts, 0.05, &narrow).len(), 2);
        // the ends 0.3 m apart in height: two cables
        let mut high = pieces();
        for q in high[1].pts.iter_mut() {
            q[2] += 0.3;
        }
        assert_eq!(join_fragments(high, &opts, 0.05, &room).len(), 2);
        // a cable seen along the floor and again climbing from 1.1 m above its end: one cable; the
        // climbing piece 0.3 m to the side of the floor piece's line: two
        let climb = |y: f64| {
            let mut p = piece(1.6, 2.5, y, 0.04);
            for q in p.pts.iter_mut() {
                *q = [1.5, y, q[0]];
            }
            p
        };
        let one = join_fragments(vec![piece(0.0, 1.0, 0.0, 0.04), climb(0.0)], &opts, 0.05, &room);
        assert_eq!(one.len(), 1);
        let two = join_fragments(vec![piece(0.0, 1.0, 0.0, 0.04), climb(0.3)], &opts, 0.05, &room);
        assert_eq!(two.len(), 2);
    }

    /// The bridge round a hidden corner follows the cable's bend: straight legs and the widest
    /// arc that fits, not a cubic that cuts the corner.
    #[test]
    fn a_hidden_corner_is_bridged_by_an_arc() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [3.0, -1.0], [3.0, 3.0], [-1.0, 3.0]];
        // seen along x up to 1.0 and along y from 1.2: the corner (1.5, 0), legs 0.5 and 1.2 m,
        // the arc of radius 0.5 about (1.0, 0.5), then straight along x = 1.5 up to y = 1.2
        let out = join_fragments(
            vec![piece(0.0, 1.0, 0.0, 0.04), piece_y(1.5, 1.2, 2.5, 0.04)],
            &opts,
            0.05,
            &room,
        );
        assert_eq!(out.len(), 1);
        let mut worst = 0.0f64;
        for p in &out[0].pts {
            let off = if p[0] <= 1.0 {
                p[1].abs()
            } else if p[1] >= 0.5 {
                (p[0] - 1.5).abs()
            } else {
                ((p[0] - 1.0).hypot(p[1] - 0.5) - 0.5).abs()
            };
            worst = worst.max(off.hypot(p[2] - 0.5));
        }
        assert!(worst < 2e-3, "bridge {worst} m off the bend");
    }

    /// A cable falling along its run as it turns (20 deg down before the corner and after it,
    /// 44 cm lower after the turn): its ends' straight continuations meet in space, so its pieces
    /// join, though the heights of the ends are further apart than a sag. A corner a few centimetres ahead of
    /// one end and a metre ahead of the other is a kink no cable makes: two cables.
    #[test]
    fn a_cable_falling_round_a_hidden_corner_is_joined() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [3.0, -1.0], [3.0, 3.0], [-1.0, 3.0]];
        let (ga, gb) = (20f64.to_radians().tan(), 20f64.to_radians().tan());
        // corner at (1.5, 0, 0.5 - 0.5 ga); A along x ending 0.5 m before it, B along y from
        // 0.7 m after it, both sloping down towards the corner and on down after it
        let zc = 0.5 - 0.5 * ga;
        let za = |x: f64| 0.5 - (x - 1.0) * ga;
        let a = through(&[[0.0, 0.0, za(0.0)], [1.0, 0.0, za(1.0)]], 0.03);
        let b = |y0: f64| through(&[[1.5, y0, zc - y0 * gb], [1.5, 2.0, zc - 2.0 * gb]], 0.03);
        let one = join_fragments(vec![a.clone(), b(0.7)], &opts, 0.05, &room);
        assert_eq!(one.len(), 1);
        // falling all the way, through the bend as well
        let z: Vec<f64> = one[0].pts.iter().map(|p| p[2]).collect();
        let falling = z.windows(2).all(|w| w[1] <= w[0] + 1e-9) || z.windows(2).all(|w| w[1] >= w[0] - 1e-9);
        assert!(falling, "{z:?}");
        // A ends 8 cm before the corner, B 1.2 m after it: the turn would need a 10 cm bend
        let short = through(&[[0.0, 0.0, za(0.0)], [1.42, 0.0, za(1.42)]], 0.03);
        let two = join_fragments(vec![short, b(1.2)], &opts, 0.05, &room);
        assert_eq!(two.len(), 2);
    }

    /// Two cables side by side (radii 40 and 47 mm, axes 0.1 m apart) turning a hidden corner
    /// together: each keeps its own pieces.
    #[test]
    fn cables_turning_a_hidden_corner_side_by_side_keep_their_pieces() {
        let opts = CableOptions::default();
        let room = [[-1.0, -1.0], [3.0, -1.0], [3.0, 3.0], [-1.0, 3.0]];
        let out = join_fragments(
            vec![
                piece(0.0, 1.0, 0.0, 0.040),
                piece(0.0, 1.0, 0.1, 0.047),
                piece_y(1.5, 1.2, 2.5, 0.040),
                piece_y(1.4, 1.3, 2.5, 0.047),
            ],
            &opts,
            0.05,
            &room,
        );
        assert_eq!(out.len(), 2);
        for c in &out {
            let p = c.pts[0];
            let q = c.pts[c.pts.len() - 1];
            let (start, end) = if p[0] < q[0] { (p, q) } else { (q, p) };
            // the one starting at y = 0 ends at x = 1.5, the one at y = 0.1 at x = 1.4
            let want = if start[1].abs() < 1e-9 { 1.5 } else { 1.4 };
            assert!((end[0] - want).abs() < 1e-9, "{start:?} -> {end:?}");
            assert!((c.radius - if want == 1.5 { 0.040 } else { 0.047 }).abs() < 1e-9);
        }
    }

    #[test]
    fn a_box_on_the_wall_is_dropped_and_a_cable_against_it_kept() {
        // a 4 x 3 m room; pieces along the wall y = 0 (at the axis offsets y, radius r)
        let room = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]];
        let mut pieces = vec![
            // a circle fitted to a rack post: its axis 1.4 cm off the wall, radius 4.7 cm
            piece(1.0, 1.6, 0.014, 0.047),
            // a 4.1 cm cable lying on the wall, its fitted axis 1.3 cm nearer than its radius
            piece(1.0, 2.0, 0.028, 0.041),
            // a cable free of the wall
            piece(1.0, 2.0, 0.3, 0.03),
            // a cable that enters its duct in the wall x = 0 (its first 6 cm inside the wall)
            piece(-0.06, 0.94, 1.0, 0.03),
        ];
        drop_in_wall(&mut pieces, &room);
        assert_eq!(pieces.len(), 3);
        assert!(pieces.iter().all(|c| c.radius != 0.047));
        // without an outline nothing is dropped
        let mut all = vec![piece(1.0, 1.6, 0.014, 0.047)];
        drop_in_wall(&mut all, &[]);
        assert_eq!(all.len(), 1);
    }

    #[test]
    fn a_piece_inside_another_cable_is_dropped_whatever_its_radius() {
        // a 45 mm cable over 3 m, a second trace of it (30 mm, 1 cm off its axis) over 1 m, and
        // a touching 30 mm partner (axis 75 mm away)
        let kept = drop_duplicates(vec![
            piece(0.0, 3.0, 0.0, 0.045),
            piece(1.0, 2.0, 0.01, 0.030),
            piece(0.5, 2.5, 0.075, 0.030),
        ]);
        assert_eq!(kept.len(), 2);
        assert!(kept.iter().any(|c| (c.radius - 0.045).abs() < 1e-9));
        assert!(kept.iter().any(|c| (c.pts[0][1] - 0.075).abs() < 1e-9));
    }

    #[test]
    fn coaxial_pieces_that_meet_or_overlap_become_one_cable() {
        let opts = CableOptions::default();
        // Overlapping by 5 cm, and meeting with a 4 cm gap: one cable each, ordered, no zigzag.
        for (a1, b0) in [(1.55, 1.5), (1.5, 1.54)] {
            let out = join_fragments(
                vec![piece(0.0, a1, 1.0, 0.04), piece(b0, 3.0, 1.0, 0.04)],
                &opts,
                0.05,
                &[],
            );
            assert_eq!(out.len(), 1, "pieces ending at {a1} and starting at {b0}");
            let xs: Vec<f64> = out[0].pts.iter().map(|p| p[0]).collect();
            let inc = xs.windows(2).all(|w| w[1] > w[0]);
            let dec = xs.windows(2).all(|w| w[1] < w[0]);
            assert!(inc || dec, "centreline doubles back: {xs:?}");
        }
        // Overlapping by 5 cm with the axes 3 cm apart (one end veered off): one cable; 5 cm
        // apart, more than R: two.
        let off = |dy: f64| {
            join_fragments(
                vec![piece(0.0, 1.55, 1.0, 0.04), piece(1.5, 3.0, 1.0 + dy, 0.04)],
                &opts,
                0.05,
                &[],
            )
            .len()
        };
        assert_eq!(off(0.03), 1);
        assert_eq!(off(0.05), 2);
        // Side by side (touching pair, axes 8 cm apart), ends overlapping: two cables.
        let out = join_fragments(
            vec![piece(0.0, 1.55, 1.0, 0.04), piece(1.5, 3.0, 1.08, 0.04)],
            &opts,
            0.05,
            &[],
        );
        assert_eq!(out.len(), 2);
    }
}
