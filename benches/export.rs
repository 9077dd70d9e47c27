//! Export speed: 1,000 wells (with their cables, ports, links and a run) to IFC, CityGML and GLB,
//! written to files. Target: all three formats together in at most 5 s.
//!
//! Run: `cargo bench --bench export` (add `-- --quick` for a short run).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wellbim::export::citygml::{self, CityGmlOptions};
use wellbim::export::gltf::{self, GltfOptions};
use wellbim::export::ifc::{self, IfcOptions};
use wellbim::export::sample::sample_network;

fn bench(c: &mut Criterion) {
    let set = sample_network(1000);
    let dir = tempfile::tempdir().expect("temp dir");
    let mut g = c.benchmark_group("export_1000_wells");
    g.sample_size(10);
    g.bench_function("ifc", |b| {
        b.iter(|| ifc::write(&dir.path().join("a.ifc"), black_box(&set), &IfcOptions::default()).unwrap())
    });
    g.bench_function("citygml2", |b| {
        b.iter(|| {
            citygml::write(
                &dir.path().join("a.gml"),
                black_box(&set),
                &CityGmlOptions::default(),
            )
            .unwrap()
        })
    });
    g.bench_function("glb", |b| {
        b.iter(|| {
            gltf::write(
                &dir.path().join("a.glb"),
                black_box(&set),
                &GltfOptions::default(),
            )
            .unwrap()
        })
    });
    g.bench_function("all_three", |b| {
        b.iter(|| {
            ifc::write(&dir.path().join("b.ifc"), &set, &IfcOptions::default()).unwrap();
            citygml::write(&dir.path().join("b.gml"), &set, &CityGmlOptions::default()).unwrap();
            gltf::write(&dir.path().join("b.glb"), &set, &GltfOptions::default()).unwrap();
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
