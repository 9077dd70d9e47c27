use wellbim::cloud::SpatialIndex;
use wellbim::sample::{generate, SampleOptions};
use wellbim::WellKind;
fn main() {
    for kind in [WellKind::Straight, WellKind::Tee] {
        let s = generate(&SampleOptions {
            kind,
            seed: 2,
            ..Default::default()
        })
        .unwrap();
        let lab = s.cloud.extra("label").unwrap();
        let inst = s.cloud.extra("instance").unwrap();
        let mut counts = vec![0usize; 10];
        for l in lab {
            counts[*l as usize] += 1;
        }
        println!(
            "{kind}: total {} labels {:?} stations {:?}",
            s.cloud.len(),
            counts,
            s.truth.stations.iter().map(|x| x.position).collect::<Vec<_>>()
        );
        for (ci, c) in s.truth.cables.iter().enumerate() {
            let pts: Vec<[f64; 3]> = (0..s.cloud.len())
                .filter(|&i| inst[i] as i64 == ci as i64 && lab[i] == 4.0)
                .map(|i| s.cloud.positions[i])
                .collect();
            let len: f64 = c
                .centerline
                .windows(2)
                .map(|w| {
                    ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2))
                        .sqrt()
                })
                .sum();
            let idx = SpatialIndex::new(&pts);
            let mut d: Vec<f64> = pts
                .iter()
                .filter_map(|p| idx.nearest(p, 2).get(1).map(|x| x.1))
                .collect();
            d.sort_by(f64::total_cmp);
            let med = d.get(d.len() / 2).copied().unwrap_or(0.0);
            println!("  cable {ci} r={:.3} len={:.2} pts {} per m {:.0} nn-med {:.4} gaps {:?} support {} touching {:?}", c.radius, len, pts.len(), pts.len() as f64/len, med, c.gaps, c.support, c.touching);
        }
    }
}
