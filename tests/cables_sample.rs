//! Cable stage on `wellbim::sample` wells: every kind, several seeds. The interior is the sample's
//! points that are not floor, ceiling, wall or neck (the pipeline's shell/interior split comes from
//! the segment stage), the context comes from the truth.

use wellbim::eval::cables::{cable_metrics, observed_fraction, CableMetrics};
use wellbim::pipeline::types::Segment;
use wellbim::sample::{generate, label, Sample, SampleOptions};
use wellbim::skeleton::{extract_cables_report, CableContext, CableOptions, CableReport};
use wellbim::WellKind;

fn interior_and_context(s: &Sample) -> (wellbim::PointCloud, CableContext) {
    let lab = s.cloud.extra("label").expect("label attribute");
    let keep: Vec<bool> = lab
        .iter()
        .map(|l| {
            let l = *l as u8;
            l != label::FLOOR && l != label::CEILING && l != label::WALL && l != label::NECK
        })
        .collect();
    let interior = s.cloud.filter_mask(&keep);
    let o = &s.truth.outline;
    let segments = (0..o.len())
        .map(|i| Segment::Line {
            start: o[i],
            end: o[(i + 1) % o.len()],
        })
        .collect();
    let ctx = CableContext {
        floor_z: s.truth.floor_z,
        ceiling_z: s.truth.ceiling_z,
        contour: o.clone(),
        segments,
        neck: Some(s.truth.neck),
        spacing: 0.0,
    };
    (interior, ctx)
}

fn run(kind: WellKind, seed: u64) -> (CableReport, CableMetrics, usize) {
    let s = generate(&SampleOptions {
        kind,
        seed,
        ..Default::default()
    })
    .unwrap();
    let (interior, ctx) = interior_and_context(&s);
    let rep = extract_cables_report(&interior, &ctx, &CableOptions::default()).unwrap();
    let m = cable_metrics(&rep.cables, &s.truth.cables);
    (rep, m, interior.len())
}

