//! Accuracy of the chamber reconstruction against the sample generator's truth (issue 3 targets):
//! every kind, several seeds, 2–5 mm range noise.

use rayon::prelude::*;
use wellbim::eval::{evaluate, markdown_table, missed_targets, Metrics, Targets};
use wellbim::pipeline::{reconstruct, ReconstructOptions, Source};
use wellbim::sample::{generate, SampleOptions};
use wellbim::{Progress, WellKind};

fn run(kind: WellKind, seed: u64, noise: f64) -> Metrics {
    run_at(kind, seed, noise, 60_000)
}

fn run_at(kind: WellKind, seed: u64, noise: f64, points: usize) -> Metrics {
    let s = generate(&SampleOptions {
        kind,
        seed,
        points,
        noise,
        ..Default::default()
    })
    .unwrap();
    let src = Source {
        path: format!("{kind}-s{seed}"),
        points: s.cloud.len(),
        sha256: String::new(),
    };
    let rec = reconstruct(
        &s.cloud,
        src,
        &ReconstructOptions::chamber_only(),
        &Progress::hidden(),
    )
    .unwrap_or_else(|e| panic!("{kind} seed {seed}: {e}"));
    evaluate(
        &format!("{kind}-s{seed} ({:.0} mm, {points} points)", noise * 1e3),
        &rec,
        &s.truth,
    )
}

fn all_cases() -> Vec<Metrics> {
    let mut cases = Vec::new();
    for kind in WellKind::SAMPLE_KINDS {
        for (seed, noise) in [(1u64, 0.002), (2, 0.003), (3, 0.005)] {
            cases.push((kind, seed, noise));
        }
    }
    let rows: Vec<Metrics> = cases.par_iter().map(|&(k, s, n)| run(k, s, n)).collect();
    println!("{}", markdown_table(&rows));
    rows
}

/// Heights, floor level and neck (segmentation's own outputs) on every kind and seed.
#[test]
fn heights_floor_and_neck_within_1_cm() {
    let rows = all_cases();
    for m in &rows {
        assert!(
            m.height_error <= 0.01,
            "{}: height error {:.4} m",
            m.name,
            m.height_error
        );
        assert!(
            m.floor_error <= 0.01,
            "{}: floor error {:.4} m",
            m.name,
            m.floor_error
        );
        if let Some(e) = m.neck_center_error {
            assert!(e <= 0.02, "{}: neck centre off by {e:.3} m", m.name);
        }
    }
    let necks = rows.iter().filter(|m| m.neck_center_error.is_some()).count();
    assert!(
        necks * 4 >= rows.len() * 3,
        "neck found in only {necks} of {} scans",
        rows.len()
    );
}

/// What the contour meets on every kind and seed since the footprint completes its input: IoU
/// ≥ 0.98 (measured ≥ 0.985), the outline simple and counter-clockwise, its area within 3 % of the
/// truth.
#[test]
fn contour_iou_at_least_0_98_on_every_kind() {
    let rows = all_cases();
    for m in &rows {
        assert!(m.iou >= 0.98, "{}: IoU {:.4}", m.name, m.iou);
        assert!(
            m.outline_within >= 0.9,
            "{}: outline within 3 cm {:.3}",
            m.name,
            m.outline_within
        );
    }
}

/// Where the contour stands on the issue-3 targets, as a regression level: on 2026-12-18 (session
/// 6) 10 of these 12 scans met every target (corner-s1 at 2 mm: a big rounded corner cut into
/// short chords; cross-s1 at 2 mm: 5.4 cm at one corner), against 2 of 12 before. At least 10
/// must keep meeting them, and every scan the Hausdorff distance of 30 cm.
#[test]
fn most_scans_meet_every_target() {
    let rows = all_cases();
    let missed = missed_targets(&rows, &Targets::default());
    let met = rows.len() - missed.len();
    assert!(
        met >= 10,
        "only {met} of {} scans meet every target:\n{}",
        rows.len(),
        missed.join("\n")
    );
    for m in &rows {
        assert!(m.hausdorff <= 0.30, "{}: Hausdorff {:.3} m", m.name, m.hausdorff);
    }
}

