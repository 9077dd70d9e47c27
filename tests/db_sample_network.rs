//! Sample street networks (`sample::network`, the real sample generator with cables through
//! aligned ducts): each well is imported with its noisy control points, and the links and runs
//! found must equal the true network.
//!
//! Three levels: the ports a perfect pipeline would report (isolates the linking); the same ports
//! with realistic errors (position, direction, radius, some ports missing); and the real pipeline
//! on the sample scans (ignored by default: it measures the cables stage as much as the linking).

mod db_support;
mod export_support;

use export_support::validate;

use std::collections::{BTreeMap, BTreeSet};
use wellbim::db::assets::AssetSet;
use wellbim::db::{Database, Georef, Selection, WellInput};
use wellbim::eval::network::{canon, match_ports, pair, port_id as port, score_network, true_cable};
use wellbim::georef::{fit_control_points, Crs, FitOptions};
use wellbim::pipeline::types::{
    AlphaInfo, Cable, CableEnd, Chamber, Reconstruction, Source, RECONSTRUCTION_SCHEMA,
};
use wellbim::rng::Rng;
use wellbim::sample::network::{generate_network, Network, NetworkOptions};
use wellbim::sample::{SampleOptions, Truth};

/// Port errors applied to the truth-derived cable ends.
#[derive(Clone, Copy)]
struct PortNoise {
    /// Position error per axis (m, σ).
    position: f64,
    /// Direction error (degrees, σ per axis of the perturbation).
    direction_deg: f64,
    /// Radius error (m, σ).
    radius: f64,
    /// Probability that a cable end yields no port (direction unknown).
    missing: f64,
}

const EXACT: PortNoise = PortNoise {
    position: 0.0,
    direction_deg: 0.0,
    radius: 0.0,
    missing: 0.0,
};

/// Test support: the reconstruction a pipeline with the given port errors would report for this
/// truth. Returns it with the set of (cable, end) whose port is missing.
fn reconstruction_from_truth(
    t: &Truth,
    noise: PortNoise,
    rng: &mut Rng,
) -> (Reconstruction, BTreeSet<(String, usize)>) {
    let mut missing = BTreeSet::new();
    let cables = t
        .cables
        .iter()
        .map(|c| {
            let n = c.centerline.len();
            let mut end = |k: usize| {
                let (p, q) = if k == 0 {
                    (c.centerline[0], c.centerline[n.min(12) - 1])
                } else {
                    (c.centerline[n - 1], c.centerline[n - n.min(12)])
                };
                let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
                let s = noise.direction_deg.to_radians();
                let d = [
                    d[0] / l + rng.gauss(0.0, s),
                    d[1] / l + rng.gauss(0.0, s),
                    d[2] / l + rng.gauss(0.0, s),
                ];
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
                let point = [
                    p[0] + rng.gauss(0.0, noise.position),
                    p[1] + rng.gauss(0.0, noise.position),
                    p[2] + rng.gauss(0.0, noise.position),
                ];
                let gone = rng.chance(noise.missing);
                if gone {
                    missing.insert((c.id.clone(), k));
                }
                CableEnd {
                    point,
                    wall: Some(c.arms[k]),
                    // a zero direction: the end is not usable as a port
                    direction: if gone {
                        [0.0; 3]
                    } else {
                        [d[0] / l, d[1] / l, d[2] / l]
                    },
                    unseen: 0.0,
                }
            };
            let ends = vec![end(0), end(1)];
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
                radius: (c.radius + rng.gauss(0.0, noise.radius)).max(0.005),
                length,
                centerline: c.centerline.clone(),
                ends,
            }
        })
        .collect();
    let rec = Reconstruction {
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
    };
    (rec, missing)
}

fn network(seed: u64, wells: usize, points: usize) -> Network {
    let opts = NetworkOptions {
        wells,
        seed,
        sample: SampleOptions {
            points,
            ..Default::default()
        },
        ..Default::default()
    };
    let net = generate_network(&opts).unwrap();
    assert_eq!(net.wells.len(), wells);
    let kinds: BTreeSet<_> = net.truth.wells.iter().map(|w| w.kind.as_str()).collect();
    assert!(kinds.len() >= 2, "mixed kinds: {kinds:?}");
    net
}

