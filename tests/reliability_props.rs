//! Property tests (seeded, so every run checks the same cases) of the geometry invariants the
//! exports and the database rely on:
//! - contours are closed rings (no repeated end vertex), simple, counter-clockwise and inside the
//!   bounds of the points they come from;
//! - chamber solids (what IFC and CityGML write) have planar faces, are closed (every edge used
//!   once in each direction) and outward oriented (positive volume equal to the extruded area),
//!   cable tubes too;
//! - georeferencing round trips: `inverse` undoes a transform at UTM magnitudes, `compose` agrees
//!   with applying one after the other, and `fit_control_points` recovers a known transform.

use proptest::prelude::*;
use std::collections::HashMap;
use wellbim::contour::synth::{plan, PlanOptions};
use wellbim::contour::{extract, metrics, ContourInput, ContourOptions};
use wellbim::db::assets::NeckAsset;
use wellbim::georef::{fit_control_points, ControlPoint, FitOptions, Transform};
use wellbim::model::chamber::{chamber_shape, ChamberOptions};
use wellbim::model::{tube_mesh, Mesh, PolySolid, TubeOptions};
use wellbim::rng::Rng;

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x8e11_ab1e),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Every directed edge of the faces used once, and its reverse once.
fn polysolid_closed(s: &PolySolid) -> bool {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for f in &s.faces {
        for k in 0..f.len() {
            *edges.entry((f[k], f[(k + 1) % f.len()])).or_insert(0) += 1;
        }
    }
    edges
        .iter()
        .all(|(&(a, b), &n)| n == 1 && a != b && edges.get(&(b, a)) == Some(&1))
}

/// A star-shaped (hence simple) polygon around `c`: `n` vertices at increasing angles.
fn star(c: [f64; 2], n: usize, r0: f64, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|i| {
            let t = (i as f64 + rng.range(-0.3, 0.3)) * std::f64::consts::TAU / n as f64;
            let r = r0 * rng.range(0.6, 1.0);
            [c[0] + r * t.cos(), c[1] + r * t.sin()]
        })
        .collect()
}

fn mesh_checks(m: &Mesh, what: &str) -> f64 {
    assert!(m.is_closed(), "{what}: mesh not closed");
    let v = m.volume();
    assert!(v > 0.0, "{what}: volume {v} (inward normals)");
    v
}

