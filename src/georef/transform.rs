//! Rigid and similarity (7-parameter Helmert) transforms from a scanner frame to a projected CRS,
//! and their least-squares fit to surveyed control points.

use crate::error::{Error, Position, Result};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `world = scale * rotation * scan + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Row-major rotation matrix (orthonormal, determinant +1).
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
    /// 1 for a rigid transform.
    pub scale: f64,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::identity()
    }
}

impl Transform {
    pub fn identity() -> Self {
        Transform {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
            scale: 1.0,
        }
    }

    /// The scanner at `origin` (E, N, H) with its x axis turned `yaw_deg` degrees counter-clockwise
    /// from grid east (z stays vertical).
    pub fn from_origin_yaw(origin: [f64; 3], yaw_deg: f64) -> Self {
        let (s, c) = yaw_deg.to_radians().sin_cos();
        Transform {
            rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            translation: origin,
            scale: 1.0,
        }
    }

    fn matrix(&self) -> Matrix3<f64> {
        let r = &self.rotation;
        Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }

    fn from_parts(m: &Matrix3<f64>, t: &Vector3<f64>, scale: f64) -> Self {
        let mut rotation = [[0.0; 3]; 3];
        for (i, row) in rotation.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Transform {
            rotation,
            translation: [t[0], t[1], t[2]],
            scale,
        }
    }

    pub fn apply_point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let s = self.scale;
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = s * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]) + self.translation[i];
        }
        out
    }

    /// Rotates a direction (no translation, no scale) and renormalises it.
    pub fn apply_direction(&self, d: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = r[i][0] * d[0] + r[i][1] * d[1] + r[i][2] * d[2];
        }
        let n = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
        if n > 0.0 {
            for v in &mut out {
                *v /= n;
            }
        }
        out
    }

    /// A plan point (x, y) at height `z` mapped to (E, N) (the H is dropped).
    pub fn apply_plan(&self, p: [f64; 2], z: f64) -> [f64; 2] {
        let q = self.apply_point([p[0], p[1], z]);
        [q[0], q[1]]
    }

    /// The rotation about the vertical in degrees (counter-clockwise from grid east), for a
    /// transform whose z axis stays (nearly) vertical.
    pub fn yaw_deg(&self) -> f64 {
        self.rotation[1][0].atan2(self.rotation[0][0]).to_degrees()
    }

    /// How far the scan's z axis is tilted from the vertical (degrees).
    pub fn tilt_deg(&self) -> f64 {
        self.rotation[2][2].clamp(-1.0, 1.0).acos().to_degrees()
    }

    pub fn inverse(&self) -> Transform {
        let rt = self.matrix().transpose();
        let t = Vector3::from(self.translation);
        let inv_s = 1.0 / self.scale;
        let ti = -(rt * t) * inv_s;
        Transform::from_parts(&rt, &ti, inv_s)
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn compose(&self, other: &Transform) -> Transform {
        let m = self.matrix() * other.matrix();
        let t =
            self.matrix() * Vector3::from(other.translation) * self.scale + Vector3::from(self.translation);
        Transform::from_parts(&m, &t, self.scale * other.scale)
    }
}

/// A surveyed target seen in the scan: `id,x,y,z,E,N,H`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlPoint {
    pub id: String,
    /// Position in the scanner frame.
    pub scan: [f64; 3],
    /// Position in the CRS (E, N, H).
    pub world: [f64; 3],
}

/// Reads a control-point CSV with the header `id,x,y,z,E,N,H` (the header is optional; `#` lines
/// and blank lines are skipped; commas, semicolons or tabs separate fields).
pub fn read_control_points(path: &Path) -> Result<Vec<ControlPoint>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_control_points(&text).map_err(|e| e.with_path(path))
}