/// The accuracy targets on the 60k-point sample wells. Not met on these sparse scans, and
/// partly not reachable at all: on average only ~76 % of a true cable's length has any of its own
/// points (see `sample_wells_measured_levels` and docs/algorithms/cables.md). Run with `--ignored`
/// to print the per-well table.
#[test]
#[ignore]
fn sample_wells_meet_the_targets() {
    let mut failures = Vec::new();
    for kind in WellKind::SAMPLE_KINDS {
        for seed in 1..=3 {
            let (rep, m, n) = run(kind, seed);
            eprintln!(
                "{kind} s{seed}: interior {n} working {} medial {} branches {} {:?} {:?}\n{}",
                rep.working_points,
                rep.medial_points,
                rep.branches,
                rep.params,
                rep.timings,
                m.table()
            );
            for c in &rep.cables {
                eprintln!(
                    "  {} r={:.4} len={:.2} {:?} .. {:?} walls {:?}",
                    c.id,
                    c.radius,
                    c.length,
                    c.centerline[0],
                    c.centerline[c.centerline.len() - 1],
                    c.ends.iter().map(|e| e.wall).collect::<Vec<_>>()
                );
            }
            let tag = format!("{kind} s{seed}");
            if m.found_count != m.true_count {
                failures.push(format!("{tag}: {} cables, {} true", m.found_count, m.true_count));
            }
            for c in &m.cables {
                if c.coverage < 0.95 {
                    failures.push(format!("{tag}: {} coverage {:.3}", c.id, c.coverage));
                }
                if c.pieces != 1 {
                    failures.push(format!("{tag}: {} in {} pieces", c.id, c.pieces));
                }
                if c.radius_error > 0.005 {
                    failures.push(format!("{tag}: {} radius error {:.4}", c.id, c.radius_error));
                }
            }
            if m.median_error.is_nan() || m.median_error > 0.005 {
                failures.push(format!("{tag}: median error {:.4}", m.median_error));
            }
            if m.ghost_fraction > 0.05 {
                failures.push(format!("{tag}: ghosts {:.3}", m.ghost_fraction));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// On every kind the stage runs and its output is well-formed: ids, radii within the options'
/// range, unit end directions, wall indices into the segments, centrelines inside the chamber.
#[test]
fn sample_wells_give_well_formed_cables() {
    let opts = CableOptions::default();
    for kind in WellKind::SAMPLE_KINDS {
        let s = generate(&SampleOptions {
            kind,
            seed: 1,
            ..Default::default()
        })
        .unwrap();
        let (interior, ctx) = interior_and_context(&s);
        let cables = wellbim::skeleton::extract_cables(&interior, &ctx, &opts).unwrap();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &ctx.contour {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        for (i, c) in cables.iter().enumerate() {
            assert_eq!(c.id, format!("C{}", i + 1));
            assert!(
                c.radius >= opts.min_radius && c.radius <= opts.max_radius,
                "{kind} {}",
                c.radius
            );
            assert!(c.centerline.len() >= 2 && c.length > 0.0);
            assert_eq!(c.ends.len(), 2);
            for e in &c.ends {
                let n = (e.direction[0].powi(2) + e.direction[1].powi(2) + e.direction[2].powi(2)).sqrt();
                assert!((n - 1.0).abs() < 1e-9);
                if let Some(w) = e.wall {
                    assert!(w < ctx.segments.len());
                }
            }
            for p in &c.centerline {
                assert!(
                    p[0] >= lo[0] - 0.05
                        && p[0] <= hi[0] + 0.05
                        && p[1] >= lo[1] - 0.05
                        && p[1] <= hi[1] + 0.05
                );
                assert!(p[2] >= ctx.floor_z - 0.05 && p[2] <= ctx.ceiling_z + 0.05);
            }
        }
    }
}

/// Per true cable of a sample: the share of its length the scan saw (the ceiling of coverage).
fn observability(s: &Sample) -> Vec<(f64, f64)> {
    let lab = s.cloud.extra("label").expect("label attribute");
    let inst = s.cloud.extra("instance").expect("instance attribute");
    (0..s.truth.cables.len())
        .map(|ci| {
            let own: Vec<[f64; 3]> = s
                .cloud
                .positions
                .iter()
                .zip(lab.iter().zip(inst))
                .filter(|(_, (l, i))| **l as u8 == label::CABLE && **i as i64 == ci as i64)
                .map(|(p, _)| *p)
                .collect();
            observed_fraction(&s.truth.cables[ci], &own)
        })
        .collect()
}

/// What the stage achieves today on the default 60k-point sample wells, 4 kinds × 3 seeds, asserted
/// as regression levels (NOT the targets, which `sample_wells_meet_the_targets` checks):
/// where a cable is found its centreline and radius are accurate, ghosts stay bounded, the count is
/// close, and coverage is a sizeable share of what the scan saw.
#[test]
fn sample_wells_measured_levels() {
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    let (mut cov_sum, mut obs_sum, mut n_cables, mut exact, mut count_err) =
        (0.0, 0.0, 0usize, 0usize, 0usize);
    let mut errs = Vec::new();
    for kind in WellKind::SAMPLE_KINDS {
        for seed in 1..=3 {
            let s = generate(&SampleOptions {
                kind,
                seed,
                ..Default::default()
            })
            .unwrap();
            let (interior, ctx) = interior_and_context(&s);
            let rep = extract_cables_report(&interior, &ctx, &CableOptions::default()).unwrap();
            let m = cable_metrics(&rep.cables, &s.truth.cables);
            let obs = observability(&s);
            let tag = format!("{kind} s{seed}");
            let mean_cov = m.cables.iter().map(|c| c.coverage).sum::<f64>() / m.cables.len().max(1) as f64;
            let mean_obs = obs.iter().map(|o| o.0).sum::<f64>() / obs.len().max(1) as f64;
            // Radius error of found cables that are not an envelope over a touching pair.
            let dr: Vec<f64> = m
                .cables
                .iter()
                .filter(|c| c.matched.is_some())
                .map(|c| c.radius_error)
                .collect();
            let mut drs = dr.clone();
            drs.sort_by(f64::total_cmp);
            let med_dr = drs.get(drs.len() / 2).copied().unwrap_or(f64::NAN);
            lines.push(format!(
                "| {tag} | {}/{} | {:.2} | {:.2} | {:.1} mm | {:.1} mm | {:.1} % |",
                m.true_count,
                m.found_count,
                mean_cov,
                mean_obs,
                m.median_error * 1000.0,
                med_dr * 1000.0,
                m.ghost_fraction * 100.0
            ));
            cov_sum += m.cables.iter().map(|c| c.coverage).sum::<f64>();
            obs_sum += obs.iter().map(|o| o.0).sum::<f64>();
            n_cables += m.cables.len();
            exact += (m.found_count == m.true_count) as usize;
            count_err += m.found_count.abs_diff(m.true_count);
            if m.median_error.is_finite() {
                errs.push(m.median_error);
            }
            if m.median_error.is_nan() || m.median_error > LEVEL_MEDIAN_ERROR {
                failures.push(format!("{tag}: median centreline error {:.4}", m.median_error));
            }
            if m.ghost_fraction > LEVEL_GHOSTS {
                failures.push(format!("{tag}: ghosts {:.3}", m.ghost_fraction));
            }
            if m.found_count.abs_diff(m.true_count) > LEVEL_COUNT {
                failures.push(format!("{tag}: {} cables, {} true", m.found_count, m.true_count));
            }
        }
    }
    let mean_cov = cov_sum / n_cables.max(1) as f64;
    let mean_obs = obs_sum / n_cables.max(1) as f64;
    errs.sort_by(f64::total_cmp);
    eprintln!(
        "| well | true/found | mean coverage | mean observed | median error | median radius error | ghosts |\n|---|---|---|---|---|---|---|\n{}\nall: mean coverage {mean_cov:.3} of observed {mean_obs:.3}, exact count {exact}/12, total |count error| {count_err}",
        lines.join("\n")
    );
    if mean_cov < LEVEL_MEAN_COVERAGE {
        failures.push(format!("mean coverage {mean_cov:.3}"));
    }
    if count_err > LEVEL_TOTAL_COUNT_ERROR {
        failures.push(format!("total count error {count_err}"));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Regression levels measured on this generator (docs/algorithms/cables.md), with a small margin.
// Measured (12 wells, main 2026-12-18, with the touching-pair partner search): worst median
// centreline error 3.6 mm (straight s2), worst ghost share 14.7 %, worst count error 3, mean
// coverage 0.536 (of 0.757 observed), total count error 16, 3 of 12 counts exact. Session 25
// (2026-12-24): worst ghost share 9.1 %, worst count error 4 (cross s3), mean coverage 0.553,
// total count error 7, 8 of 12 exact. The stage
// amplifies round-off (docs/algorithms/cables.md), so a change that only alters last bits can move
// the counts by a few. The median-error level is the 5 mm target.
const LEVEL_MEDIAN_ERROR: f64 = 0.005;
const LEVEL_GHOSTS: f64 = 0.17;
const LEVEL_COUNT: usize = 4;
const LEVEL_MEAN_COVERAGE: f64 = 0.51;
const LEVEL_TOTAL_COUNT_ERROR: usize = 19;

/// A sparse scan whose interior is half dense (cables next to the scanners, the rest far off) goes
/// through the normal-free fits: 60k tee-s19 has its 24th neighbour within 5 cm at half of its
/// working points (three quarters of a 1M scan's are). Through the normal-based fits, as when the
/// median point decided, it gave 1 cable of 7 and a mean coverage of 0.04.
#[test]
fn a_half_dense_sparse_scan_takes_the_sparse_fits() {
    let s = generate(&SampleOptions {
        kind: WellKind::Tee,
        seed: 19,
        ..Default::default()
    })
    .unwrap();
    let rec = wellbim::pipeline::reconstruct(
        &s.cloud,
        wellbim::pipeline::types::Source {
            path: "tee-s19.ply".into(),
            points: s.cloud.len(),
            sha256: String::new(),
        },
        &Default::default(),
        &wellbim::Progress::hidden(),
    )
    .unwrap();
    let m = cable_metrics(&rec.cables, &s.truth.cables);
    let mean_cov = m.cables.iter().map(|c| c.coverage).sum::<f64>() / m.cables.len() as f64;
    eprintln!(
        "tee s19 through the pipeline: {} of {} cables, mean coverage {mean_cov:.3}, ghosts {:.3}",
        m.found_count, m.true_count, m.ghost_fraction
    );
    assert_eq!(m.true_count, 7);
    assert!(m.found_count >= 5, "{} cables found", m.found_count);
    assert!(mean_cov >= 0.35, "mean coverage {mean_cov:.3}");
    assert!(m.ghost_fraction <= 0.1, "ghosts {:.3}", m.ghost_fraction);
}
