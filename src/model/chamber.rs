//! The chamber solid: the floor outline extruded from the floor to the ceiling, with the neck shaft
//! standing on the ceiling over its opening, as one closed, outward-oriented solid.

use super::polygon::{boundary_distance, clean_ring, contains, is_simple, triangulate_with_holes};
use super::{Mesh, PolySolid};
use crate::db::assets::NeckAsset;
use crate::error::{Error, Result};

/// How the chamber solid is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberOptions {
    /// Segments of the neck circle.
    pub neck_segments: usize,
    /// Outline vertices closer than this (metres) are merged (1 mm: below what a scan resolves, and
    /// above the 0.1 mm resolution of the CityGML coordinates).
    pub tolerance: f64,
}

impl Default for ChamberOptions {
    fn default() -> Self {
        ChamberOptions {
            neck_segments: 32,
            tolerance: 1e-3,
        }
    }
}

/// The chamber's outline as it goes into the solid (cleaned, counter-clockwise) and the neck circle.
#[derive(Debug, Clone, PartialEq)]
pub struct ChamberShape {
    pub outline: Vec<[f64; 2]>,
    pub floor: f64,
    pub ceiling: f64,
    /// Neck circle polygon (counter-clockwise) and its top elevation.
    pub neck: Option<(Vec<[f64; 2]>, f64)>,
}

/// Checks and cleans the inputs of a chamber solid. `what` names the asset in errors.
pub fn chamber_shape(
    what: &str,
    footprint: &[[f64; 2]],
    floor: f64,
    ceiling: f64,
    neck: Option<&NeckAsset>,
    opts: &ChamberOptions,
) -> Result<ChamberShape> {
    if !(floor.is_finite() && ceiling.is_finite()) {
        return Err(Error::Invalid(format!(
            "{what}: floor/ceiling elevation is not a finite number"
        )));
    }
    if ceiling - floor <= opts.tolerance {
        return Err(Error::Invalid(format!(
            "{what}: ceiling elevation {ceiling} is not above the floor elevation {floor}"
        )));
    }
    let outline = clean_ring(footprint, opts.tolerance).ok_or_else(|| {
        Error::Invalid(format!(
            "{what}: footprint has fewer than 3 distinct vertices, no area, or non-finite coordinates"
        ))
    })?;
    if !is_simple(&outline) {
        return Err(Error::Invalid(format!(
            "{what}: footprint outline intersects itself"
        )));
    }
    let neck = match neck {
        None => None,
        Some(n) => {
            if !(n.radius.is_finite() && n.radius > opts.tolerance) {
                return Err(Error::Invalid(format!(
                    "{what}: neck radius {} is not positive",
                    n.radius
                )));
            }
            if !(n.top_elevation.is_finite() && n.top_elevation > ceiling + opts.tolerance) {
                return Err(Error::Invalid(format!(
                    "{what}: neck top elevation {} is not above the ceiling {ceiling}",
                    n.top_elevation
                )));
            }
            if !contains(&outline, n.center)
                || boundary_distance(&outline, n.center) <= n.radius + opts.tolerance * 10.0
            {
                return Err(Error::Invalid(format!(
                    "{what}: neck (centre {:.3}, {:.3}, radius {:.3}) does not lie inside the footprint",
                    n.center[0], n.center[1], n.radius
                )));
            }
            let k = opts.neck_segments.max(8);
            let circle: Vec<[f64; 2]> = (0..k)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / k as f64;
                    [n.center[0] + n.radius * a.cos(), n.center[1] + n.radius * a.sin()]
                })
                .collect();
            Some((circle, n.top_elevation))
        }
    };
    Ok(ChamberShape {
        outline,
        floor,
        ceiling,
        neck,
    })
}

impl ChamberShape {
    /// Volume of the exact solid (outline prism plus neck polygon prism).
    pub fn volume(&self) -> f64 {
        let mut v = super::polygon::signed_area(&self.outline) * (self.ceiling - self.floor);
        if let Some((c, top)) = &self.neck {
            v += super::polygon::signed_area(c) * (top - self.ceiling);
        }
        v
    }

