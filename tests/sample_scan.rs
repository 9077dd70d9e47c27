//! Scanning realism of the sample generator: determinism, shadows, one-sided cables, gaps,
//! stations.

mod sample_util;
use sample_util::*;
use wellbim::sample::{generate, label, Defects, Sample, SampleOptions};
use wellbim::WellKind;

fn gen(kind: WellKind, seed: u64, stations: Option<usize>) -> Sample {
    generate(&SampleOptions {
        kind,
        seed,
        stations,
        ..Default::default()
    })
    .expect("generate")
}

#[test]
fn same_seed_same_scan_whatever_the_thread_count() {
    let o = SampleOptions {
        kind: WellKind::Cross,
        seed: 11,
        points: 30_000,
        stations: Some(2),
        ..Default::default()
    };
    let a = generate(&o).unwrap();
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| generate(&o).unwrap());
    assert_eq!(a.cloud, b.cloud);
    assert_eq!(a.truth, b.truth);
    let c = generate(&SampleOptions {
        seed: 12,
        ..o.clone()
    })
    .unwrap();
    assert_ne!(a.truth.outline, c.truth.outline);
    // Kinds differ for one seed, and the defects do not move the geometry.
    let d = generate(&SampleOptions {
        defects: Defects::none(),
        ..o.clone()
    })
    .unwrap();
    assert_eq!(a.truth.outline, d.truth.outline);
    assert_eq!(a.truth.cables[0].centerline, d.truth.cables[0].centerline);
    assert!(d.truth.label_counts[label::MIST as usize] == 0);
    assert!(d.truth.label_counts[label::OUTLIER as usize] == 0);
}

#[test]
fn requested_point_counts_are_met() {
    for (kind, n) in [(WellKind::Straight, 5_000usize), (WellKind::Tee, 150_000)] {
        let s = generate(&SampleOptions {
            kind,
            seed: 4,
            points: n,
            ..Default::default()
        })
        .unwrap();
        let got = s.cloud.len() as f64;
        println!("{kind}: asked {n}, got {got}");
        assert!((got - n as f64).abs() < 0.04 * n as f64);
        assert_eq!(s.truth.points, s.cloud.len());
        assert_eq!(s.truth.label_counts.iter().sum::<usize>(), s.cloud.len());
    }
}

#[test]
fn two_stations_share_one_frame() {
    let s = gen(WellKind::Tee, 5, Some(2));
    let t = &s.truth;
    assert_eq!(t.stations.len(), 2);
    assert_eq!(t.stations[0].position, [0.0, 0.0, 0.0]);
    let ids = s.cloud.scan_id.as_ref().unwrap();
    let n1 = ids.iter().filter(|&&i| i == 1).count();
    assert_eq!(n1, t.stations[1].points);
    assert_eq!(ids.len() - n1, t.stations[0].points);
    // Second station is elsewhere in the chamber at scanner height above the floor.
    let p = t.stations[1].position;
    assert!((p[0] * p[0] + p[1] * p[1]).sqrt() > 0.8);
    assert!((1.2..=1.6 + 1e-9).contains(&(p[2] - t.floor_z)));
    // Floor points of both stations lie on the same floor plane.
    let (lab, _) = labels(&s);
    for st in 0..2u16 {
        let zs: Vec<f64> = (0..s.cloud.len())
            .filter(|&i| ids[i] == st && lab[i] == label::FLOOR)
            .map(|i| s.cloud.positions[i][2])
            .collect();
        let mean = zs.iter().sum::<f64>() / zs.len() as f64;
        assert!(
            (mean - t.floor_z).abs() < 0.001,
            "station {st}: {mean} vs {}",
            t.floor_z
        );
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn seg_dist(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(p, [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]]))
}

