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
}
