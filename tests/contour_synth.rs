//! Contour accuracy on synthetic plan inputs (`wellbim::contour::synth`) with known outlines.

use wellbim::contour::metrics;
use wellbim::contour::synth::{plan, PlanOptions};
use wellbim::contour::{extract, ContourInput, ContourOptions};
use wellbim::WellKind;

struct Score {
    iou: f64,
    hausdorff: f64,
    vertices_ok: f64,
    truth_ok: f64,
    vertices: usize,
    lines: usize,
    arcs: usize,
    kind: WellKind,
    alpha: f64,
}

fn run(o: &PlanOptions) -> (Score, WellKind) {
    let p = plan(o).expect("known shape");
    let input = ContourInput {
        floor: &p.floor,
        walls: &p.walls,
        spacing: o.floor_spacing,
        neck: p.neck,
    };
    let r = extract(&input, &ContourOptions::default()).expect("contour");
    assert!(metrics::area(&r.contour) > 0.0, "not counter-clockwise");
    assert!(metrics::is_simple(&r.contour), "not simple");
    let lines = r
        .segments
        .iter()
        .filter(|s| matches!(s, wellbim::pipeline::types::Segment::Line { .. }))
        .count();
    let s = Score {
        iou: metrics::iou(&r.contour, &p.outline),
        hausdorff: metrics::hausdorff(&r.contour, &p.outline, 0.01),
        vertices_ok: metrics::vertices_within(&r.contour, &p.outline, 0.03),
        truth_ok: metrics::length_within(&p.outline, &r.contour, 0.03, 0.01),
        vertices: r.contour.len(),
        lines,
        arcs: r.segments.len() - lines,
        kind: r.kind,
        alpha: r.alpha.chosen,
    };
    (s, p.kind)
}

fn check(shape: &str, yaw: f64, offset: [f64; 2], seed: u64, max_segments: usize) {
    let o = PlanOptions {
        shape: shape.into(),
        seed,
        yaw_deg: yaw,
        offset,
        ..Default::default()
    };
    let (s, kind) = run(&o);
    println!(
        "{shape:10} seed {seed} yaw {yaw:6.1}: IoU {:.4} H {:.4} m  vert<=3cm {:.3} truth<=3cm {:.3}  \
         {} vertices, {} lines, {} arcs, alpha {:.4}, kind {}",
        s.iou, s.hausdorff, s.vertices_ok, s.truth_ok, s.vertices, s.lines, s.arcs, s.alpha, s.kind
    );
    assert!(s.iou >= 0.99, "{shape}: IoU {}", s.iou);
    assert!(s.hausdorff <= 0.03, "{shape}: Hausdorff {}", s.hausdorff);
    assert!(
        s.vertices_ok >= 0.97,
        "{shape}: vertices within 3 cm {}",
        s.vertices_ok
    );
    assert!(s.truth_ok >= 0.98, "{shape}: truth within 3 cm {}", s.truth_ok);
    assert_eq!(s.kind, kind, "{shape}: kind");
    assert!(
        s.lines + s.arcs <= max_segments,
        "{shape}: {} segments",
        s.lines + s.arcs
    );
}

#[test]
fn straight() {
    check("straight", 0.0, [0.0, 0.0], 1, 6);
}

#[test]
fn corner() {
    check("corner", 33.0, [12.5, -7.25], 2, 9);
}

#[test]
fn tee() {
    check("tee", 117.0, [500_000.0, 4_400_000.0], 3, 12);
}

#[test]
fn cross() {
    check("cross", -71.5, [500_123.4, 4_400_567.8], 4, 18);
}

#[test]
fn pentagon() {
    check("pentagon", 12.0, [3.0, 4.0], 5, 7);
}

#[test]
fn trapezoid() {
    check("trapezoid", 200.0, [500_000.0, 4_400_000.0], 6, 5);
}

/// Writes the points, truth and result of one case as JSON to /tmp when CONTOUR_SVG is
/// `shape[,seed[,yaw]]` (debugging aid).
#[test]
fn svg_dump() {
    let Ok(spec) = std::env::var("CONTOUR_SVG") else {
        return;
    };
    let f: Vec<&str> = spec.split(',').collect();
    let shape = f[0].to_string();
    let o = PlanOptions {
        shape: shape.clone(),
        seed: f.get(1).and_then(|x| x.parse().ok()).unwrap_or(1),
        yaw_deg: f.get(2).and_then(|x| x.parse().ok()).unwrap_or(0.0),
        ..Default::default()
    };
    let p = plan(&o).unwrap();
    let input = ContourInput {
        floor: &p.floor,
        walls: &p.walls,
        spacing: o.floor_spacing,
        neck: p.neck,
    };
    let r = extract(&input, &ContourOptions::default()).unwrap();
    let j = serde_json::json!({"floor": p.floor, "walls": p.walls, "truth": p.outline, "raw": r.raw, "contour": r.contour, "neck": p.neck});
    std::fs::write(format!("/tmp/contour_{shape}.json"), j.to_string()).unwrap();
    println!(
        "raw: {} vertices, IoU {:.4}, H {:.4}",
        r.raw.len(),
        metrics::iou(&r.raw, &p.outline),
        metrics::hausdorff(&r.raw, &p.outline, 0.01)
    );
    println!(
        "alpha {:?} curve {:?}",
        (r.alpha.chosen, r.alpha.boundary_check),
        r.alpha.curve
    );
    for s in &r.segments {
        println!("{s:?} len {:.3}", s.length());
    }
}

/// Every shape over several seeds and rotations (UTM-sized offsets): the accuracy targets hold.
#[test]
fn shapes_by_seeds() {
    let shapes = [
        ("straight", 6),
        ("corner", 10),
        ("tee", 14),
        ("cross", 20),
        ("pentagon", 7),
        ("trapezoid", 5),
    ];
    for seed in 10..14u64 {
        for (i, (shape, max_segments)) in shapes.iter().enumerate() {
            let yaw = (seed as f64 * 47.0 + i as f64 * 31.0) % 360.0;
            check(
                shape,
                yaw,
                [500_000.0 + seed as f64, 4_400_000.0],
                seed,
                *max_segments,
            );
        }
    }
}
