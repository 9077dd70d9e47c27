//! Speed of the chamber pipeline (issue 3): a 60k-point sample well through every chamber stage
//! (target ≤ 0.1 s on 2 cores) and radius outlier removal on 1M points (target ≤ 0.7 s).
//!
//! `cargo bench --bench chamber`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use wellbim::filter::{radius_outlier, RadiusOutlierOptions};
use wellbim::PointCloud;

/// A 1M-point box room (4 × 2 × 2 m surfaces, random positions) with 1 % dust.
fn room_1m() -> PointCloud {
    let mut r = wellbim::rng::Rng::new(1);
    let mut pts = Vec::with_capacity(1_000_000);
    while pts.len() < 990_000 {
        let face = r.below(6);
        let (u, v) = (r.f64(), r.f64());
        let n = r.gauss(0.0, 0.003);
        pts.push(match face {
            0 => [u * 4.0, v * 2.0, n],
            1 => [u * 4.0, v * 2.0, 2.0 + n],
            2 => [u * 4.0, n, v * 2.0],
            3 => [u * 4.0, 2.0 + n, v * 2.0],
            4 => [n, u * 2.0, v * 2.0],
            _ => [4.0 + n, u * 2.0, v * 2.0],
        });
    }
    while pts.len() < 1_000_000 {
        pts.push([r.range(0.0, 4.0), r.range(0.0, 2.0), r.range(0.0, 2.0)]);
    }
    PointCloud::from_positions(pts)
}

fn bench_outliers(c: &mut Criterion) {
    let cloud = room_1m();
    let mut g = c.benchmark_group("filter");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    // Index build included: a fresh cloud per iteration, as the pipeline sees it.
    g.bench_function("radius_outlier_1m", |b| {
        b.iter_batched(
            || PointCloud::from_positions(cloud.positions.clone()),
            |c| {
                black_box(
                    radius_outlier(&c, &RadiusOutlierOptions::default())
                        .unwrap()
                        .removed,
                )
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn bench_chamber(c: &mut Criterion) {
    use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
    use wellbim::sample::{generate, SampleOptions};
    let mut g = c.benchmark_group("chamber");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for kind in [wellbim::WellKind::Tee, wellbim::WellKind::Cross] {
        let s = generate(&SampleOptions {
            kind,
            seed: 1,
            points: 60_000,
            ..Default::default()
        })
        .unwrap();
        let opts = ReconstructOptions::chamber_only();
        g.bench_function(format!("pipeline_60k_{kind}"), |b| {
            b.iter_batched(
                || s.cloud.clone(),
                |cloud| {
                    let src = Source {
                        path: String::new(),
                        points: cloud.len(),
                        sha256: String::new(),
                    };
                    black_box(reconstruct(&cloud, src, &opts, &wellbim::Progress::hidden()).unwrap())
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench_outliers, bench_chamber);
criterion_main!(benches);
