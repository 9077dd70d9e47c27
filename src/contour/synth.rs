//! Synthetic plan-view inputs for the contour stage (tests and benches): a true outline made of
//! lines and fillet arcs, floor points inside it with the holes real scans have (cable shadow
//! stripes, a sump, the scanner/neck disc), wall points on it with range noise and a gap, a few
//! stray points, density falling off with distance from the scanner, any rotation and offset.
//!
//! The full 3-D generator is `wellbim::sample`; this one only makes what the contour stage sees.

use crate::rng::Rng;
use crate::types::{Neck, WellKind};

/// Corner vertices (counter-clockwise, design frame, metres) and the fillet radius at each (0 =
/// sharp) of the shapes used in tests.
pub fn shape(kind: &str) -> Option<(Vec<[f64; 2]>, Vec<f64>)> {
    let s = match kind {
        "straight" => (
            vec![[0.0, 0.0], [2.4, 0.0], [2.4, 1.2], [0.0, 1.2]],
            vec![0.0, 0.0, 0.25, 0.0],
        ),
        "corner" => (
            vec![
                [0.0, 0.0],
                [2.6, 0.0],
                [2.6, 1.2],
                [1.2, 1.2],
                [1.2, 2.6],
                [0.0, 2.6],
            ],
            vec![0.3, 0.0, 0.0, 0.2, 0.0, 0.0],
        ),
        "tee" => (
            vec![
                [-0.6, -1.6],
                [0.6, -1.6],
                [0.6, 0.0],
                [2.0, 0.0],
                [2.0, 1.2],
                [-2.0, 1.2],
                [-2.0, 0.0],
                [-0.6, 0.0],
            ],
            vec![0.0, 0.0, 0.15, 0.0, 0.3, 0.0, 0.0, 0.15],
        ),
        "cross" => {
            let (w, l) = (0.6, 1.6);
            (
                vec![
                    [w, -l],
                    [w, -w],
                    [l, -w],
                    [l, w],
                    [w, w],
                    [w, l],
                    [-w, l],
                    [-w, w],
                    [-l, w],
                    [-l, -w],
                    [-w, -w],
                    [-w, -l],
                ],
                vec![0.0, 0.15, 0.0, 0.2, 0.15, 0.0, 0.0, 0.15, 0.0, 0.0, 0.15, 0.0],
            )
        }
        "pentagon" => {
            let v = (0..5)
                .map(|i| {
                    let a = std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::TAU / 5.0;
                    [1.3 * a.cos(), 1.3 * a.sin()]
                })
                .collect();
            (v, vec![0.0, 0.0, 0.2, 0.0, 0.0])
        }
        "trapezoid" => {
            let (b, h) = (3.0, 1.5);
            let off = h / 70f64.to_radians().tan();
            (
                vec![[0.0, 0.0], [b, 0.0], [b - off, h], [off, h]],
                vec![0.0, 0.0, 0.0, 0.0],
            )
        }
        _ => return None,
    };
    Some(s)
}

/// The kind a test shape should be classified as.
pub fn shape_kind(kind: &str) -> WellKind {
    kind.parse().unwrap_or(WellKind::Irregular)
}

fn unit(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (x, y) = (b[0] - a[0], b[1] - a[1]);
    let n = x.hypot(y);
    [x / n, y / n]
}

/// The outline of a polygon whose corners are rounded with the given radii, sampled at most
/// `step` apart, counter-clockwise, not repeated at the end.
pub fn rounded_polygon(v: &[[f64; 2]], radii: &[f64], step: f64) -> Vec<[f64; 2]> {
    let n = v.len();
    // Tangent points (entry, exit) and arc of every corner.
    let mut corners = Vec::with_capacity(n);
    for i in 0..n {
        let (p, c, q) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        let (d1, d2) = (unit(p, c), unit(c, q));
        let r = radii.get(i).copied().unwrap_or(0.0);
        let cr = d1[0] * d2[1] - d1[1] * d2[0];
        let th = cr.atan2(d1[0] * d2[0] + d1[1] * d2[1]);
        if r <= 0.0 || th.abs() < 1e-9 {
            corners.push((c, c, None));
            continue;
        }
        let t = r * (th.abs() / 2.0).tan();
        let t1 = [c[0] - t * d1[0], c[1] - t * d1[1]];
        let t2 = [c[0] + t * d2[0], c[1] + t * d2[1]];
        let s = th.signum();
        let center = [t1[0] - s * r * d1[1], t1[1] + s * r * d1[0]];
        corners.push((t1, t2, Some((center, r, th))));
    }
    let mut out = Vec::new();
    for i in 0..n {
        let (t1, t2, arc) = corners[i];
        out.push(t1);
        if let Some((c, r, th)) = arc {
            let a0 = (t1[1] - c[1]).atan2(t1[0] - c[0]);
            let k = ((r * th.abs()) / step).ceil().max(1.0) as usize;
            for j in 1..=k {
                let a = a0 + th * j as f64 / k as f64;
                out.push([c[0] + r * a.cos(), c[1] + r * a.sin()]);
            }
        }
        let next = corners[(i + 1) % n].0;
        let end = if arc.is_some() { t2 } else { t1 };
        let len = (next[0] - end[0]).hypot(next[1] - end[1]);
        let k = (len / step).ceil().max(1.0) as usize;
        for j in 1..k {
            let t = j as f64 / k as f64;
            out.push([end[0] + t * (next[0] - end[0]), end[1] + t * (next[1] - end[1])]);
        }
    }
    out.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9);
    while out.len() > 1 && {
        let (a, b) = (out[0], out[out.len() - 1]);
        (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9
    } {
        out.pop();
    }
    out
}

