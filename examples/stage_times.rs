//! Times wellbim's cleaning and segmentation stages on one scan file with explicit parameters, so that
//! `benches/compare_open3d.sh` can run Open3D with exactly the same ones. Prints one JSON line.
//!
//!     cargo run --release --example stage_times -- SCAN.ply [--reps 3] [--radius R] [--nb 3]
//!         [--voxel LEAF] [--dist D]
//!
//! Without `--radius`/`--voxel` the pipeline's own derivations from the measured spacing are used
//! (and printed in `params`). Each stage is timed `--reps` times; the median and the minimum of the
//! wall time, and the CPU time of all threads (from /proc/self/task/*/schedstat) of the median run, are
//! reported in milliseconds.
//!
//! Stages: `read` (file → columnar cloud), `radius_outlier` (the filter alone, mask only),
//! `voxel_downsample` (on the cleaned cloud), `normals`, `floor_ceiling`, `walls` (sub-stages of
//! `segment`, i.e. RANSAC floor/ceiling and the wall footprint + vertical RANSAC planes), and
//! `chamber` (the whole in-memory chamber pipeline from the raw cloud, cables off).
//!
//! With `--truth NAME.truth.json` (as `wellbim sample` writes it) it also runs the whole pipeline with
//! cables once and adds `cables_accuracy` (`wellbim::eval::cables::cable_metrics` against the truth)
//! and `chamber_height_error` — the accuracy check at 10M points.

use std::path::PathBuf;
use std::time::Instant;
use wellbim::filter::{
    estimate_spacing, radius_outlier, voxel_downsample, RadiusOutlierOptions, VoxelOptions,
};
use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
use wellbim::segment::{segment, SegmentOptions};

/// CPU time of all threads of the process so far, in milliseconds: the sum of the run times in
/// /proc/self/task/*/schedstat (nanoseconds; threads that ended are not counted, rayon's pool lives
/// as long as the process). 0 where unavailable.
fn cpu_ms() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0.0;
    };
    let mut ns = 0.0;
    for t in tasks.flatten() {
        if let Ok(s) = std::fs::read_to_string(t.path().join("schedstat")) {
            ns += s
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(0.0);
        }
    }
    ns * 1e-6
}

#[derive(serde::Serialize)]
struct Timing {
    median_ms: f64,
    min_ms: f64,
    cpu_ms: f64,
    reps: usize,
    points_in: usize,
    points_out: usize,
}

