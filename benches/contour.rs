//! The floor contour stage on a 60k-point-like well (floor + wall plan points of a tee with
//! fillets, shadows, a sump and the neck, at UTM-sized coordinates).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wellbim::contour::synth::{plan, PlanOptions};
use wellbim::contour::{extract, ContourInput, ContourOptions};

fn bench(c: &mut Criterion) {
    for shape in ["tee", "cross"] {
        let o = PlanOptions {
            shape: shape.into(),
            seed: 7,
            yaw_deg: 23.0,
            offset: [500_000.0, 4_400_000.0],
            floor_spacing: 0.012,
            ..Default::default()
        };
        let Some(p) = plan(&o) else { return };
        let input = ContourInput {
            floor: &p.floor,
            walls: &p.walls,
            spacing: o.floor_spacing,
            neck: p.neck,
        };
        let opts = ContourOptions::default();
        let n = p.floor.len() + p.walls.len();
        c.bench_function(&format!("contour/{shape}_{}k_points", n / 1000), |b| {
            b.iter(|| extract(black_box(&input), black_box(&opts)))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