/// Closest distance between segments `p0`–`p1` and `q0`–`q1` (by ternary-free clamped solve).
fn seg_seg(p0: [f64; 3], p1: [f64; 3], q0: [f64; 3], q1: [f64; 3]) -> f64 {
    let d1 = sub(p1, p0);
    let d2 = sub(q1, q0);
    let r = sub(p0, q0);
    let (a, e, f) = (dot(d1, d1), dot(d2, d2), dot(d2, r));
    let c = dot(d1, r);
    let b = dot(d1, d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1e-18 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    let x = [p0[0] + d1[0] * s, p0[1] + d1[1] * s, p0[2] + d1[2] * s];
    let y = [q0[0] + d2[0] * t, q0[1] + d2[1] * t, q0[2] + d2[2] * t];
    norm(sub(x, y))
}

/// True when the sight line from the scanner at the origin to floor point `q` passes within
/// `shrink`·radius of a cable's centreline (outside its gaps): plain geometry on the truth,
/// independent of the ray caster.
fn shadowed(s: &Sample, q: [f64; 3], shrink: f64) -> bool {
    for c in &s.truth.cables {
        let mut sc = 0.0;
        for w in c.centerline.windows(2) {
            let l = norm(sub(w[1], w[0]));
            let in_gap = c.gaps.iter().any(|g| sc + l >= g[0] - 0.02 && sc <= g[1] + 0.02);
            sc += l;
            if in_gap {
                continue;
            }
            if seg_seg([0.0, 0.0, 0.0], q, w[0], w[1]) < c.radius * shrink {
                return true;
            }
        }
    }
    false
}

#[test]
fn cables_cast_shadows_on_the_floor() {
    let mut checked = 0;
    for (kind, seed) in [
        (WellKind::Straight, 2u64),
        (WellKind::Corner, 2),
        (WellKind::Tee, 2),
        (WellKind::Cross, 2),
    ] {
        let s = gen(kind, seed, Some(1));
        let t = &s.truth;
        let (lab, _) = labels(&s);
        let cell = 0.05;
        let floor: Vec<[f64; 3]> = (0..s.cloud.len())
            .filter(|&i| lab[i] == label::FLOOR)
            .map(|i| s.cloud.positions[i])
            .collect();
        let mut counts = std::collections::HashMap::<(i64, i64), usize>::new();
        for p in &floor {
            *counts
                .entry(((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64))
                .or_default() += 1;
        }
        // Cells within 2.5 m of the scanner, away from walls, outside the blind cone.
        let (mut sh_n, mut sh_pts, mut op_n, mut op_pts) = (0usize, 0usize, 0usize, 0usize);
        for ix in -50..50 {
            for iy in -50..50 {
                let c = [(ix as f64 + 0.5) * cell, (iy as f64 + 0.5) * cell];
                let r = (c[0] * c[0] + c[1] * c[1]).sqrt();
                let cone = -t.floor_z * (30f64.to_radians()).tan();
                if r < cone + 0.1 || r > 2.5 || outline_distance(&t.outline, c) < 0.1 {
                    continue;
                }
                if !point_in(&t.outline, c) {
                    continue;
                }
                let q = [c[0], c[1], t.floor_z];
                let n = counts.get(&(ix, iy)).copied().unwrap_or(0);
                // Whole cell in shadow: its centre is deep in it (sight line well inside a cable).
                if shadowed(&s, q, 0.35) {
                    sh_n += 1;
                    sh_pts += n;
                } else if !shadowed(&s, q, 3.0) {
                    op_n += 1;
                    op_pts += n;
                }
            }
        }
        let sh = sh_pts as f64 / sh_n.max(1) as f64;
        let op = op_pts as f64 / op_n.max(1) as f64;
        println!(
            "{}: shadow cells {sh_n} mean {sh:.2} pts, open cells {op_n} mean {op:.2}",
            t.name
        );
        if sh_n >= 5 {
            checked += 1;
            assert!(sh < 0.15 * op, "{}: shadow {sh} vs open {op}", t.name);
        }
    }
    assert!(checked >= 2, "too few wells with floor shadows to check");
}

fn point_in(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[test]
fn cables_are_seen_from_one_side_and_not_in_their_gaps() {
    let mut gaps_seen = 0;
    let mut windows = 0;
    let (mut facing, mut total) = (0usize, 0usize);
    let mut worst = 0;
    for kind in WellKind::SAMPLE_KINDS {
        for seed in [1u64, 2, 3] {
            let s = gen(kind, seed, None);
            let t = &s.truth;
            let (lab, inst) = labels(&s);
            let ids = s.cloud.scan_id.as_ref().unwrap();
            for (ci, c) in t.cables.iter().enumerate() {
                gaps_seen += c.gaps.len();
                // Per station and 0.25 m stretch: angular coverage around the axis.
                let mut bins = std::collections::HashMap::<(u16, i64), [bool; 36]>::new();
                let mut pts = std::collections::HashMap::<(u16, i64), usize>::new();
                for i in 0..s.cloud.len() {
                    if lab[i] != label::CABLE || inst[i] != ci as i32 {
                        continue;
                    }
                    let p = s.cloud.positions[i];
                    let (_, sc) = centerline_distance(c, p);
                    for g in &c.gaps {
                        assert!(
                            !(sc > g[0] + 0.01 && sc < g[1] - 0.01),
                            "{} cable {ci}: point at s={sc} inside gap {g:?}",
                            t.name
                        );
                    }
                    // Local frame at the closest centreline segment.
                    let (k, foot) = closest_segment(&c.centerline, p);
                    let tan = unit(sub(c.centerline[k + 1], c.centerline[k]));
                    let up = if tan[2].abs() < 0.9 {
                        [0.0, 0.0, 1.0]
                    } else {
                        [1.0, 0.0, 0.0]
                    };
                    let u = unit(cross(tan, up));
                    let v = cross(tan, u);
                    let rel = sub(p, foot);
                    let ang = dot(rel, v).atan2(dot(rel, u)).to_degrees();
                    let bin = (((ang + 180.0) / 10.0) as usize).min(35);
                    let key = (ids[i], (sc / 0.1).floor() as i64);
                    // Back faces are never seen: the outward normal faces the station.
                    let st = t.stations[ids[i] as usize].position;
                    total += 1;
                    if dot(rel, sub(st, foot)) > 0.0 {
                        facing += 1;
                    }
                    bins.entry(key).or_insert([false; 36])[bin] = true;
                    *pts.entry(key).or_default() += 1;
                }
                for (key, b) in &bins {
                    if pts[key] < 15 {
                        continue;
                    }
                    windows += 1;
                    let cover = b.iter().filter(|&&x| x).count() * 10;
                    worst = worst.max(cover);
                    assert!(cover <= 200, "{} cable {ci} window {key:?}: {cover}°", t.name);
                }
            }
        }
    }
    println!(
        "gaps {gaps_seen}, windows {windows}, widest coverage {worst}°, facing {:.4}",
        facing as f64 / total as f64
    );
    assert!(facing as f64 >= 0.995 * total as f64);
    assert!(gaps_seen >= 5);
    assert!(windows >= 100);
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn closest_segment(line: &[[f64; 3]], p: [f64; 3]) -> (usize, [f64; 3]) {
    let mut best = (0, line[0], f64::INFINITY);
    for k in 0..line.len() - 1 {
        let (a, b) = (line[k], line[k + 1]);
        let d = seg_dist(p, a, b);
        if d < best.2 {
            let ab = sub(b, a);
            let l2 = dot(ab, ab);
            let t = if l2 > 0.0 {
                (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            best = (k, [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]], d);
        }
    }
    (best.0, best.1)
}

#[test]
fn truth_geometry_is_consistent() {
    for kind in WellKind::SAMPLE_KINDS {
        let s = gen(kind, 7, None);
        let t = &s.truth;
        assert_eq!(t.arms.len(), kind.arms());
        assert!((t.ceiling_z - t.floor_z - t.height).abs() < 1e-12);
        assert!((1.8..=2.6).contains(&t.height));
        assert!((-1.6 - 1e-9..=-1.2 + 1e-9).contains(&t.floor_z));
        // CCW outline with ≤ 1 cm edges on arcs, area matches the shoelace.
        let n = t.outline.len();
        let area: f64 = (0..n)
            .map(|i| {
                let (a, b) = (t.outline[i], t.outline[(i + 1) % n]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            * 0.5;
        assert!(area > 0.0 && (area - t.area).abs() < 1e-9);
        for w in &t.arms {
            assert!((1.1..=1.8).contains(&w.width));
        }
        for c in &t.cables {
            assert!((0.02..=0.06).contains(&c.radius));
            let len = cable_length(c);
            assert!(len > 1.0);
            for w in c.centerline.windows(2) {
                assert!(norm(sub(w[1], w[0])) <= 0.02 + 1e-9);
            }
            // Above the floor, below the ceiling.
            for p in &c.centerline {
                assert!(p[2] - c.radius >= t.floor_z - 1e-9);
                assert!(p[2] + c.radius <= t.ceiling_z);
            }
        }
        // Neck opening inside the outline.
        assert!(point_in(&t.outline, t.neck.center));
        assert!(outline_distance(&t.outline, t.neck.center) > t.neck.radius);
        assert!((t.neck.top_z - t.ceiling_z - 0.5).abs() < 1e-9);
    }
}
