//! The sample generator's points agree with its ground truth.

mod sample_util;
use sample_util::*;
use wellbim::sample::{generate, label, SampleOptions};
use wellbim::WellKind;

fn opts(kind: WellKind, seed: u64) -> SampleOptions {
    SampleOptions {
        kind,
        seed,
        ..Default::default()
    }
}

#[test]
fn points_agree_with_truth_for_every_kind() {
    for kind in WellKind::SAMPLE_KINDS {
        for seed in [1u64, 2, 3] {
            let o = opts(kind, seed);
            let t0 = std::time::Instant::now();
            let s = generate(&o).expect("generate");
            let dt = t0.elapsed();
            let t = &s.truth;
            let n = s.cloud.len();
            let (lab, inst) = labels(&s);
            println!(
                "{} {} pts, {} stations, {} cables, {:.0} ms, counts {:?}",
                t.name,
                n,
                t.stations.len(),
                t.cables.len(),
                dt.as_secs_f64() * 1e3,
                t.label_counts
            );
            assert!((n as f64 - o.points as f64).abs() < 0.05 * o.points as f64, "{n}");
            assert!((3..=8).contains(&t.cables.len()));
            let (mut fl, mut fl_ok, mut wl, mut wl_ok, mut cb, mut cb_ok) = (0, 0, 0, 0, 0, 0);
            for (i, p) in s.cloud.positions.iter().enumerate() {
                match lab[i] {
                    label::FLOOR => {
                        fl += 1;
                        if (p[2] - t.floor_z).abs() <= 0.01 {
                            fl_ok += 1;
                        }
                    }
                    label::WALL => {
                        wl += 1;
                        if outline_distance(&t.outline, [p[0], p[1]]) <= 0.01 {
                            wl_ok += 1;
                        }
                    }
                    label::CABLE => {
                        cb += 1;
                        let c = &t.cables[inst[i] as usize];
                        let (d, _) = centerline_distance(c, *p);
                        if (d - c.radius).abs() <= 3.0 * t.noise + 1e-6 {
                            cb_ok += 1;
                        }
                    }
                    _ => {}
                }
            }
            let f = |a: usize, b: usize| a as f64 / b.max(1) as f64;
            println!(
                "  floor {:.4} wall {:.4} cable {:.4}",
                f(fl_ok, fl),
                f(wl_ok, wl),
                f(cb_ok, cb)
            );
            assert!(f(fl_ok, fl) >= 0.95 && fl > 1000);
            assert!(f(wl_ok, wl) >= 0.95 && wl > 1000);
            assert!(f(cb_ok, cb) >= 0.99 && cb > 100);
        }
    }
}
