//! Per-well diagnostic of the cable stage on sample wells: where coverage is lost (medial fits,
//! skeleton tracing, joining, refinement, plausibility filters). Prints only; run with
//! `cargo test --release --test cables_diag -- --ignored --nocapture`.

use wellbim::pipeline::types::Segment;
use wellbim::sample::{generate, label, SampleOptions};
use wellbim::skeleton::geom::*;
use wellbim::skeleton::{extract_cables_report, CableContext, CableOptions};
use wellbim::WellKind;

fn cover(truth: &[V3], tol: f64, sets: &[Vec<V3>], polyline: bool) -> f64 {
    let s = resample(truth, 0.01);
    let mut hit = 0;
    for p in &s {
        let ok = sets.iter().any(|pl| {
            if polyline && pl.len() >= 2 {
                pl.windows(2).any(|w| point_segment(*p, w[0], w[1]).0 < tol)
            } else {
                pl.iter().any(|q| dist(*p, *q) < tol)
            }
        });
        if ok {
            hit += 1;
        }
    }
    hit as f64 / s.len().max(1) as f64
}

/// Options under test: the defaults, `DIAG_MINLEN` overrides `min_length`.
fn diag_opts() -> CableOptions {
    let mut o = CableOptions::default();
    if let Some(v) = std::env::var("DIAG_MINLEN").ok().and_then(|v| v.parse().ok()) {
        o.min_length = v;
    }
    if std::env::var("DIAG_NOPAIRS").is_ok() {
        o.pairs = false;
    }
    if let Some(v) = std::env::var("DIAG_MAXEXT").ok().and_then(|v| v.parse().ok()) {
        o.max_extension = v;
    }
    o
}

/// Process CPU time (all threads), milliseconds.
fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields after the command: state is 0, utime 11, stime 12 (clock ticks of 10 ms).
    (tick(11) + tick(12)) * 10.0
}

/// Fraction of the truth (1 cm samples) with an own point within `tol`, longest unseen run (m).
fn observed(truth: &[V3], tol: f64, own: &[V3]) -> (f64, f64) {
    let s = resample(truth, 0.01);
    if own.is_empty() {
        return (0.0, polyline_length(truth));
    }
    let idx = wellbim::cloud::SpatialIndex::new(own);
    let mut hit = 0;
    let mut run = 0.0f64;
    let mut cur = 0.0;
    for p in &s {
        if idx.nearest_one(p).is_some_and(|(_, d)| d < tol) {
            hit += 1;
            cur = 0.0;
        } else {
            cur += 0.01;
            run = run.max(cur);
        }
    }
    (hit as f64 / s.len().max(1) as f64, run)
}

