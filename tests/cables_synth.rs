//! Cable stage on the self-contained synthetic interior (`skeleton::synth`): two cables lying against
//! each other, a third crossing over both, 0.3 m gaps at a 90° bend and mid-span, a ladder, brackets
//! under the cables, a box and a bucket, mist and 3 mm range noise; three seeds.

use wellbim::eval::cables::cable_metrics;
use wellbim::skeleton::synth::{synth_interior, SynthOptions};
use wellbim::skeleton::{extract_cables_report, CableOptions};

#[test]
fn synthetic_interiors_meet_the_targets() {
    for seed in 1..=3 {
        let scene = synth_interior(&SynthOptions {
            seed,
            ..Default::default()
        });
        let rep = extract_cables_report(&scene.cloud, &scene.ctx, &CableOptions::default()).unwrap();
        let m = cable_metrics(&rep.cables, &scene.cables);
        eprintln!("seed {seed}: {:?}\n{}", rep.timings, m.table());
        for c in &rep.cables {
            eprintln!(
                "  {} r={:.4} len={:.2} {:?} .. {:?}",
                c.id,
                c.radius,
                c.length,
                c.centerline[0],
                c.centerline[c.centerline.len() - 1]
            );
        }
        assert_eq!(
            m.found_count,
            m.true_count,
            "seed {seed}: cable count\n{}",
            m.table()
        );
        for c in &m.cables {
            assert!(
                c.coverage >= 0.95,
                "seed {seed}: {} coverage {}",
                c.id,
                c.coverage
            );
            assert_eq!(c.pieces, 1, "seed {seed}: {} split or missing", c.id);
            assert!(
                c.radius_error <= 0.005,
                "seed {seed}: {} radius error {}",
                c.id,
                c.radius_error
            );
        }
        assert!(
            m.median_error <= 0.005,
            "seed {seed}: median error {}",
            m.median_error
        );
        assert!(
            m.ghost_fraction <= 0.05,
            "seed {seed}: ghosts {}",
            m.ghost_fraction
        );
        // Every cable of the synthetic well runs wall to wall: both ends on a wall.
        for c in &rep.cables {
            assert_eq!(c.ends.len(), 2);
            assert!(
                c.ends.iter().all(|e| e.wall.is_some()),
                "{} ends {:?}",
                c.id,
                c.ends
            );
            let d = c.ends[0].direction;
            assert!(((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - 1.0).abs() < 1e-9);
        }
    }
}