fn input(id: &str, rec: Reconstruction, w: &wellbim::sample::network::NetworkWell) -> WellInput {
    let fit = fit_control_points(&w.control_points, &FitOptions::default()).unwrap();
    WellInput {
        id: id.to_string(),
        reconstruction: rec,
        crs: Crs::from_epsg(4547).unwrap(),
        georef: Georef {
            method: "control-points".into(),
            transform: fit.transform,
            rms: Some(fit.rms),
            residuals: fit.residuals,
        },
        surveyed: "2026-12-01".into(),
        source_file: format!("{id}.ply"),
        attrs: Default::default(),
        params: serde_json::Value::Null,
    }
}

/// The true links and runs once the ports in `missing` (well, cable, end) are gone: a run is split
/// where its link lost a port.
fn expected(
    net: &Network,
    missing: &BTreeSet<(String, String, usize)>,
) -> (BTreeSet<(String, String)>, BTreeSet<Vec<String>>) {
    let gone = |w: &str, c: &str, e: usize| missing.contains(&(w.to_string(), c.to_string(), e));
    let mut links = BTreeSet::new();
    for l in &net.truth.links {
        if !gone(&l.well_a, &l.cable_a, l.end_a) && !gone(&l.well_b, &l.cable_b, l.end_b) {
            links.insert(pair(
                port(&l.well_a, &l.cable_a, l.end_a),
                port(&l.well_b, &l.cable_b, l.end_b),
            ));
        }
    }
    let mut runs = BTreeSet::new();
    for r in &net.truth.runs {
        let mut cur: Vec<String> = Vec::new();
        for k in 0..r.cables.len() {
            cur.push(format!("{}/{}", r.wells[k], r.cables[k]));
            let cut = k + 1 == r.cables.len() || {
                let l = net
                    .truth
                    .links
                    .iter()
                    .find(|l| {
                        l.well_a == r.wells[k] && l.cable_a == r.cables[k] && l.well_b == r.wells[k + 1]
                    })
                    .expect("truth link between consecutive run members");
                !links.contains(&pair(
                    port(&l.well_a, &l.cable_a, l.end_a),
                    port(&l.well_b, &l.cable_b, l.end_b),
                ))
            };
            if cut {
                if cur.len() >= 2 {
                    runs.insert(canon(std::mem::take(&mut cur)));
                }
                cur.clear();
            }
        }
    }
    (links, runs)
}

struct Outcome {
    truth: usize,
    found: usize,
    missed: Vec<(String, String)>,
    false_links: Vec<(String, String)>,
    runs_ok: bool,
    min_confidence: f64,
    /// Confidence of the false links (each should be flagged: low).
    false_confidence: Vec<f64>,
    /// Confidence of the true links found.
    true_confidence: Vec<f64>,
}

fn compare(
    a: &AssetSet,
    links: &BTreeSet<(String, String)>,
    runs: &BTreeSet<Vec<String>>,
    rename: &dyn Fn(&str) -> Option<String>,
) -> Outcome {
    let found: BTreeSet<(String, String)> = a
        .links
        .iter()
        .map(|l| {
            let f = |p: &str| rename(p).unwrap_or_else(|| format!("?{p}"));
            pair(f(&l.port_a), f(&l.port_b))
        })
        .collect();
    let cable_name = |c: &str| true_cable(rename, c);
    let got_runs: BTreeSet<Vec<String>> = a
        .runs
        .iter()
        .map(|r| {
            canon(
                r.cables
                    .iter()
                    .map(|c| cable_name(c).unwrap_or_else(|| format!("?{c}")))
                    .collect(),
            )
        })
        .collect();
    let conf = |l: &wellbim::db::assets::LinkAsset| {
        let f = |p: &str| rename(p).unwrap_or_else(|| format!("?{p}"));
        (links.contains(&pair(f(&l.port_a), f(&l.port_b))), l.confidence)
    };
    let confs: Vec<(bool, f64)> = a.links.iter().map(conf).collect();
    Outcome {
        false_confidence: confs.iter().filter(|c| !c.0).map(|c| c.1).collect(),
        true_confidence: confs.iter().filter(|c| c.0).map(|c| c.1).collect(),
        truth: links.len(),
        found: found.len(),
        missed: links.difference(&found).cloned().collect(),
        false_links: found.difference(links).cloned().collect(),
        runs_ok: &got_runs == runs,
        min_confidence: a.links.iter().map(|l| l.confidence).fold(1.0, f64::min),
    }
}

