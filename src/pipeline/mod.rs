//! The reconstruction pipeline: read → clean → segment → contour → cables, with stage timings.
//!
//! [`reconstruct`] runs every stage on a cloud in memory; [`reconstruct_file`] reads a scan first
//! and fingerprints it (sha256). Coordinates of the result are in the input frame, metres.

pub mod svg;
pub mod types;

use crate::cloud::PointCloud;
use crate::contour::{self, ContourInput, ContourOptions};
use crate::deadline::Deadline;
use crate::error::{Error, Result};
use crate::filter::{
    radius_outlier, statistical_outlier, voxel_downsample, Downsampled, RadiusOutlierOptions,
    StatisticalOutlierOptions, VoxelOptions,
};
use crate::io;
use crate::progress::Progress;
use crate::segment::{footprint, segment, Footprint, FootprintParams, SegmentOptions, Segmentation};
use crate::skeleton::{self, CableContext, CableOptions};
use std::path::Path;
use std::time::{Duration, Instant};
pub use types::*;

/// Options of every stage; `Default` is what `wellbim reconstruct` uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconstructOptions {
    pub radius_outlier: RadiusOutlierOptions,
    /// Statistical outlier removal after the radius filter; off by default.
    pub statistical_outlier: Option<StatisticalOutlierOptions>,
    pub voxel: VoxelOptions,
    pub segment: SegmentOptions,
    pub contour: ContourOptions,
    /// The footprint (region the walls enclose) that completes the floor and wall points handed to
    /// the contour; `None` hands them over as segmentation found them.
    pub footprint: Option<FootprintOptions>,
    pub cables: CableOptions,
    /// Run the cables stage after the chamber (on the interior points).
    pub run_cables: bool,
    /// [`reconstruct_file`]: refuse scans with more points than this, before reading them
    /// (`io::ReadOptions::max_points`). `None`: no limit.
    pub max_points: Option<u64>,
    /// Read the file's extra per-point attributes too (PLY properties, LAS extra bytes and
    /// classification: e.g. a sample's `label` and `instance`), kept in
    /// [`Detailed::cleaned`]; off by default (memory).
    pub keep_extras: bool,
    /// Stop with a stage error once the reconstruction (after reading) has run this long; see
    /// [`crate::deadline`].
    pub time_limit: TimeLimit,
    /// The chamber's wall thickness (metres) when drawings or a survey give it: a scan from inside
    /// cannot measure it. It goes with the well into the database, and the exports then model the
    /// concrete structure (outline offset outwards) instead of the inner space only. `None`:
    /// unknown. At most [`MAX_WALL_THICKNESS`].
    pub wall_thickness: Option<f64>,
}

/// The thickest chamber wall accepted (metres); cable chambers have 0.1–0.5 m.
pub const MAX_WALL_THICKNESS: f64 = 2.0;

/// A wall thickness must be more than 0 and at most [`MAX_WALL_THICKNESS`] metres.
pub fn check_wall_thickness(t: f64) -> Result<()> {
    if t.is_finite() && t > 0.0 && t <= MAX_WALL_THICKNESS {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "wall thickness must be more than 0 and at most {MAX_WALL_THICKNESS} m, got {t}"
        )))
    }
}

/// How long a reconstruction may run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeLimit {
    /// No limit (the library's default).
    #[default]
    Unlimited,
    /// A fixed limit.
    After(Duration),
    /// [`scaled_time_limit`] of the scan's point count (the command line's default).
    Scaled,
}

impl TimeLimit {
    /// The limit for a scan of `points` points.
    pub fn resolve(self, points: usize) -> Option<Duration> {
        match self {
            TimeLimit::Unlimited => None,
            TimeLimit::After(d) => Some(d),
            TimeLimit::Scaled => Some(scaled_time_limit(points)),
        }
    }
}

