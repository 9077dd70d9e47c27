//! Test support for the asset database: a small street network of wells designed in world
//! coordinates, each "scanned" in its own scanner frame as a `Reconstruction` (the pipeline's
//! output contract), with control points carrying survey noise. Links and runs are known exactly.
#![allow(dead_code)]

use std::collections::BTreeMap;
use wellbim::db::{Georef, WellInput};
use wellbim::georef::{fit_control_points, ControlPoint, Crs, FitOptions, Transform};
use wellbim::pipeline::types::{
    AlphaInfo, Cable, CableEnd, Chamber, Reconstruction, Source, RECONSTRUCTION_SCHEMA,
};
use wellbim::rng::Rng;
use wellbim::{Neck, WellKind};

pub const E0: f64 = 500_000.0;
pub const N0: f64 = 3_400_000.0;

/// A well in world coordinates (E, N, H).
#[derive(Debug, Clone)]
pub struct WorldWell {
    pub id: String,
    pub kind: WellKind,
    pub outline: Vec<[f64; 2]>,
    pub floor: f64,
    pub ceiling: f64,
    pub neck: Neck,
    /// (local cable id, radius, centreline from wall to wall)
    pub cables: Vec<(String, f64, Vec<[f64; 3]>)>,
    /// Outward directions at the two ends of each cable.
    pub end_dirs: Vec<[[f64; 3]; 2]>,
    /// The scanner pose (scan frame → world).
    pub pose: Transform,
}

#[derive(Debug, Clone)]
pub struct Street {
    pub wells: Vec<WorldWell>,
    /// True links as unordered port id pairs "W/c:x".
    pub links: Vec<(String, String)>,
    /// True runs: cable ids in order (canonical direction: first id < last id).
    pub runs: Vec<Vec<String>>,
}

fn rect(cx: f64, cy: f64, hx: f64, hy: f64) -> Vec<[f64; 2]> {
    vec![
        [cx - hx, cy - hy],
        [cx + hx, cy - hy],
        [cx + hx, cy + hy],
        [cx - hx, cy + hy],
    ]
}