/// Imports the network with truth-derived ports under `noise`; returns the outcome.
fn run_truth_ports(seed: u64, wells: usize, noise: PortNoise) -> Outcome {
    let net = network(seed, wells, 2_000);
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("city.gpkg");
    let mut db = Database::open(&path).unwrap();
    let mut rng = Rng::stream(seed, 4242);
    let mut missing = BTreeSet::new();
    let mut worst: f64 = 0.0;
    for w in &net.wells {
        let (rec, gone) = reconstruction_from_truth(&w.sample.truth, noise, &mut rng);
        missing.extend(gone.into_iter().map(|(c, e)| (w.id.clone(), c, e)));
        let inp = input(&w.id, rec, w);
        // footprint accuracy after the control-point fit (3 mm target noise)
        let pose = &net
            .truth
            .wells
            .iter()
            .find(|p| p.id == w.id)
            .unwrap()
            .scan_to_world;
        for v in &w.sample.truth.outline {
            let z = w.sample.truth.floor_z;
            let a = inp.georef.transform.apply_point([v[0], v[1], z]);
            let b = pose.apply_point([v[0], v[1], z]);
            worst = worst.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt());
        }
        db.import(&inp).unwrap();
    }
    assert!(worst < 0.02, "seed {seed}: footprint vertex {worst} m from truth");
    let a = db.load_assets(&Selection::default()).unwrap();
    let (links, runs) = expected(&net, &missing);
    let o = compare(&a, &links, &runs, &|p| Some(p.to_string()));
    if std::env::var("DIAG").is_ok() {
        for (x, y) in o.missed.iter().chain(&o.false_links) {
            for pid in [x, y] {
                if let Some(p) = a.ports.iter().find(|p| &p.id == pid) {
                    println!(
                        "  {} pos {:.3?} dir {:.3?} r {:.4}",
                        p.id, p.position, p.direction, p.radius
                    );
                }
            }
        }
    }
    drop(db);
    if seed == 1 {
        validate(&path);
    }
    o
}

fn report(label: &str, seed: u64, o: &Outcome) {
    println!(
        "{label} seed {seed}: {} true links, {} found, {} missed, {} false, runs {}, lowest confidence {:.2}; false-link confidences {:.2?}",
        o.truth,
        o.found,
        o.missed.len(),
        o.false_links.len(),
        if o.runs_ok { "match" } else { "DIFFER" },
        o.min_confidence,
        o.false_confidence
    );
    let mut t = o.true_confidence.clone();
    t.sort_by(f64::total_cmp);
    println!(
        "  true-link confidences (lowest five): {:.2?}",
        &t[..t.len().min(5)]
    );
}

const SEEDS: [(u64, usize); 5] = [(1, 8), (2, 10), (3, 12), (4, 9), (5, 14)];

#[test]
fn sample_network_links_and_runs_match_truth() {
    for (seed, wells) in SEEDS {
        let o = run_truth_ports(seed, wells, EXACT);
        report("exact ports", seed, &o);
        assert!(o.truth >= 10, "seed {seed}: a network with ducts ({})", o.truth);
        assert!(
            o.missed.is_empty() && o.false_links.is_empty(),
            "seed {seed}: missed {:?} false {:?}",
            o.missed,
            o.false_links
        );
        assert!(o.runs_ok, "seed {seed}: runs differ from truth");
        // a duct whose neighbour duct is empty at the other well can be as likely as a coin flip
        assert!(
            o.min_confidence > 0.3,
            "seed {seed}: exact ports, confidence {}",
            o.min_confidence
        );
    }
}

/// Links below this confidence are flagged for the user to confirm (`wellbim network link`).
const REVIEW: f64 = 0.5;

