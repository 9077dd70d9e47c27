//! The cable stage on degenerate interiors: nothing panics, nothing cable-like gives no cables, bad
//! options are clear errors.

use wellbim::rng::Rng;
use wellbim::skeleton::synth::{synth_interior, SynthOptions};
use wellbim::skeleton::{extract_cables, CableContext, CableOptions};
use wellbim::PointCloud;

fn ctx() -> CableContext {
    CableContext {
        floor_z: 0.0,
        ceiling_z: 2.0,
        contour: vec![[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]],
        segments: Vec::new(),
        neck: None,
        spacing: 0.0,
    }
}

fn run(points: Vec<[f64; 3]>) -> usize {
    let cloud = PointCloud::from_positions(points);
    extract_cables(&cloud, &ctx(), &CableOptions::default())
        .unwrap()
        .len()
}

#[test]
fn degenerate_interiors_give_no_cables() {
    assert_eq!(run(vec![]), 0);
    assert_eq!(run(vec![[1.0, 1.0, 1.0]]), 0);
    assert_eq!(run(vec![[1.0, 1.0, 1.0]; 5000]), 0);
    assert_eq!(run((0..5000).map(|i| [i as f64 * 0.001, 0.5, 0.5]).collect()), 0);
    let plane: Vec<[f64; 3]> = (0..100)
        .flat_map(|i| (0..100).map(move |j| [i as f64 * 0.01, j as f64 * 0.01, 0.7]))
        .collect();
    assert_eq!(run(plane), 0);
    let mut rng = Rng::new(9);
    let noise: Vec<[f64; 3]> = (0..20_000)
        .map(|_| [rng.range(0.0, 3.0), rng.range(0.0, 2.0), rng.range(0.0, 2.0)])
        .collect();
    assert_eq!(run(noise), 0);
    // Non-finite coordinates are ignored, not a panic.
    assert_eq!(run(vec![[f64::NAN, 0.0, 0.0], [f64::INFINITY, 1.0, 1.0]]), 0);
}

#[test]
fn a_well_without_cables_gives_an_empty_list() {
    let scene = synth_interior(&SynthOptions::default());
    let label = scene.cloud.extra("label").unwrap();
    let keep: Vec<bool> = label.iter().map(|l| *l != 4.0).collect();
    let clutter_only = scene.cloud.filter_mask(&keep);
    assert!(clutter_only.len() > 3000);
    let cables = extract_cables(&clutter_only, &scene.ctx, &CableOptions::default()).unwrap();
    assert!(cables.is_empty(), "{} ghost cables", cables.len());
}

#[test]
fn bad_options_are_errors() {
    let cloud = PointCloud::from_positions(vec![[0.0; 3]; 10]);
    let bad = CableOptions {
        min_radius: 0.05,
        max_radius: 0.01,
        ..Default::default()
    };
    let e = extract_cables(&cloud, &ctx(), &bad).unwrap_err();
    assert!(e.to_string().contains("min_radius"), "{e}");
    let bad = CableOptions {
        standard_diameters: vec![0.05, -1.0],
        ..Default::default()
    };
    assert!(extract_cables(&cloud, &ctx(), &bad).is_err());
}