/// W-001..W-004 straight wells along E (40 m apart), T-005 a tee that turns one cable north to
/// W-006. Three cables (slots) run through; slot 0 turns north at the tee.
pub fn street(seed: u64) -> Street {
    let mut rng = Rng::new(seed);
    let slots = [(-0.3, 0.45, 0.030), (0.0, 0.85, 0.045), (0.3, 1.25, 0.025)];
    let mut wells = Vec::new();
    let pose = |rng: &mut Rng, cx: f64, cy: f64, h: f64| {
        Transform::from_origin_yaw(
            [cx + rng.range(-0.5, 0.5), cy + rng.range(-0.4, 0.4), h + 1.2],
            rng.range(-180.0, 180.0),
        )
    };
    for k in 0..4 {
        let cx = E0 + 40.0 * k as f64 + rng.range(-3.0, 3.0);
        let cy = N0;
        let floor = 20.0 + 0.1 * k as f64;
        let mut cables = Vec::new();
        let mut dirs = Vec::new();
        for (s, (lat, h, r)) in slots.iter().enumerate() {
            let z = floor + h;
            cables.push((
                format!("c{s}"),
                *r,
                vec![
                    [cx - 1.2, cy + lat, z],
                    [cx - 0.4, cy + lat, z - 0.1],
                    [cx + 0.4, cy + lat, z - 0.1],
                    [cx + 1.2, cy + lat, z],
                ],
            ));
            dirs.push([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        }
        wells.push(WorldWell {
            id: format!("W-00{}", k + 1),
            kind: WellKind::Straight,
            outline: rect(cx, cy, 1.2, 0.7),
            floor,
            ceiling: floor + 2.1,
            neck: Neck {
                center: [cx + 0.3, cy],
                radius: 0.35,
                top_z: floor + 3.2,
            },
            cables,
            end_dirs: dirs,
            pose: pose(&mut rng, cx, cy, floor),
        });
    }
    // the tee
    let (tx, ty, tf) = (E0 + 160.0, N0, 20.5);
    let outline = vec![
        [tx - 1.2, ty - 0.7],
        [tx + 1.2, ty - 0.7],
        [tx + 1.2, ty + 0.7],
        [tx + 0.7, ty + 0.7],
        [tx + 0.7, ty + 1.6],
        [tx - 0.7, ty + 1.6],
        [tx - 0.7, ty + 0.7],
        [tx - 1.2, ty + 0.7],
    ];
    let mut cables = Vec::new();
    let mut dirs = Vec::new();
    for (s, (lat, h, r)) in slots.iter().enumerate() {
        let z = tf + h;
        if s == 0 {
            cables.push((
                format!("c{s}"),
                *r,
                vec![
                    [tx - 1.2, ty + lat, z],
                    [tx + 0.1, ty + lat, z],
                    [tx + 0.1, ty + 1.6, z],
                ],
            ));
            dirs.push([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        } else {
            cables.push((
                format!("c{s}"),
                *r,
                vec![[tx - 1.2, ty + lat, z], [tx + 1.2, ty + lat, z]],
            ));
            dirs.push([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        }
    }
    wells.push(WorldWell {
        id: "T-005".into(),
        kind: WellKind::Tee,
        outline,
        floor: tf,
        ceiling: tf + 2.2,
        neck: Neck {
            center: [tx, ty],
            radius: 0.35,
            top_z: tf + 3.0,
        },
        cables,
        end_dirs: dirs,
        pose: pose(&mut rng, tx, ty, tf),
    });
    // W-006 north of the tee, along N
    let (nx, ny, nf) = (tx + 0.1, N0 + 45.0, 20.8);
    let z = nf + slots[0].1 + 0.1;
    wells.push(WorldWell {
        id: "W-006".into(),
        kind: WellKind::Straight,
        outline: rect(nx, ny, 0.7, 1.2),
        floor: nf,
        ceiling: nf + 2.0,
        neck: Neck {
            center: [nx, ny],
            radius: 0.3,
            top_z: nf + 2.8,
        },
        cables: vec![(
            "c0".into(),
            slots[0].2,
            vec![[nx, ny - 1.2, z], [nx, ny + 1.2, z]],
        )],
        end_dirs: vec![[[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]]],
        pose: pose(&mut rng, nx, ny, nf),
    });
    let mut links = Vec::new();
    for k in 0..3 {
        for s in 0..3 {
            links.push((format!("W-00{}/c{s}:b", k + 1), format!("W-00{}/c{s}:a", k + 2)));
        }
    }
    for s in 0..3 {
        links.push((format!("W-004/c{s}:b"), format!("T-005/c{s}:a")));
    }
    links.push(("T-005/c0:b".into(), "W-006/c0:a".into()));
    let mut runs = Vec::new();
    for s in 0..3 {
        let mut r: Vec<String> = (1..=4).map(|k| format!("W-00{k}/c{s}")).collect();
        r.push(format!("T-005/c{s}"));
        if s == 0 {
            r.push("W-006/c0".into());
        }
        runs.push(r);
    }
    Street { wells, links, runs }
}

fn rot_noise(d: [f64; 3], deg: f64) -> [f64; 3] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
}

/// The well as the pipeline would report it in the scanner frame, with measurement noise.
pub fn reconstruction(w: &WorldWell, seed: u64) -> Reconstruction {
    let mut rng = Rng::new(seed);
    let inv = w.pose.inverse();
    let to_scan = |p: [f64; 3]| inv.apply_point(p);
    let contour: Vec<[f64; 2]> = w
        .outline
        .iter()
        .map(|p| {
            let q = to_scan([p[0], p[1], w.floor]);
            [q[0], q[1]]
        })
        .collect();
    let c0 = to_scan([w.neck.center[0], w.neck.center[1], w.ceiling]);
    let floor_z = to_scan([w.outline[0][0], w.outline[0][1], w.floor])[2];
    let ceiling_z = to_scan([w.outline[0][0], w.outline[0][1], w.ceiling])[2];
    let cables = w
        .cables
        .iter()
        .zip(&w.end_dirs)
        .map(|((id, r, line), dirs)| {
            let mut cl: Vec<[f64; 3]> = line.iter().map(|p| to_scan(*p)).collect();
            for p in &mut cl {
                for v in p.iter_mut() {
                    *v += rng.gauss(0.0, 0.004);
                }
            }
            let ends = [0usize, 1]
                .iter()
                .map(|&k| {
                    let p = if k == 0 { cl[0] } else { cl[cl.len() - 1] };
                    let d = rot_noise(inv.apply_direction(dirs[k]), rng.gauss(0.0, 1.5));
                    CableEnd {
                        point: p,
                        wall: Some(0),
                        direction: d,
                        unseen: 0.0,
                    }
                })
                .collect();
            let length = cl
                .windows(2)
                .map(|s| {
                    ((s[1][0] - s[0][0]).powi(2) + (s[1][1] - s[0][1]).powi(2) + (s[1][2] - s[0][2]).powi(2))
                        .sqrt()
                })
                .sum();
            Cable {
                id: id.clone(),
                radius: r * (1.0 + rng.gauss(0.0, 0.05)),
                length,
                centerline: cl,
                ends,
            }
        })
        .collect();
    let area = {
        let n = contour.len();
        (0..n)
            .map(|i| contour[i][0] * contour[(i + 1) % n][1] - contour[(i + 1) % n][0] * contour[i][1])
            .sum::<f64>()
            * 0.5
    };
    Reconstruction {
        schema: RECONSTRUCTION_SCHEMA.into(),
        source: Source {
            path: format!("{}.ply", w.id),
            points: 123_456,
            sha256: format!("{:064x}", seed),
        },
        chamber: Chamber {
            kind: w.kind,
            floor_z,
            ceiling_z,
            height: ceiling_z - floor_z,
            contour,
            segments: Vec::new(),
            area,
            perimeter: 0.0,
            alpha: AlphaInfo {
                chosen: 0.1,
                boundary_check: 0.08,
                curve: Vec::new(),
            },
            neck: Some(Neck {
                center: [c0[0], c0[1]],
                radius: w.neck.radius,
                top_z: ceiling_z + (w.neck.top_z - w.ceiling),
            }),
            wall_thickness: Some(0.2),
        },
        cables,
        stages: Vec::new(),
    }
}

/// Five survey targets on the chamber walls (scan frame) with world coordinates plus `noise`.
pub fn control_points(w: &WorldWell, noise: f64, seed: u64) -> Vec<ControlPoint> {
    let mut rng = Rng::new(seed ^ 0xC0FFEE);
    let inv = w.pose.inverse();
    let n = w.outline.len();
    (0..5)
        .map(|i| {
            let p = w.outline[(i * 3) % n];
            let world = [p[0], p[1], w.floor + 0.3 + 0.35 * i as f64];
            ControlPoint {
                id: format!("T{i}"),
                scan: inv.apply_point(world),
                world: [
                    world[0] + rng.gauss(0.0, noise),
                    world[1] + rng.gauss(0.0, noise),
                    world[2] + rng.gauss(0.0, noise),
                ],
            }
        })
        .collect()
}

pub fn well_input(w: &WorldWell, seed: u64) -> WellInput {
    let cps = control_points(w, 0.003, seed);
    let fit = fit_control_points(&cps, &FitOptions::default()).expect("fit");
    WellInput {
        id: w.id.clone(),
        reconstruction: reconstruction(w, seed),
        crs: Crs::from_epsg(4547).unwrap(),
        georef: Georef {
            method: "control-points".into(),
            transform: fit.transform,
            rms: Some(fit.rms),
            residuals: fit.residuals,
        },
        surveyed: "2026-12-01".into(),
        source_file: format!("{}.ply", w.id),
        attrs: BTreeMap::from([("owner".to_string(), "city".to_string())]),
        params: serde_json::json!({"alpha": "adaptive"}),
    }
}
