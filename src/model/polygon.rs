//! Plane polygon helpers: orientation, cleaning, point-in-polygon and triangulation (constrained
//! Delaunay via `spade`, so outlines with fillets and holes triangulate without new vertices).

use crate::error::{Error, Result};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Signed area (positive for counter-clockwise rings). The ring is not closed (no repeated end).
pub fn signed_area(ring: &[[f64; 2]]) -> f64 {
    if ring.len() < 3 {
        return 0.0;
    }
    let o = ring[0];
    let mut a = 0.0;
    for i in 1..ring.len() - 1 {
        let p = [ring[i][0] - o[0], ring[i][1] - o[1]];
        let q = [ring[i + 1][0] - o[0], ring[i + 1][1] - o[1]];
        a += p[0] * q[1] - p[1] * q[0];
    }
    a / 2.0
}

/// Perimeter of a closed ring.
pub fn perimeter(ring: &[[f64; 2]]) -> f64 {
    (0..ring.len())
        .map(|i| {
            let a = ring[i];
            let b = ring[(i + 1) % ring.len()];
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
        })
        .sum()
}

/// Removes a repeated closing vertex and consecutive vertices closer than `tol`, and drops vertices
/// that lie on the straight line between their neighbours (within `tol`), then makes the ring
/// counter-clockwise. Returns `None` when fewer than three vertices or no area remain.
pub fn clean_ring(ring: &[[f64; 2]], tol: f64) -> Option<Vec<[f64; 2]>> {
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) <= tol;
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(ring.len());
    for &p in ring {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        if out.last().is_some_and(|&q| close(p, q)) {
            continue;
        }
        out.push(p);
    }
    while out.len() > 1 && close(out[0], out[out.len() - 1]) {
        out.pop();
    }
    // drop collinear vertices (distance from the chord of the neighbours below tol)
    let mut changed = true;
    while changed && out.len() >= 3 {
        changed = false;
        let n = out.len();
        for i in 0..n {
            let a = out[(i + n - 1) % n];
            let b = out[i];
            let c = out[(i + 1) % n];
            let (dx, dy) = (c[0] - a[0], c[1] - a[1]);
            let len = dx.hypot(dy);
            let dist = if len > 0.0 {
                ((b[0] - a[0]) * dy - (b[1] - a[1]) * dx).abs() / len
            } else {
                0.0
            };
            let t = if len > 0.0 {
                ((b[0] - a[0]) * dx + (b[1] - a[1]) * dy) / (len * len)
            } else {
                0.0
            };
            if dist <= tol * 0.01 && (0.0..=1.0).contains(&t) {
                out.remove(i);
                changed = true;
                break;
            }
        }
    }
    if out.len() < 3 {
        return None;
    }
    let a = signed_area(&out);
    if a.abs() <= tol * tol {
        return None;
    }
    if a < 0.0 {
        out.reverse();
    }
    Some(out)
}

/// Even-odd point-in-polygon test.
pub fn contains(ring: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = ring.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0];
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Distance from `p` to the ring's boundary.
pub fn boundary_distance(ring: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = ring.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = ring[i];
        let b = ring[(i + 1) % n];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + t * dx, a[1] + t * dy];
        best = best.min((p[0] - q[0]).hypot(p[1] - q[1]));
    }
    best
}

/// Distance from `p` to the ring's boundary, positive inside the ring and negative outside.
pub fn signed_distance(ring: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let d = boundary_distance(ring, p);
    if contains(ring, p) {
        d
    } else {
        -d
    }
}

/// True when no two non-adjacent edges of the ring intersect.
pub fn is_simple(ring: &[[f64; 2]]) -> bool {
    let n = ring.len();
    let orient =
        |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        for j in i + 1..n {
            if j == i || (j + 1) % n == i || (i + 1) % n == j {
                continue;
            }
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            let (o1, o2) = (orient(a, b, c), orient(a, b, d));
            let (o3, o4) = (orient(c, d, a), orient(c, d, b));
            if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
                return false;
            }
        }
    }
    true
}