/// Ports with the errors of a good cables stage: 1 cm position, 3° direction, 5 mm radius, and one
/// cable end in 12 without a port. Every link at or above `REVIEW` confidence is true; every true
/// link whose two ports exist is found, or one of its ports went to a flagged (below `REVIEW`)
/// link — a duct whose neighbour is empty at the far well, which the errors make ambiguous. With no
/// such case the runs are the true runs split where a port is missing.
#[test]
fn sample_network_links_survive_port_errors() {
    let noise = PortNoise {
        position: 0.01,
        direction_deg: 3.0,
        radius: 0.005,
        missing: 1.0 / 12.0,
    };
    let (mut t, mut f, mut flagged_false, mut flagged_true) = (0, 0, 0, 0);
    for (seed, wells) in SEEDS {
        let o = run_truth_ports(seed, wells, noise);
        report("noisy ports", seed, &o);
        assert!(
            o.false_confidence.iter().all(|&c| c < REVIEW),
            "seed {seed}: a confident false link: {:?} {:?}",
            o.false_links,
            o.false_confidence
        );
        assert!(
            o.missed.len() <= o.false_links.len(),
            "seed {seed}: missed {:?} not explained by flagged links {:?}",
            o.missed,
            o.false_links
        );
        for (a, b) in &o.missed {
            assert!(
                o.false_links
                    .iter()
                    .any(|(x, y)| [x, y].contains(&a) || [x, y].contains(&b)),
                "seed {seed}: true link {a} = {b} missed and its ports are free"
            );
        }
        if o.false_links.is_empty() {
            assert!(o.runs_ok, "seed {seed}: runs differ from truth");
        }
        t += o.truth;
        f += o.found - o.false_links.len();
        flagged_false += o.false_links.len();
        flagged_true += o.true_confidence.iter().filter(|&&c| c < REVIEW).count();
    }
    println!(
        "noisy ports: {t} true links, {f} found, {flagged_false} false (all flagged), {flagged_true} true links flagged"
    );
    assert!(f * 100 >= t * 95, "recall {f} of {t}");
}

/// How far the linking degrades with larger port errors: confident false links stay rare and the
/// recall high.
#[test]
fn sample_network_links_degrade_gracefully() {
    // (position σ, direction σ, least recall): at 3 cm the cross-section residuals reach the
    // bundle tolerance (10 cm) and links are lost, but none of the false ones is confident
    for (pos, dir, recall) in [(0.02, 4.0, 0.9), (0.03, 6.0, 0.7)] {
        let noise = PortNoise {
            position: pos,
            direction_deg: dir,
            radius: 0.008,
            missing: 0.0,
        };
        let (mut t, mut f, mut x, mut xc) = (0, 0, 0, 0);
        for (seed, wells) in SEEDS {
            let o = run_truth_ports(seed, wells, noise);
            t += o.truth;
            f += o.found - o.false_links.len();
            x += o.false_links.len();
            xc += o.false_confidence.iter().filter(|&&c| c >= REVIEW).count();
        }
        println!("ports ±{pos} m, {dir}°: {t} true links, {f} found, {x} false ({xc} of them at confidence ≥ {REVIEW})");
        assert!(
            xc * 50 <= t,
            "confident false links at {pos} m / {dir}°: {xc} of {t}"
        );
        assert!(
            f as f64 >= recall * t as f64,
            "recall at {pos} m / {dir}°: {f} of {t}"
        );
    }
}