#[test]
#[ignore]
fn diagnose_sample_wells() {
    let seeds: Vec<u64> = std::env::var("DIAG_SEEDS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or(vec![1, 2, 3]);
    let points: usize = std::env::var("DIAG_POINTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60_000);
    let (mut cnt_err, mut exact, mut cov_sum, mut cov_n, mut ghost_sum, mut wells, mut cpu_sum, mut obs_sum) =
        (0usize, 0usize, 0.0, 0usize, 0.0, 0usize, 0.0, 0.0);
    for kind in WellKind::SAMPLE_KINDS {
        for &seed in &seeds {
            let s = generate(&SampleOptions {
                kind,
                seed,
                points,
                ..Default::default()
            })
            .unwrap();
            let lab = s.cloud.extra("label").unwrap();
            let inst = s.cloud.extra("instance").unwrap();
            let mut per_label = [0usize; 10];
            let keep: Vec<bool> = lab
                .iter()
                .map(|l| {
                    let l = *l as u8;
                    let k = l != label::FLOOR && l != label::CEILING && l != label::WALL && l != label::NECK;
                    if k {
                        per_label[l as usize] += 1;
                    }
                    k
                })
                .collect();
            let interior = s.cloud.filter_mask(&keep);
            let interior_all = &s.cloud.positions;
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
            let rep = extract_cables_report(&interior, &ctx, &diag_opts()).unwrap();
            if std::env::var("DIAG_PROFILE").is_ok() {
                for _ in 0..20 {
                    let _ = extract_cables_report(&interior, &ctx, &diag_opts()).unwrap();
                }
                continue;
            }
            let c0 = cpu_ms();
            let t0 = std::time::Instant::now();
            for _ in 0..3 {
                let _ = extract_cables_report(&interior, &ctx, &diag_opts()).unwrap();
            }
            cpu_sum += (cpu_ms() - c0) / 3.0;
            eprintln!(
                "   per run: cpu {:.0} ms, wall {:.0} ms",
                (cpu_ms() - c0) / 3.0,
                t0.elapsed().as_secs_f64() * 1000.0 / 3.0
            );
            let m = wellbim::eval::cables::cable_metrics(&rep.cables, &s.truth.cables);
            eprintln!(
                "== {kind} s{seed}: interior {} labels {:?} found {}/{} ghosts {:.3} times {:?}",
                interior.len(),
                per_label
                    .iter()
                    .enumerate()
                    .filter(|x| *x.1 > 0)
                    .map(|(l, n)| format!("{}={}", label::NAMES[l], n))
                    .collect::<Vec<_>>(),
                rep.cables.len(),
                s.truth.cables.len(),
                m.ghost_fraction,
                rep.timings
                    .iter()
                    .map(|t| format!("{}:{:.0}", t.0, t.1))
                    .collect::<Vec<_>>()
            );
            wells += 1;
            cnt_err += m.found_count.abs_diff(m.true_count);
            exact += (m.found_count == m.true_count) as usize;
            ghost_sum += m.ghost_fraction;
            for c in &m.cables {
                cov_sum += c.coverage;
                cov_n += 1;
            }
            let medial: Vec<Vec<V3>> = vec![rep.debug.medial.iter().map(|a| a.p).collect()];
            let ghost_medial = rep
                .debug
                .medial
                .iter()
                .filter(|a| {
                    s.truth.cables.iter().all(|t| {
                        t.centerline
                            .windows(2)
                            .all(|w| point_segment(a.p, w[0], w[1]).0 > 0.03)
                    })
                })
                .count();
            eprintln!(
                "   medial {} ghost-medial {} params {:?}",
                rep.debug.medial.len(),
                ghost_medial,
                rep.params
            );
            for (ci, t) in s.truth.cables.iter().enumerate() {
                let n = inst
                    .iter()
                    .zip(lab.iter())
                    .filter(|(i, l)| **i as i64 == ci as i64 && **l as u8 == label::CABLE)
                    .count();
                let len = polyline_length(&t.centerline);
                let gap: f64 = t.gaps.iter().map(|g| g[1] - g[0]).sum();
                let tol = t.radius.max(0.02);
                // Radii of the medial points within 1.5 cm of this cable's axis.
                let mut medr: Vec<f64> = rep
                    .debug
                    .medial
                    .iter()
                    .filter(|a| {
                        t.centerline
                            .windows(2)
                            .any(|w| point_segment(a.p, w[0], w[1]).0 < 0.015)
                    })
                    .map(|a| a.r)
                    .collect();
                let nmed = medr.len();
                medr.sort_by(f64::total_cmp);
                let medr = medr.get(medr.len() / 2).copied().unwrap_or(f64::NAN);
                // Refined cables lying mostly within R + 3 cm of this cable's axis: their radii.
                let refr: Vec<String> = rep
                    .debug
                    .refined
                    .iter()
                    .filter(|(c, ..)| {
                        let rs = resample(c, 0.05);
                        let near = rs
                            .iter()
                            .filter(|p| {
                                t.centerline
                                    .windows(2)
                                    .any(|w| point_segment(**p, w[0], w[1]).0 < t.radius + 0.03)
                            })
                            .count();
                        2 * near > rs.len()
                    })
                    .map(|(_, r, ..)| format!("{:.0}", r * 1000.0))
                    .collect();
                let own: Vec<V3> = inst
                    .iter()
                    .zip(lab.iter())
                    .zip(interior_all.iter())
                    .filter(|((i, l), _)| **i as i64 == ci as i64 && **l as u8 == label::CABLE)
                    .map(|(_, p)| *p)
                    .collect();
                let (obs, run) = observed(&t.centerline, t.radius + 0.02, &own);
                obs_sum += obs;
                let sc = &m.cables[ci];
                eprintln!(
                    "   {} r={:.0}mm {} len={:.2} gap={:.2} touch={:?} pts={} ({:.0}/m) observed {:.2} longest-unseen {:.2} medial={} (r {:.0}) refined-r {:?} | cov medial {:.2} branch {:.2} joined {:.2} refined {:.2} final {:.2} pieces {} err {:.1}mm dr {:.1}mm",
                    t.id,
                    t.radius * 1000.0,
                    t.support,
                    len,
                    gap,
                    t.touching,
                    n,
                    n as f64 / (len - gap).max(0.1),
                    obs,
                    run,
                    nmed,
                    medr * 1000.0,
                    refr,
                    cover(&t.centerline, tol, &medial, false),
                    cover(&t.centerline, tol, &rep.debug.branches, true),
                    cover(&t.centerline, tol, &rep.debug.joined, true),
                    cover(&t.centerline, tol, &rep.debug.refined.iter().map(|r| r.0.clone()).collect::<Vec<_>>(), true),
                    sc.coverage,
                    sc.pieces,
                    sc.median_error * 1000.0,
                    sc.radius_error * 1000.0,
                );
            }
            // Each found cable: which true cable it follows and over which arc-length range.
            for c in &rep.cables {
                let rs = resample(&c.centerline, 0.05);
                let mut best: Option<(usize, usize)> = None;
                for (ti, t) in s.truth.cables.iter().enumerate() {
                    let k = rs
                        .iter()
                        .filter(|p| {
                            t.centerline
                                .windows(2)
                                .any(|w| point_segment(**p, w[0], w[1]).0 < 0.03)
                        })
                        .count();
                    if k > 0 && best.is_none_or(|b| k > b.1) {
                        best = Some((ti, k));
                    }
                }
                let Some((ti, k)) = best else {
                    eprintln!(
                        "   FOUND {} len {:.2} r {:.3}: no true cable",
                        c.id, c.length, c.radius
                    );
                    continue;
                };
                let t = &s.truth.cables[ti];
                let arc = |p: V3| {
                    let mut acc = 0.0;
                    let mut bestd = f64::INFINITY;
                    let mut bests = 0.0;
                    for w in t.centerline.windows(2) {
                        let (d, u) = point_segment(p, w[0], w[1]);
                        if d < bestd {
                            bestd = d;
                            bests = acc + u * dist(w[0], w[1]);
                        }
                        acc += dist(w[0], w[1]);
                    }
                    bests
                };
                eprintln!(
                    "   FOUND {} len {:.2} r {:.3} on {} ({:.0}%) s {:.2}..{:.2} walls {:?}",
                    c.id,
                    c.length,
                    c.radius,
                    t.id,
                    100.0 * k as f64 / rs.len() as f64,
                    arc(c.centerline[0]),
                    arc(c.centerline[c.centerline.len() - 1]),
                    c.ends.iter().map(|e| e.wall).collect::<Vec<_>>()
                );
            }
            let ilab: Vec<u8> = lab
                .iter()
                .zip(&keep)
                .filter(|x| *x.1)
                .map(|x| *x.0 as u8)
                .collect();
            let iidx = wellbim::cloud::SpatialIndex::new(&interior.positions);
            for c in &rep.cables {
                let rs = resample(&c.centerline, 0.02);
                let ghost = rs
                    .iter()
                    .filter(|p| {
                        s.truth.cables.iter().all(|t| {
                            t.centerline
                                .windows(2)
                                .all(|w| point_segment(**p, w[0], w[1]).0 > 0.03)
                        })
                    })
                    .count() as f64
                    / rs.len().max(1) as f64;
                if ghost < 0.3 {
                    continue;
                }
                let mut h = [0usize; 10];
                let mut seen = std::collections::HashSet::new();
                for p in &rs {
                    for i in iidx.within(p, c.radius + 0.015) {
                        if seen.insert(i) {
                            h[ilab[i] as usize] += 1;
                        }
                    }
                }
                eprintln!(
                    "   GHOST {} len {:.2} r {:.3} ghost {:.2} from {:?} z {:.2}..{:.2}",
                    c.id,
                    c.length,
                    c.radius,
                    ghost,
                    h.iter()
                        .enumerate()
                        .filter(|x| *x.1 > 0)
                        .map(|(l, n)| format!("{}={}", label::NAMES[l], n))
                        .collect::<Vec<_>>(),
                    c.centerline[0][2],
                    c.centerline[c.centerline.len() - 1][2]
                );
            }
            if std::env::var("DIAG_REFINED").is_err() {
                continue;
            }
            for (c, r, f, sup) in &rep.debug.refined {
                let l = polyline_length(c);
                let ghost = resample(c, 0.02)
                    .iter()
                    .filter(|p| {
                        s.truth.cables.iter().all(|t| {
                            t.centerline
                                .windows(2)
                                .all(|w| point_segment(**p, w[0], w[1]).0 > 0.03)
                        })
                    })
                    .count() as f64
                    / resample(c, 0.02).len().max(1) as f64;
                eprintln!(
                    "     refined len {:.2} r {:.3} fitted {:.2} support {} ({:.0}/m) ghost {:.2}",
                    l,
                    r,
                    f,
                    sup,
                    *sup as f64 / l.max(1e-3),
                    ghost
                );
            }
        }
    }
    eprintln!(
        "SUMMARY wells {wells}: exact count {exact}, |count error| {cnt_err}, mean coverage {:.3}, mean ghosts {:.3}, mean cpu {:.0} ms, mean observed (ceiling) {:.3}",
        cov_sum / cov_n.max(1) as f64,
        ghost_sum / wells.max(1) as f64,
        cpu_sum / wells.max(1) as f64,
        obs_sum / cov_n.max(1) as f64
    );
}