fn summarize(mut runs: Vec<(f64, f64)>, points_in: usize, points_out: usize) -> Timing {
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (median_ms, cpu_ms) = runs[runs.len() / 2];
    Timing {
        median_ms,
        min_ms: runs[0].0,
        cpu_ms,
        reps: runs.len(),
        points_in,
        points_out,
    }
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, (f64, f64)) {
    let (c0, t0) = (cpu_ms(), Instant::now());
    let v = f();
    (v, (t0.elapsed().as_secs_f64() * 1e3, cpu_ms() - c0))
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let mut path: Option<PathBuf> = None;
    let (mut reps, mut radius, mut nb, mut leaf, mut dist) = (3usize, None, 3usize, None, None);
    let mut truth: Option<PathBuf> = None;
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--reps" => reps = val()?.parse()?,
            "--radius" => radius = Some(val()?.parse::<f64>()?),
            "--nb" => nb = val()?.parse()?,
            "--voxel" => leaf = Some(val()?.parse::<f64>()?),
            "--dist" => dist = Some(val()?.parse::<f64>()?),
            "--truth" => truth = Some(PathBuf::from(val()?)),
            _ if a.starts_with("--") => anyhow::bail!("unknown option {a}"),
            _ => path = Some(PathBuf::from(a)),
        }
    }
    let path = path.ok_or_else(|| anyhow::anyhow!("usage: stage_times SCAN [--reps N] ..."))?;
    let reps = reps.max(1);
    let mut out = serde_json::Map::new();
    let mut put = |name: &str, t: Timing| {
        out.insert(name.into(), serde_json::to_value(t).unwrap_or_default());
    };

    let mut runs = Vec::new();
    let mut scan = None;
    for _ in 0..reps {
        let (s, t) = timed(|| wellbim::io::read(&path, &wellbim::io::ReadOptions::default()));
        runs.push(t);
        scan = Some(s?);
    }
    let cloud = scan.map(|s| s.cloud).ok_or_else(|| anyhow::anyhow!("no read"))?;
    put("read", summarize(runs, cloud.len(), cloud.len()));

    let spacing = estimate_spacing(&cloud, 4000).ok_or_else(|| anyhow::anyhow!("no spacing"))?;
    let ror_defaults = RadiusOutlierOptions::default();
    let radius = radius.unwrap_or((ror_defaults.radius_factor * spacing).max(ror_defaults.min_radius));
    let ror_opts = RadiusOutlierOptions {
        radius: Some(radius),
        min_neighbors: nb,
        ..ror_defaults
    };
    let mut runs = Vec::new();
    let mut keep = None;
    for _ in 0..reps {
        let (r, t) = timed(|| radius_outlier(&cloud, &ror_opts));
        runs.push(t);
        keep = Some(r?);
    }
    let keep = keep.ok_or_else(|| anyhow::anyhow!("no ror"))?;
    let cleaned = cloud.filter_mask(&keep.keep);
    put("radius_outlier", summarize(runs, cloud.len(), cleaned.len()));

    let vd = VoxelOptions::default();
    let leaf = leaf.unwrap_or((vd.leaf_factor * spacing).clamp(vd.min_leaf, vd.max_leaf));
    let vox = VoxelOptions {
        leaf: Some(leaf),
        ..vd
    };
    let mut runs = Vec::new();
    let mut down = None;
    for _ in 0..reps {
        let (d, t) = timed(|| voxel_downsample(&cleaned, &vox));
        runs.push(t);
        down = Some(d?);
    }
    let down = down.ok_or_else(|| anyhow::anyhow!("no voxel"))?;
    put(
        "voxel_downsample",
        summarize(runs, cleaned.len(), down.cloud.len()),
    );

    let mut seg_opts = SegmentOptions::default();
    if let Some(d) = dist {
        seg_opts.ransac.threshold = d;
    }
    let mut sub: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    let mut counts: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    let mut runs = Vec::new();
    for _ in 0..reps {
        let (seg, t) = timed(|| segment(&cleaned, &down, &seg_opts));
        runs.push(t);
        for s in seg?.stages {
            sub.entry(s.name.clone()).or_default().push((s.ms, f64::NAN));
            counts.insert(s.name, (s.points_in, s.points_out));
        }
    }
    put("segment", summarize(runs, cleaned.len(), down.cloud.len()));
    for (name, mut v) in sub {
        // Sub-stage CPU time is not measured separately.
        v.iter_mut().for_each(|x| x.1 = 0.0);
        let (a, b) = counts.get(&name).copied().unwrap_or_default();
        put(&name, summarize(v, a, b));
    }

    let mut runs = Vec::new();
    let mut n_out = 0;
    for _ in 0..reps {
        let source = Source {
            path: path.display().to_string(),
            points: cloud.len(),
            sha256: String::new(),
        };
        let (r, t) = timed(|| {
            reconstruct(
                &cloud,
                source,
                &ReconstructOptions::chamber_only(),
                &wellbim::Progress::hidden(),
            )
        });
        runs.push(t);
        n_out = r?.chamber.contour.len();
    }
    put("chamber", summarize(runs, cloud.len(), n_out));

    let mut accuracy = serde_json::Value::Null;
    if let Some(t) = &truth {
        let truth: wellbim::sample::Truth = serde_json::from_slice(&std::fs::read(t)?)?;
        let source = Source {
            path: path.display().to_string(),
            points: cloud.len(),
            sha256: String::new(),
        };
        let (r, tm) = timed(|| {
            reconstruct(
                &cloud,
                source,
                &ReconstructOptions::default(),
                &wellbim::Progress::hidden(),
            )
        });
        let r = r?;
        let m = wellbim::eval::cables::cable_metrics(&r.cables, &truth.cables);
        let c = wellbim::eval::evaluate(&path.display().to_string(), &r, &truth);
        accuracy = serde_json::json!({
            "contour_iou": c.iou,
            "contour_hausdorff": c.hausdorff,
            "whole_pipeline_ms": tm.0,
            "whole_pipeline_cpu_ms": tm.1,
            "cables_found": r.cables.len(),
            "cables_truth": truth.cables.len(),
            "cables_accuracy": m,
            "chamber_height_error": r.chamber.height - truth.height,
            "kind": r.chamber.kind,
        });
    }

    let seg_d = seg_opts.ransac.threshold;
    let doc = serde_json::json!({
        "accuracy": accuracy,
        "tool": "wellbim",
        "input": path.display().to_string(),
        "n_points": cloud.len(),
        "threads": rayon::current_num_threads(),
        "params": {
            "spacing": spacing,
            "radius": radius,
            "nb_points": nb,
            "voxel": leaf,
            "dist": seg_d,
            "ransac_iterations": seg_opts.ransac.iterations,
        },
        "ror_kept": cleaned.len(),
        "voxel_out": down.cloud.len(),
        "steps": out,
    });
    println!("{doc}");
    Ok(())
}
