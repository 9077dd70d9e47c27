//! Reading speed: a 1M-point binary PLY (double xyz, intensity, rgb) and the same cloud as LAS and
//! LAZ, generated into a temporary directory. Throughput is reported in points per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use wellbim::io::{read, write_las, write_ply, LasWriteOptions, ReadOptions};
use wellbim::rng::Rng;
use wellbim::PointCloud;

const N: usize = 1_000_000;

fn cloud() -> PointCloud {
    let mut rng = Rng::new(42);
    let mut c = PointCloud::from_positions(
        (0..N)
            .map(|_| [rng.range(-2.0, 2.0), rng.range(-3.0, 3.0), rng.range(0.0, 2.5)])
            .collect(),
    );
    c.intensity = Some((0..N).map(|_| rng.f64() as f32).collect());
    c.rgb = Some((0..N).map(|i| [(i % 256) as u8, 128, 64]).collect());
    c
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let pc = cloud();
    let ply = dir.path().join("bench.ply");
    let las = dir.path().join("bench.las");
    let laz = dir.path().join("bench.laz");
    write_ply(&ply, &pc).expect("write ply");
    write_las(&las, &pc, &LasWriteOptions::default()).expect("write las");
    write_las(&laz, &pc, &LasWriteOptions::default()).expect("write laz");
    let opts = ReadOptions::default();
    let mut g = c.benchmark_group("read_1M");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    for (name, path) in [("ply_binary", &ply), ("las", &las), ("laz", &laz)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let s = read(black_box(path), &opts).expect("read");
                assert_eq!(s.cloud.len(), N);
                s
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
