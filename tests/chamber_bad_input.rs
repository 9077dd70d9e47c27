//! Bad input to the chamber pipeline: a clear `Error::Stage` naming the stage, never a panic.

use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
use wellbim::rng::Rng;
use wellbim::{Error, PointCloud, Progress};

fn src() -> Source {
    Source {
        path: "test".into(),
        points: 0,
        sha256: String::new(),
    }
}

/// Points of a box room's faces: which faces is chosen by the flags.
fn room(floor: bool, ceiling: bool, walls: bool, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Rng::new(seed);
    let (x, y, z0, z1) = (3.0, 1.6, -1.2, 0.8);
    let mut p = Vec::new();
    let n = 0.002;
    for _ in 0..15_000 {
        let (u, v) = (r.range(0.0, x), r.range(0.0, y));
        if floor {
            p.push([u, v, z0 + r.gauss(0.0, n)]);
        }
        if ceiling {
            p.push([u, v, z1 + r.gauss(0.0, n)]);
        }
    }
    if walls {
        for _ in 0..30_000 {
            let t = r.range(0.0, 2.0 * (x + y));
            let z = r.range(z0, z1);
            let (a, b) = if t < x {
                (t, 0.0)
            } else if t < x + y {
                (x, t - x)
            } else if t < 2.0 * x + y {
                (t - x - y, y)
            } else {
                (0.0, t - 2.0 * x - y)
            };
            p.push([a + r.gauss(0.0, n), b + r.gauss(0.0, n), z]);
        }
    }
    p
}

fn stage_of(points: Vec<[f64; 3]>) -> (&'static str, String) {
    let cloud = PointCloud::from_positions(points);
    match reconstruct(
        &cloud,
        src(),
        &ReconstructOptions::chamber_only(),
        &Progress::hidden(),
    ) {
        Ok(_) => panic!("bad input was accepted"),
        Err(e) => {
            let msg = e.to_string();
            assert!(e.is_input(), "{msg}");
            match e {
                Error::Stage { stage, .. } => (stage, msg),
                other => panic!("expected a stage error, got {other}"),
            }
        }
    }
}

#[test]
fn two_points() {
    let (stage, msg) = stage_of(vec![[0.0; 3], [1.0, 1.0, 1.0]]);
    assert_eq!(stage, "radius_outlier", "{msg}");
    assert!(msg.contains("2 points"), "{msg}");
}

#[test]
fn identical_points() {
    let (stage, msg) = stage_of(vec![[1.0, 2.0, 3.0]; 5000]);
    assert_eq!(stage, "radius_outlier", "{msg}");
    assert!(msg.contains("same position"), "{msg}");
}

#[test]
fn scattered_noise() {
    let mut r = Rng::new(3);
    let pts = (0..3000)
        .map(|_| [r.range(0.0, 50.0), r.range(0.0, 50.0), r.range(0.0, 50.0)])
        .collect();
    let (stage, msg) = stage_of(pts);
    assert!(["radius_outlier", "floor_ceiling"].contains(&stage), "{msg}");
}

#[test]
fn a_single_plane() {
    let (stage, msg) = stage_of(room(true, false, false, 1));
    assert_eq!(stage, "floor_ceiling", "{msg}");
}

#[test]
fn no_ceiling() {
    let (stage, msg) = stage_of(room(true, false, true, 2));
    assert_eq!(stage, "floor_ceiling", "{msg}");
    assert!(msg.contains("no ceiling"), "{msg}");
}

#[test]
fn no_floor() {
    let (stage, msg) = stage_of(room(false, true, true, 3));
    assert_eq!(stage, "floor_ceiling", "{msg}");
    assert!(msg.contains("no floor"), "{msg}");
}

#[test]
fn no_walls() {
    let (stage, msg) = stage_of(room(true, true, false, 4));
    assert_eq!(stage, "walls", "{msg}");
}

#[test]
fn only_walls() {
    let (stage, msg) = stage_of(room(false, false, true, 5));
    assert_eq!(stage, "floor_ceiling", "{msg}");
}

#[test]
fn a_sphere_is_not_a_well() {
    let mut r = Rng::new(6);
    let pts = (0..40_000)
        .map(|_| {
            let (a, b, c) = (r.normal(), r.normal(), r.normal());
            let l = (a * a + b * b + c * c).sqrt().max(1e-9);
            [1.5 * a / l, 1.5 * b / l, 1.5 * c / l + r.gauss(0.0, 0.002)]
        })
        .collect();
    let (stage, msg) = stage_of(pts);
    assert!(["floor_ceiling", "walls"].contains(&stage), "{stage}: {msg}");
}

#[test]
fn a_box_room_is_accepted_by_segmentation() {
    // The complete room passes every chamber stage up to the contour.
    let cloud = PointCloud::from_positions(room(true, true, true, 7));
    let r = reconstruct(
        &cloud,
        src(),
        &ReconstructOptions::chamber_only(),
        &Progress::hidden(),
    );
    if let Err(Error::Stage { stage, .. }) = &r {
        assert_ne!(stage, &"floor_ceiling");
        assert_ne!(stage, &"walls");
    }
    if let Ok(rec) = r {
        assert!((rec.chamber.height - 2.0).abs() < 0.005, "{}", rec.chamber.height);
        assert!((rec.chamber.area - 4.8).abs() < 0.1, "{}", rec.chamber.area);
    }
}
