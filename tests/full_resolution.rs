//! Issue 7: accuracy must not drop at full scan resolution. The same sample wells (same kind, seed
//! and scanner stations) at 60k, 1M and 10M points go through the whole pipeline (chamber and
//! cables); the chamber must meet every issue-3 target at every size, and the cables at full
//! resolution must be at least as good as at 60k (coverage, ghosts, count) and meet the issue-4
//! centreline and radius targets.

use wellbim::eval::cables::{cable_metrics, CableMetrics};
use wellbim::eval::{evaluate, Metrics, Targets};
use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
use wellbim::sample::{generate, SampleOptions};
use wellbim::{Progress, WellKind};

struct Run {
    chamber: Metrics,
    cables: CableMetrics,
}

fn run(kind: WellKind, seed: u64, points: usize) -> Run {
    let s = generate(&SampleOptions {
        kind,
        seed,
        points,
        ..Default::default()
    })
    .unwrap();
    let src = Source {
        path: format!("{kind}-s{seed}-{points}"),
        points: s.cloud.len(),
        sha256: String::new(),
    };
    let rec = reconstruct(&s.cloud, src, &ReconstructOptions::default(), &Progress::hidden())
        .unwrap_or_else(|e| panic!("{kind} seed {seed} at {points} points: {e}"));
    let chamber = evaluate(&format!("{kind}-s{seed} {points}"), &rec, &s.truth);
    let cables = cable_metrics(&rec.cables, &s.truth.cables);
    Run { chamber, cables }
}

fn mean_coverage(m: &CableMetrics) -> f64 {
    m.cables.iter().map(|c| c.coverage).sum::<f64>() / m.cables.len().max(1) as f64
}

fn median_radius_error(m: &CableMetrics) -> f64 {
    let mut e: Vec<f64> = m
        .cables
        .iter()
        .filter(|c| c.matched.is_some())
        .map(|c| c.radius_error)
        .collect();
    e.sort_by(f64::total_cmp);
    e.get(e.len() / 2).copied().unwrap_or(f64::NAN)
}

fn line(r: &Run) -> String {
    let c = &r.chamber;
    let m = &r.cables;
    format!(
        "{}: kind {} IoU {:.4} Hausdorff {:.2} cm height error {:.1} mm | cables {}/{} coverage {:.3} \
         median error {:.1} mm radius error {:.1} mm ghosts {:.1} %",
        c.name,
        c.kind,
        c.iou,
        c.hausdorff * 100.0,
        c.height_error * 1000.0,
        m.found_count,
        m.true_count,
        mean_coverage(m),
        m.median_error * 1000.0,
        median_radius_error(m) * 1000.0,
        m.ghost_fraction * 100.0
    )
}

/// Checks a full-resolution run against the same well at 60k points.
fn compare(base: &Run, full: &Run, failures: &mut Vec<String>) {
    let t = Targets::default();
    for r in [base, full] {
        for f in r.chamber.failures(&t) {
            failures.push(format!("{}: {f}", r.chamber.name));
        }
    }
    let (b, f) = (&base.cables, &full.cables);
    let name = &full.chamber.name;
    if mean_coverage(f) < mean_coverage(b) - 0.03 {
        failures.push(format!(
            "{name}: cable coverage {:.3} < {:.3} at 60k",
            mean_coverage(f),
            mean_coverage(b)
        ));
    }
    if f.ghost_fraction > (b.ghost_fraction + 0.03).max(0.05) {
        failures.push(format!(
            "{name}: ghosts {:.3} (60k: {:.3})",
            f.ghost_fraction, b.ghost_fraction
        ));
    }
    if f.found_count.abs_diff(f.true_count) > b.found_count.abs_diff(b.true_count) + 1 {
        failures.push(format!(
            "{name}: {} cables of {} (60k: {})",
            f.found_count, f.true_count, b.found_count
        ));
    }
    if f.median_error.is_nan() || f.median_error > 0.005 {
        failures.push(format!("{name}: median centreline error {:.4} m", f.median_error));
    }
    let dr = median_radius_error(f);
    if dr.is_nan() || dr > 0.005 {
        failures.push(format!(
            "{name}: median radius error {:.4} m",
            median_radius_error(f)
        ));
    }
}

#[test]
fn one_million_points_are_as_accurate_as_60k() {
    let mut failures = Vec::new();
    for kind in [WellKind::Tee, WellKind::Cross] {
        let base = run(kind, 1, 60_000);
        let full = run(kind, 1, 1_000_000);
        eprintln!("{}\n{}", line(&base), line(&full));
        compare(&base, &full, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The 10M-point sample (about 10 s and 2.5 GB here: generation, then the whole pipeline).
#[test]
fn ten_million_points_are_as_accurate_as_60k() {
    let mut failures = Vec::new();
    let base = run(WellKind::Cross, 1, 60_000);
    let full = run(WellKind::Cross, 1, 10_000_000);
    eprintln!("{}\n{}", line(&base), line(&full));
    compare(&base, &full, &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