/// A generous time limit for a scan of `points` points: 60 s plus 20 s per million points. The
/// whole pipeline measured 0.9–1.6 s per million points on 2 loaded cores (docs/performance.md),
/// so a scan that reaches it is pathological, not large.
pub fn scaled_time_limit(points: usize) -> Duration {
    Duration::from_secs_f64(60.0 + 20.0 * points as f64 / 1e6)
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        ReconstructOptions {
            radius_outlier: RadiusOutlierOptions::default(),
            statistical_outlier: None,
            voxel: VoxelOptions::default(),
            segment: SegmentOptions::default(),
            contour: ContourOptions::default(),
            footprint: Some(FootprintOptions::default()),
            cables: CableOptions::default(),
            run_cables: true,
            max_points: None,
            keep_extras: false,
            time_limit: TimeLimit::Unlimited,
            wall_thickness: None,
        }
    }
}

impl ReconstructOptions {
    /// The chamber stages only (issue 3): no cables.
    pub fn chamber_only() -> Self {
        ReconstructOptions {
            run_cables: false,
            ..Default::default()
        }
    }
}

/// How the footprint completes the contour's input (see [`crate::segment::footprint`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintOptions {
    pub params: FootprintParams,
    /// Points within this distance (metres) of the floor or ceiling plane are not wall points; the
    /// footprint takes points up to this far below the floor / above the ceiling.
    pub band: f64,
    /// Points of the raw scan this deep (metres) or less inside the footprint are wall points; so
    /// are those this close to the edge of a reflex corner the closing filled
    /// ([`Footprint::at_reflex_fill`]).
    pub wall_depth: f64,
}

impl Default for FootprintOptions {
    fn default() -> Self {
        FootprintOptions {
            params: FootprintParams::default(),
            band: 0.03,
            wall_depth: 0.045,
        }
    }
}

/// The contour's input completed by the footprint.
#[derive(Debug, Clone)]
pub struct CompletedInput {
    pub footprint: Footprint,
    /// The footprint's cell centres: the floor samples handed to the alpha shape.
    pub floor: Vec<[f64; 2]>,
    /// Points of the raw scan between floor and ceiling along the footprint's edge.
    pub walls: Vec<[f64; 2]>,
}

/// The contour's input completed by the footprint: the footprint's cells as floor samples, and the
/// points of the raw scan (between floor and ceiling) along its edge as wall points.
pub fn footprint_input(raw: &PointCloud, seg: &Segmentation, o: &FootprintOptions) -> Option<CompletedInput> {
    let mut xy = Vec::with_capacity(raw.len());
    let mut mid = Vec::with_capacity(raw.len());
    for p in &raw.positions {
        let df = seg.floor.signed_distance(p);
        let dc = seg.ceiling.signed_distance(p);
        if df >= -o.band && dc <= o.band {
            xy.push([p[0], p[1]]);
            mid.push(df > 2.0 * o.band && dc < -2.0 * o.band);
        }
    }
    let fp = footprint(&xy, &o.params)?;
    let floor = fp.samples(1);
    let walls: Vec<[f64; 2]> = xy
        .iter()
        .zip(&mid)
        .filter(|(q, &m)| {
            let d = fp.depth_at(**q);
            m && d > 0.0 && (d <= o.wall_depth || fp.at_reflex_fill(**q, o.wall_depth))
        })
        .map(|(q, _)| *q)
        .collect();
    Some(CompletedInput {
        footprint: fp,
        floor,
        walls,
    })
}

/// Everything the pipeline computed, for callers that need more than the JSON result (the SVG plan,
/// the cables stage, exports).
#[derive(Debug)]
pub struct Detailed {
    pub reconstruction: Reconstruction,
    /// The cloud after outlier removal (the labels in `segmentation` refer to it).
    pub cleaned: PointCloud,
    /// Its voxel downsampling.
    pub down: Downsampled,
    pub segmentation: Segmentation,
    /// The local origin the stages ran in ([`PointCloud::local_origin`]): `cleaned`, `down` and
    /// `segmentation` are in the input frame minus `origin`; `reconstruction`, [`Self::interior`]
    /// and [`Self::shell`] are in the input frame. `[0, 0, 0]` for scans near the origin.
    pub origin: [f64; 3],
}

impl Detailed {
    /// The interior points (cables, brackets, ladder, clutter), full resolution, all attributes,
    /// in the input frame.
    pub fn interior(&self) -> PointCloud {
        let mut c = self.cleaned.select(&self.segmentation.interior_indices());
        c.translate(self.origin);
        c
    }

