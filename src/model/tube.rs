//! Cable tubes: a circle swept along the centreline (rings in the miter plane at each joint,
//! parallel-transported so they do not twist), closed with flat end caps.

use super::{cross, dot, normalize, sub, Mesh};
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeOptions {
    /// Vertices around the tube.
    pub segments: usize,
    /// Centreline points closer than this (metres) are merged.
    pub tolerance: f64,
}

impl Default for TubeOptions {
    fn default() -> Self {
        TubeOptions {
            segments: 16,
            tolerance: 1e-4,
        }
    }
}

/// Drops consecutive points closer than `tol`. Errors on non-finite coordinates.
pub fn clean_polyline(what: &str, pts: &[[f64; 3]], tol: f64) -> Result<Vec<[f64; 3]>> {
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Error::Invalid(format!(
                "{what}: centreline point {i} has a non-finite coordinate"
            )));
        }
        if out.last().is_some_and(|q| super::norm(sub(*p, *q)) <= tol) {
            continue;
        }
        out.push(*p);
    }
    if out.len() < 2 {
        return Err(Error::Invalid(format!(
            "{what}: centreline needs at least 2 distinct points, has {}",
            out.len()
        )));
    }
    Ok(out)
}

/// Centreline simplification before sweeping (metres): vertices within this of the simplified
/// line are dropped (Douglas–Peucker). Below the reconstruction's centreline error.
pub const SWEEP_SIMPLIFY: f64 = 1e-3;
/// Interior vertices turning by less than this (degrees) are dropped before sweeping, as long as
/// the line moves by at most [`SWEEP_MAX_SHIFT`].
pub const SWEEP_MIN_TURN_DEG: f64 = 1.0;
/// How far (metres) dropping a nearly straight vertex may move the line from the original points.
pub const SWEEP_MAX_SHIFT: f64 = 3e-3;

