//! The chamber solid: the floor outline extruded from the floor to the ceiling, with the neck shaft
//! standing on the ceiling over its opening, as one closed, outward-oriented solid.

use super::polygon::{
    boundary_distance, clean_ring, contains, is_simple, signed_distance, triangulate_with_holes,
};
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

/// The chamber's concrete structure when its wall thickness is known (a scan from inside sees
/// only the inner faces, so the thickness comes from the user or the utility's records): walls
/// between the outline and the outline offset outward by the thickness, a floor slab under the
/// whole outer outline, a roof slab over it with the neck opening, and the neck shaft as a tube
/// of the same wall thickness from the roof slab to the neck top.
#[derive(Debug, Clone, PartialEq)]
pub struct Structure {
    /// Wall (and floor slab) thickness, metres.
    pub thickness: f64,
    /// The outline offset outward by `thickness` (mitred corners), counter-clockwise.
    pub outer: Vec<[f64; 2]>,
    /// Roof slab thickness: `thickness`, or less where the neck top is closer than that above the
    /// ceiling.
    pub roof: f64,
    /// The neck as centre, inner radius and top elevation.
    pub neck: Option<([f64; 2], f64, f64)>,
}

impl Structure {
    /// Length of the neck shaft above the roof slab (0 without a neck or when the slab reaches
    /// the neck top).
    pub fn shaft_length(&self, shape: &ChamberShape) -> f64 {
        match self.neck {
            Some((_, _, top)) => (top - shape.ceiling - self.roof).max(0.0),
            None => 0.0,
        }
    }

    /// Exact volume of the structure (walls, slabs, shaft), with true circles for the neck.
    pub fn volume(&self, shape: &ChamberShape) -> f64 {
        use std::f64::consts::PI;
        let a_out = super::polygon::signed_area(&self.outer);
        let a_in = super::polygon::signed_area(&shape.outline);
        let t = self.thickness;
        let mut v = (a_out - a_in) * (shape.ceiling - shape.floor) + a_out * t;
        match self.neck {
            Some((_, r, _)) => {
                v += (a_out - PI * r * r) * self.roof;
                v += PI * ((r + t).powi(2) - r * r) * self.shaft_length(shape);
            }
            None => v += a_out * self.roof,
        }
        v
    }
}

impl Structure {
    /// The structure as one closed, outward-oriented solid with planar faces (circles as
    /// `shape`'s neck polygon and a concentric one `thickness` wider).
    pub fn solid(&self, shape: &ChamberShape) -> Result<PolySolid> {
        let mut s = PolySolid::default();
        let z_bottom = shape.floor - self.thickness;
        let z_roof = shape.ceiling + self.roof;
        // a ring of vertices at height z; returns the index of its first vertex
        let ring = |s: &mut PolySolid, pts: &[[f64; 2]], z: f64| -> u32 {
            let i0 = s.vertices.len() as u32;
            s.vertices.extend(pts.iter().map(|p| [p[0], p[1], z]));
            i0
        };
        // side faces between two copies of a ring; `outward` when the solid lies inside the ring
        let sides = |s: &mut PolySolid, n: u32, lo: u32, hi: u32, outward: bool| {
            for i in 0..n {
                let j = (i + 1) % n;
                if outward {
                    s.faces.push(vec![lo + i, lo + j, hi + j, hi + i]);
                } else {
                    s.faces.push(vec![lo + i, hi + i, hi + j, lo + j]);
                }
            }
        };
        // a horizontal face: `outer` ring with an optional hole ring, facing up or down
        let cap =
            |s: &mut PolySolid, outer: (&[[f64; 2]], u32), hole: Option<(&[[f64; 2]], u32)>, up: bool| {
                let holes: Vec<Vec<[f64; 2]>> = hole.iter().map(|h| h.0.to_vec()).collect();
                let n = outer.0.len();
                let tris = triangulate_with_holes(outer.0, &holes)?;
                for tr in tris {
                    let m = |i: usize| -> u32 {
                        if i < n {
                            outer.1 + i as u32
                        } else {
                            hole.map(|h| h.1).unwrap_or(0) + (i - n) as u32
                        }
                    };
                    if up {
                        s.faces.push(vec![m(tr[0]), m(tr[1]), m(tr[2])]);
                    } else {
                        s.faces.push(vec![m(tr[0]), m(tr[2]), m(tr[1])]);
                    }
                }
                Ok::<(), Error>(())
            };
        let (no, ni) = (self.outer.len() as u32, shape.outline.len() as u32);
        let ob = ring(&mut s, &self.outer, z_bottom);
        let ot = ring(&mut s, &self.outer, z_roof);
        let ib = ring(&mut s, &shape.outline, shape.floor);
        let it = ring(&mut s, &shape.outline, shape.ceiling);
        s.faces.push((0..no).rev().map(|i| ob + i).collect());
        sides(&mut s, no, ob, ot, true);
        s.faces.push((0..ni).map(|i| ib + i).collect());
        sides(&mut s, ni, ib, it, false);
        match (&shape.neck, self.neck) {
            (Some((bore, top)), Some((c, r, _))) => {
                let k = bore.len() as u32;
                let scale = (r + self.thickness) / r;
                let shaft: Vec<[f64; 2]> = bore
                    .iter()
                    .map(|p| [c[0] + (p[0] - c[0]) * scale, c[1] + (p[1] - c[1]) * scale])
                    .collect();
                let bc = ring(&mut s, bore, shape.ceiling);
                let bt = ring(&mut s, bore, *top);
                cap(&mut s, (&shape.outline, it), Some((bore, bc)), false)?;
                sides(&mut s, k, bc, bt, false);
                if self.shaft_length(shape) > 1e-9 {
                    let sr = ring(&mut s, &shaft, z_roof);
                    let st = ring(&mut s, &shaft, *top);
                    cap(&mut s, (&self.outer, ot), Some((&shaft, sr)), true)?;
                    sides(&mut s, k, sr, st, true);
                    cap(&mut s, (&shaft, st), Some((bore, bt)), true)?;
                } else {
                    cap(&mut s, (&self.outer, ot), Some((bore, bt)), true)?;
                }
            }
            _ => {
                s.faces.push((0..ni).rev().map(|i| it + i).collect());
                s.faces.push((0..no).map(|i| ot + i).collect());
            }
        }
        Ok(s)
    }
}

