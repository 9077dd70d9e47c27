//! From a reconstruction in the scanner frame to georeferenced assets: footprint, closed shell,
//! cables and their wall ports, all in the project CRS.

use super::assets::{CableAsset, NeckAsset, PortAsset, WellAsset};
use super::geom::{closed, Ring};
use crate::error::{Error, Result};
use crate::georef::{Crs, Residual, Transform};
use crate::pipeline::types::Reconstruction;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a scan was placed in the CRS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Georef {
    /// "control-points" or "origin-yaw".
    pub method: String,
    pub transform: Transform,
    /// RMS of the control-point residuals (metres), for "control-points".
    pub rms: Option<f64>,
    pub residuals: Vec<Residual>,
}

/// Everything `Database::import` needs for one well.
#[derive(Debug, Clone)]
pub struct WellInput {
    pub id: String,
    pub reconstruction: Reconstruction,
    pub crs: Crs,
    pub georef: Georef,
    /// ISO 8601 date of the survey.
    pub surveyed: String,
    pub source_file: String,
    pub attrs: BTreeMap<String, String>,
    /// Reconstruction parameters used (stored as JSON).
    pub params: serde_json::Value,
}

/// A well's rows, ready to be written.
#[derive(Debug, Clone, PartialEq)]
pub struct WellRecord {
    pub well: WellAsset,
    pub perimeter: f64,
    /// Closed-solid faces (each a polygon: exterior ring, then holes), outward oriented.
    pub shell: Vec<Vec<Ring>>,
    pub volume: f64,
    pub cables: Vec<CableAsset>,
    /// Parallel to `ports`: (end index, wall segment index).
    pub port_ends: Vec<(usize, Option<usize>)>,
    pub ports: Vec<PortAsset>,
}

/// Ends within this distance of the outline become ports where they are.
pub const PORT_MAX_WALL_DISTANCE: f64 = 0.25;
/// A cable end farther from the outline (the scan did not see the cable's last stretch into its
/// duct, e.g. deep in an arm) becomes a port where its straight continuation meets a wall, when that
/// is at most [`PORT_EXTRAPOLATION`] or, farther, at most [`EXTRAPOLATION_PER_STRAIGHT`] times the
/// straight stretch seen before the end, and never more than this (plan metres).
pub const PORT_MAX_EXTRAPOLATION: f64 = 3.5;
/// A continuation this long (plan metres) needs no more straight evidence than the chord.
pub const PORT_EXTRAPOLATION: f64 = 2.5;
/// Arc length of the centreline's last stretch whose chord gives the continuation's direction.
const EXTRAPOLATION_CHORD: f64 = 0.6;
/// A continuation longer than [`PORT_EXTRAPOLATION`] is at most this many times as long as the
/// straight stretch seen before the end (the centreline within [`STRAIGHT_TOLERANCE`] of the end's
/// chord line): a short straight piece says little about where the cable goes farther on.
const EXTRAPOLATION_PER_STRAIGHT: f64 = 3.0;
/// Off-line distance (m) that ends the straight stretch before a cable end.
const STRAIGHT_TOLERANCE: f64 = 0.05;

/// First crossing of the ray p + t·d (t > 0, plan, d unit) with the closed polygon: t.
fn ray_to_boundary(poly: &[[f64; 2]], p: [f64; 2], d: [f64; 2]) -> Option<f64> {
    let n = poly.len();
    let mut best: Option<f64> = None;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let w = [a[0] - p[0], a[1] - p[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        if t > 1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s) && best.is_none_or(|x| t < x) {
            best = Some(t);
        }
    }
    best
}

/// The centreline's points starting at its end `end` (0: first, else last).
fn from_end(centerline: &[[f64; 3]], end: usize) -> Vec<[f64; 3]> {
    if end == 0 {
        centerline.to_vec()
    } else {
        centerline.iter().rev().copied().collect()
    }
}