/// Parses the text of a control-point CSV (see [`read_control_points`]).
pub fn parse_control_points(text: &str) -> Result<Vec<ControlPoint>> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split([',', ';', '\t']).map(str::trim).collect();
        if out.is_empty() && fields.first().is_some_and(|f| f.eq_ignore_ascii_case("id")) {
            let want = ["id", "x", "y", "z", "e", "n", "h"];
            let got: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
            if got != want {
                return Err(Error::format(
                    None,
                    Position::Line(i as u64 + 1),
                    format!("control-point header is `{l}`, expected `id,x,y,z,E,N,H`"),
                ));
            }
            continue;
        }
        if fields.len() != 7 {
            return Err(Error::format(
                None,
                Position::Line(i as u64 + 1),
                format!("expected 7 fields id,x,y,z,E,N,H, found {}", fields.len()),
            ));
        }
        let mut v = [0.0; 6];
        for (k, f) in fields[1..].iter().enumerate() {
            v[k] = f.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                Error::format(
                    None,
                    Position::Line(i as u64 + 1),
                    format!("field {} (`{f}`) is not a finite number", k + 2),
                )
            })?;
        }
        out.push(ControlPoint {
            id: fields[0].to_string(),
            scan: [v[0], v[1], v[2]],
            world: [v[3], v[4], v[5]],
        });
    }
    Ok(out)
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Also fit a scale factor (7-parameter Helmert) instead of a rigid transform.
    pub with_scale: bool,
    /// Refuse the fit when the RMS of the residuals exceeds this (metres).
    pub max_rms: f64,
    /// Targets closer than this to a common line count as collinear (metres).
    pub min_spread: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            with_scale: false,
            max_rms: 0.05,
            min_spread: 0.05,
        }
    }
}

/// One target's misfit after the transform (world − transformed scan point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    pub id: String,
    pub delta: [f64; 3],
    pub norm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    pub transform: Transform,
    pub residuals: Vec<Residual>,
    /// Root mean square of the residual norms (metres).
    pub rms: f64,
}

