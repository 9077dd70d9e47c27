//! Speed of the sample generator: a 60k-point well and a 1M-point well.

use criterion::{criterion_group, criterion_main, Criterion};
use wellbim::sample::{generate, SampleOptions};
use wellbim::WellKind;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sample");
    g.sample_size(10);
    for (name, points) in [("tee_60k", 60_000usize), ("cross_1m", 1_000_000)] {
        let kind = if points > 100_000 {
            WellKind::Cross
        } else {
            WellKind::Tee
        };
        let opts = SampleOptions {
            kind,
            seed: 2,
            points,
            ..Default::default()
        };
        g.throughput(criterion::Throughput::Elements(points as u64));
        g.bench_function(name, |b| {
            b.iter(|| generate(&opts).expect("generate").cloud.len())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