    /// The solid with planar faces: floor, walls, ceiling (triangulated around the neck opening
    /// when there is a neck), neck walls and neck top.
    pub fn solid(&self) -> Result<PolySolid> {
        let n = self.outline.len();
        let mut s = PolySolid::default();
        for p in &self.outline {
            s.vertices.push([p[0], p[1], self.floor]);
        }
        for p in &self.outline {
            s.vertices.push([p[0], p[1], self.ceiling]);
        }
        let (b, t) = (0u32, n as u32);
        // floor, seen from below: clockwise in plan
        s.faces.push((0..n as u32).rev().map(|i| b + i).collect());
        // walls
        for i in 0..n as u32 {
            let j = (i + 1) % n as u32;
            s.faces.push(vec![b + i, b + j, t + j, t + i]);
        }
        match &self.neck {
            None => s.faces.push((0..n as u32).map(|i| t + i).collect()),
            Some((circle, top)) => {
                let k = circle.len() as u32;
                let c0 = s.vertices.len() as u32;
                for p in circle {
                    s.vertices.push([p[0], p[1], self.ceiling]);
                }
                let d0 = s.vertices.len() as u32;
                for p in circle {
                    s.vertices.push([p[0], p[1], *top]);
                }
                // ceiling with the opening: indices into outline ++ circle
                let tris = triangulate_with_holes(&self.outline, std::slice::from_ref(circle))?;
                for tr in tris {
                    let map = |i: usize| -> u32 {
                        if i < n {
                            t + i as u32
                        } else {
                            c0 + (i - n) as u32
                        }
                    };
                    s.faces.push(vec![map(tr[0]), map(tr[1]), map(tr[2])]);
                }
                for i in 0..k {
                    let j = (i + 1) % k;
                    s.faces.push(vec![c0 + i, c0 + j, d0 + j, d0 + i]);
                }
                s.faces.push((0..k).map(|i| d0 + i).collect());
            }
        }
        Ok(s)
    }

    /// The solid, triangulated.
    pub fn mesh(&self) -> Result<Mesh> {
        self.solid()?.to_mesh()
    }
}

/// Builds the chamber solid of a well directly from its asset fields.
pub fn chamber_solid(
    what: &str,
    footprint: &[[f64; 2]],
    floor: f64,
    ceiling: f64,
    neck: Option<&NeckAsset>,
    opts: &ChamberOptions,
) -> Result<PolySolid> {
    chamber_shape(what, footprint, floor, ceiling, neck, opts)?.solid()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tee() -> Vec<[f64; 2]> {
        vec![
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [2.0, 1.0],
            [2.0, 2.5],
            [1.0, 2.5],
            [1.0, 1.0],
            [0.0, 1.0],
        ]
    }

    #[test]
    fn tee_with_neck_is_closed_with_exact_volume() {
        let neck = NeckAsset {
            center: [1.5, 0.5],
            radius: 0.3,
            top_elevation: 3.0,
        };
        let sh = chamber_shape("t", &tee(), 0.0, 2.0, Some(&neck), &ChamberOptions::default()).unwrap();
        let s = sh.solid().unwrap();
        let m = s.to_mesh().unwrap();
        assert!(m.is_closed());
        let v = m.volume();
        assert!((v - sh.volume()).abs() < 1e-9, "{v} vs {}", sh.volume());
        let circle = 0.5 * 32.0 * 0.09 * (std::f64::consts::TAU / 32.0).sin();
        assert!((v - (4.5 * 2.0 + circle)).abs() < 1e-9);
        for f in 0..s.faces.len() {
            assert!(s.face_planarity(f) < 1e-9);
        }
    }

    #[test]
    fn clockwise_and_far_from_origin_still_outward() {
        let mut fp: Vec<[f64; 2]> = tee()
            .iter()
            .map(|p| [p[0] + 500_000.0, p[1] + 3_400_000.0])
            .collect();
        fp.reverse();
        let s = chamber_solid("t", &fp, 20.0, 22.0, None, &ChamberOptions::default()).unwrap();
        let m = s.to_mesh().unwrap();
        assert!(m.is_closed());
        assert!((m.volume() - 9.0).abs() < 1e-6);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let o = ChamberOptions::default();
        assert!(chamber_solid("w", &tee(), 2.0, 1.0, None, &o).is_err());
        assert!(chamber_solid("w", &tee()[..2], 0.0, 1.0, None, &o).is_err());
        let out = NeckAsset {
            center: [2.9, 0.5],
            radius: 0.3,
            top_elevation: 3.0,
        };
        let e = chamber_solid("W-9", &tee(), 0.0, 2.0, Some(&out), &o).unwrap_err();
        assert!(e.to_string().contains("W-9"));
    }
}
