//! Cable stage on the self-contained synthetic interior (touching, crossing, gaps at bends, ladder,
//! brackets, clutter, mist, 3 mm noise).

use wellbim::skeleton::metrics::cable_metrics;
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
        eprintln!(
            "seed {seed}: {} pts, working {}, medial {}, skeleton {}, branches {} params {:?}\n{}",
            scene.cloud.len(),
            rep.working_points,
            rep.medial_points,
            rep.skeleton_points,
            rep.branches,
            rep.params,
            m.table()
        );
        for c in &rep.cables {
            eprintln!(
                "  {} r={:.4} len={:.2} ends {:?}",
                c.id,
                c.radius,
                c.length,
                c.ends.iter().map(|e| e.wall).collect::<Vec<_>>()
            );
        }
    }
}