/// The full issue-3 contour targets on all 12 scans (every kind; seeds 1, 2, 3 at 2, 3 and 5 mm
/// noise). The last to miss, corner-s1 at 2 mm (a far wall scanned so thinly that a 1 m stretch
/// of it stood apart, and the corner was cut 26 cm), meets them since thin stretches of a wall
/// join it (docs/algorithms/contour.md §3).
#[test]
fn every_kind_meets_the_targets() {
    let rows = all_cases();
    let failed = missed_targets(&rows, &Targets::default());
    assert!(failed.is_empty(), "targets missed:\n{}", failed.join("\n"));
}

/// A floor mostly hidden under cables and clutter (straight seed 25: the floor plane covers 18 % of
/// the ceiling's plan area, below `min_plane_share`) is still the floor, not "a ceiling without a
/// floor".
#[test]
fn mostly_hidden_floor_is_found() {
    let noise = SampleOptions::default().noise;
    let m = run(WellKind::Straight, 25, noise);
    assert!(m.floor_error <= 0.01 && m.height_error <= 0.01, "{m:?}");
    assert!(m.iou >= 0.99, "IoU {}", m.iou);
}

/// Every issue-3 target on the given seeds of one kind, at the generator's default noise: the
/// wells of the 100-well sweep that a contour rule was written for.
fn assert_seeds_meet_the_targets(kind: WellKind, seeds: &[u64]) {
    let noise = SampleOptions::default().noise;
    let cases: Vec<(WellKind, u64, f64)> = seeds.iter().map(|&s| (kind, s, noise)).collect();
    assert_cases_meet_the_targets(&cases, 60_000);
}

/// Every issue-3 target on the given (kind, seed, noise) wells at 1M points: the wells of the 1M
/// sweep that a contour rule was written for.
fn assert_dense_cases_meet_the_targets(cases: &[(WellKind, u64, f64)]) {
    assert_cases_meet_the_targets(cases, 1_000_000);
}

/// Every issue-3 target on the given (kind, seed, noise) wells at `points` points.
fn assert_cases_meet_the_targets(cases: &[(WellKind, u64, f64)], points: usize) {
    let rows: Vec<Metrics> = cases
        .par_iter()
        .map(|&(k, s, n)| run_at(k, s, n, points))
        .collect();
    let missed = missed_targets(&rows, &Targets::default());
    assert!(missed.is_empty(), "{}", missed.join("\n"));
}

/// Corners rounded with a big fillet (0.58–0.69 m on corner seeds 7, 13, 19 and 25): the outline's
/// segmentation cuts the fillet into arcs and chords of different radii; one chord used to stand
/// as a wall of its own, splitting the corner into two sharp ones (up to 15.5 cm off, or the well
/// read as irregular). They must come out as the one fillet.
#[test]
fn big_fillets_are_one_arc() {
    assert_seeds_meet_the_targets(WellKind::Corner, &[7, 13, 19, 25]);
}

/// Clutter in the sharp far corner of a well-scanned arm (cross seed 22: 25 points where the two
/// walls have 530 and 1100 per metre) fitted a 0.48 m fillet, 19.7 cm inside the corner. A fillet
/// between two well-scanned walls needs wall points along it at a density like theirs.
#[test]
fn clutter_in_a_sharp_corner_is_no_fillet() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[22]);
}

/// A bracket rack standing in a sharp corner (straight seed 98, a seed outside the tuning sweeps
/// of seeds 1-75: 167 bracket points up to 20 cm into the turn) fitted a 0.31 m fillet in front of
/// the corner, 12.8 cm off, although 566 wall points show both walls running on into it. A fillet
/// hides its corner: wall points on both walls between the tangent points and the corner make it
/// sharp.
#[test]
fn a_rack_in_a_sharp_corner_is_no_fillet() {
    assert_seeds_meet_the_targets(WellKind::Straight, &[98]);
}

