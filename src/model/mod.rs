//! Meshes and solids of the assets: the chamber as a closed, outward-oriented solid built from its
//! floor outline, floor and ceiling elevations and the neck shaft, and cable tubes swept along their
//! centrelines. Everything is f64 and in whatever frame the caller gives (map or local).
//!
//! A [`PolySolid`] keeps planar polygonal faces (what CityGML wants: one ring per wall); a [`Mesh`]
//! is its triangulation (what glTF and tessellated IFC want). Both come with the checks the
//! validators apply: closedness (every edge used once in each direction) and a positive signed
//! volume (normals point outwards).

pub mod chamber;
pub mod polygon;
pub mod tube;

pub use chamber::{chamber_solid, chamber_structure, ChamberOptions, Structure};
pub use tube::{tube_mesh, TubeOptions};

use std::collections::HashMap;

/// A triangle mesh: positions and counter-clockwise (seen from outside) triangles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// A solid bounded by planar polygons; each face lists vertex indices counter-clockwise seen from
/// outside, without repeating the first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolySolid {
    pub vertices: Vec<[f64; 3]>,
    pub faces: Vec<Vec<u32>>,
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    if n > 1e-300 && n.is_finite() {
        Some([a[0] / n, a[1] / n, a[2] / n])
    } else {
        None
    }
}

impl Mesh {
    /// Signed volume (divergence theorem); positive for a closed mesh with outward normals.
    pub fn volume(&self) -> f64 {
        // Relative to the first vertex, so map-sized coordinates do not cost precision.
        let o = match self.positions.first() {
            Some(p) => *p,
            None => return 0.0,
        };
        let mut v = 0.0;
        for t in &self.triangles {
            let a = sub(self.positions[t[0] as usize], o);
            let b = sub(self.positions[t[1] as usize], o);
            let c = sub(self.positions[t[2] as usize], o);
            v += dot(a, cross(b, c));
        }
        v / 6.0
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let a = self.positions[t[0] as usize];
                let b = self.positions[t[1] as usize];
                let c = self.positions[t[2] as usize];
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// True when every directed edge is used exactly once and its reverse exactly once: a closed,
    /// consistently oriented (2-manifold at edges) surface.
    pub fn is_closed(&self) -> bool {
        let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                let e = (t[k], t[(k + 1) % 3]);
                if e.0 == e.1 {
                    return false;
                }
                *edges.entry(e).or_insert(0) += 1;
            }
        }
        edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
    }

    /// Unit normal of each triangle (zero for degenerate ones).
    pub fn face_normals(&self) -> Vec<[f64; 3]> {
        self.triangles
            .iter()
            .map(|t| {
                let a = self.positions[t[0] as usize];
                let b = self.positions[t[1] as usize];
                let c = self.positions[t[2] as usize];
                normalize(cross(sub(b, a), sub(c, a))).unwrap_or([0.0, 0.0, 0.0])
            })
            .collect()
    }

    /// Area-weighted unit vertex normals (for smooth shading of tubes). Vertices only used by
    /// degenerate triangles get +Z.
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut acc = vec![[0.0f64; 3]; self.positions.len()];
        for t in &self.triangles {
            let a = self.positions[t[0] as usize];
            let b = self.positions[t[1] as usize];
            let c = self.positions[t[2] as usize];
            let n = cross(sub(b, a), sub(c, a));
            for &i in t {
                let s = &mut acc[i as usize];
                s[0] += n[0];
                s[1] += n[1];
                s[2] += n[2];
            }
        }
        acc.into_iter()
            .map(|n| normalize(n).unwrap_or([0.0, 0.0, 1.0]))
            .collect()
    }

    /// A copy whose triangles do not share vertices, so each carries its own flat normal.
    /// Returns the new mesh and one normal per new vertex.
    pub fn flat_shaded(&self) -> (Mesh, Vec<[f64; 3]>) {
        let fnorm = self.face_normals();
        let mut m = Mesh {
            positions: Vec::with_capacity(self.triangles.len() * 3),
            triangles: Vec::with_capacity(self.triangles.len()),
        };
        let mut normals = Vec::with_capacity(self.triangles.len() * 3);
        for (t, n) in self.triangles.iter().zip(&fnorm) {
            let base = m.positions.len() as u32;
            for &i in t {
                m.positions.push(self.positions[i as usize]);
                normals.push(*n);
            }
            m.triangles.push([base, base + 1, base + 2]);
        }
        (m, normals)
    }

    /// The same surface seen from the other side (reversed triangles).
    pub fn flipped(&self) -> Mesh {
        Mesh {
            positions: self.positions.clone(),
            triangles: self.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        }
    }

    /// Axis-aligned bounds (min, max); `None` for an empty mesh.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut it = self.positions.iter();
        let first = *it.next()?;
        let (mut lo, mut hi) = (first, first);
        for p in it {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }

    /// Appends another mesh (indices shifted).
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }
}