/// The structure of a chamber whose walls are `thickness` thick; `neck` is the same neck that
/// built `shape`. `what` names the asset in errors.
pub fn chamber_structure(
    what: &str,
    shape: &ChamberShape,
    thickness: f64,
    neck: Option<&NeckAsset>,
) -> Result<Structure> {
    use geo::{Buffer, Coord, LineString, Polygon};
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(Error::Invalid(format!(
            "{what}: wall thickness {thickness} is not a positive length"
        )));
    }
    // Offset in coordinates relative to the outline's first vertex: the overlay engine snaps to a
    // grid over the coordinate range, which must not be the range of a projected CRS.
    let o = shape.outline[0];
    let ring: Vec<Coord<f64>> = shape
        .outline
        .iter()
        .map(|p| Coord {
            x: p[0] - o[0],
            y: p[1] - o[1],
        })
        .collect();
    let poly = Polygon::new(LineString::new(ring), vec![]);
    // Mitred joins keep square corners square; corners sharper than ~20° are bevelled.
    let style = geo::algorithm::buffer::BufferStyle::new(thickness)
        .line_join(geo::algorithm::buffer::LineJoin::Miter(0.35));
    let grown = poly.buffer_with_style(style);
    let best = grown
        .0
        .iter()
        .max_by(|a, b| {
            use geo::Area;
            a.unsigned_area().total_cmp(&b.unsigned_area())
        })
        .ok_or_else(|| {
            Error::Invalid(format!(
                "{what}: the outline cannot be offset by the wall thickness"
            ))
        })?;
    let mut outer: Vec<[f64; 2]> = best
        .exterior()
        .0
        .iter()
        .map(|c| [c.x + o[0], c.y + o[1]])
        .collect();
    if outer.len() > 1 && outer.first() == outer.last() {
        outer.pop();
    }
    let mut outer = clean_ring(&outer, 1e-4).ok_or_else(|| {
        Error::Invalid(format!(
            "{what}: offsetting the outline by the wall thickness failed"
        ))
    })?;
    if super::polygon::signed_area(&outer) < 0.0 {
        outer.reverse();
    }
    if !is_simple(&outer)
        || shape
            .outline
            .iter()
            .any(|p| signed_distance(&outer, *p) < 0.5 * thickness)
    {
        return Err(Error::Invalid(format!(
            "{what}: the outline offset by the wall thickness {thickness} m is not a simple ring around it"
        )));
    }
    let neck = neck.map(|n| (n.center, n.radius, n.top_elevation));
    let roof = match neck {
        Some((_, _, top)) => thickness.min(top - shape.ceiling),
        None => thickness,
    };
    Ok(Structure {
        thickness,
        outer,
        roof,
        neck,
    })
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
    fn structure_of_a_tee_has_the_exact_volume() {
        let neck = NeckAsset {
            center: [1.5, 0.5],
            radius: 0.3,
            top_elevation: 3.0,
        };
        let fp: Vec<[f64; 2]> = tee()
            .iter()
            .map(|p| [p[0] + 500_000.0, p[1] + 3_400_000.0])
            .collect();
        let n = NeckAsset {
            center: [neck.center[0] + 500_000.0, neck.center[1] + 3_400_000.0],
            ..neck
        };
        let sh = chamber_shape("t", &fp, 0.0, 2.0, Some(&n), &ChamberOptions::default()).unwrap();
        let st = chamber_structure("t", &sh, 0.2, Some(&n)).unwrap();
        // the tee grown by 0.2 m with square corners: 3.4 x 1.4 plus the 1.4 x 1.5 stem
        let a_out = super::super::polygon::signed_area(&st.outer);
        assert!((a_out - (3.4 * 1.4 + 1.4 * 1.5)).abs() < 1e-6, "{a_out}");
        assert_eq!(st.outer.len(), 8);
        let pi = std::f64::consts::PI;
        let want = (a_out - 4.5) * 2.0 + a_out * 0.2 + (a_out - pi * 0.09) * 0.2 + pi * (0.25 - 0.09) * 0.8;
        assert!((st.volume(&sh) - want).abs() < 1e-9);
        let m = st.solid(&sh).unwrap().to_mesh().unwrap();
        assert!(m.is_closed());
        // the mesh has 32-gons for the circles: a little less than the exact volume
        let rel = (m.volume() - want) / want;
        assert!((-0.01..0.0).contains(&rel), "{} vs {want}", m.volume());
        let flat = chamber_shape("t", &fp, 0.0, 2.0, None, &ChamberOptions::default()).unwrap();
        let st = chamber_structure("t", &flat, 0.2, None).unwrap();
        let m = st.solid(&flat).unwrap().to_mesh().unwrap();
        assert!(m.is_closed());
        assert!((m.volume() - st.volume(&flat)).abs() < 1e-6);
        assert!(chamber_structure("t", &sh, -1.0, Some(&n)).is_err());
        assert!(chamber_structure("t", &sh, f64::NAN, Some(&n)).is_err());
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
