//! The pipeline runs the cable stage in two phases, the first before the contour exists
//! (`prepare_cables` with an empty outline, then `CablePrep::complete` with it): that must give
//! exactly what the one-call `extract_cables_report` gives with the outline from the start. It fails
//! when a step before the split starts to read `ctx.contour` or `ctx.segments`.

use wellbim::skeleton::synth::{synth_interior, SynthOptions};
use wellbim::skeleton::{extract_cables_report, prepare_cables, CableContext, CableOptions};

#[test]
fn the_first_phase_does_not_need_the_outline() {
    for seed in 1..=2 {
        let scene = synth_interior(&SynthOptions {
            seed,
            ..Default::default()
        });
        let opts = CableOptions::default();
        let whole = extract_cables_report(&scene.cloud, &scene.ctx, &opts).unwrap();
        let no_outline = CableContext {
            contour: Vec::new(),
            segments: Vec::new(),
            ..scene.ctx.clone()
        };
        let split = prepare_cables(&scene.cloud, &no_outline, &opts)
            .unwrap()
            .complete(&scene.ctx.contour, &scene.ctx.segments)
            .unwrap();
        assert!(!whole.cables.is_empty(), "seed {seed}: the scene has cables");
        assert_eq!(whole.cables, split.cables, "seed {seed}");
        assert_eq!(whole.params, split.params, "seed {seed}");
        assert_eq!(
            (
                whole.working_points,
                whole.medial_points,
                whole.skeleton_points,
                whole.branches
            ),
            (
                split.working_points,
                split.medial_points,
                split.skeleton_points,
                split.branches
            ),
            "seed {seed}"
        );
        let names = |r: &wellbim::skeleton::CableReport| r.timings.iter().map(|t| t.0).collect::<Vec<_>>();
        assert_eq!(names(&whole), names(&split), "seed {seed}");
    }
}
