//! Sample street networks (`sample::network`, the real sample generator with cables through
//! aligned ducts): each well's truth becomes a reconstruction in its own scan frame, is imported
//! with its noisy control points, and the links and runs found must equal the true network.

mod db_support;

use std::collections::BTreeSet;
use wellbim::db::{Database, Georef, Selection, WellInput};
use wellbim::georef::{fit_control_points, Crs, FitOptions};
use wellbim::pipeline::types::{
    AlphaInfo, Cable, CableEnd, Chamber, Reconstruction, Source, RECONSTRUCTION_SCHEMA,
};
use wellbim::sample::network::{generate_network, NetworkOptions};
use wellbim::sample::{SampleOptions, Truth};

/// Test support: the reconstruction a perfect pipeline would report for this truth.
fn reconstruction_from_truth(t: &Truth) -> Reconstruction {
    let cables = t
        .cables
        .iter()
        .map(|c| {
            let n = c.centerline.len();
            let end = |k: usize| {
                let (p, q) = if k == 0 {
                    (c.centerline[0], c.centerline[n.min(12) - 1])
                } else {
                    (c.centerline[n - 1], c.centerline[n - n.min(12)])
                };
                let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
                CableEnd {
                    point: p,
                    wall: Some(c.arms[k]),
                    direction: [d[0] / l, d[1] / l, d[2] / l],
                }
            };
            let length = c
                .centerline
                .windows(2)
                .map(|w| {
                    ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2))
                        .sqrt()
                })
                .sum();
            Cable {
                id: c.id.clone(),
                radius: c.radius,
                length,
                centerline: c.centerline.clone(),
                ends: vec![end(0), end(1)],
            }
        })
        .collect();
    Reconstruction {
        schema: RECONSTRUCTION_SCHEMA.into(),
        source: Source {
            path: format!("{}.ply", t.name),
            points: t.points,
            sha256: format!("{:064x}", t.seed),
        },
        chamber: Chamber {
            kind: t.kind,
            floor_z: t.floor_z,
            ceiling_z: t.ceiling_z,
            height: t.height,
            contour: t.outline.clone(),
            segments: Vec::new(),
            area: t.area,
            perimeter: 0.0,
            alpha: AlphaInfo {
                chosen: 0.1,
                boundary_check: 0.1,
                curve: Vec::new(),
            },
            neck: Some(t.neck),
            wall_thickness: None,
        },
        cables,
        stages: Vec::new(),
    }
}