/// The centreline a tube of `radius` is swept along (IFC's IfcSweptDiskSolid, our tube mesh):
///
/// 1. Douglas–Peucker at [`SWEEP_SIMPLIFY`]: a reconstructed centreline has a vertex every few
///    centimetres, most of them turning by a fraction of a degree.
/// 2. Vertices turning by less than [`SWEEP_MIN_TURN_DEG`] go, flattest first, while the line stays
///    within [`SWEEP_MAX_SHIFT`] of the points it replaces. Sweeping kernels (OpenCASCADE behind
///    IfcOpenShell) build a joint at every vertex, and at near-zero angles those joints come out
///    degenerate: the swept solid is open, its volume negative (measured on the demo network's
///    cables: every one of 11 failed as reconstructed, all were closed after steps 1–2).
/// 3. At a vertex turning by θ the tube's mitre reaches r·tan(θ/2) along both segments; on every
///    segment the reaches of its two ends must fit in its length, or the tube folds over itself
///    (a centreline zigzagging by millimetres between close vertices; a real cable cannot bend
///    that tightly anyway). The vertex turning more on the most overfilled segment goes first.
///
/// The ends are always kept; the input is already cleaned ([`clean_polyline`]).
pub fn sweepable(line: &[[f64; 3]], radius: f64) -> Vec<[f64; 3]> {
    if line.len() <= 2 {
        return line.to_vec();
    }
    // indices into `line` of the vertices kept
    let mut keep = douglas_peucker(line, SWEEP_SIMPLIFY);
    // dropping a vertex for its mitre can leave a nearly straight one, and the other way round
    loop {
        let n = keep.len();
        drop_flat_vertices(line, &mut keep);
        fit_mitres(line, &mut keep, radius);
        if keep.len() == n {
            return keep.iter().map(|&i| line[i]).collect();
        }
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    crate::skeleton::geom::point_segment(p, a, b).0
}

/// Indices of the vertices Douglas–Peucker keeps at tolerance `tol` (first and last always).
fn douglas_peucker(line: &[[f64; 3]], tol: f64) -> Vec<usize> {
    let n = line.len();
    let mut kept = vec![false; n];
    kept[0] = true;
    kept[n - 1] = true;
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (far, d) = (a + 1..b)
            .map(|i| (i, segment_distance(line[i], line[a], line[b])))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap_or((a, 0.0));
        if d > tol {
            kept[far] = true;
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    (0..n).filter(|&i| kept[i]).collect()
}

/// Turn angle (radians) at `b` between `a`→`b` and `b`→`c`; π for a reversal or a zero segment.
fn turn(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    match (normalize(sub(b, a)), normalize(sub(c, b))) {
        (Some(u), Some(v)) => dot(u, v).clamp(-1.0, 1.0).acos(),
        _ => std::f64::consts::PI,
    }
}

/// Step 2 of [`sweepable`] on the kept indices.
fn drop_flat_vertices(line: &[[f64; 3]], keep: &mut Vec<usize>) {
    let min_turn = SWEEP_MIN_TURN_DEG.to_radians();
    // vertices that turn too little but cannot go without moving the line too far
    let mut fixed = vec![false; line.len()];
    loop {
        let flattest = (1..keep.len().saturating_sub(1))
            .filter(|&k| !fixed[keep[k]])
            .map(|k| (k, turn(line[keep[k - 1]], line[keep[k]], line[keep[k + 1]])))
            .filter(|&(_, t)| t < min_turn)
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((k, _)) = flattest else {
            return;
        };
        let (a, b) = (keep[k - 1], keep[k + 1]);
        let shift = (a + 1..b)
            .map(|i| segment_distance(line[i], line[a], line[b]))
            .fold(0.0, f64::max);
        if shift <= SWEEP_MAX_SHIFT {
            keep.remove(k);
        } else {
            fixed[keep[k]] = true;
        }
    }
}

/// Step 3 of [`sweepable`] on the kept indices.
fn fit_mitres(line: &[[f64; 3]], keep: &mut Vec<usize>, radius: f64) {
    // mitre reach at kept vertex i (infinite for a reversal)
    let reach = |keep: &[usize], i: usize| -> f64 {
        if i == 0 || i + 1 >= keep.len() {
            return 0.0;
        }
        let t = turn(line[keep[i - 1]], line[keep[i]], line[keep[i + 1]]);
        if t >= 0.999 * std::f64::consts::PI {
            return f64::INFINITY;
        }
        radius * (t / 2.0).tan()
    };
    loop {
        let n = keep.len();
        if n <= 2 {
            return;
        }
        let r: Vec<f64> = (0..n).map(|i| reach(keep, i)).collect();
        // the segment overfilled the most, and the vertex at its end that turns more
        let worst = (0..n - 1)
            .map(|i| {
                let len = super::norm(sub(line[keep[i + 1]], line[keep[i]]));
                (i, (r[i] + r[i + 1]) / len.max(1e-12))
            })
            .filter(|(_, q)| *q > 1.0)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = worst else {
            return;
        };
        // an end vertex never has reach: the interior one of the pair goes
        let drop = if i == 0 {
            1
        } else if i + 1 == n - 1 || r[i] >= r[i + 1] {
            i
        } else {
            i + 1
        };
        if drop == 0 || drop >= n - 1 {
            return;
        }
        keep.remove(drop);
    }
}

fn perpendicular(t: [f64; 3]) -> [f64; 3] {
    // the axis least aligned with t, made orthogonal
    let a = if t[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let c = cross(a, t);
    normalize(cross(t, c)).unwrap_or([1.0, 0.0, 0.0])
}

/// The closed tube mesh of a centreline (already cleaned with [`clean_polyline`]).
pub fn tube_mesh(centerline: &[[f64; 3]], radius: f64, opts: &TubeOptions) -> Mesh {
    let k = opts.segments.max(3);
    let n = centerline.len();
    let seg_t: Vec<[f64; 3]> = (0..n - 1)
        .map(|i| normalize(sub(centerline[i + 1], centerline[i])).unwrap_or([1.0, 0.0, 0.0]))
        .collect();
    let mut mesh = Mesh::default();
    let mut u = perpendicular(seg_t[0]);
    for i in 0..n {
        let t = if i == 0 {
            seg_t[0]
        } else if i == n - 1 {
            seg_t[n - 2]
        } else {
            let a = seg_t[i - 1];
            let b = seg_t[i];
            normalize([a[0] + b[0], a[1] + b[1], a[2] + b[2]]).unwrap_or(b)
        };
        // parallel transport: keep u perpendicular to the current tangent
        u = normalize(sub(u, {
            let d = dot(u, t);
            [t[0] * d, t[1] * d, t[2] * d]
        }))
        .unwrap_or_else(|| perpendicular(t));
        let v = cross(t, u);
        let c = centerline[i];
        // At a joint the ring lies in the bisector (miter) plane: there the cylinder's section is an
        // ellipse, stretched by 1/cos(half the bend) along the bend direction `w`. Without the
        // stretch both neighbouring segments would taper towards the joint.
        let (w, stretch) = if i > 0 && i < n - 1 {
            let a = seg_t[i - 1];
            let ct = dot(a, t).clamp(0.25, 1.0);
            let proj = sub(a, [t[0] * dot(a, t), t[1] * dot(a, t), t[2] * dot(a, t)]);
            match normalize(proj) {
                Some(w) => (w, 1.0 / ct - 1.0),
                None => ([0.0; 3], 0.0),
            }
        } else {
            ([0.0; 3], 0.0)
        };
        for j in 0..k {
            let a = std::f64::consts::TAU * j as f64 / k as f64;
            let (s, co) = a.sin_cos();
            let mut d = [co * u[0] + s * v[0], co * u[1] + s * v[1], co * u[2] + s * v[2]];
            let dw = dot(d, w) * stretch;
            d = [d[0] + dw * w[0], d[1] + dw * w[1], d[2] + dw * w[2]];
            mesh.positions
                .push([c[0] + radius * d[0], c[1] + radius * d[1], c[2] + radius * d[2]]);
        }
    }
    let k32 = k as u32;
    for i in 0..(n - 1) as u32 {
        for j in 0..k32 {
            let jn = (j + 1) % k32;
            let a = i * k32 + j;
            let b = i * k32 + jn;
            let c = (i + 1) * k32 + jn;
            let d = (i + 1) * k32 + j;
            mesh.triangles.push([a, b, c]);
            mesh.triangles.push([a, c, d]);
        }
    }
    let c0 = mesh.positions.len() as u32;
    mesh.positions.push(centerline[0]);
    let c1 = mesh.positions.len() as u32;
    mesh.positions.push(centerline[n - 1]);
    let last = (n as u32 - 1) * k32;
    for j in 0..k32 {
        let jn = (j + 1) % k32;
        mesh.triangles.push([c0, jn, j]);
        mesh.triangles.push([c1, last + j, last + jn]);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bent_tube_is_closed_and_has_cylinder_volume() {
        let line = vec![
            [500_000.0, 3_400_000.0, 20.0],
            [500_002.0, 3_400_000.0, 20.0],
            [500_002.0, 3_400_002.0, 20.5],
        ];
        let m = tube_mesh(
            &line,
            0.05,
            &TubeOptions {
                segments: 64,
                ..Default::default()
            },
        );
        assert!(m.is_closed());
        let len = 2.0 + (4.0f64 + 0.25).sqrt();
        let expect = std::f64::consts::PI * 0.05 * 0.05 * len;
        assert!(
            (m.volume() - expect).abs() / expect < 0.02,
            "{} vs {expect}",
            m.volume()
        );
        assert!(clean_polyline("c", &[[0.0; 3], [0.0; 3]], 1e-4).is_err());
    }

    /// Every segment has room for the mitres at its ends, every interior vertex turns by at least
    /// the minimum, the ends are the input's.
    fn assert_sweepable(line: &[[f64; 3]], s: &[[f64; 3]], radius: f64, all_turn: bool) {
        assert_eq!(s.first(), line.first());
        assert_eq!(s.last(), line.last());
        let reach = |i: usize| {
            if i == 0 || i + 1 == s.len() {
                0.0
            } else {
                radius * (turn(s[i - 1], s[i], s[i + 1]) / 2.0).tan()
            }
        };
        for i in 0..s.len() - 1 {
            let len = super::super::norm(sub(s[i + 1], s[i]));
            assert!(reach(i) + reach(i + 1) <= len + 1e-12, "segment {i} overfilled");
        }
        for i in (1..s.len() - 1).filter(|_| all_turn) {
            assert!(turn(s[i - 1], s[i], s[i + 1]) >= SWEEP_MIN_TURN_DEG.to_radians() - 1e-12);
        }
    }

    #[test]
    fn zigzag_centreline_becomes_sweepable() {
        // a straight 1 m cable with 5 mm zigzags every 1 cm, radius 3 cm
        let line: Vec<[f64; 3]> = (0..=100)
            .map(|i| [i as f64 * 0.01, if i % 2 == 0 { 0.0 } else { 0.005 }, 1.0])
            .collect();
        let s = sweepable(&line, 0.03);
        // (a vertex between two zigzag levels 5 mm apart may stay nearly straight: dropping it
        // would move the line by more than SWEEP_MAX_SHIFT)
        assert_sweepable(&line, &s, 0.03, false);
        assert!(s.len() < line.len() / 2, "{} vertices left", s.len());
        // what is left stays on the line within the zigzag
        assert!(s.iter().all(|p| p[1].abs() <= 0.005 + 1e-12));
        // a smooth bend of radius 0.5 m in 4.5° steps is left alone
        let arc: Vec<[f64; 3]> = (0..=20)
            .map(|i| {
                let a = i as f64 / 20.0 * std::f64::consts::FRAC_PI_2;
                [0.5 * a.cos(), 0.5 * a.sin(), 0.0]
            })
            .collect();
        assert_eq!(sweepable(&arc, 0.03), arc);
        // a reversal is removed
        let back = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 1.0, 0.0]];
        assert!(sweepable(&back, 0.03).len() < 4);
    }

    #[test]
    fn nearly_straight_centreline_keeps_only_its_real_bends() {
        // 3 m with 0.3 mm jitter every 3 cm, one 30° bend in the middle: the jitter goes, the
        // bend stays, and the line moves by at most the simplification limits
        let mut line = Vec::new();
        let bend = 30f64.to_radians();
        for i in 0..=100 {
            let s = i as f64 * 0.03;
            let j = if i % 2 == 0 { 0.0003 } else { -0.0003 };
            let p = if s <= 1.5 {
                [s, j, 0.0]
            } else {
                let d = s - 1.5;
                [1.5 + d * bend.cos(), j + d * bend.sin(), 0.0]
            };
            line.push(p);
        }
        let s = sweepable(&line, 0.02);
        assert_sweepable(&line, &s, 0.02, true);
        assert_eq!(s.len(), 3, "{s:?}");
        assert!(super::super::norm(sub(s[1], [1.5, 0.0, 0.0])) < 0.002);
        let worst = line
            .iter()
            .map(|p| {
                s.windows(2)
                    .map(|w| segment_distance(*p, w[0], w[1]))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(worst <= SWEEP_SIMPLIFY + SWEEP_MAX_SHIFT, "moved by {worst}");
    }
}
