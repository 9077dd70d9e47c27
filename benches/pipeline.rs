//! Issue 7: every cleaning/segmentation stage and the whole pipeline at 60k and 1M points (a cross
//! well from `wellbim::sample`), and at 10M points only when `WELLBIM_BENCH_10M=1` is set (the 10M
//! cloud alone takes a while to generate, and a run of the group takes minutes on 2 cores).
//!
//!     cargo bench --bench pipeline
//!     WELLBIM_BENCH_10M=1 cargo bench --bench pipeline -- 10m
//!
//! Stage parameters are the pipeline's own derivations from the measured spacing, as in
//! `wellbim reconstruct`. Side-by-side figures with Open3D: `benches/compare_open3d.sh`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::hint::black_box;
use std::time::Duration;
use wellbim::filter::{
    estimate_spacing, radius_outlier, voxel_downsample, RadiusOutlierOptions, VoxelOptions,
};
use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
use wellbim::sample::{generate, SampleOptions};
use wellbim::segment::{estimate_normals, segment, SegmentOptions};
use wellbim::{PointCloud, Progress, WellKind};

fn cloud(points: usize) -> PointCloud {
    generate(&SampleOptions {
        kind: WellKind::Cross,
        seed: 1,
        points,
        ..Default::default()
    })
    .expect("sample")
    .cloud
}

fn source(c: &PointCloud) -> Source {
    Source {
        path: String::new(),
        points: c.len(),
        sha256: String::new(),
    }
}

fn bench_size(c: &mut Criterion, name: &str, points: usize) {
    let raw = cloud(points);
    let spacing = estimate_spacing(&raw, 4000).expect("spacing");
    let rd = RadiusOutlierOptions::default();
    let ror = RadiusOutlierOptions {
        radius: Some((rd.radius_factor * spacing).max(rd.min_radius)),
        ..rd
    };
    let vd = VoxelOptions::default();
    let vox = VoxelOptions {
        leaf: Some((vd.leaf_factor * spacing).clamp(vd.min_leaf, vd.max_leaf)),
        ..vd
    };
    let keep = radius_outlier(&raw, &ror).expect("ror");
    let cleaned = raw.filter_mask(&keep.keep);
    let down = voxel_downsample(&cleaned, &vox).expect("voxel");
    let seg_opts = SegmentOptions::default();

    let mut g = c.benchmark_group(format!("pipeline_{name}"));
    let big = points >= 5_000_000;
    g.sample_size(10)
        .measurement_time(Duration::from_secs(if big { 60 } else { 10 }))
        .warm_up_time(Duration::from_secs(if big { 1 } else { 3 }));
    g.throughput(criterion::Throughput::Elements(points as u64));
    g.bench_function("estimate_spacing", |b| {
        b.iter(|| black_box(estimate_spacing(&raw, 4000)))
    });
    g.bench_function("radius_outlier", |b| {
        b.iter(|| black_box(radius_outlier(&raw, &ror).expect("ror").removed))
    });
    g.bench_function("voxel_downsample", |b| {
        b.iter(|| black_box(voxel_downsample(&cleaned, &vox).expect("voxel").cloud.len()))
    });
    g.bench_function("normals", |b| {
        b.iter(|| black_box(estimate_normals(&down.cloud, seg_opts.normal_k, 2.0 * down.leaf).len()))
    });
    g.bench_function("segment", |b| {
        b.iter(|| black_box(segment(&cleaned, &down, &seg_opts).expect("segment").floor_z))
    });
    let chamber = ReconstructOptions::chamber_only();
    g.bench_function("chamber_pipeline", |b| {
        b.iter(|| {
            black_box(
                reconstruct(&raw, source(&raw), &chamber, &Progress::hidden())
                    .expect("reconstruct")
                    .chamber
                    .area,
            )
        })
    });
    if !big {
        // The whole pipeline including cables (the cables stage is issue 5's; its own bench is
        // benches/cables.rs). At 10M a single run takes tens of seconds: left to compare_open3d.sh.
        let all = ReconstructOptions::default();
        g.bench_function("whole_pipeline", |b| {
            b.iter_batched(
                || (),
                |()| {
                    black_box(
                        reconstruct(&raw, source(&raw), &all, &Progress::hidden())
                            .expect("reconstruct")
                            .cables
                            .len(),
                    )
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_size(c, "60k", 60_000);
    bench_size(c, "1m", 1_000_000);
    if std::env::var("WELLBIM_BENCH_10M").is_ok_and(|v| v == "1") {
        bench_size(c, "10m", 10_000_000);
    }
}

criterion_group!(pipeline, benches);
criterion_main!(pipeline);