/// Whether `q` is inside the closed polygon (even–odd rule).
pub fn inside(q: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut c = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            c = !c;
        }
        j = i;
    }
    c
}

/// What to generate.
#[derive(Debug, Clone)]
pub struct PlanOptions {
    /// One of the names of [`shape`].
    pub shape: String,
    pub seed: u64,
    /// Rotation about z (degrees) and offset applied to everything.
    pub yaw_deg: f64,
    pub offset: [f64; 2],
    /// Floor point spacing near the scanner (metres).
    pub floor_spacing: f64,
    /// Wall points per metre of outline (their plan footprint).
    pub wall_per_m: f64,
    /// Standard deviation of the wall points' distance from the true wall (metres).
    pub noise: f64,
    /// Cable shadow stripes, sump, scanner disc, wall gap and strays.
    pub holes: bool,
    /// Add the neck shaft's footprint (a circle of wall points) and report the neck.
    pub neck: bool,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            shape: "tee".into(),
            seed: 1,
            yaw_deg: 0.0,
            offset: [0.0, 0.0],
            floor_spacing: 0.015,
            wall_per_m: 2500.0,
            noise: 0.003,
            holes: true,
            neck: true,
        }
    }
}

/// A generated input with its truth.
#[derive(Debug, Clone)]
pub struct Plan {
    /// True outline, counter-clockwise, sampled at 1 cm.
    pub outline: Vec<[f64; 2]>,
    pub floor: Vec<[f64; 2]>,
    pub walls: Vec<[f64; 2]>,
    pub neck: Option<Neck>,
    pub kind: WellKind,
}

/// Generates a plan input. `None` for an unknown shape name.
pub fn plan(o: &PlanOptions) -> Option<Plan> {
    let (v, radii) = shape(&o.shape)?;
    Some(plan_polygon(&v, &radii, o))
}