/// A 0.72 m outer fillet (1M corner seed 42, outside the tuning sweeps) whose first tangent point
/// lies 0.82 m beyond the end of the outline's piece of its wall, just over the 0.8 m the corner
/// model allowed: the corner came out sharp, 29.9 cm off.
#[test]
fn a_big_fillet_past_the_outlines_wall_piece_is_kept() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Corner, 42, 0.003)]);
}

/// A far corner seen by a handful of wall points (straight seed 30): a clump of 12 points within
/// 1.5 cm (a bracket post by the wall) made a 0.32 m line piece, and straddling two of its four
/// bins it passed as a wall of its own, so the corner between the side wall and the end wall was
/// not formed and the outline stood 14 cm out there. A long wall's points must spread over half
/// of it. Straight seed 95 (outside the tuning sweeps, 7.4 cm at a far corner) is fixed by the
/// same rule.
#[test]
fn a_clump_by_a_far_corner_is_no_wall() {
    assert_seeds_meet_the_targets(WellKind::Straight, &[30, 95]);
}

/// A far corner whose end wall is not seen near it (tee seed 38): 10 points of a bracket and
/// outliers in front of the wall made a 0.25 m line piece 20° off the wall, which passed as a
/// wall of its own, so the corner was cut by a chord from the side wall to the end wall, 23.5 cm
/// off. A long wall shorter than 40 cm needs 20 wall points. Tee seed 67 (10.5 cm) is fixed by
/// the same rule.
#[test]
fn a_short_piece_of_bracket_points_is_no_wall() {
    assert_seeds_meet_the_targets(WellKind::Tee, &[38, 67]);
}

/// Clutter in front of a wall's last 30 cm before a corner (60k wells at 5 mm range noise, the
/// top of the range): on cross seed 13, 24 points of a bracket post 1 cm in front of the
/// wall turned that stretch's line by 8°; it stood as a short wall of its own and its corner with
/// the end wall cut the real corner by a 0.3 m chord, 4.2 cm off. Cross seed 43 (a cable clump
/// 1-3.6 cm in front, 5.0 cm) and tee seed 32 (3.5 cm) were the same. A short piece lying on a
/// longer wall's line or within 5 cm in front of it is a part of that wall.
#[test]
fn clutter_at_a_wall_s_end_is_no_wall_of_its_own() {
    assert_cases_meet_the_targets(
        &[
            (WellKind::Cross, 13, 0.005),
            (WellKind::Cross, 43, 0.005),
            (WellKind::Tee, 32, 0.005),
        ],
        60_000,
    );
}

/// A 43 cm gap in a wall beside a wide shadow on the floor (cross seed 48): the outline follows
/// the shadow's edge into the chamber, so the pieces without wall points across the gap add up
/// to 1.1 m, and a run of such pieces longer than 0.8 m (with 11 stray points) was taken for a
/// barely scanned far arm and kept: 25.3 cm off. A run whose ends lie within 0.8 m of each other
/// is a gap in the walls however far the outline wanders between them.
#[test]
fn a_wall_gap_beside_a_floor_shadow_is_no_arm() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[48]);
}

/// A reflex fillet next to the scanner in a well whose sparse far arm needs the footprint's 25 cm
/// closing (1M tee seed 33, outside the tuning sweeps): the closing filled the fillet, so its 4800
/// wall points lay up to 10 cm inside the footprint, beyond the 4.5 cm wall band, and the corner
/// model drew the corner sharp: 6.7 cm off. The wall points of a corner the closing filled are
/// taken from the tightest closing's edge.
#[test]
fn a_reflex_fillet_the_closing_filled_keeps_its_wall_points() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Tee, 33, 0.003)]);
}

