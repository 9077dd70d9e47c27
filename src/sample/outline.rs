//! The floor outline of a sample well: a counter-clockwise polygon of axis-aligned walls whose
//! corners are rounded by circular arcs (filleted inner corners, a rounded outer corner on corner
//! wells), kept both analytically (for ray casting) and sampled (for the truth file).

use super::geom::{v2, V2};

/// One piece of the wall boundary in plan.
#[derive(Debug, Clone, Copy)]
pub enum Piece {
    /// A straight wall from `a` to `b` (interior on the left).
    Line { a: V2, b: V2 },
    /// An arc around `c` of radius `r` from angle `a0` sweeping `sweep` radians (positive = CCW).
    Arc { c: V2, r: f64, a0: f64, sweep: f64 },
}

#[derive(Debug, Clone)]
pub struct Outline {
    pub pieces: Vec<Piece>,
    /// The boundary sampled with arcs at ≤ `ARC_STEP`, CCW, not closed.
    pub polygon: Vec<V2>,
}

/// Chord length used when sampling arcs for the truth outline (the brief asks for ≤ 1 cm).
pub const ARC_STEP: f64 = 0.005;

impl Outline {
    /// Builds the outline from corner vertices (CCW) and a fillet radius per vertex (0 = sharp).
    pub fn rounded(vertices: &[V2], radii: &[f64]) -> Outline {
        let n = vertices.len();
        // Tangent points per vertex.
        let mut corners: Vec<(V2, V2, Option<Piece>)> = Vec::with_capacity(n);
        for i in 0..n {
            let p = vertices[(i + n - 1) % n];
            let v = vertices[i];
            let q = vertices[(i + 1) % n];
            let e1 = (v - p).unit();
            let e2 = (q - v).unit();
            let r = radii[i];
            if r <= 0.0 {
                corners.push((v, v, None));
                continue;
            }
            let turn = e1.cross(e2);
            let theta = e1.dot(e2).clamp(-1.0, 1.0).acos();
            let t = r * (0.5 * theta).tan();
            let t1 = v - e1 * t;
            let t2 = v + e2 * t;
            let left = turn > 0.0;
            let c = if left {
                t1 + e1.perp() * r
            } else {
                t1 - e1.perp() * r
            };
            let a0 = (t1.y - c.y).atan2(t1.x - c.x);
            let sweep = if left { theta } else { -theta };
            corners.push((t1, t2, Some(Piece::Arc { c, r, a0, sweep })));
        }
        let mut pieces = Vec::new();
        let mut polygon = Vec::new();
        for i in 0..n {
            let (t1, t2, arc) = corners[i];
            if let Some(arc) = arc {
                pieces.push(arc);
                if let Piece::Arc { c, r, a0, sweep } = arc {
                    let m = ((r * sweep.abs()) / ARC_STEP).ceil().max(1.0) as usize;
                    for k in 0..m {
                        let a = a0 + sweep * k as f64 / m as f64;
                        polygon.push(v2(c.x + r * a.cos(), c.y + r * a.sin()));
                    }
                }
            } else {
                polygon.push(t1);
            }
            let next_start = corners[(i + 1) % n].0;
            if (next_start - t2).norm() > 1e-12 {
                pieces.push(Piece::Line { a: t2, b: next_start });
                if arc.is_some() {
                    polygon.push(t2);
                }
            }
        }
        Outline { pieces, polygon }
    }

    pub fn area(&self) -> f64 {
        let p = &self.polygon;
        let n = p.len();
        (0..n).map(|i| p[i].cross(p[(i + 1) % n])).sum::<f64>() * 0.5
    }