/// Generates a plan input for any counter-clockwise polygon with the given corner radii
/// (`o.shape` only names the kind it should be classified as).
pub fn plan_polygon(v: &[[f64; 2]], radii: &[f64], o: &PlanOptions) -> Plan {
    let outline = rounded_polygon(v, radii, 0.01);
    let mut rng = Rng::new(o.seed);
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in &outline {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let centroid = {
        let n = outline.len() as f64;
        let s = outline.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
        [s[0] / n, s[1] / n]
    };
    // The scanner stands under the neck: an interior point with room for the neck, the one
    // nearest the centroid among random candidates.
    let neck_r = 0.35;
    let clearance = |c: [f64; 2]| {
        outline
            .iter()
            .map(|q| (q[0] - c[0]).hypot(q[1] - c[1]))
            .fold(f64::MAX, f64::min)
    };
    let mut station = centroid;
    let mut best = f64::MAX;
    for _ in 0..400 {
        let c = [rng.range(x0, x1), rng.range(y0, y1)];
        let d = (c[0] - centroid[0]).hypot(c[1] - centroid[1]);
        if d < best && inside(c, &outline) && clearance(c) > neck_r + 0.1 {
            best = d;
            station = c;
        }
    }
    let stripes: Vec<([f64; 2], [f64; 2], f64)> = if o.holes {
        (0..3)
            .map(|_| {
                let a = rng.range(0.0, std::f64::consts::PI);
                let p = [rng.range(x0, x1), rng.range(y0, y1)];
                (p, [a.cos(), a.sin()], rng.range(0.05, 0.15))
            })
            .collect()
    } else {
        Vec::new()
    };
    let sump = {
        let mut c = centroid;
        for _ in 0..1000 {
            c = [rng.range(x0, x1), rng.range(y0, y1)];
            let clear = outline.iter().all(|q| (q[0] - c[0]).hypot(q[1] - c[1]) > 0.3);
            if inside(c, &outline) && clear {
                break;
            }
        }
        c
    };
    let mut floor = Vec::new();
    let s = o.floor_spacing;
    let mut y = y0 + s * 0.5;
    while y < y1 {
        let mut x = x0 + s * 0.5;
        while x < x1 {
            let p = [x + rng.range(-0.4, 0.4) * s, y + rng.range(-0.4, 0.4) * s];
            x += s;
            if !inside(p, &outline) {
                continue;
            }
            let dist_station = (p[0] - station[0]).hypot(p[1] - station[1]);
            if o.holes {
                // Density falls off with range from the scanner; nothing right under it.
                if dist_station < neck_r || !rng.chance(1.0 / (1.0 + (dist_station / 1.5).powi(2))) {
                    continue;
                }
                if stripes
                    .iter()
                    .any(|(c, d, w)| ((p[0] - c[0]) * d[1] - (p[1] - c[1]) * d[0]).abs() < w / 2.0)
                {
                    continue;
                }
                if (p[0] - sump[0]).hypot(p[1] - sump[1]) < 0.2 {
                    continue;
                }
            }
            floor.push(p);
        }
        y += s;
    }
    // Wall points: uniform along the outline, with a gap.
    let n = outline.len();
    let mut cum = vec![0.0; n + 1];
    for i in 0..n {
        let (a, b) = (outline[i], outline[(i + 1) % n]);
        cum[i + 1] = cum[i] + (b[0] - a[0]).hypot(b[1] - a[1]);
    }
    let perim = cum[n];
    let gap_at = rng.range(0.0, perim);
    let count = (o.wall_per_m * perim) as usize;
    let mut walls = Vec::with_capacity(count + 400);
    for _ in 0..count {
        let t = rng.range(0.0, perim);
        if o.holes && (t - gap_at).abs() < 0.12 {
            continue;
        }
        let i = cum.partition_point(|c| *c <= t).clamp(1, n) - 1;
        let (a, b) = (outline[i], outline[(i + 1) % n]);
        let seg = (cum[i + 1] - cum[i]).max(1e-12);
        let u = (t - cum[i]) / seg;
        let d = [(b[0] - a[0]) / seg, (b[1] - a[1]) / seg];
        let e = rng.gauss(0.0, o.noise);
        // Outward normal of a counter-clockwise outline is (dy, -dx).
        walls.push([
            a[0] + u * (b[0] - a[0]) + e * d[1],
            a[1] + u * (b[1] - a[1]) - e * d[0],
        ]);
    }
    if o.holes {
        // A few strays out through a duct opening.
        let i = rng.below(n);
        let (a, b) = (outline[i], outline[(i + 1) % n]);
        let d = unit(a, b);
        for _ in 0..8 {
            let off = rng.range(0.35, 0.45);
            walls.push([
                a[0] + off * d[1] + rng.gauss(0.0, 0.01),
                a[1] - off * d[0] + rng.gauss(0.0, 0.01),
            ]);
        }
    }
    let mut neck = None;
    if o.neck {
        for k in 0..(2.0 * std::f64::consts::PI * neck_r * o.wall_per_m * 0.5) as usize {
            let a = k as f64 * 0.37;
            let r = neck_r + rng.gauss(0.0, o.noise);
            walls.push([station[0] + r * a.cos(), station[1] + r * a.sin()]);
        }
        neck = Some(Neck {
            center: station,
            radius: neck_r,
            top_z: 1.5,
        });
    }
    // Rotate and offset.
    let (sn, cs) = o.yaw_deg.to_radians().sin_cos();
    let tf = |p: [f64; 2]| {
        [
            cs * p[0] - sn * p[1] + o.offset[0],
            sn * p[0] + cs * p[1] + o.offset[1],
        ]
    };
    let neck = neck.map(|k| Neck {
        center: tf(k.center),
        ..k
    });
    Plan {
        outline: outline.into_iter().map(tf).collect(),
        floor: floor.into_iter().map(tf).collect(),
        walls: walls.into_iter().map(tf).collect(),
        neck,
        kind: shape_kind(&o.shape),
    }
}
