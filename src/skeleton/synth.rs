//! A self-contained synthetic cable-well interior with exact truth, for the cable stage's own tests
//! and benchmark: one-sided tubes (only the half facing the scanner is sampled) along sagging and
//! bent paths, two cables lying against each other, one crossing over them, 0.3 m gaps at bends, a
//! ladder, brackets under the cables, a box and a bucket on the floor, mist, and range noise.
//!
//! The well is a 3 m × 2 m rectangle (x ∈ [0, 3], y ∈ [0, 2]), floor at z = 0, ceiling at z = 2.

use super::geom::*;
use super::CableContext;
use crate::cloud::PointCloud;
use crate::pipeline::types::Segment;
use crate::rng::Rng;
use crate::sample::truth::{label, TruthCable};

/// Options of the synthetic interior.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    pub seed: u64,
    /// Mean point spacing on surfaces (metres).
    pub spacing: f64,
    /// Range noise standard deviation (metres).
    pub noise: f64,
    /// Include ladder, brackets, clutter and mist.
    pub clutter: bool,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            seed: 1,
            spacing: 0.008,
            noise: 0.003,
            clutter: true,
        }
    }
}

/// The synthetic interior: labelled points (extras `label`, `instance`), true cables, context.
#[derive(Debug)]
pub struct SynthScene {
    pub cloud: PointCloud,
    pub cables: Vec<TruthCable>,
    pub ctx: CableContext,
}

fn sample_curve(f: impl Fn(f64) -> V3, n: usize) -> Vec<V3> {
    (0..=n).map(|i| f(i as f64 / n as f64)).collect()
}

/// Arc-length parameterised polyline lookup: position and tangent at arc length `s`.
struct Path {
    pts: Vec<V3>,
    cum: Vec<f64>,
}

impl Path {
    fn new(pts: Vec<V3>) -> Path {
        let mut cum = vec![0.0];
        for w in pts.windows(2) {
            let l = cum[cum.len() - 1] + dist(w[0], w[1]);
            cum.push(l);
        }
        Path { pts, cum }
    }
    fn len(&self) -> f64 {
        self.cum[self.cum.len() - 1]
    }
    fn at(&self, s: f64) -> (V3, V3) {
        let s = s.clamp(0.0, self.len());
        let k = match self.cum.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(k) => k.min(self.pts.len() - 2),
            Err(k) => k.saturating_sub(1).min(self.pts.len() - 2),
        };
        let l = self.cum[k + 1] - self.cum[k];
        let t = if l > 0.0 { (s - self.cum[k]) / l } else { 0.0 };
        let d = unit(sub(self.pts[k + 1], self.pts[k])).unwrap_or([1.0, 0.0, 0.0]);
        (lerp(self.pts[k], self.pts[k + 1], t), d)
    }
    /// Arc length where the path is closest to `p` (coarse, by vertices).
    fn arclength_near(&self, p: V3) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for (i, q) in self.pts.iter().enumerate() {
            let d = dist2(*q, p);
            if d < best.0 {
                best = (d, self.cum[i]);
            }
        }
        best.1
    }
}