/// The real pipeline on the sample scans: every found link is checked against the truth through the
/// true cable each pipeline end lies on (scan frame). Prints found/true/false and why each missed
/// link was missed. Asserted: at 1M points (the demo's density) no false link, and at least 90 of
/// the 93 true ducts of seeds 1–3 found (of the three missed, two are one cable the scan has no
/// point of: seed 2 W-008/c0, hidden behind the others from the single station; the third, seed 1
/// W-001/c0:b, was lost on the diagonal of a lane change 3.7 m before its wall); at 40k at least
/// 54 of 93 and at most 9 false links; the demo's network (seed 1, 4 wells) every one of its 10
/// (session 34's figures, 90 / 57 with 9 false: a guard against regressions). Runs are scored as
/// the demo scores them (`eval::network::score_network`): at 1M at least 19 of the 21 true runs
/// come out whole and every run found is a part of a true one (session 34: 5 / 6 / 8 of 6 / 7 / 8;
/// the two split by the missed links above).
#[test]
fn sample_network_real_pipeline() {
    use wellbim::pipeline::{reconstruct, ReconstructOptions};
    use wellbim::Progress;
    // the demo's network (4 wells), 40k points per well (the default of `wellbim sample
    // --network`) and 1M (a low-resolution terrestrial scan, the demo's density)
    // (points, wells > 4) -> (true links found, false links, true links)
    let mut totals: BTreeMap<usize, (usize, usize, usize)> = BTreeMap::new();
    // (points, wells > 4) -> (runs as in the truth, found runs a part of a true one, found, true)
    let mut run_totals: BTreeMap<usize, (usize, usize, usize, usize)> = BTreeMap::new();
    for (seed, wells, points) in [
        (1u64, 4usize, 1_000_000usize),
        (1u64, 8usize, 40_000usize),
        (2, 10, 40_000),
        (3, 12, 40_000),
        (1, 8, 1_000_000),
        (2, 10, 1_000_000),
        (3, 12, 1_000_000),
    ] {
        let net = network(seed, wells, points);
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("city.gpkg");
        let mut db = Database::open(&path).unwrap();
        // pipeline port id -> true port id
        let mut rename: BTreeMap<String, String> = BTreeMap::new();
        let mut ends_found = 0;
        let mut ends_true = 0;
        // well id -> (reconstructed cables, truth), for explaining a missing port
        let mut seen: BTreeMap<String, (Vec<Cable>, _)> = BTreeMap::new();
        for w in &net.wells {
            let src = Source {
                path: format!("{}.ply", w.id),
                points: w.sample.cloud.len(),
                sha256: format!("{:064x}", w.sample.truth.seed),
            };
            let rec = reconstruct(
                &w.sample.cloud,
                src,
                &ReconstructOptions::default(),
                &Progress::hidden(),
            )
            .unwrap();
            let t = &w.sample.truth;
            ends_true += 2 * t.cables.len();
            // pipeline port -> the true port of the cable it lies on (wellbim::eval::network)
            let m = match_ports(&w.id, &rec, t);
            ends_found += m.len();
            rename.extend(m);
            seen.insert(w.id.clone(), (rec.cables.clone(), t.clone()));
            db.import(&input(&w.id, rec, w)).unwrap();
        }
        let a = db.load_assets(&Selection::default()).unwrap();
        let (links, runs) = expected(&net, &BTreeSet::new());
        let o = compare(&a, &links, &runs, &|p| rename.get(p).cloned());
        // runs scored as `wellbim demo` does (a pipeline cable is named by either matched end)
        let sc = score_network(&net.truth, &a, &rename);
        println!(
            "real pipeline seed {seed}, {points} points: cable ends on a true cable near its wall end {ends_found} of {ends_true}; {} true links, {} found ({} true, {} false); runs: {} of {} as in the truth, {} of {} found a part of one",
            o.truth,
            o.found,
            o.found - o.false_links.len(),
            o.false_links.len(),
            sc.correct_runs,
            sc.true_runs,
            sc.partial_runs,
            sc.found_runs
        );
        println!(
            "  false links {:?} at confidence {:.2?}",
            o.false_links, o.false_confidence
        );
        if points >= 1_000_000 {
            assert!(
                o.false_links.is_empty(),
                "seed {seed}, {wells} wells, 1M points: false links {:?}",
                o.false_links
            );
        }
        if wells == 4 {
            // the demo's network: every duct, no false one (tests/demo.rs asserts its runs)
            assert_eq!(
                o.found - o.false_links.len(),
                o.truth,
                "the demo's network: {} of {} true links",
                o.found - o.false_links.len(),
                o.truth
            );
        }
        if wells > 4 {
            let r = run_totals.entry(points).or_default();
            r.0 += sc.correct_runs;
            r.1 += sc.partial_runs;
            r.2 += sc.found_runs;
            r.3 += sc.true_runs;
            let t = totals.entry(points).or_default();
            t.0 += o.found - o.false_links.len();
            t.1 += o.false_links.len();
            t.2 += o.truth;
        }
        let mut tc = o.true_confidence.clone();
        tc.sort_by(f64::total_cmp);
        println!(
            "  true-link confidences (lowest five): {:.2?}",
            &tc[..tc.len().min(5)]
        );
        // Why each missed true link was missed: its ports (as the pipeline found them) and the
        // duct-line angles, height step and radii the matcher gates on.
        let mut by_true: BTreeMap<String, Vec<&wellbim::db::assets::PortAsset>> = BTreeMap::new();
        for p in &a.ports {
            if let Some(t) = rename.get(&p.id) {
                by_true.entry(t.clone()).or_default().push(p);
            }
        }
        for (x, y) in &o.missed {
            let (Some(px), Some(py)) = (by_true.get(x), by_true.get(y)) else {
                let why = |t: &String| match by_true.get(t) {
                    Some(v) => format!("{} port(s)", v.len()),
                    None => explain_missing_port(t, &rename, &seen),
                };
                println!("  missed {x} - {y}: port missing ({} / {})", why(x), why(y));
                continue;
            };
            for p in px {
                for q in py {
                    let d = [q.position[0] - p.position[0], q.position[1] - p.position[1]];
                    let l = d[0].hypot(d[1]);
                    let ang = |v: [f64; 3], s: f64| {
                        let h = v[0].hypot(v[1]).max(1e-12);
                        ((v[0] * d[0] + v[1] * d[1]) * s / (h * l))
                            .clamp(-1.0, 1.0)
                            .acos()
                            .to_degrees()
                    };
                    println!(
                        "  missed {} - {}: {l:.1} m, angles {:.1} / {:.1} deg, dh {:.2} m, r {:.3} / {:.3}",
                        p.id,
                        q.id,
                        ang(p.direction, 1.0),
                        ang(q.direction, -1.0),
                        q.position[2] - p.position[2],
                        p.radius,
                        q.radius
                    );
                }
            }
        }
    }
    println!("totals (points -> true found, false, true): {totals:?}");
    println!("runs (points -> as in the truth, a part of a true run, found, true): {run_totals:?}");
    let (found, _, truth) = totals[&1_000_000];
    assert!(truth == 93 && found >= 90, "1M: {found} of {truth} true links");
    // at 1M every run found is right as far as it goes (a missed link only splits a run)
    let (exact, part, found, truth) = run_totals[&1_000_000];
    assert!(
        truth == 21 && part == found && exact >= 19,
        "1M runs: {exact} of {truth} as in the truth, {part} of {found} found a part of one"
    );
    let (found, false_links, truth) = totals[&40_000];
    assert!(
        truth == 93 && found >= 54 && false_links <= 9,
        "40k: {found} of {truth} true links, {false_links} false"
    );
}