    pub fn contains(&self, q: V2) -> bool {
        let p = &self.polygon;
        let n = p.len();
        let mut inside = false;
        let mut j = n - 1;
        for i in 0..n {
            let (a, b) = (p[i], p[j]);
            if (a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// Distance from `q` to the wall boundary (analytic pieces).
    pub fn boundary_distance(&self, q: V2) -> f64 {
        self.pieces
            .iter()
            .map(|pc| piece_distance(pc, q).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Signed distance to the walls: positive inside the chamber.
    pub fn signed_distance(&self, q: V2) -> f64 {
        let d = self.boundary_distance(q);
        if self.contains(q) {
            d
        } else {
            -d
        }
    }

    /// The nearest piece to `q` (index, distance).
    pub fn nearest_piece(&self, q: V2) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (i, pc) in self.pieces.iter().enumerate() {
            let d = piece_distance(pc, q).0;
            if d < best.1 {
                best = (i, d);
            }
        }
        best
    }

    /// First crossing of the plan ray `o + t·d` (t > `t_min`, `d` need not be unit) with a wall seen
    /// from the inside: (t, inward unit normal).
    pub fn cast(&self, o: V2, d: V2, t_min: f64) -> Option<(f64, V2)> {
        let mut best: Option<(f64, V2)> = None;
        for pc in &self.pieces {
            if let Some((t, n)) = cast_piece(pc, o, d, t_min) {
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, n));
                }
            }
        }
        best
    }
}

/// Distance from `q` to a piece and the inward normal at the closest point.
pub fn piece_distance(pc: &Piece, q: V2) -> (f64, V2) {
    match *pc {
        Piece::Line { a, b } => {
            let ab = b - a;
            let t = ((q - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0);
            ((a + ab * t - q).norm(), ab.unit().perp())
        }
        Piece::Arc { c, r, a0, sweep } => {
            let rel = q - c;
            let ang = rel.y.atan2(rel.x);
            let n_in = if sweep > 0.0 { (-rel).unit() } else { rel.unit() };
            if angle_in_arc(ang, a0, sweep) {
                ((rel.norm() - r).abs(), n_in)
            } else {
                let p0 = c + v2(a0.cos(), a0.sin()) * r;
                let a1 = a0 + sweep;
                let p1 = c + v2(a1.cos(), a1.sin()) * r;
                ((q - p0).norm().min((q - p1).norm()), n_in)
            }
        }
    }
}

fn angle_in_arc(ang: f64, a0: f64, sweep: f64) -> bool {
    let tau = std::f64::consts::TAU;
    let rel = if sweep >= 0.0 {
        (ang - a0).rem_euclid(tau)
    } else {
        (a0 - ang).rem_euclid(tau)
    };
    rel <= sweep.abs() + 1e-12
}

fn cast_piece(pc: &Piece, o: V2, d: V2, t_min: f64) -> Option<(f64, V2)> {
    match *pc {
        Piece::Line { a, b } => {
            let e = b - a;
            let n = e.unit().perp();
            let dn = d.dot(n);
            if dn >= 0.0 {
                return None; // moving away from the wall's inner face
            }
            let denom = d.cross(e);
            if denom.abs() < 1e-300 {
                return None;
            }
            let w = a - o;
            let t = w.cross(e) / denom;
            let u = w.cross(d) / denom;
            if t > t_min && (-1e-12..=1.0 + 1e-12).contains(&u) {
                Some((t, n))
            } else {
                None
            }
        }
        Piece::Arc { c, r, a0, sweep } => {
            let oc = o - c;
            let aa = d.dot(d);
            let bb = oc.dot(d);
            let cc = oc.dot(oc) - r * r;
            let h = bb * bb - aa * cc;
            if h < 0.0 {
                return None;
            }
            let sq = h.sqrt();
            let mut best: Option<(f64, V2)> = None;
            for t in [(-bb - sq) / aa, (-bb + sq) / aa] {
                if t <= t_min {
                    continue;
                }
                let p = o + d * t;
                let rel = p - c;
                if !angle_in_arc(rel.y.atan2(rel.x), a0, sweep) {
                    continue;
                }
                let n_in = if sweep > 0.0 { (-rel).unit() } else { rel.unit() };
                if d.dot(n_in) >= 0.0 {
                    continue;
                }
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, n_in));
                }
            }
            best
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shape_area_and_cast() {
        // An L: 3 x 1 arm along x and 1 x 3 arm along y sharing a 1 x 1 square, inner fillet 0.2.
        let v = [
            v2(0.0, 0.0),
            v2(3.0, 0.0),
            v2(3.0, 1.0),
            v2(1.0, 1.0),
            v2(1.0, 3.0),
            v2(0.0, 3.0),
        ];
        let o = Outline::rounded(&v, &[0.0, 0.0, 0.0, 0.2, 0.0, 0.0]);
        let fillet_extra = 0.04 - std::f64::consts::PI * 0.01;
        assert!((o.area() - (5.0 + fillet_extra)).abs() < 1e-4, "{}", o.area());
        let (t, n) = o.cast(v2(0.5, 0.5), v2(1.0, 0.0), 1e-9).unwrap();
        assert!((t - 2.5).abs() < 1e-12 && (n.x + 1.0).abs() < 1e-12);
        // Straight at the fillet: the 45° ray from (0.5,0.5) hits the arc.
        let (t, _) = o.cast(v2(0.5, 0.5), v2(1.0, 1.0).unit(), 1e-9).unwrap();
        let hit = v2(0.5, 0.5) + v2(1.0, 1.0).unit() * t;
        assert!((o.boundary_distance(hit)).abs() < 1e-9);
        assert!(o.contains(v2(0.5, 2.5)) && !o.contains(v2(2.0, 2.0)));
        assert!(o.signed_distance(v2(0.5, 0.5)) > 0.49);
    }
}