/// Fits `world ≈ s·R·scan + t` by least squares (Umeyama's closed form via SVD). Refuses fewer than
/// 3 targets, (nearly) collinear targets, and an RMS above `opts.max_rms`, each with a clear error.
pub fn fit_control_points(points: &[ControlPoint], opts: &FitOptions) -> Result<Fit> {
    let n = points.len();
    if n < 3 {
        return Err(Error::Invalid(format!(
            "control points: {n} target(s) given, at least 3 non-collinear targets are needed"
        )));
    }
    let nf = n as f64;
    let cs = points
        .iter()
        .fold(Vector3::zeros(), |a, p| a + Vector3::from(p.scan))
        / nf;
    let cw = points
        .iter()
        .fold(Vector3::zeros(), |a, p| a + Vector3::from(p.world))
        / nf;
    // Spread of the scan targets: the second principal axis must not vanish.
    let mut cov_s = Matrix3::zeros();
    let mut cov_ws = Matrix3::zeros();
    let mut var_s = 0.0;
    for p in points {
        let ds = Vector3::from(p.scan) - cs;
        let dw = Vector3::from(p.world) - cw;
        cov_s += ds * ds.transpose();
        cov_ws += dw * ds.transpose();
        var_s += ds.norm_squared();
    }
    let eig = cov_s.symmetric_eigen();
    let mut ev: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    let spread = (ev[1].max(0.0) / nf).sqrt();
    if spread < opts.min_spread {
        return Err(Error::Invalid(format!(
            "control points are collinear (or coincide): the {n} targets lie within {:.3} m of one \
             line; at least 3 targets off a common line are needed (spread ≥ {} m)",
            spread, opts.min_spread
        )));
    }
    let svd = cov_ws.svd(true, true);
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => {
            return Err(Error::Internal(
                "SVD of the control-point covariance failed".into(),
            ))
        }
    };
    let d = (u * vt).determinant();
    let mut dmat = Matrix3::identity();
    if d < 0.0 {
        dmat[(2, 2)] = -1.0;
    }
    let r = u * dmat * vt;
    let scale = if opts.with_scale {
        let sv = svd.singular_values;
        (sv[0] * dmat[(0, 0)] + sv[1] * dmat[(1, 1)] + sv[2] * dmat[(2, 2)]) / var_s
    } else {
        1.0
    };
    let t = cw - r * cs * scale;
    let transform = Transform::from_parts(&r, &t, scale);
    let mut residuals = Vec::with_capacity(n);
    let mut ss = 0.0;
    for p in points {
        let q = transform.apply_point(p.scan);
        let delta = [p.world[0] - q[0], p.world[1] - q[1], p.world[2] - q[2]];
        let norm = (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]).sqrt();
        ss += norm * norm;
        residuals.push(Residual {
            id: p.id.clone(),
            delta,
            norm,
        });
    }
    let rms = (ss / nf).sqrt();
    if rms > opts.max_rms {
        let worst = residuals
            .iter()
            .max_by(|a, b| a.norm.total_cmp(&b.norm))
            .map(|r| format!("{} ({:.3} m)", r.id, r.norm))
            .unwrap_or_default();
        return Err(Error::Invalid(format!(
            "control-point fit RMS {rms:.3} m exceeds --max-rms {:.3} m (worst target {worst}); check \
             the target ids and coordinates",
            opts.max_rms
        )));
    }
    Ok(Fit {
        transform,
        residuals,
        rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn targets(t: &Transform, noise: f64, seed: u64) -> Vec<ControlPoint> {
        let mut rng = Rng::new(seed);
        let scan = [
            [1.2, 0.3, -0.5],
            [-1.0, 1.4, 0.2],
            [0.4, -1.3, 1.1],
            [-0.8, -0.9, -0.6],
            [1.5, 1.1, 0.9],
        ];
        scan.iter()
            .enumerate()
            .map(|(i, s)| {
                let w = t.apply_point(*s);
                ControlPoint {
                    id: format!("T{i}"),
                    scan: *s,
                    world: [
                        w[0] + rng.gauss(0.0, noise),
                        w[1] + rng.gauss(0.0, noise),
                        w[2] + rng.gauss(0.0, noise),
                    ],
                }
            })
            .collect()
    }

    #[test]
    fn exact_fit_recovers_pose() {
        let t = Transform::from_origin_yaw([500_123.4, 3_400_456.7, 21.3], 37.5);
        let fit = fit_control_points(&targets(&t, 0.0, 1), &FitOptions::default()).unwrap();
        assert!(fit.rms < 1e-9, "{}", fit.rms);
        assert!(
            (fit.transform.yaw_deg() - 37.5).abs() < 1e-7,
            "{}",
            fit.transform.yaw_deg()
        );
        let inv = fit.transform.inverse().compose(&t);
        let p = inv.apply_point([3.0, 4.0, 5.0]);
        assert!((p[0] - 3.0).abs() < 1e-8 && (p[1] - 4.0).abs() < 1e-8 && (p[2] - 5.0).abs() < 1e-8);
    }

    #[test]
    fn helmert_scale() {
        let mut t = Transform::from_origin_yaw([500_000.0, 3_400_000.0, 10.0], -120.0);
        t.scale = 1.0004;
        let opts = FitOptions {
            with_scale: true,
            ..Default::default()
        };
        let fit = fit_control_points(&targets(&t, 0.0, 2), &opts).unwrap();
        assert!((fit.transform.scale - 1.0004).abs() < 1e-9);
        assert!(fit.rms < 1e-8);
    }

    #[test]
    fn collinear_and_too_few_refused() {
        let t = Transform::from_origin_yaw([500_000.0, 3_400_000.0, 10.0], 10.0);
        let mut cps = targets(&t, 0.0, 3);
        let e = fit_control_points(&cps[..2], &FitOptions::default()).unwrap_err();
        assert!(e.to_string().contains("at least 3"), "{e}");
        for (i, c) in cps.iter_mut().enumerate() {
            c.scan = [i as f64, 2.0 * i as f64, 0.5 * i as f64];
            c.world = t.apply_point(c.scan);
        }
        let e = fit_control_points(&cps, &FitOptions::default()).unwrap_err();
        assert!(e.to_string().contains("collinear"), "{e}");
    }

    #[test]
    fn large_rms_refused() {
        let t = Transform::from_origin_yaw([500_000.0, 3_400_000.0, 10.0], 10.0);
        let mut cps = targets(&t, 0.0, 4);
        cps[2].world[0] += 0.5;
        let e = fit_control_points(&cps, &FitOptions::default()).unwrap_err();
        assert!(e.to_string().contains("exceeds --max-rms"), "{e}");
    }

    #[test]
    fn csv_parsing() {
        let cps =
            parse_control_points("id,x,y,z,E,N,H\nA,1,2,3,500000,3400000,20\n# c\nB;0;0;0;1;2;3\n").unwrap();
        assert_eq!(cps.len(), 2);
        assert_eq!(cps[1].world, [1.0, 2.0, 3.0]);
        let e = parse_control_points("A,1,2,x,4,5,6\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("not a finite number"), "{e}");
    }
}