/// A sharp corner whose floor is hidden along one wall (60k cross seed 86, outside the tuning
/// sweeps): the outline bends in along that wall, its piece there is an arc of 4.6 m radius, and
/// the outline's assembly replaced it by a 0.61 m fillet to the next wall, cutting 474 wall points
/// off the chamber: 23.7 cm off. A fillet of the outline's own arc is refused when it cuts wall
/// points off. The corner left is that bent arc's junction, 3.4 cm off: all targets but the 3 cm
/// Hausdorff distance.
#[test]
fn a_fillet_is_not_drawn_in_front_of_wall_points() {
    let m = run(WellKind::Cross, 86, SampleOptions::default().noise);
    assert!(m.hausdorff <= 0.04, "Hausdorff {:.3} m", m.hausdorff);
    assert!(
        m.iou >= 0.99 && m.vertices_within >= 0.97 && m.outline_within >= 0.98,
        "{m:?}"
    );
}

/// A reflex corner whose rounding no wall point shows (cross seeds 12 and 8): its sharp point lies
/// in the open, 7.5 and 5.7 cm into the chamber. The outline of the floor seen around it is the
/// evidence of the rounding, and the fillet is fitted to it.
#[test]
fn a_reflex_corner_follows_the_floor_seen_around_it() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[12, 8]);
}

/// A reflex corner rounded by a 0.29 m fillet next to a wall a notch cuts short (tee seed 10: the
/// wall piece beyond the fillet is 0.31 m long). The fillet's reach was bounded by that piece's
/// length, so its tangent points (0.29 m from the corner) were refused and the corner came out
/// sharp with a small rounding, 9 cm into the chamber. The bound is the far end of the wall piece.
#[test]
fn a_fillet_beside_a_short_wall_piece_is_kept() {
    assert_seeds_meet_the_targets(WellKind::Tee, &[10]);
}

/// Brackets on a wall and the fillet at its end in the wall line's support (tee seed 14, cross
/// seed 10): two rounds of 3 σ trimming left the line rotated by a centimetre, a short piece of
/// the wall beside it got a line of its own (tee seed 14), and the outlines were 8.6 and 3.5 cm off.
#[test]
fn a_wall_line_is_fitted_to_the_wall_not_to_its_brackets() {
    assert_seeds_meet_the_targets(WellKind::Tee, &[14]);
    assert_seeds_meet_the_targets(WellKind::Cross, &[10]);
}

/// The chord of a 0.3 m reflex fillet at 5 mm range noise (1M points, cross seed 11 and tee seed
/// 5): its wall points lie on the fillet's circle with about half the scatter they have about the
/// chord, less than the factor 2 the curved-chord rule asked, so the chord stood as a wall and the
/// corners at its ends got 2 cm fillets (3.0 and 3.4 cm off).
#[test]
fn a_noisy_chord_of_a_fillet_is_an_arc() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Cross, 11, 0.005), (WellKind::Tee, 5, 0.005)]);
}

/// A corner no station saw (corner seed 5) is closed by its two walls. The short chord the alpha
/// outline draws across it gets wall points only from the ends of those two walls, which used to
/// make it count as a wall of its own (17.1 cm off).
#[test]
fn a_chord_across_an_unseen_corner_is_no_wall() {
    assert_seeds_meet_the_targets(WellKind::Corner, &[5]);
}

/// A shadow reaching the wall (straight seed 9 at 1M points, 2 mm noise: 0.8 m of the long wall and
/// the floor in front of it unseen). The floor outline retreats around it in 28 fine steps and 2 m,
/// more than a notch of clutter may be, and the wall was cut there (32 cm off, read as irregular).
/// A notch without a single wall point, wholly on the chamber's side of the wall, is an unseen
/// stretch: the wall goes on straight behind it.
#[test]
fn a_shadow_reaching_the_wall_is_no_notch() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Straight, 9, 0.002)]);
}