/// Generates the scene.
pub fn synth_interior(opts: &SynthOptions) -> SynthScene {
    let mut rng = Rng::new(opts.seed);
    let jitter = |r: &mut Rng, v: f64, f: f64| v * (1.0 + r.range(-f, f));
    let ra = jitter(&mut rng, 0.03, 0.15);
    let rb = jitter(&mut rng, 0.025, 0.15);
    let rc = jitter(&mut rng, 0.022, 0.1);
    let rd = jitter(&mut rng, 0.045, 0.15);
    let re = jitter(&mut rng, 0.055, 0.1);
    let sag = rng.range(0.04, 0.1);
    let ya = rng.range(0.2, 0.3);
    let za = rng.range(0.85, 0.95);
    let z_a = move |x: f64| za - sag * (std::f64::consts::PI * x / 3.0).sin();
    // A: along the y = 0 wall, sagging.
    let a = sample_curve(|t| [3.0 * t, ya, z_a(3.0 * t)], 300);
    // B: lying against A on the room side.
    let b = sample_curve(|t| [3.0 * t, ya + ra + rb, z_a(3.0 * t)], 300);
    // C: crossing over A and B at x = xc, touching both.
    let xc = rng.range(0.9, 1.2);
    let zc = z_a(xc) + ra + rc;
    let c = sample_curve(|t| [xc, 2.0 * t, zc], 200);
    // D: along x, 90° bend towards +y, to the y = 2 wall; gap over the bend.
    let yd = rng.range(1.1, 1.3);
    let zd = rng.range(0.45, 0.6);
    let bend_r = rng.range(0.3, 0.4);
    let xd = 1.8;
    let mut d = Vec::new();
    for i in 0..=180 {
        d.push([xd * i as f64 / 180.0, yd, zd]);
    }
    for i in 1..=40 {
        let ang = std::f64::consts::FRAC_PI_2 * i as f64 / 40.0;
        d.push([xd + bend_r * ang.sin(), yd + bend_r * (1.0 - ang.cos()), zd]);
    }
    let y0 = yd + bend_r;
    let n_tail = ((2.0 - y0) / 0.01).ceil() as usize;
    for i in 1..=n_tail {
        d.push([xd + bend_r, y0 + (2.0 - y0) * i as f64 / n_tail as f64, zd]);
    }
    // E: thick, curving from the x = 3 wall to the y = 0 wall with a gap at its middle.
    let e = sample_curve(
        |t| {
            let p0 = [3.0, 1.5, 1.15];
            let p1 = [2.45, 1.0, 0.9];
            let p2 = [2.4, 0.0, 1.15];
            let w0 = (1.0 - t) * (1.0 - t);
            let w1 = 2.0 * t * (1.0 - t);
            let w2 = t * t;
            [
                w0 * p0[0] + w1 * p1[0] + w2 * p2[0],
                w0 * p0[1] + w1 * p1[1] + w2 * p2[1],
                w0 * p0[2] + w1 * p1[2] + w2 * p2[2],
            ]
        },
        250,
    );
    let paths = [a, b, c, d, e].map(Path::new);
    let radii = [ra, rb, rc, rd, re];
    let bend_mid_d = 1.8 + bend_r * std::f64::consts::FRAC_PI_4;
    let mid_e = paths[4].len() * 0.5;
    let gaps: [Vec<[f64; 2]>; 5] = [
        vec![],
        vec![],
        vec![],
        vec![[bend_mid_d - 0.15, bend_mid_d + 0.15]],
        vec![[mid_e - 0.15, mid_e + 0.15]],
    ];

    let scanner = [1.5, 1.0, 1.45];
    let mut pos: Vec<V3> = Vec::new();
    let mut lab: Vec<f32> = Vec::new();
    let mut inst: Vec<f32> = Vec::new();
    let area_pts = |area: f64| (area / (opts.spacing * opts.spacing)).round() as usize;
    let noise = opts.noise;
    let mut emit = |p: V3,
                    n: V3,
                    l: u8,
                    i: i32,
                    rng: &mut Rng,
                    pos: &mut Vec<V3>,
                    lab: &mut Vec<f32>,
                    inst: &mut Vec<f32>| {
        let ray = sub(p, scanner);
        if dot(ray, n) >= -0.05 * norm(ray) {
            return; // facing away from the scanner
        }
        let q = match unit(ray) {
            Some(u) => add(p, scale(u, rng.gauss(0.0, noise))),
            None => p,
        };
        pos.push(q);
        lab.push(l as f32);
        inst.push(i as f32);
    };

    // Tubes.
    for (ci, path) in paths.iter().enumerate() {
        let r = radii[ci];
        let n = area_pts(path.len() * std::f64::consts::TAU * r);
        for _ in 0..n {
            let s = rng.range(0.0, path.len());
            if gaps[ci].iter().any(|g| s >= g[0] && s <= g[1]) {
                continue;
            }
            let (c, t) = path.at(s);
            let (u, v) = basis(t);
            let ang = rng.range(0.0, std::f64::consts::TAU);
            let nrm = add(scale(u, ang.cos()), scale(v, ang.sin()));
            let p = add(c, scale(nrm, r));
            // Skip surface buried inside another cable (contact zones).
            let buried = paths.iter().enumerate().any(|(cj, other)| {
                cj != ci && {
                    let (q, _) = other.at(other.arclength_near(p));
                    dist(p, q) < radii[cj] * 0.98
                }
            });
            if buried || p[0] < 0.0 || p[0] > 3.0 || p[1] < 0.0 || p[1] > 2.0 {
                continue;
            }
            emit(
                p,
                nrm,
                label::CABLE,
                ci as i32,
                &mut rng,
                &mut pos,
                &mut lab,
                &mut inst,
            );
        }
    }

    if opts.clutter {
        // Ladder against the y = 2 wall: two vertical rails and rungs.
        let rails = [[0.35, 1.93], [0.75, 1.93]];
        let rail_r = 0.018;
        for rail in rails {
            let n = area_pts(2.0 * std::f64::consts::TAU * rail_r);
            for _ in 0..n {
                let z = rng.range(0.0, 2.0);
                let ang = rng.range(0.0, std::f64::consts::TAU);
                let nrm = [ang.cos(), ang.sin(), 0.0];
                let p = [rail[0] + rail_r * nrm[0], rail[1] + rail_r * nrm[1], z];
                emit(p, nrm, label::LADDER, -1, &mut rng, &mut pos, &mut lab, &mut inst);
            }
        }
        let rung_r = 0.012;
        for k in 0..6 {
            let z = 0.3 + 0.3 * k as f64;
            let n = area_pts(0.4 * std::f64::consts::TAU * rung_r);
            for _ in 0..n {
                let x = rng.range(0.35, 0.75);
                let ang = rng.range(0.0, std::f64::consts::TAU);
                let nrm = [0.0, ang.cos(), ang.sin()];
                let p = [x, 1.93 + rung_r * nrm[1], z + rung_r * nrm[2]];
                emit(p, nrm, label::LADDER, -1, &mut rng, &mut pos, &mut lab, &mut inst);
            }
        }
        // Brackets: horizontal plates from the y = 0 wall under cables A and B.
        for xb in [0.6, 1.6, 2.6] {
            let top = z_a(xb) - ra;
            let n = area_pts(0.05 * 0.45);
            for _ in 0..n {
                let p = [xb + rng.range(-0.025, 0.025), rng.range(0.02, 0.45), top - 0.003];
                emit(
                    p,
                    [0.0, 0.0, 1.0],
                    label::BRACKET,
                    -1,
                    &mut rng,
                    &mut pos,
                    &mut lab,
                    &mut inst,
                );
            }
            // Front edge (vertical lip) of the plate.
            let n = area_pts(0.05 * 0.04);
            for _ in 0..n {
                let p = [xb + rng.range(-0.025, 0.025), 0.45, top - rng.range(0.0, 0.04)];
                emit(
                    p,
                    [0.0, 1.0, 0.0],
                    label::BRACKET,
                    -1,
                    &mut rng,
                    &mut pos,
                    &mut lab,
                    &mut inst,
                );
            }
        }
        // A box on the floor (five faces).
        let (bx0, by0, bx1, by1, bh) = (1.9, 0.6, 2.3, 0.9, 0.25);
        let faces: [(V3, V3, V3, V3); 5] = [
            (
                [bx0, by0, bh],
                [bx1 - bx0, 0.0, 0.0],
                [0.0, by1 - by0, 0.0],
                [0.0, 0.0, 1.0],
            ),
            (
                [bx0, by0, 0.0],
                [bx1 - bx0, 0.0, 0.0],
                [0.0, 0.0, bh],
                [0.0, -1.0, 0.0],
            ),
            (
                [bx0, by1, 0.0],
                [bx1 - bx0, 0.0, 0.0],
                [0.0, 0.0, bh],
                [0.0, 1.0, 0.0],
            ),
            (
                [bx0, by0, 0.0],
                [0.0, by1 - by0, 0.0],
                [0.0, 0.0, bh],
                [-1.0, 0.0, 0.0],
            ),
            (
                [bx1, by0, 0.0],
                [0.0, by1 - by0, 0.0],
                [0.0, 0.0, bh],
                [1.0, 0.0, 0.0],
            ),
        ];
        for (o, e1, e2, nrm) in faces {
            let n = area_pts(norm(e1) * norm(e2));
            for _ in 0..n {
                let p = add(o, add(scale(e1, rng.f64()), scale(e2, rng.f64())));
                emit(
                    p,
                    nrm,
                    label::CLUTTER,
                    -1,
                    &mut rng,
                    &mut pos,
                    &mut lab,
                    &mut inst,
                );
            }
        }
        // A bucket (vertical cylinder, r = 0.12) on the floor.
        let (cx, cy, cr, ch) = (0.6, 0.9, 0.12, 0.3);
        let n = area_pts(ch * std::f64::consts::TAU * cr);
        for _ in 0..n {
            let ang = rng.range(0.0, std::f64::consts::TAU);
            let nrm = [ang.cos(), ang.sin(), 0.0];
            let p = [cx + cr * nrm[0], cy + cr * nrm[1], rng.range(0.0, ch)];
            emit(
                p,
                nrm,
                label::CLUTTER,
                -1,
                &mut rng,
                &mut pos,
                &mut lab,
                &mut inst,
            );
        }
        // Mist: scattered points in the volume.
        for _ in 0..400 {
            pos.push([rng.range(0.0, 3.0), rng.range(0.0, 2.0), rng.range(0.0, 2.0)]);
            lab.push(label::MIST as f32);
            inst.push(-1.0);
        }
    }

    let mut cloud = PointCloud::from_positions(pos);
    cloud.set_extra("label", lab);
    cloud.set_extra("instance", inst);
    let cables = paths
        .iter()
        .enumerate()
        .map(|(i, p)| TruthCable {
            id: format!("T{}", i + 1),
            radius: radii[i],
            centerline: p.pts.clone(),
            gaps: gaps[i].clone(),
            arms: [0, 0],
            support: "hanging".to_string(),
            touching: Vec::new(),
        })
        .collect();
    let contour = vec![[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]];
    let segments = (0..4)
        .map(|i| Segment::Line {
            start: contour[i],
            end: contour[(i + 1) % 4],
        })
        .collect();
    SynthScene {
        cloud,
        cables,
        ctx: CableContext {
            floor_z: 0.0,
            ceiling_z: 2.0,
            contour,
            segments,
            neck: None,
            spacing: opts.spacing,
        },
    }
}