/// The continuation of a cable end into its wall: the direction of the chord over the centreline's
/// last [`EXTRAPOLATION_CHORD`] metres (less noisy than a local tangent), oriented like `dir`.
fn end_chord(centerline: &[[f64; 3]], end: usize, dir: [f64; 3]) -> Option<[f64; 3]> {
    let pts = from_end(centerline, end);
    let p0 = *pts.first()?;
    let mut acc = 0.0;
    let mut far = None;
    for w in pts.windows(2) {
        acc +=
            ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2)).sqrt();
        if acc >= EXTRAPOLATION_CHORD {
            far = Some(w[1]);
            break;
        }
    }
    let q = far?;
    let c = [p0[0] - q[0], p0[1] - q[1], p0[2] - q[2]];
    let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    if l < 0.5 * EXTRAPOLATION_CHORD {
        return None;
    }
    let c = [c[0] / l, c[1] / l, c[2] / l];
    // the chord must agree with the end's own direction (within 20°)
    (c[0] * dir[0] + c[1] * dir[1] + c[2] * dir[2] >= 20f64.to_radians().cos() * norm3(dir)).then_some(c)
}

/// Length of the straight stretch before a cable end: how far back along the chord line `c` (unit,
/// pointing out of the end) the centreline stays within [`STRAIGHT_TOLERANCE`] of that line.
fn straight_before_end(centerline: &[[f64; 3]], end: usize, c: [f64; 3]) -> f64 {
    let pts = from_end(centerline, end);
    let Some(&p0) = pts.first() else {
        return 0.0;
    };
    let mut back = 0.0;
    for q in &pts[1..] {
        let v = [q[0] - p0[0], q[1] - p0[1], q[2] - p0[2]];
        let along = v[0] * c[0] + v[1] * c[1] + v[2] * c[2];
        let off = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - along * along)
            .max(0.0)
            .sqrt();
        if off > STRAIGHT_TOLERANCE {
            break;
        }
        back = f64::max(back, -along);
    }
    back
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Where a cable end meets the wall: the end itself when it is near the outline (or attributed to
/// a wall by the pipeline and no wall is within reach of its continuation), else the continuation's
/// crossing with the outline within [`PORT_MAX_EXTRAPOLATION`]. None: not a port. With the
/// position, the length of the cable's continuation to it that the scan did not see (the
/// pipeline's own extension to the wall plus this continuation).
fn port_position(
    contour: &[[f64; 2]],
    centerline: &[[f64; 3]],
    end: usize,
    e: &crate::pipeline::types::CableEnd,
) -> Option<([f64; 3], f64)> {
    let p = e.point;
    let seen_unseen = if e.unseen.is_finite() {
        e.unseen.max(0.0)
    } else {
        0.0
    };
    if boundary_distance(contour, [p[0], p[1]]) <= PORT_MAX_WALL_DISTANCE {
        return Some((p, seen_unseen));
    }
    let extrapolated = point_in_polygon(contour, [p[0], p[1]])
        .then(|| end_chord(centerline, end, e.direction))
        .flatten()
        .and_then(|d| {
            let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if h < 0.5 {
                return None; // mostly vertical: not heading for a wall
            }
            let t = ray_to_boundary(contour, [p[0], p[1]], [d[0] / h, d[1] / h])?;
            let reach = (EXTRAPOLATION_PER_STRAIGHT * straight_before_end(centerline, end, d))
                .clamp(PORT_EXTRAPOLATION, PORT_MAX_EXTRAPOLATION);
            (t <= reach).then(|| {
                let slope = (d[2] / h).clamp(-0.15, 0.15);
                (
                    [p[0] + d[0] / h * t, p[1] + d[1] / h * t, p[2] + slope * t],
                    seen_unseen + t * slope.hypot(1.0),
                )
            })
        });
    extrapolated.or(e.wall.map(|_| (p, seen_unseen)))
}
const NECK_SEGMENTS: usize = 32;

fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let a = p[i];
            let b = p[(i + 1) % n];
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Distance from `q` to the closed polygon boundary `poly`.
pub fn boundary_distance(poly: &[[f64; 2]], q: [f64; 2]) -> f64 {
    let n = poly.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        best = best.min(seg_dist(poly[i], poly[(i + 1) % n], q));
    }
    best
}