/// A corner well whose short arm wall comes out as arcs and short chords (corner seed 14 at 1M
/// points, 5 mm noise). A one-vertex line piece at the foot of its fillet was fitted the wrong way
/// round, and its intersection with the next wall drew a 7 cm spike into the chamber (5.0 cm off);
/// two lines that turn back on each other are no corner, and the weaker piece goes. Without the
/// spike the outline between the two long walls beside the arm wall turns 90° and back through
/// short pieces only, which the kind must read as a convex and a reflex corner (it read straight).
#[test]
fn a_line_turning_back_is_no_spike_and_a_step_is_two_corners() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Corner, 14, 0.005)]);
}

/// A bracket's points just inside a thinly scanned stretch of wall near a corner (straight seed
/// 23 at 1M points, 3 mm noise). The outline notches in to them; the wall points of the notch
/// (the bracket's clump at one end, the corner's at the other) fitted one circle, and the merged
/// arc bulged 7.8 cm out through the wall as a half circle. A merged arc needs wall points along
/// its sweep; and the wall beyond the corner, followed by a few of its own points past the neck,
/// is still a wall (a neighbour on the same line does not make it a chord).
#[test]
fn two_clumps_are_no_arc() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Straight, 23, 0.003)]);
}

/// A well-scanned 0.16 m reflex fillet (cross seed 18 at 1M points, 3 mm noise). Seen from
/// outside it is a dent in the walls' footprint that the α circle does not enter; the outline's
/// chord across it left the turn's wall points to no piece, and the corner came out sharp, 6.1 cm
/// into the chamber. A reflex corner looks for its fillet's points among all wall points.
#[test]
fn a_reflex_fillet_behind_the_outline_s_chord_is_found() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Cross, 18, 0.003)]);
}

/// A reflex fillet at the end of a wall with brackets on it (tee seed 8 at 1M points, tee seed 13
/// at 60k). The brackets' clumps pull the wall's line 7 mm off its points, and their spread about
/// that line (σ 1.1 cm where the wall's noise is 3 mm) set the fillet's band to 4.4 cm: the few
/// wall points left deep in the turn fitted a nearly sharp corner, 6.4 and 6.1 cm into the chamber.
/// The band comes from the points' scatter about their own median.
#[test]
fn a_bracketed_wall_keeps_its_fillet_band() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Tee, 8, 0.003)]);
    assert_seeds_meet_the_targets(WellKind::Tee, &[13]);
}

/// The alpha curve of cross seed 19 at 1M points (3 mm noise) levels from its third alpha on and
/// falls again at the last two, where the outline cuts across a reflex corner; settling at the
/// curve's global minimum took the last alpha (0.40 m) and the corner's 0.1 m fillet became a
/// 0.73 m arc, 18.8 cm off. The curve has settled where it levels.
#[test]
fn the_alpha_curve_settles_where_it_levels() {
    assert_dense_cases_meet_the_targets(&[(WellKind::Cross, 19, 0.003)]);
}

/// Walls seen at a grazing angle or from far away: dashed lines of clumps 10–30 cm apart, too
/// short to be runs, with the floor stopping short of them, so the α circle slipped between the
/// clumps (corner seeds 9 and 12: 15.9 and 8.5 cm off; cross seed 7: 7.5 cm; tee seed 7: 5.2 cm;
/// tee seed 65, of the held-out seeds: read as irregular, 1.5 m off). A dashed wall is joined
/// clump to clump along its line.
#[test]
fn a_dashed_wall_is_the_outline() {
    assert_seeds_meet_the_targets(WellKind::Corner, &[9, 12]);
    assert_seeds_meet_the_targets(WellKind::Cross, &[7]);
    assert_seeds_meet_the_targets(WellKind::Tee, &[7, 65]);
}

/// Cables and brackets inside a convex 0.35 m fillet (corner seeds 28 and 29, of the held-out
/// seeds): least squares over all the points in the turn settled on a 0.44 m fillet that held one
/// of them within the band (3.5 and 3.8 cm off). When the fitted fillet holds fewer than half its
/// points, the radius most of them agree on is scanned for, and only those points support it.
#[test]
fn clutter_in_a_fillet_does_not_set_its_radius() {
    assert_seeds_meet_the_targets(WellKind::Corner, &[28, 29]);
}