/// Why the true port `t` (`WELL/CABLE:a|b`) has no pipeline port: a cable end matched it but
/// gave no port (off the wall, not heading for one), or no end matched: then how far the nearest
/// reconstructed end lies from the true wall end, and how much of the true cable any
/// reconstructed centreline covers (within 5 cm).
fn explain_missing_port(
    t: &str,
    rename: &BTreeMap<String, String>,
    seen: &BTreeMap<String, (Vec<Cable>, Truth)>,
) -> String {
    if let Some((p, _)) = rename.iter().find(|(_, v)| v.as_str() == t) {
        return format!("end {p} matched, no port");
    }
    let (well, rest) = t.split_once('/').unwrap();
    let (cable, end) = rest.split_once(':').unwrap();
    let Some((cables, truth)) = seen.get(well) else {
        return "well not seen".into();
    };
    let Some(tc) = truth.cables.iter().find(|c| c.id == cable) else {
        return "cable not in truth".into();
    };
    let cl = &tc.centerline;
    let wall_end = if end == "a" { cl[0] } else { cl[cl.len() - 1] };
    let d3 = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let nearest_end = cables
        .iter()
        .flat_map(|c| c.ends.iter().map(move |e| (c.id.clone(), e.point)))
        .map(|(id, p)| {
            (
                id,
                d3(p, wall_end),
                cl.iter().map(|q| d3(*q, p)).fold(f64::INFINITY, f64::min),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let near = |q: [f64; 3]| {
        cables
            .iter()
            .flat_map(|c| c.centerline.windows(2))
            .any(|s| seg3(s[0], s[1], q) < 0.05)
    };
    let covered = cl.iter().filter(|q| near(**q)).count() as f64 / cl.len().max(1) as f64;
    match nearest_end {
        Some((id, dw, dc)) => format!(
            "no end: nearest {id} {dw:.2} m from the wall end, {dc:.3} m off the cable; {:.0} % covered",
            covered * 100.0
        ),
        None => "no cables".into(),
    }
}

fn seg3(a: [f64; 3], b: [f64; 3], q: [f64; 3]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1] + (q[2] - a[2]) * d[2]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a[0] + t * d[0] - q[0]).powi(2) + (a[1] + t * d[1] - q[1]).powi(2) + (a[2] + t * d[2] - q[2]).powi(2))
        .sqrt()
}