    /// The shell points (floor, ceiling, walls, neck), in the input frame.
    pub fn shell(&self) -> PointCloud {
        let mut c = self.cleaned.select(&self.segmentation.shell_indices());
        c.translate(self.origin);
        c
    }
}

/// Moves a reconstruction made in a local frame back by `o` (the local origin).
fn shift_reconstruction(r: &mut Reconstruction, o: [f64; 3]) {
    if o == [0.0; 3] {
        return;
    }
    let c = &mut r.chamber;
    c.floor_z += o[2];
    c.ceiling_z += o[2];
    for p in &mut c.contour {
        p[0] += o[0];
        p[1] += o[1];
    }
    for s in &mut c.segments {
        *s = s.shifted([o[0], o[1]]);
    }
    if let Some(n) = c.neck.as_mut() {
        n.center[0] += o[0];
        n.center[1] += o[1];
        n.top_z += o[2];
    }
    let add = |p: &mut [f64; 3]| {
        for (v, d) in p.iter_mut().zip(o) {
            *v += d;
        }
    };
    for cable in &mut r.cables {
        cable.centerline.iter_mut().for_each(add);
        for e in &mut cable.ends {
            add(&mut e.point);
        }
    }
}

fn record(stages: &mut Vec<StageTiming>, name: &str, t0: Instant, points_in: usize, points_out: usize) {
    stages.push(timing(name, t0.elapsed(), points_in, points_out));
}

fn timing(name: &str, time: Duration, points_in: usize, points_out: usize) -> StageTiming {
    StageTiming {
        name: name.to_string(),
        ms: time.as_secs_f64() * 1e3,
        points_in,
        points_out,
    }
}