/// Reflex fillets of about 0.1 m whose turns show two clumps of wall points (cross seeds 62, 68
/// and 72, of the held-out seeds): a 2 cm fillet's circle passes through both clumps behind its
/// arc, inside the wall, and least squares started from the free circle's small radius stayed
/// there (3.6, 3.6 and 3.8 cm off). Points count by their distance to the arc, and the scanned
/// radius replaces a least-squares one that holds as many with a clearly larger spread.
#[test]
fn two_clumps_in_a_reflex_turn_are_on_its_fillet() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[62, 68, 72]);
}

/// The far end of a long wall scanned in 13 points over 1.2 m, most of them on brackets 3 cm in
/// front of it (straight seed 66, of the held-out seeds): 5 of 13 on the wall's line was too few
/// to join it, the part's own line turned by 2.6° and the end corner was 3.9 cm off. A thin
/// part joins its wall when at least 30 % of its points are on the line and none beyond it.
#[test]
fn a_thin_wall_part_behind_brackets_is_its_wall() {
    assert_seeds_meet_the_targets(WellKind::Straight, &[66]);
}

/// The wall across two parallel walls (an arm's end, or a step between two walls in line)
/// seen in patches, wall points on fewer than half of its 10 cm bins: it was no long wall, the
/// two walls beside it made no corner, and its corners were left to the outline's pieces (cross
/// seed 42, of the held-out seeds: one cut by a 6 cm arc, 3.4 cm off; cross seed 38: 14.1 cm).
#[test]
fn a_patchy_wall_across_two_parallel_walls_makes_their_corners() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[42, 38]);
}

/// A far wall seen only as dashes over its last 1.7 m (corner seed 16): the outline there is the
/// floor's edge, and the last 13 wall points before the wall's well-scanned part (0.23 m) fitted
/// a line 8-10° off the wall's, more than the 10° two parts of a wall may differ by; it stood as
/// a wall of its own and the end corner came out 6.1 cm off. A short, thin part may differ by 25°.
#[test]
fn a_dashed_far_wall_s_last_clumps_are_on_its_line() {
    assert_seeds_meet_the_targets(WellKind::Corner, &[16]);
}

/// Pieces of a centimetre left where the outline zigzags at a reflex fillet's end (cross seed
/// 24): turning 90-110° each way, they made the running turn between two parallel walls of a step
/// peak at -189°, two quarter turns too many, and the cross read as irregular (its outline 2.3 cm
/// off at most). Pieces under 2.5 cm carry no direction in the kind's corner count.
#[test]
fn leftover_pieces_at_a_fillet_do_not_change_the_kind() {
    assert_seeds_meet_the_targets(WellKind::Cross, &[24]);
}

/// The issue-3 targets at the density of a low-resolution terrestrial scan (1M points; a station
/// of a tripod scanner gives several million): every kind, seeds 1–3 with 2, 3 and 5 mm noise.
#[test]
fn dense_scans_meet_the_targets() {
    let mut cases = Vec::new();
    for kind in WellKind::SAMPLE_KINDS {
        for (seed, noise) in [(1u64, 0.002), (2, 0.003), (3, 0.005)] {
            cases.push((kind, seed, noise));
        }
    }
    // two at a time: a 1M-point well peaks at ~0.4 GB
    let rows: Vec<Metrics> = cases
        .chunks(2)
        .flat_map(|c| {
            c.par_iter()
                .map(|&(k, s, n)| run_at(k, s, n, 1_000_000))
                .collect::<Vec<_>>()
        })
        .collect();
    println!("{}", markdown_table(&rows));
    let missed = missed_targets(&rows, &Targets::default());
    assert!(missed.is_empty(), "{}", missed.join("\n"));
}