/// Importing one well at a time relinks only around the new well; the result equals a full relink
/// of the network, and user overrides (`network unlink` / `network link`) stay when a neighbouring
/// well is re-imported with a changed scan.
#[test]
fn incremental_relink_equals_full_relink_and_overrides_stick() {
    let net = network(3, 12, 2_000);
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("city.gpkg");
    let mut db = Database::open(&path).unwrap();
    let mut rng = Rng::stream(3, 7);
    let mut recs = Vec::new();
    // an order that is not the id order: each well arrives among already linked neighbours
    let mut order: Vec<usize> = (0..net.wells.len()).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.below(i + 1));
    }
    for &i in &order {
        let w = &net.wells[i];
        let (rec, _) = reconstruction_from_truth(&w.sample.truth, EXACT, &mut rng);
        db.import(&input(&w.id, rec.clone(), w)).unwrap();
        recs.push((i, rec));
    }
    let snapshot = |db: &Database| {
        let a = db.load_assets(&Selection::default()).unwrap();
        let links: BTreeSet<(String, String, String)> = a
            .links
            .iter()
            .map(|l| (l.port_a.clone(), l.port_b.clone(), l.origin.clone()))
            .collect();
        let runs: BTreeSet<Vec<String>> = a.runs.iter().map(|r| r.cables.clone()).collect();
        (links, runs)
    };
    let incremental = snapshot(&db);
    let (truth, truth_runs) = expected(&net, &BTreeSet::new());
    assert_eq!(
        incremental
            .0
            .iter()
            .map(|l| (l.0.clone(), l.1.clone()))
            .collect::<BTreeSet<_>>(),
        truth
    );
    assert_eq!(incremental.1.len(), truth_runs.len());
    db.relink(&Default::default()).unwrap();
    assert_eq!(
        snapshot(&db),
        incremental,
        "full relink differs from the incremental result"
    );

    // user overrides: reject one true link, confirm another pair by hand
    let (ra, rb) = truth.iter().next().unwrap().clone();
    db.unlink(&ra).unwrap();
    let (ua, ub) = truth.iter().nth(3).unwrap().clone();
    db.unlink(&ua).unwrap();
    db.link(&ua, &ub).unwrap();
    // re-import a well next to the rejected link with a changed scan (new hash)
    let wid = ra.split('/').next().unwrap().to_string();
    let (i, rec) = recs.iter().find(|(i, _)| net.wells[*i].id == wid).unwrap();
    let mut rec = rec.clone();
    rec.source.sha256 = format!("{:064x}", 99);
    let r = db.import(&input(&wid, rec, &net.wells[*i])).unwrap();
    assert_eq!(r.action, wellbim::db::ImportAction::Replaced);
    let a = db.load_assets(&Selection::default()).unwrap();
    assert!(
        !a.links.iter().any(|l| l.port_a == ra && l.port_b == rb),
        "rejected link came back"
    );
    let user: Vec<_> = a.links.iter().filter(|l| l.origin == "user").collect();
    assert_eq!(user.len(), 1);
    assert_eq!((user[0].port_a.clone(), user[0].port_b.clone()), (ua, ub));
    assert_eq!(user[0].confidence, 1.0);
    // everything else is still linked
    assert_eq!(a.links.len(), truth.len() - 1);
}