/// Runs the chamber reconstruction on a cloud.
pub fn reconstruct(
    cloud: &PointCloud,
    source: Source,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Reconstruction> {
    reconstruct_detailed(cloud, source, opts, progress).map(|d| d.reconstruction)
}

/// Runs the chamber reconstruction and keeps the intermediate results.
pub fn reconstruct_detailed(
    cloud: &PointCloud,
    source: Source,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Detailed> {
    if let Some(t) = opts.wall_thickness {
        check_wall_thickness(t)?;
    }
    if cloud.len() < 100 {
        return Err(Error::stage(
            "radius_outlier",
            format!("the scan has {} points; a well needs thousands", cloud.len()),
        ));
    }
    // Map coordinates (UTM eastings of 500 000 m, northings of 4 400 000 m) lose millimetres in
    // every stage that squares a coordinate (running covariances, circle fits): all stages run
    // in a frame centred on the scan, and the result is moved back at the end.
    let origin = cloud.local_origin();
    let mut d = if origin == [0.0; 3] {
        reconstruct_local(cloud, source, opts, progress)?
    } else {
        let local = cloud.translated([-origin[0], -origin[1], -origin[2]]);
        reconstruct_local(&local, source, opts, progress)?
    };
    shift_reconstruction(&mut d.reconstruction, origin);
    d.origin = origin;
    Ok(d)
}

/// [`reconstruct_detailed`] on a cloud near the origin.
fn reconstruct_local(
    cloud: &PointCloud,
    source: Source,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Detailed> {
    let mut stages = Vec::new();
    let deadline = Deadline::from_limit(opts.time_limit.resolve(cloud.len()));

    let bar = progress.stage("outliers", 0);
    let t0 = Instant::now();
    let spacing = crate::filter::estimate_spacing(cloud, 4000).ok_or_else(|| {
        Error::stage(
            "radius_outlier",
            "all points are at the same position: there is no surface",
        )
    })?;
    let mut ror_opts = opts.radius_outlier.clone();
    if ror_opts.radius.is_none() {
        ror_opts.radius = Some((ror_opts.radius_factor * spacing).max(ror_opts.min_radius));
    }
    let ror = radius_outlier(cloud, &ror_opts)?;
    let mut cleaned = if ror.removed == 0 {
        cloud.clone()
    } else {
        cloud.filter_mask(&ror.keep)
    };
    record(&mut stages, "radius_outlier", t0, cloud.len(), cleaned.len());
    if let Some(so) = &opts.statistical_outlier {
        let t0 = Instant::now();
        let n_in = cleaned.len();
        let r = statistical_outlier(&cleaned, so)?;
        if r.removed > 0 {
            cleaned = cleaned.filter_mask(&r.keep);
        }
        record(&mut stages, "statistical_outlier", t0, n_in, cleaned.len());
    }
    if cleaned.len() < 100 {
        return Err(Error::stage(
            "radius_outlier",
            format!(
                "only {} of {} points have neighbours within {:.3} m: the scan is noise, not surfaces",
                cleaned.len(),
                cloud.len(),
                ror.threshold
            ),
        ));
    }
    drop(bar);

    deadline.check("radius_outlier")?;
    let bar = progress.stage("downsample", 0);
    let t0 = Instant::now();
    let mut vox = opts.voxel.clone();
    if vox.leaf.is_none() {
        // The spacing of the raw scan; outlier removal hardly changes it.
        vox.leaf = Some((vox.leaf_factor * spacing).clamp(vox.min_leaf, vox.max_leaf));
    }
    let down = voxel_downsample(&cleaned, &vox)?;
    record(
        &mut stages,
        "voxel_downsample",
        t0,
        cleaned.len(),
        down.cloud.len(),
    );
    drop(bar);

    deadline.check("voxel_downsample")?;
    let bar = progress.stage("segment", 0);
    let seg = segment(&cleaned, &down, &opts.segment)?;
    stages.extend(seg.stages.iter().cloned());
    drop(bar);

    deadline.check("segment")?;
    // The contour and the first phase of the cables stage (everything up to the steps that need the
    // outline, see `skeleton::CablePrep`) do not depend on each other: they run side by side, and
    // the cables' second phase follows the contour. Timing: "contour" is the contour's own run
    // (footprint completion and alpha shape, timed on its thread); "cables" is the sum of the two
    // cable phases (selecting the interior points included), without the wait for the contour
    // in between. The two stages overlap, so the stage times add up to more than the wall time.
    let cable_opts = CableOptions {
        deadline,
        ..opts.cables.clone()
    };
    let contour_bar = progress.stage("contour", 0);
    let cables_bar = opts.run_cables.then(|| progress.stage("cables", 0));
    // With cables, the contour runs on a pool of its own, one thread: on the shared pool, a worker
    // waiting for the footprint's parallel passes steals the cables' long jobs, and the contour is
    // late by them. (No pool: it runs where it is, which is only slower.)
    let contour_pool = opts
        .run_cables
        .then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "wellbim-contour".into())
                .build()
                .ok()
        })
        .flatten();
    let (contour_run, cables_prep) = rayon::join(
        || {
            let run = || {
                let t0 = Instant::now();
                let completed = opts
                    .footprint
                    .as_ref()
                    .and_then(|o| footprint_input(cloud, &seg, o));
                let (floor_xy, wall_xy) = match &completed {
                    Some(c) if c.walls.len() >= 20 => (c.floor.as_slice(), c.walls.as_slice()),
                    _ => (seg.floor_xy.as_slice(), seg.wall_xy.as_slice()),
                };
                let input = ContourInput {
                    floor: floor_xy,
                    walls: wall_xy,
                    spacing: seg.spacing,
                    neck: seg.neck,
                };
                let c = contour::extract(&input, &opts.contour);
                c.map(|c| (c, t0.elapsed(), floor_xy.len() + wall_xy.len()))
            };
            let c = match &contour_pool {
                Some(pool) => pool.install(run),
                None => run(),
            };
            drop(contour_bar);
            c
        },
        || {
            opts.run_cables.then(|| {
                let t0 = Instant::now();
                let interior = cleaned.select(&seg.interior_indices());
                let ctx = CableContext {
                    floor_z: seg.floor_z,
                    ceiling_z: seg.ceiling_z,
                    contour: Vec::new(),
                    segments: Vec::new(),
                    neck: seg.neck,
                    spacing,
                };
                let prep = skeleton::prepare_cables(&interior, &ctx, &cable_opts);
                (prep, t0.elapsed(), interior.len())
            })
        },
    );
    let (c, contour_time, contour_in) = contour_run?;
    stages.push(timing("contour", contour_time, contour_in, c.contour.len()));

    deadline.check("contour")?;
    let mut cables = Vec::new();
    if let Some((prep, prep_time, interior_len)) = cables_prep {
        let t0 = Instant::now();
        cables = prep?.complete(&c.contour, &c.segments)?.cables;
        stages.push(timing(
            "cables",
            prep_time + t0.elapsed(),
            interior_len,
            cables.len(),
        ));
        drop(cables_bar);
    }

    let chamber = Chamber {
        kind: c.kind,
        floor_z: seg.floor_z,
        ceiling_z: seg.ceiling_z,
        height: seg.height,
        contour: c.contour,
        segments: c.segments,
        area: c.area,
        perimeter: c.perimeter,
        alpha: c.alpha,
        neck: seg.neck,
        wall_thickness: opts.wall_thickness,
    };
    let reconstruction = Reconstruction {
        schema: RECONSTRUCTION_SCHEMA.to_string(),
        source,
        chamber,
        cables,
        stages,
    };
    Ok(Detailed {
        reconstruction,
        cleaned,
        down,
        segmentation: seg,
        origin: [0.0; 3],
    })
}

