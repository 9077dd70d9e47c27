//! Cable stage on `wellbim::sample` wells: every kind, several seeds. The interior is the sample's
//! points that are not floor, ceiling, wall or neck (the pipeline's shell/interior split comes from
//! the segment stage), the context comes from the truth.

use wellbim::eval::cables::{cable_metrics, CableMetrics};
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

#[test]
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
            if !(m.median_error <= 0.005) {
                failures.push(format!("{tag}: median error {:.4}", m.median_error));
            }
            if m.ghost_fraction > 0.05 {
                failures.push(format!("{tag}: ghosts {:.3}", m.ghost_fraction));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