/// Triangulates a polygon with holes. The outer ring is counter-clockwise, holes any orientation;
/// vertex indices refer to the concatenation `outer ++ holes[0] ++ holes[1] ...`. Output triangles
/// are counter-clockwise. Uses only the given vertices (no Steiner points), so every ring edge is
/// a triangle edge.
pub fn triangulate_with_holes(outer: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> Result<Vec<[usize; 3]>> {
    // Work relative to the first vertex: map coordinates would cost the predicates precision.
    let o = *outer
        .first()
        .ok_or_else(|| Error::Invalid("cannot triangulate an empty polygon".into()))?;
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    let rings: Vec<&[[f64; 2]]> = std::iter::once(outer)
        .chain(holes.iter().map(|h| h.as_slice()))
        .collect();
    let mut back: Vec<usize> = Vec::new(); // spade vertex index -> our index
    let mut ours = 0usize;
    let mut ring_handles = Vec::with_capacity(rings.len());
    for ring in &rings {
        let mut hs = Vec::with_capacity(ring.len());
        for p in ring.iter() {
            let h = cdt
                .insert(Point2::new(p[0] - o[0], p[1] - o[1]))
                .map_err(|e| Error::Invalid(format!("cannot triangulate polygon: {e:?}")))?;
            if h.index() >= back.len() {
                back.resize(h.index() + 1, usize::MAX);
            }
            if back[h.index()] != usize::MAX {
                return Err(Error::Invalid(format!(
                    "polygon has a repeated vertex at ({:.4}, {:.4})",
                    p[0], p[1]
                )));
            }
            back[h.index()] = ours;
            ours += 1;
            hs.push(h);
        }
        ring_handles.push(hs);
    }
    for hs in &ring_handles {
        for i in 0..hs.len() {
            let (a, b) = (hs[i], hs[(i + 1) % hs.len()]);
            if !cdt.can_add_constraint(a, b) {
                return Err(Error::Invalid(
                    "polygon outline intersects itself (or a hole crosses it)".into(),
                ));
            }
            cdt.add_constraint(a, b);
        }
    }
    let mut tris = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let pts: Vec<[f64; 2]> = vs
            .iter()
            .map(|v| {
                let p = v.position();
                [p.x + o[0], p.y + o[1]]
            })
            .collect();
        let c = [
            (pts[0][0] + pts[1][0] + pts[2][0]) / 3.0,
            (pts[0][1] + pts[1][1] + pts[2][1]) / 3.0,
        ];
        if !contains(outer, c) || holes.iter().any(|h| contains(h, c)) {
            continue;
        }
        let mut t = [
            back[vs[0].fix().index()],
            back[vs[1].fix().index()],
            back[vs[2].fix().index()],
        ];
        if signed_area(&pts) < 0.0 {
            t.swap(1, 2);
        }
        tris.push(t);
    }
    // Deterministic order independent of spade's internal face numbering.
    tris.sort_unstable();
    Ok(tris)
}

/// Triangulates a planar 3D polygon (simple, any orientation) into triangles with the same
/// orientation as the polygon.
pub fn triangulate_planar(pts: &[[f64; 3]]) -> Result<Vec<[usize; 3]>> {
    let n = super::newell(pts);
    // drop the dominant axis of the normal
    let (ax, flip) = {
        let a = [n[0].abs(), n[1].abs(), n[2].abs()];
        if a[2] >= a[0] && a[2] >= a[1] {
            (2, n[2] < 0.0)
        } else if a[0] >= a[1] {
            (0, n[0] < 0.0)
        } else {
            (1, n[1] < 0.0)
        }
    };
    let proj = |p: &[f64; 3]| -> [f64; 2] {
        match ax {
            2 => [p[0], p[1]],
            0 => [p[1], p[2]],
            _ => [p[2], p[0]],
        }
    };
    let mut ring: Vec<[f64; 2]> = pts.iter().map(proj).collect();
    if flip {
        ring.reverse();
    }
    let tris = triangulate_with_holes(&ring, &[])?;
    let m = pts.len();
    Ok(tris
        .into_iter()
        .map(|t| {
            if flip {
                // undo the reversal: index i in the reversed ring is m-1-i
                [m - 1 - t[0], m - 1 - t[2], m - 1 - t[1]]
            } else {
                t
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shape_triangulates_to_its_area() {
        let l = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let t = triangulate_with_holes(&l, &[]).unwrap();
        assert_eq!(t.len(), 4);
        let a: f64 = t.iter().map(|t| signed_area(&[l[t[0]], l[t[1]], l[t[2]]])).sum();
        assert!((a - 3.0).abs() < 1e-12);
    }

    #[test]
    fn hole_is_left_out() {
        let sq = vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        let hole = vec![[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]];
        let all: Vec<[f64; 2]> = sq.iter().chain(&hole).copied().collect();
        let t = triangulate_with_holes(&sq, std::slice::from_ref(&hole)).unwrap();
        let a: f64 = t
            .iter()
            .map(|t| signed_area(&[all[t[0]], all[t[1]], all[t[2]]]))
            .sum();
        assert!((a - 12.0).abs() < 1e-12);
    }

    #[test]
    fn clean_ring_fixes_orientation_and_duplicates() {
        let r = vec![
            [0.0, 0.0],
            [0.0, 1.0],
            [0.0, 1.0],
            [1.0, 1.0],
            [1.0, 0.0],
            [0.0, 0.0],
        ];
        let c = clean_ring(&r, 1e-6).unwrap();
        assert_eq!(c.len(), 4);
        assert!(signed_area(&c) > 0.0);
        assert!(clean_ring(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], 1e-6).is_none());
    }
}