/// Reads a scan, fingerprints it and reconstructs it.
pub fn reconstruct_file(
    path: &Path,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Reconstruction> {
    reconstruct_file_detailed(path, opts, progress).map(|d| d.reconstruction)
}

/// [`reconstruct_file`] for a file whose sha256 the caller has already computed (an importer
/// fingerprints every scan before it decides what to reconstruct): the file is not hashed again.
pub fn reconstruct_file_hashed(
    path: &Path,
    sha256: &str,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Reconstruction> {
    reconstruct_file_inner(path, Some(sha256), opts, progress).map(|d| d.reconstruction)
}

/// [`reconstruct_file`] keeping the intermediate results.
pub fn reconstruct_file_detailed(
    path: &Path,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Detailed> {
    reconstruct_file_inner(path, None, opts, progress)
}

fn reconstruct_file_inner(
    path: &Path,
    known_sha256: Option<&str>,
    opts: &ReconstructOptions,
    progress: &Progress,
) -> Result<Detailed> {
    // The fingerprint is hashed on its own thread while the scan is read and reconstructed (one
    // sequential pass over the file that would otherwise add to the wall time).
    let (sha256, result) = std::thread::scope(|scope| {
        let hasher = known_sha256.is_none().then(|| scope.spawn(|| sha256_file(path)));
        let result = (|| {
            let t0 = Instant::now();
            let bar = progress.stage("read", 0);
            let read_opts = io::ReadOptions {
                max_points: opts.max_points,
                keep_extras: opts.keep_extras,
                ..Default::default()
            };
            let scan = io::read(path, &read_opts)?;
            let read_ms = t0.elapsed().as_secs_f64() * 1e3;
            drop(bar);
            let source = Source {
                path: path.display().to_string(),
                points: scan.cloud.len(),
                sha256: String::new(),
            };
            let d =
                reconstruct_detailed(&scan.cloud, source, opts, progress).map_err(|e| e.with_path(path))?;
            Ok::<_, Error>((d, read_ms, scan.cloud.len()))
        })();
        let sha256 = match hasher {
            None => Ok(known_sha256.unwrap_or_default().to_string()),
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(Error::Invalid(format!(
                    "{}: hashing the file failed",
                    path.display()
                )))
            }),
        };
        (sha256, result)
    });
    let (mut d, read_ms, scan_len) = result?;
    d.reconstruction.source.sha256 = sha256?;
    d.reconstruction.stages.insert(
        0,
        StageTiming {
            name: "read".into(),
            ms: read_ms,
            points_in: scan_len,
            points_out: scan_len,
        },
    );
    Ok(d)
}

/// Hex sha256 of a file's bytes.
pub fn sha256_file(path: &Path) -> Result<String> {
    use sha2::{Digest, Sha256};
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}