/// Cables seen only up to some distance from their walls (the scan misses the last stretch into the
/// duct, as in deep arms): the ports are continued to the wall along the centreline's chord. Most
/// links survive; a cable that bends in the unseen stretch (a jog between two duct slots) gets a
/// port off its duct, and such links are lost, not made confidently false.
#[test]
fn ports_of_cables_cut_short_are_continued_to_the_wall() {
    // (cut, least share of ports within 3 cm of the wall end, least recall)
    for (cut, port_share, recall) in [(0.5, 0.75, 0.85), (1.0, 0.6, 0.5)] {
        let (mut t, mut f, mut xc, mut within) = (0, 0, 0, (0, 0));
        for (seed, wells) in SEEDS {
            let net = network(seed, wells, 2_000);
            let d = tempfile::tempdir().unwrap();
            let mut db = Database::open(d.path().join("city.gpkg")).unwrap();
            let mut rng = Rng::stream(seed, 5);
            let mut true_ends: BTreeMap<String, [f64; 3]> = BTreeMap::new();
            for w in &net.wells {
                let (mut rec, _) = reconstruction_from_truth(&w.sample.truth, EXACT, &mut rng);
                let pose = &net
                    .truth
                    .wells
                    .iter()
                    .find(|p| p.id == w.id)
                    .unwrap()
                    .scan_to_world;
                for c in &mut rec.cables {
                    let n = c.centerline.len();
                    true_ends.insert(port(&w.id, &c.id, 0), pose.apply_point(c.centerline[0]));
                    true_ends.insert(port(&w.id, &c.id, 1), pose.apply_point(c.centerline[n - 1]));
                    // drop `cut` metres of centreline at both ends
                    let keep_from = |pts: &[[f64; 3]]| {
                        let mut acc = 0.0;
                        for i in 1..pts.len() {
                            acc += ((pts[i][0] - pts[i - 1][0]).powi(2)
                                + (pts[i][1] - pts[i - 1][1]).powi(2)
                                + (pts[i][2] - pts[i - 1][2]).powi(2))
                            .sqrt();
                            if acc >= cut {
                                return i;
                            }
                        }
                        pts.len()
                    };
                    let a = keep_from(&c.centerline);
                    let rev: Vec<[f64; 3]> = c.centerline.iter().rev().copied().collect();
                    let b = n - keep_from(&rev);
                    if b <= a + 2 {
                        continue;
                    }
                    c.centerline = c.centerline[a..b].to_vec();
                    let m = c.centerline.len();
                    for (k, e) in c.ends.iter_mut().enumerate() {
                        let (p, q) = if k == 0 {
                            (c.centerline[0], c.centerline[m.min(12) - 1])
                        } else {
                            (c.centerline[m - 1], c.centerline[m - m.min(12)])
                        };
                        let dd = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                        let l = (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]).sqrt().max(1e-9);
                        e.point = p;
                        e.wall = None;
                        e.direction = [dd[0] / l, dd[1] / l, dd[2] / l];
                    }
                }
                db.import(&input(&w.id, rec, w)).unwrap();
            }
            let a = db.load_assets(&Selection::default()).unwrap();
            for p in &a.ports {
                if let Some(q) = true_ends.get(&p.id) {
                    within.1 += 1;
                    let dd = ((p.position[0] - q[0]).powi(2)
                        + (p.position[1] - q[1]).powi(2)
                        + (p.position[2] - q[2]).powi(2))
                    .sqrt();
                    if dd < 0.03 {
                        within.0 += 1;
                    }
                }
            }
            let (links, runs) = expected(&net, &BTreeSet::new());
            let o = compare(&a, &links, &runs, &|p| Some(p.to_string()));
            t += o.truth;
            f += o.found - o.false_links.len();
            xc += o.false_confidence.iter().filter(|&&c| c >= REVIEW).count();
        }
        println!(
            "cables cut {cut} m short: ports within 3 cm of the true wall end {} of {}; {t} true links, {f} found, {xc} confident false",
            within.0, within.1
        );
        assert!(
            within.0 as f64 >= port_share * within.1 as f64,
            "cut {cut}: ports {within:?}"
        );
        assert!(f as f64 >= recall * t as f64, "cut {cut}: {f} of {t} links");
        assert!(xc * 50 <= t, "cut {cut}: {xc} confident false links");
    }
}