proptest! {
    #![proptest_config(config(16))]

    /// Synthetic plans of every kind, rotated and moved to UTM coordinates.
    #[test]
    fn contours_are_simple_ccw_closed_and_inside(kind in 0usize..4, seed in 0u64..10_000, yaw in 0.0f64..360.0, far in any::<bool>()) {
        let shape = ["straight", "corner", "tee", "cross"][kind];
        let o = PlanOptions {
            shape: shape.into(),
            seed,
            yaw_deg: yaw,
            offset: if far { [500_000.0, 4_400_000.0] } else { [0.0, 0.0] },
            ..Default::default()
        };
        let p = plan(&o).expect("known shape");
        let spacing = 0.01;
        let r = extract(
            &ContourInput { floor: &p.floor, walls: &p.walls, spacing, neck: p.neck },
            &ContourOptions::default(),
        );
        let r = match r {
            Ok(r) => r,
            // a refusal must be a clear stage error
            Err(wellbim::Error::Stage { stage, .. }) => { prop_assert_eq!(stage, "contour"); return Ok(()); }
            Err(e) => panic!("{shape}: unexpected error {e}"),
        };
        let c = &r.contour;
        prop_assert!(c.len() >= 3, "{} vertices", c.len());
        prop_assert!(c.first() != c.last(), "ring repeats its first vertex");
        prop_assert!(c.iter().flatten().all(|v| v.is_finite()));
        prop_assert!(metrics::area(c) > 0.0, "not counter-clockwise");
        prop_assert!(metrics::is_simple(c), "not simple");
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in p.floor.iter().chain(&p.walls) {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let tol = 3.0 * spacing;
        for v in c {
            for k in 0..2 {
                prop_assert!(v[k] >= lo[k] - tol && v[k] <= hi[k] + tol,
                    "vertex {v:?} outside the points' bounds {lo:?}..{hi:?}");
            }
        }
        // the vectorised outline is a closed chain
        if let (Some(first), Some(last)) = (r.segments.first(), r.segments.last()) {
            let (a, b) = (first.start(), last.end());
            prop_assert!(metrics::dist(a, b) < 1e-6, "segments do not close: {a:?} vs {b:?}");
            for w in r.segments.windows(2) {
                prop_assert!(metrics::dist(w[0].end(), w[1].start()) < 1e-6);
            }
        }
    }

    /// Chamber solids from random simple outlines (either orientation), at UTM coordinates, with
    /// and without a neck: planar faces, closed, outward, volume = area × height (+ the shaft).
    #[test]
    fn chamber_solids_are_closed_and_outward(n in 3usize..24, r0 in 0.8f64..3.0, seed in 0u64..10_000,
                                             floor in -5.0f64..30.0, h in 0.8f64..3.0, neck in any::<bool>(),
                                             cw in any::<bool>(), far in any::<bool>()) {
        let c = if far { [500_123.25, 4_400_456.5] } else { [0.0, 0.0] };
        let mut outline = star(c, n, r0, seed);
        if cw {
            outline.reverse();
        }
        let ceiling = floor + h;
        let neck_asset = neck.then(|| NeckAsset { center: c, radius: 0.25 * r0.min(1.2), top_elevation: ceiling + 1.0 });
        let opts = ChamberOptions::default();
        let shape = match chamber_shape("w", &outline, floor, ceiling, neck_asset.as_ref(), &opts) {
            Ok(s) => s,
            // the neck may not fit a thin random outline: that must be a clear refusal
            Err(e) => { prop_assert!(neck && e.is_input(), "{e}"); return Ok(()); }
        };
        let solid = shape.solid().expect("solid");
        prop_assert!(polysolid_closed(&solid), "solid faces not closed");
        for f in 0..solid.faces.len() {
            let pl = solid.face_planarity(f);
            prop_assert!(pl < 1e-6, "face {f} not planar ({pl} m)");
        }
        let mesh = solid.to_mesh().expect("mesh");
        let v = mesh_checks(&mesh, "chamber");
        let area = metrics::area(&shape.outline);
        let mut want = area * h;
        if let Some((ring, top)) = &shape.neck {
            want += metrics::area(ring) * (top - ceiling);
        }
        prop_assert!((v - want).abs() <= 1e-6 * want.max(1.0), "volume {v}, expected {want}");
    }

    /// Cable tubes along random smooth centrelines: closed, outward, volume ≈ π r² L.
    #[test]
    fn tubes_are_closed_and_outward(k in 2usize..12, seed in 0u64..10_000, radius in 0.01f64..0.08, far in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let o = if far { [500_000.0, 4_400_000.0, 20.0] } else { [0.0; 3] };
        let mut p = o;
        let mut dir = [1.0, 0.0, 0.0f64];
        let mut line = vec![p];
        for _ in 1..k {
            // turn at most ~30° per joint, so the tube does not fold onto itself
            dir = [dir[0] + rng.range(-0.3, 0.3), dir[1] + rng.range(-0.3, 0.3), dir[2] + rng.range(-0.15, 0.15)];
            let l = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
            dir = [dir[0] / l, dir[1] / l, dir[2] / l];
            let step = rng.range(0.3, 1.0);
            p = [p[0] + step * dir[0], p[1] + step * dir[1], p[2] + step * dir[2]];
            line.push(p);
        }
        let opts = TubeOptions::default();
        let m = tube_mesh(&line, radius, &opts);
        let v = mesh_checks(&m, "tube");
        let len: f64 = line.windows(2).map(|w| {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        }).sum();
        let s = opts.segments as f64;
        let want = 0.5 * s * radius * radius * (std::f64::consts::TAU / s).sin() * len;
        prop_assert!((v - want).abs() < 0.05 * want, "volume {v}, expected {want}");
    }
}

fn random_transform(rng: &mut Rng, with_scale: bool) -> Transform {
    // a random rotation from a random unit quaternion, a UTM-sized translation
    let (mut w, mut x, mut y, mut z) = (rng.normal(), rng.normal(), rng.normal(), rng.normal());
    let n = (w * w + x * x + y * y + z * z).sqrt();
    w /= n;
    x /= n;
    y /= n;
    z /= n;
    let rotation = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    Transform {
        rotation,
        translation: [rng.range(2e5, 8e5), rng.range(3e6, 5e6), rng.range(-50.0, 3000.0)],
        scale: if with_scale { rng.range(0.999, 1.001) } else { 1.0 },
    }
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn transforms_round_trip(seed in any::<u64>(), with_scale in any::<bool>(), yaw in -720.0f64..720.0) {
        let mut rng = Rng::new(seed);
        let t = random_transform(&mut rng, with_scale);
        let inv = t.inverse();
        let u = Transform::from_origin_yaw([rng.range(2e5, 8e5), rng.range(3e6, 5e6), 12.0], yaw);
        for _ in 0..8 {
            let p = [rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), rng.range(-5.0, 5.0)];
            // scan → world → scan within a micrometre at UTM magnitudes
            prop_assert!(dist3(inv.apply_point(t.apply_point(p)), p) < 1e-6);
            prop_assert!(dist3(u.inverse().apply_point(u.apply_point(p)), p) < 1e-6);
            // compose = apply one after the other
            let c = t.compose(&u.inverse());
            let q = u.apply_point(p);
            prop_assert!(dist3(c.apply_point(q), t.apply_point(u.inverse().apply_point(q))) < 1e-6);
        }
        let y = u.yaw_deg();
        let d = (y - yaw).rem_euclid(360.0);
        prop_assert!(d.min(360.0 - d) < 1e-9, "yaw {y} vs {yaw}");
    }

    /// Noise-free control points give back the transform; 2 mm noise gives an RMS of that size.
    #[test]
    fn fit_recovers_a_known_transform(seed in any::<u64>(), n in 3usize..10, with_scale in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let t = random_transform(&mut rng, with_scale);
        let scan: Vec<[f64; 3]> = (0..n).map(|_| [rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(-2.5, 2.5)]).collect();
        let cps: Vec<ControlPoint> = scan.iter().enumerate().map(|(i, s)| ControlPoint {
            id: format!("T{i}"),
            scan: *s,
            world: t.apply_point(*s),
        }).collect();
        let opts = FitOptions { with_scale, ..Default::default() };
        let fit = match fit_control_points(&cps, &opts) {
            Ok(f) => f,
            // three random points can be (nearly) collinear: that is a refusal, not a wrong fit
            Err(e) => { prop_assert!(e.to_string().contains("collinear"), "{e}"); return Ok(()); }
        };
        prop_assert!(fit.rms < 1e-6, "rms {}", fit.rms);
        for s in &scan {
            prop_assert!(dist3(fit.transform.apply_point(*s), t.apply_point(*s)) < 1e-6);
        }
        for i in 0..3 {
            for j in 0..3 {
                prop_assert!((fit.transform.rotation[i][j] - t.rotation[i][j]).abs() < 1e-7);
            }
        }
        prop_assert!((fit.transform.scale - t.scale).abs() < 1e-9);
        // with noise: the RMS reports it, the transform stays within a few millimetres on the scan
        let noisy: Vec<ControlPoint> = cps.iter().map(|c| ControlPoint {
            world: [c.world[0] + rng.gauss(0.0, 0.002), c.world[1] + rng.gauss(0.0, 0.002), c.world[2] + rng.gauss(0.0, 0.002)],
            ..c.clone()
        }).collect();
        if n >= 5 {
            let f2 = fit_control_points(&noisy, &opts).expect("noisy fit");
            prop_assert!(f2.rms < 0.01, "rms {}", f2.rms);
            for s in &scan {
                prop_assert!(dist3(f2.transform.apply_point(*s), t.apply_point(*s)) < 0.02);
            }
        }
    }
}