impl PolySolid {
    /// Triangulates every face (ear clipping in the face's plane) into one mesh over the same
    /// vertices.
    pub fn to_mesh(&self) -> crate::Result<Mesh> {
        let mut triangles = Vec::new();
        for f in &self.faces {
            if f.len() == 3 {
                triangles.push([f[0], f[1], f[2]]);
                continue;
            }
            let pts: Vec<[f64; 3]> = f.iter().map(|&i| self.vertices[i as usize]).collect();
            if is_convex(&pts) {
                // fan from the first vertex: exact for convex planar polygons, and cheap
                for k in 1..f.len() - 1 {
                    triangles.push([f[0], f[k], f[k + 1]]);
                }
                continue;
            }
            for t in polygon::triangulate_planar(&pts)? {
                triangles.push([f[t[0]], f[t[1]], f[t[2]]]);
            }
        }
        Ok(Mesh {
            positions: self.vertices.clone(),
            triangles,
        })
    }

    /// Newell normal (not normalised) of a face: robust for any planar polygon.
    pub fn face_normal(&self, face: usize) -> [f64; 3] {
        newell(
            &self.faces[face]
                .iter()
                .map(|&i| self.vertices[i as usize])
                .collect::<Vec<_>>(),
        )
    }

    /// Largest distance of a face's vertex from the face's best plane (through the centroid with
    /// the Newell normal).
    pub fn face_planarity(&self, face: usize) -> f64 {
        let pts: Vec<[f64; 3]> = self.faces[face]
            .iter()
            .map(|&i| self.vertices[i as usize])
            .collect();
        let n = match normalize(newell(&pts)) {
            Some(n) => n,
            None => return f64::INFINITY,
        };
        let c = centroid(&pts);
        pts.iter().map(|p| dot(sub(*p, c), n).abs()).fold(0.0, f64::max)
    }
}

/// True when a planar polygon turns the same way at every vertex (strictly convex, no collinear
/// vertices), judged against its Newell normal.
pub(crate) fn is_convex(pts: &[[f64; 3]]) -> bool {
    let n = newell(pts);
    let m = pts.len();
    if m < 3 {
        return false;
    }
    let scale = dot(n, n).sqrt();
    (0..m).all(|i| {
        let a = pts[i];
        let b = pts[(i + 1) % m];
        let c = pts[(i + 2) % m];
        dot(cross(sub(b, a), sub(c, b)), n) > 1e-12 * scale.max(1e-300)
    })
}

/// Newell's polygon normal: twice the area vector.
pub(crate) fn newell(pts: &[[f64; 3]]) -> [f64; 3] {
    let c = centroid(pts);
    let mut n = [0.0; 3];
    for i in 0..pts.len() {
        let a = sub(pts[i], c);
        let b = sub(pts[(i + 1) % pts.len()], c);
        let x = cross(a, b);
        n[0] += x[0];
        n[1] += x[1];
        n[2] += x[2];
    }
    n
}

pub(crate) fn centroid(pts: &[[f64; 3]]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in pts {
        c[0] += p[0];
        c[1] += p[1];
        c[2] += p[2];
    }
    let n = pts.len().max(1) as f64;
    [c[0] / n, c[1] / n, c[2] / n]
}