pub fn seg_dist(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = [a[0] + t * d[0] - q[0], a[1] + t * d[1] - q[1]];
    (p[0] * p[0] + p[1] * p[1]).sqrt()
}

/// Even-odd point in polygon.
pub fn point_in_polygon(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Distance from `q` to the polygon area (0 inside).
pub fn polygon_distance(poly: &[[f64; 2]], q: [f64; 2]) -> f64 {
    if point_in_polygon(poly, q) {
        0.0
    } else {
        boundary_distance(poly, q)
    }
}

pub fn centroid(poly: &[[f64; 2]]) -> [f64; 2] {
    let a = signed_area(poly);
    let n = poly.len();
    if a.abs() < 1e-12 {
        let s = poly.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        return [s[0] / n.max(1) as f64, s[1] / n.max(1) as f64];
    }
    // Relative to the first vertex for precision with large coordinates.
    let o = poly[0];
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..n {
        let p = [poly[i][0] - o[0], poly[i][1] - o[1]];
        let q = [poly[(i + 1) % n][0] - o[0], poly[(i + 1) % n][1] - o[1]];
        let c = p[0] * q[1] - q[0] * p[1];
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    [o[0] + cx / (6.0 * a), o[1] + cy / (6.0 * a)]
}

/// The closed chamber solid in the scan frame: floor (facing down), ceiling with the neck
/// opening, walls, and the neck shaft with its top — all faces outward.
fn shell_faces(
    contour: &[[f64; 2]],
    floor: f64,
    ceil: f64,
    neck: Option<&crate::types::Neck>,
) -> Vec<Vec<Ring>> {
    let n = contour.len();
    let mut faces = Vec::with_capacity(n + NECK_SEGMENTS + 3);
    // floor: reversed (clockwise seen from above = normal down)
    let floor_ring: Vec<[f64; 3]> = contour.iter().rev().map(|p| [p[0], p[1], floor]).collect();
    faces.push(vec![closed(&floor_ring)]);
    let ceil_ring: Vec<[f64; 3]> = contour.iter().map(|p| [p[0], p[1], ceil]).collect();
    let neck_ring: Option<Vec<[f64; 2]>> = neck.and_then(|nk| {
        let ring: Vec<[f64; 2]> = (0..NECK_SEGMENTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / NECK_SEGMENTS as f64;
                [
                    nk.center[0] + nk.radius * a.cos(),
                    nk.center[1] + nk.radius * a.sin(),
                ]
            })
            .collect();
        let fits = nk.radius > 0.0
            && nk.top_z > ceil
            && ring
                .iter()
                .all(|p| point_in_polygon(contour, *p) && boundary_distance(contour, *p) > 1e-3);
        fits.then_some(ring)
    });
    match (&neck_ring, neck) {
        (Some(ring), Some(nk)) => {
            // ceiling with the opening as a hole (clockwise)
            let hole: Vec<[f64; 3]> = ring.iter().rev().map(|p| [p[0], p[1], ceil]).collect();
            faces.push(vec![closed(&ceil_ring), closed(&hole)]);
            for k in 0..NECK_SEGMENTS {
                let a = ring[k];
                let b = ring[(k + 1) % NECK_SEGMENTS];
                faces.push(vec![closed(&[
                    [a[0], a[1], ceil],
                    [b[0], b[1], ceil],
                    [b[0], b[1], nk.top_z],
                    [a[0], a[1], nk.top_z],
                ])]);
            }
            let top: Vec<[f64; 3]> = ring.iter().map(|p| [p[0], p[1], nk.top_z]).collect();
            faces.push(vec![closed(&top)]);
        }
        _ => faces.push(vec![closed(&ceil_ring)]),
    }
    for i in 0..n {
        let a = contour[i];
        let b = contour[(i + 1) % n];
        faces.push(vec![closed(&[
            [a[0], a[1], floor],
            [b[0], b[1], floor],
            [b[0], b[1], ceil],
            [a[0], a[1], ceil],
        ])]);
    }
    faces
}

/// Builds the georeferenced records of one well.
pub fn georeference(input: &WellInput) -> Result<WellRecord> {
    let r = &input.reconstruction;
    let ch = &r.chamber;
    let bad = |m: String| {
        Error::Invalid(format!(
            "well {}: reconstruction of {}: {m}",
            input.id, r.source.path
        ))
    };
    if ch.contour.len() < 3 {
        return Err(bad(format!(
            "floor contour has {} points, at least 3 are needed",
            ch.contour.len()
        )));
    }
    if ch.ceiling_z.is_nan() || ch.floor_z.is_nan() || ch.ceiling_z <= ch.floor_z {
        return Err(bad(format!(
            "ceiling z {} is not above floor z {}",
            ch.ceiling_z, ch.floor_z
        )));
    }
    if ch.contour.iter().flatten().any(|v| !v.is_finite()) {
        return Err(bad("floor contour has non-finite coordinates".into()));
    }
    let t = &input.georef.transform;
    let mut contour = ch.contour.clone();
    if signed_area(&contour) < 0.0 {
        contour.reverse();
    }
    let c_scan = centroid(&contour);
    let footprint: Vec<[f64; 2]> = contour.iter().map(|p| t.apply_plan(*p, ch.floor_z)).collect();
    let floor_elevation = t.apply_point([c_scan[0], c_scan[1], ch.floor_z])[2];
    let ceiling_elevation = t.apply_point([c_scan[0], c_scan[1], ch.ceiling_z])[2];
    let s = t.scale;
    let area = signed_area(&contour) * s * s;
    let perimeter: f64 = (0..contour.len())
        .map(|i| {
            let a = contour[i];
            let b = contour[(i + 1) % contour.len()];
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
        })
        .sum::<f64>()
        * s;
    let neck = ch.neck.as_ref().map(|nk| {
        let c = t.apply_point([nk.center[0], nk.center[1], ch.ceiling_z]);
        NeckAsset {
            center: [c[0], c[1]],
            radius: nk.radius * s,
            top_elevation: t.apply_point([nk.center[0], nk.center[1], nk.top_z])[2],
        }
    });
    let shell: Vec<Vec<Ring>> = shell_faces(&contour, ch.floor_z, ch.ceiling_z, ch.neck.as_ref())
        .into_iter()
        .map(|face| {
            face.into_iter()
                .map(|ring| ring.into_iter().map(|p| t.apply_point(p)).collect())
                .collect()
        })
        .collect();
    let mut volume = area * (ceiling_elevation - floor_elevation);
    if let Some(nk) = &neck {
        volume +=
            std::f64::consts::PI * nk.radius * nk.radius * (nk.top_elevation - ceiling_elevation).max(0.0);
    }
    let mut quality = BTreeMap::new();
    quality.insert("points".to_string(), r.source.points as f64);
    quality.insert("perimeter".to_string(), perimeter);
    quality.insert("cables".to_string(), r.cables.len() as f64);
    quality.insert("alpha_boundary_check".to_string(), ch.alpha.boundary_check);
    quality.insert(
        "reconstruction_ms".to_string(),
        r.stages.iter().map(|s| s.ms).sum(),
    );
    if let Some(rms) = input.georef.rms {
        quality.insert("georef_rms".to_string(), rms);
    }
    quality.insert("georef_tilt_deg".to_string(), t.tilt_deg());
    let well = WellAsset {
        id: input.id.clone(),
        kind: ch.kind,
        footprint,
        floor_elevation,
        ceiling_elevation,
        height: ceiling_elevation - floor_elevation,
        area,
        neck,
        wall_thickness: ch.wall_thickness.map(|w| w * s),
        surveyed: input.surveyed.clone(),
        source_file: input.source_file.clone(),
        source_sha256: r.source.sha256.clone(),
        alpha: ch.alpha.chosen,
        quality,
        attrs: input.attrs.clone(),
    };
    let mut cables = Vec::new();
    let mut ports = Vec::new();
    let mut port_ends = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for c in &r.cables {
        if !seen.insert(c.id.clone()) {
            return Err(bad(format!("cable id `{}` appears twice", c.id)));
        }
        if c.centerline.len() < 2 || c.centerline.iter().flatten().any(|v| !v.is_finite()) {
            return Err(bad(format!("cable `{}` has an unusable centreline", c.id)));
        }
        let cid = format!("{}/{}", input.id, c.id);
        cables.push(CableAsset {
            id: cid.clone(),
            well_id: input.id.clone(),
            radius: c.radius * s,
            length: c.length * s,
            centerline: c.centerline.iter().map(|p| t.apply_point(*p)).collect(),
            run_id: None,
        });
        for (k, e) in c.ends.iter().enumerate() {
            let dn = (e.direction[0].powi(2) + e.direction[1].powi(2) + e.direction[2].powi(2)).sqrt();
            if dn.is_nan() || dn <= 0.0 || !dn.is_finite() || e.point.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let Some((position, unseen)) = port_position(&contour, &c.centerline, k, e) else {
                continue;
            };
            ports.push(PortAsset {
                id: format!(
                    "{cid}:{}",
                    if k == 0 {
                        "a".to_string()
                    } else if k == 1 {
                        "b".to_string()
                    } else {
                        k.to_string()
                    }
                ),
                well_id: input.id.clone(),
                cable_id: cid.clone(),
                position: t.apply_point(position),
                direction: t.apply_direction(e.direction),
                radius: c.radius * s,
                unseen: unseen * s,
            });
            port_ends.push((k, e.wall));
        }
    }
    Ok(WellRecord {
        well,
        perimeter,
        shell,
        volume,
        cables,
        port_ends,
        ports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::types::CableEnd;

    /// One arm of a well, 1.4 m wide, its end walls at y = ±4 (CCW).
    const ARM: [[f64; 2]; 4] = [[-0.7, -4.0], [0.7, -4.0], [0.7, 4.0], [-0.7, 4.0]];

    /// A centreline along +y at x = 0.2 from y0 to y1, after `lead` m coming in along +x.
    fn cable(lead: f64, y0: f64, y1: f64) -> Vec<[f64; 3]> {
        let mut c: Vec<[f64; 3]> = (0..=(lead / 0.05).round() as usize)
            .map(|i| [0.2 - lead + i as f64 * 0.05, y0, -0.5])
            .collect();
        let n = ((y1 - y0) / 0.05).round() as usize;
        c.extend((1..=n).map(|i| [0.2, y0 + i as f64 * 0.05, -0.5]));
        c
    }

    fn b_end(c: &[[f64; 3]]) -> CableEnd {
        CableEnd {
            point: *c.last().unwrap(),
            wall: None,
            direction: [0.0, 1.0, 0.0],
            unseen: 0.0,
        }
    }

    #[test]
    fn a_long_straight_cable_is_continued_to_its_far_wall() {
        // 3 m short of the wall after 3 m of straight cable: continued, the 3 m unseen
        let c = cable(0.0, -2.0, 1.0);
        let (p, unseen) = port_position(&ARM, &c, 1, &b_end(&c)).unwrap();
        assert!((p[0] - 0.2).abs() < 1e-9 && (p[1] - 4.0).abs() < 1e-9 && (p[2] + 0.5).abs() < 1e-9);
        assert!((unseen - 3.0).abs() < 1e-9, "{unseen}");
        // beyond the longest continuation: no port
        let c = cable(0.0, -3.9, 0.4);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_none());
    }

    #[test]
    fn a_short_straight_piece_after_a_bend_is_continued_only_the_usual_reach() {
        // 0.7 m straight after a bend: 2.4 m to the wall is within the usual reach ...
        let c = cable(0.8, 0.9, 1.6);
        let (p, unseen) = port_position(&ARM, &c, 1, &b_end(&c)).unwrap();
        assert!((p[1] - 4.0).abs() < 1e-9 && (unseen - 2.4).abs() < 1e-9);
        // ... 3 m is not (it would need 1 m of straight cable seen)
        let c = cable(0.8, 0.3, 1.0);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_none());
        // the same 3 m after 1.2 m of straight cable is
        let c = cable(0.8, -0.2, 1.0);
        assert!(port_position(&ARM, &c, 1, &b_end(&c)).is_some());
    }
}
