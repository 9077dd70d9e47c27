//! Spatial queries over an asset database of 10,000 wells (GeoPackage R-tree).
//! Done-when (issue 5): a spatial query over 10,000 wells answers in ≤ 5 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use std::collections::BTreeMap;
use wellbim::db::{Database, Georef, Query, WellInput};
use wellbim::georef::{Crs, Transform};
use wellbim::pipeline::types::{
    AlphaInfo, Cable, CableEnd, Chamber, Reconstruction, Source, RECONSTRUCTION_SCHEMA,
};
use wellbim::rng::Rng;
use wellbim::WellKind;

const SIDE: usize = 100; // 100 × 100 = 10,000 wells
const SPACING: f64 = 35.0;
const E0: f64 = 500_000.0;
const N0: f64 = 3_400_000.0;

/// A 2.4 × 1.4 m straight well with two cables running through (scan frame = well frame).
fn recon(i: usize) -> Reconstruction {
    let contour = vec![[-1.2, -0.7], [1.2, -0.7], [1.2, 0.7], [-1.2, 0.7]];
    let cables = (0..2)
        .map(|k| {
            let y = -0.25 + 0.5 * k as f64;
            Cable {
                id: format!("c{k}"),
                radius: 0.03,
                length: 2.4,
                centerline: vec![[-1.2, y, 0.8], [1.2, y, 0.8]],
                ends: vec![
                    CableEnd {
                        point: [-1.2, y, 0.8],
                        wall: Some(3),
                        direction: [-1.0, 0.0, 0.0],
                        unseen: 0.0,
                    },
                    CableEnd {
                        point: [1.2, y, 0.8],
                        wall: Some(1),
                        direction: [1.0, 0.0, 0.0],
                        unseen: 0.0,
                    },
                ],
            }
        })
        .collect();
    Reconstruction {
        schema: RECONSTRUCTION_SCHEMA.into(),
        source: Source {
            path: format!("w{i}.ply"),
            points: 1,
            sha256: format!("{i:064x}"),
        },
        chamber: Chamber {
            kind: WellKind::Straight,
            floor_z: 0.0,
            ceiling_z: 2.0,
            height: 2.0,
            contour,
            segments: Vec::new(),
            area: 3.36,
            perimeter: 7.6,
            alpha: AlphaInfo {
                chosen: 0.1,
                boundary_check: 0.1,
                curve: Vec::new(),
            },
            neck: None,
            wall_thickness: None,
        },
        cables,
        stages: Vec::new(),
    }
}

fn inputs() -> Vec<WellInput> {
    let crs = Crs::from_epsg(4547).unwrap();
    let mut rng = Rng::new(5);
    (0..SIDE * SIDE)
        .map(|i| {
            let (gx, gy) = ((i % SIDE) as f64, (i / SIDE) as f64);
            let origin = [E0 + gx * SPACING + rng.range(-2.0, 2.0), N0 + gy * SPACING, 20.0];
            WellInput {
                id: format!("W-{i:05}"),
                reconstruction: recon(i),
                crs: crs.clone(),
                georef: Georef {
                    method: "origin-yaw".into(),
                    transform: Transform::from_origin_yaw(origin, 0.0),
                    rms: None,
                    residuals: Vec::new(),
                },
                surveyed: "2026-12-01".into(),
                source_file: format!("w{i}.ply"),
                attrs: BTreeMap::new(),
                params: serde_json::Value::Null,
            }
        })
        .collect()
}

fn build(path: &std::path::Path) -> Database {
    let mut db = Database::open(path).unwrap();
    db.import_batch(&inputs()).unwrap();
    db
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut db = build(&dir.path().join("bench.gpkg"));
    let mid = [E0 + 50.0 * SPACING, N0 + 50.0 * SPACING];
    let n = db
        .query(&Query {
            near: Some([mid[0], mid[1], 50.0]),
            ..Default::default()
        })
        .unwrap()
        .len();
    assert!(n >= 5, "{n}");
    let mut g = c.benchmark_group("db_10000_wells");
    g.bench_function("near_50m", |b| {
        b.iter(|| {
            db.query(&Query {
                near: Some([mid[0], mid[1], 50.0]),
                ..Default::default()
            })
            .unwrap()
        })
    });
    g.bench_function("bbox_200m", |b| {
        b.iter(|| {
            db.query(&Query {
                bbox: Some([mid[0] - 100.0, mid[1] - 100.0, mid[0] + 100.0, mid[1] + 100.0]),
                ..Default::default()
            })
            .unwrap()
        })
    });
    g.bench_function("load_assets_bbox_200m", |b| {
        b.iter(|| {
            db.load_assets(&wellbim::db::Selection {
                ids: Vec::new(),
                bbox: Some([mid[0] - 100.0, mid[1] - 100.0, mid[0] + 100.0, mid[1] + 100.0]),
            })
            .unwrap()
        })
    });
    // Re-importing one changed well in the middle of the network relinks only around it
    // (incremental relinking) and rewrites only the runs through it.
    let mut one = inputs().swap_remove(50 * SIDE + 50);
    let mut k = 0u64;
    g.sample_size(20);
    g.bench_function("reimport_one_well", |b| {
        b.iter(|| {
            k += 1;
            one.reconstruction.source.sha256 = format!("{:064x}", 1_000_000 + k);
            db.import(&one).unwrap()
        })
    });
    g.sample_size(10);
    g.bench_function("relink_all", |b| {
        b.iter(|| db.relink(&Default::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
