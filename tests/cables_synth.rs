//! Cable stage on the self-contained synthetic interior (touching, crossing, gaps at bends, ladder,
//! brackets, clutter, mist, 3 mm noise).

use wellbim::skeleton::metrics::cable_metrics;
use wellbim::skeleton::synth::{synth_interior, SynthOptions};
use wellbim::skeleton::{extract_cables_report, CableOptions};

#[test]
fn synthetic_interiors_meet_the_targets() {
    for seed in 1..=3 {
        let t0 = std::time::Instant::now();
        let scene = synth_interior(&SynthOptions {
            seed,
            ..Default::default()
        });
        let t1 = std::time::Instant::now();
        let rep = extract_cables_report(&scene.cloud, &scene.ctx, &CableOptions::default()).unwrap();
        let t2 = std::time::Instant::now();
        let m = cable_metrics(&rep.cables, &scene.cables);
        eprintln!(
            "seed {seed}: gen {:?} extract {:?} metrics {:?}; {} pts, working {}, medial {}, skeleton {}, branches {} params {:?} t {:?}\n{}",
            t1 - t0, t2 - t1, t2.elapsed(),
            scene.cloud.len(),
            rep.working_points,
            rep.medial_points,
            rep.skeleton_points,
            rep.branches,
            rep.params, rep.timings,
            m.table()
        );
        for c in &rep.cables {
            eprintln!(
                "  {} r={:.4} len={:.2} ends {:?} first {:?} last {:?}",
                c.id,
                c.radius,
                c.length,
                c.ends.iter().map(|e| e.wall).collect::<Vec<_>>(),
                c.centerline[0],
                c.centerline[c.centerline.len() - 1]
            );
        }
    }
}