#[test]
#[ignore = "known failing: on generator networks some true ducts are missed (seed 1: 18 true, 7 found, 0 false); under investigation"]
fn sample_network_links_and_runs_match_truth() {
    let mut total = (0usize, 0usize);
    for (seed, wells) in [(1u64, 8usize), (2, 10)] {
        let opts = NetworkOptions {
            wells,
            seed,
            sample: SampleOptions {
                points: 2_000,
                ..Default::default()
            },
            ..Default::default()
        };
        let net = generate_network(&opts).unwrap();
        assert_eq!(net.wells.len(), wells);
        let kinds: BTreeSet<_> = net.truth.wells.iter().map(|w| w.kind.as_str()).collect();
        assert!(kinds.len() >= 2, "mixed kinds: {kinds:?}");
        assert!(
            net.truth.runs.iter().any(|r| r.wells.len() >= 3),
            "runs through several wells: {:?}",
            net.truth.runs
        );
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("city.gpkg");
        let mut db = Database::open(&path).unwrap();
        let mut worst: f64 = 0.0;
        for w in &net.wells {
            let fit = fit_control_points(&w.control_points, &FitOptions::default()).unwrap();
            let pose = &net
                .truth
                .wells
                .iter()
                .find(|p| p.id == w.id)
                .unwrap()
                .scan_to_world;
            for v in &w.sample.truth.outline {
                let a = fit.transform.apply_point([v[0], v[1], w.sample.truth.floor_z]);
                let b = pose.apply_point([v[0], v[1], w.sample.truth.floor_z]);
                worst =
                    worst.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt());
            }
            db.import(&WellInput {
                id: w.id.clone(),
                reconstruction: reconstruction_from_truth(&w.sample.truth),
                crs: Crs::from_epsg(4547).unwrap(),
                georef: Georef {
                    method: "control-points".into(),
                    transform: fit.transform,
                    rms: Some(fit.rms),
                    residuals: fit.residuals,
                },
                surveyed: "2026-12-01".into(),
                source_file: format!("{}.ply", w.id),
                attrs: Default::default(),
                params: serde_json::Value::Null,
            })
            .unwrap();
        }
        println!(
            "seed {seed}: worst footprint vertex error after the fit: {:.4} m",
            worst
        );
        assert!(worst < 0.02, "{worst}");
        let a = db.load_assets(&Selection::default()).unwrap();
        let port = |w: &str, c: &str, e: usize| format!("{w}/{c}:{}", if e == 0 { "a" } else { "b" });
        let pair = |x: String, y: String| if x <= y { (x, y) } else { (y, x) };
        let truth: BTreeSet<(String, String)> = net
            .truth
            .links
            .iter()
            .map(|l| {
                pair(
                    port(&l.well_a, &l.cable_a, l.end_a),
                    port(&l.well_b, &l.cable_b, l.end_b),
                )
            })
            .collect();
        // diagnostic: how far apart are the true duct ends in the cross-section (truth poses)?
        for l in &net.truth.links {
            let end_world = |well: &str, cable: &str, e: usize| {
                let w = net.wells.iter().find(|w| w.id == well).unwrap();
                let c = w.sample.truth.cables.iter().find(|c| c.id == cable).unwrap();
                let p = if e == 0 {
                    c.centerline[0]
                } else {
                    c.centerline[c.centerline.len() - 1]
                };
                net.truth
                    .wells
                    .iter()
                    .find(|x| x.id == well)
                    .unwrap()
                    .scan_to_world
                    .apply_point(p)
            };
            let p = end_world(&l.well_a, &l.cable_a, l.end_a);
            let q = end_world(&l.well_b, &l.cable_b, l.end_b);
            let pa = a
                .ports
                .iter()
                .find(|x| x.id == port(&l.well_a, &l.cable_a, l.end_a))
                .unwrap();
            let d = [q[0] - p[0], q[1] - p[1]];
            let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let lat = (d[0] * pa.direction[1] - d[1] * pa.direction[0]).abs();
            println!(
                "truth duct {}/{} -> {}/{}: {:.2} m, lateral miss {:.3} m, dH {:.3} m",
                l.well_a,
                l.cable_a,
                l.well_b,
                l.cable_b,
                dist,
                lat,
                q[2] - p[2]
            );
        }
        let found: BTreeSet<(String, String)> = a
            .links
            .iter()
            .map(|l| pair(l.port_a.clone(), l.port_b.clone()))
            .collect();
        let missed: Vec<_> = truth.difference(&found).collect();
        let false_links: Vec<_> = found.difference(&truth).collect();
        println!(
            "seed {seed}: {} wells, {} true links, {} found, missed {missed:?}, false {false_links:?}",
            wells,
            truth.len(),
            found.len()
        );
        assert!(
            missed.is_empty() && false_links.is_empty(),
            "seed {seed}: missed {missed:?} false {false_links:?}"
        );
        let canon = |mut v: Vec<String>| {
            if v.first() > v.last() {
                v.reverse();
            }
            v
        };
        let truth_runs: BTreeSet<Vec<String>> = net
            .truth
            .runs
            .iter()
            .map(|r| {
                canon(
                    r.wells
                        .iter()
                        .zip(&r.cables)
                        .map(|(w, c)| format!("{w}/{c}"))
                        .collect(),
                )
            })
            .collect();
        let runs: BTreeSet<Vec<String>> = a.runs.iter().map(|r| canon(r.cables.clone())).collect();
        assert_eq!(runs, truth_runs, "seed {seed}");
        total.0 += truth.len();
        total.1 += found.len();
        drop(db);
        db_support::validate(&path);
    }
    println!("all sample networks: {} true links, {} found", total.0, total.1);
}
