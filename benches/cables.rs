//! Cable stage speed: the interior of 60k-point sample wells (sparse path) and the denser
//! synthetic interior (dense path, ~31k interior points).

use criterion::{criterion_group, criterion_main, Criterion};
use wellbim::pipeline::types::Segment;
use wellbim::sample::{generate, label, SampleOptions};
use wellbim::skeleton::synth::{synth_interior, SynthOptions};
use wellbim::skeleton::{extract_cables, CableContext, CableOptions};
use wellbim::WellKind;

fn sample_interior(kind: WellKind) -> (wellbim::PointCloud, CableContext) {
    let s = generate(&SampleOptions {
        kind,
        seed: 1,
        ..Default::default()
    })
    .expect("sample");
    let lab = s.cloud.extra("label").expect("label");
    let keep: Vec<bool> = lab
        .iter()
        .map(|l| {
            let l = *l as u8;
            l != label::FLOOR && l != label::CEILING && l != label::WALL && l != label::NECK
        })
        .collect();
    let o = s.truth.outline.clone();
    let segments = (0..o.len())
        .map(|i| Segment::Line {
            start: o[i],
            end: o[(i + 1) % o.len()],
        })
        .collect();
    (
        s.cloud.filter_mask(&keep),
        CableContext {
            floor_z: s.truth.floor_z,
            ceiling_z: s.truth.ceiling_z,
            contour: o,
            segments,
            neck: Some(s.truth.neck),
            spacing: 0.0,
        },
    )
}

fn bench(c: &mut Criterion) {
    let opts = CableOptions::default();
    let mut g = c.benchmark_group("cables");
    g.sample_size(10);
    for kind in [WellKind::Tee, WellKind::Cross] {
        let (interior, ctx) = sample_interior(kind);
        g.bench_function(format!("sample_60k_{kind}"), |b| {
            b.iter(|| extract_cables(&interior, &ctx, &opts).expect("cables"))
        });
    }
    let scene = synth_interior(&SynthOptions::default());
    g.bench_function("synthetic_dense_31k", |b| {
        b.iter(|| extract_cables(&scene.cloud, &scene.ctx, &opts).expect("cables"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
