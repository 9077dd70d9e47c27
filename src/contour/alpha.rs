//! Delaunay triangulation, alpha shapes and the adaptive alpha (the paper's boundary condition
//! checking and curvature complexity analysis).
//!
//! The alpha shape at `alpha` is the union of the Delaunay triangles whose circumradius is at most
//! `alpha`. Triangles are sorted by circumradius once, so the shape at any alpha is a prefix of that
//! order; the boundary check runs an incremental union-find over that prefix, which finds exactly
//! the alpha a bisection over the (monotone) condition converges to, without re-triangulating.

use super::grid::Prepared;
use super::{ContourOptions, STAGE};
use crate::error::{Error, Result};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

/// A triangulation vertex: a grid centroid and whether wall points made it.
#[derive(Debug, Clone, Copy)]
struct Vertex {
    p: Point2<f64>,
    wall: bool,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

const NONE: u32 = u32::MAX;

/// Reusable buffers of [`Mesh::largest_filled`].
#[derive(Default)]
pub(crate) struct Scratch {
    outside: Vec<bool>,
    stack: Vec<u32>,
    parent: Vec<u32>,
    size: Vec<u32>,
}

/// A triangulation as flat arrays.
pub(crate) struct Mesh {
    pub pts: Vec<[f64; 2]>,
    /// Vertices of each triangle, counter-clockwise; edge `i` runs from `tris[t][i]` to `tris[t][(i+1)%3]`.
    pub tris: Vec<[u32; 3]>,
    /// The triangle across edge `i`, or `NONE` on the convex hull.
    pub nbr: Vec<[u32; 3]>,
    /// Circumradius of each triangle.
    pub radius: Vec<f64>,
    /// Triangles by increasing circumradius.
    pub order: Vec<u32>,
    /// Position of each triangle in `order`: it belongs to the shape of the first `k` iff `rank < k`.
    pub rank: Vec<u32>,
    /// Length of edge `i` of triangle `t`, at `3 t + i`.
    pub elen: Vec<f64>,
    /// For a convex hull vertex, `3 t + i` of the hull edge `i` of triangle `t` that starts at it.
    pub hull_start: Vec<u32>,
}

fn circumradius(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let la = ((b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2)).sqrt();
    let lb = ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt();
    let lc = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let area2 = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
    if area2 <= 1e-18 * (la * lb).max(1e-300) {
        f64::INFINITY
    } else {
        la * lb * lc / (2.0 * area2)
    }
}

impl Mesh {
    /// Triangulates `points`; edges between two `is_wall` points no longer than `wall_link` are
    /// solid: the alpha disc never passes them (the walls' footprint is the outline).
    ///
    /// Longer edges between wall points, up to `wall_gap`, are solid too when they run along the
    /// wall at both ends (within 25° of the wall direction there): they bridge gaps in the walls'
    /// footprint, while links across a corner or an arm (at an angle to the walls) stay open.
    pub fn new(points: &[[f64; 2]], is_wall: &[bool], wall_link: f64, wall_gap: f64) -> Result<Mesh> {
        let verts: Vec<Vertex> = points
            .iter()
            .zip(is_wall.iter().chain(std::iter::repeat(&false)))
            .map(|(p, w)| Vertex {
                p: Point2::new(p[0], p[1]),
                wall: *w,
            })
            .collect();
        let t: DelaunayTriangulation<Vertex> = DelaunayTriangulation::bulk_load(verts)
            .map_err(|e| Error::stage(STAGE, format!("Delaunay triangulation failed: {e:?}")))?;
        let mut pts = vec![[0.0; 2]; t.num_vertices()];
        let mut wall = vec![false; t.num_vertices()];
        for v in t.vertices() {
            let p = v.position();
            pts[v.fix().index()] = [p.x, p.y];
            wall[v.fix().index()] = v.data().wall;
        }
        let nf = t.num_inner_faces();
        if nf == 0 {
            return Err(Error::stage(
                STAGE,
                format!(
                    "the {} distinct floor/wall places are collinear: they enclose no area",
                    pts.len()
                ),
            ));
        }
        let mut face_slot = vec![NONE; t.num_all_faces()];
        for (i, f) in t.inner_faces().enumerate() {
            face_slot[f.fix().index()] = i as u32;
        }
        let mut tris = Vec::with_capacity(nf);
        let mut nbr = Vec::with_capacity(nf);
        let mut radius = Vec::with_capacity(nf);
        for f in t.inner_faces() {
            let e = f.adjacent_edges();
            let v = [
                e[0].from().fix().index() as u32,
                e[1].from().fix().index() as u32,
                e[2].from().fix().index() as u32,
            ];
            let n = [0, 1, 2].map(|i| match e[i].rev().face().as_inner() {
                Some(g) => face_slot[g.fix().index()],
                None => NONE,
            });
            radius.push(circumradius(
                pts[v[0] as usize],
                pts[v[1] as usize],
                pts[v[2] as usize],
            ));
            tris.push(v);
            nbr.push(n);
        }
        let mut order: Vec<u32> = (0..nf as u32).collect();
        order.sort_unstable_by(|a, b| radius[*a as usize].total_cmp(&radius[*b as usize]));
        let mut rank = vec![0u32; nf];
        for (r, t) in order.iter().enumerate() {
            rank[*t as usize] = r as u32;
        }
        let mut hull_start = vec![NONE; pts.len()];
        for (t, nb) in nbr.iter().enumerate() {
            for i in 0..3 {
                if nb[i] == NONE {
                    hull_start[tris[t][i] as usize] = (3 * t + i) as u32;
                }
            }
        }
        // Local wall direction at each wall vertex: principal axis of it and its short wall links.
        let nv = pts.len();
        let mut mom = vec![[0.0f64; 5]; nv]; // sum dx, dy, dxx, dxy, dyy over linked neighbours
        for v in &tris {
            for i in 0..3 {
                let (a, b) = (v[i] as usize, v[(i + 1) % 3] as usize);
                if !(wall[a] && wall[b]) {
                    continue;
                }
                let (pa, pb) = (pts[a], pts[b]);
                let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
                if (dx * dx + dy * dy).sqrt() > wall_link {
                    continue;
                }
                for (k, s) in [(a, 1.0), (b, -1.0)] {
                    let m = &mut mom[k];
                    m[0] += s * dx;
                    m[1] += s * dy;
                    m[2] += dx * dx;
                    m[3] += dx * dy;
                    m[4] += dy * dy;
                }
            }
        }
        let dir: Vec<Option<[f64; 2]>> = mom
            .iter()
            .map(|m| {
                if m[2] + m[4] <= 0.0 {
                    return None;
                }
                let th = 0.5 * (2.0 * m[3]).atan2(m[2] - m[4]);
                Some([th.cos(), th.sin()])
            })
            .collect();
        let along = |a: usize, d: [f64; 2]| match dir[a] {
            Some(w) => (w[0] * d[0] + w[1] * d[1]).abs() >= 25f64.to_radians().cos(),
            None => false,
        };
        // Edge "lengths" for the alpha disc: solid wall links count as zero.
        let elen = tris
            .iter()
            .flat_map(|v| {
                let p = v.map(|i| pts[i as usize]);
                let w = v.map(|i| wall[i as usize]);
                [0, 1, 2].map(|i| {
                    let j = (i + 1) % 3;
                    let (a, b) = (p[i], p[j]);
                    let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                    let solid = w[i]
                        && w[j]
                        && (l <= wall_link
                            || (l <= wall_gap && {
                                let d = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
                                along(v[i] as usize, d) && along(v[j] as usize, d)
                            }));
                    if solid {
                        0.0
                    } else {
                        l
                    }
                })
            })
            .collect();
        Ok(Mesh {
            elen,
            hull_start,
            pts,
            tris,
            nbr,
            radius,
            order,
            rank,
        })
    }

    /// Number of triangles in the shape at `alpha`.
    pub fn count_at(&self, alpha: f64) -> usize {
        self.order.partition_point(|t| self.radius[*t as usize] <= alpha)
    }

    /// The filled shape of the first `k` triangles: every triangle that is kept or enclosed by kept
    /// ones (a hole). A triangle is outside when the alpha disc can roll into it from outside the
    /// convex hull: through not-kept triangles, across edges longer than 2 alpha.
    pub fn filled(&self, alpha: f64, outside: &mut Vec<bool>, stack: &mut Vec<u32>) {
        let k = self.count_at(alpha);
        let kept = |t: u32| (self.rank[t as usize] as usize) < k;
        // The alpha disc passes an edge only when the edge is longer than its diameter.
        let open = |t: usize, i: usize| self.elen[3 * t + i] > 2.0 * alpha;
        outside.clear();
        outside.resize(self.tris.len(), false);
        stack.clear();
        for (t, nb) in self.nbr.iter().enumerate() {
            if !kept(t as u32) && (0..3).any(|i| nb[i] == NONE && open(t, i)) {
                outside[t] = true;
                stack.push(t as u32);
            }
        }
        while let Some(t) = stack.pop() {
            for (i, &u) in self.nbr[t as usize].iter().enumerate() {
                if u != NONE && !outside[u as usize] && !kept(u) && open(t as usize, i) {
                    outside[u as usize] = true;
                    stack.push(u);
                }
            }
        }
    }

    /// The alpha of the shape made of the first `k` triangles (the largest circumradius in it).
    pub fn alpha_of(&self, k: usize) -> f64 {
        if k == 0 {
            0.0
        } else {
            self.radius[self.order[k - 1] as usize]
        }
    }

    /// Number of vertices in the largest vertex-connected component of the filled shape of the
    /// first `k` triangles (vertices on its boundary or inside it).
    pub fn largest_filled(&self, alpha: f64, scratch: &mut Scratch) -> usize {
        self.filled(alpha, &mut scratch.outside, &mut scratch.stack);
        let n = self.pts.len();
        let parent = &mut scratch.parent;
        parent.clear();
        parent.extend(0..n as u32);
        let size = &mut scratch.size;
        size.clear();
        size.resize(n, 1);
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                let g = p[p[x as usize] as usize];
                p[x as usize] = g;
                x = g;
            }
            x
        }
        let mut largest = 0usize;
        for (t, v) in self.tris.iter().enumerate() {
            if scratch.outside[t] {
                continue;
            }
            largest = largest.max(1);
            for (a, b) in [(v[0], v[1]), (v[1], v[2])] {
                let (ra, rb) = (find(parent, a), find(parent, b));
                if ra != rb {
                    let (big, small) = if size[ra as usize] >= size[rb as usize] {
                        (ra, rb)
                    } else {
                        (rb, ra)
                    };
                    parent[small as usize] = big;
                    size[big as usize] += size[small as usize];
                    largest = largest.max(size[big as usize] as usize);
                }
            }
        }
        largest
    }

    /// Boundary condition checking: the smallest alpha (a triangle's circumradius) whose filled
    /// shape has one component holding at least `need` vertices (all the others are strays),
    /// found by bisection over the sorted circumradii (the condition is monotone in alpha).
    /// Returns the alpha and the number of triangles of that shape; `None` when no alpha up to
    /// `alpha_max` passes.
    pub fn boundary_check(&self, need: usize, alpha_min: f64, alpha_max: f64) -> Option<(f64, usize)> {
        let mut sc = Scratch::default();
        let lo_k = self.count_at(alpha_min);
        let hi_k = self.count_at(alpha_max);
        if hi_k == 0 || self.largest_filled(alpha_max, &mut sc) < need {
            return None;
        }
        if self.largest_filled(alpha_min, &mut sc) >= need {
            return Some((alpha_min, lo_k));
        }
        // Invariant: fails at lo (lo_k triangles), passes at hi.
        let (mut lo, mut hi) = (lo_k, hi_k);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.largest_filled(self.alpha_of(mid), &mut sc) >= need {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((self.alpha_of(hi).max(alpha_min), hi))
    }

    /// The outer boundary of the shape made of the first `k` triangles with its holes filled: the
    /// loop between the outside (see [`Mesh::filled`]) and the rest that encloses the largest area;
    /// smaller separate pieces are dropped. At a vertex where the shape only touches itself the
    /// loop passes through (it turns through the outside), so it stays one loop. Vertices
    /// counter-clockwise, not repeated at the end; `None` when the shape is empty.
    pub fn outer_loop(&self, alpha: f64, sc: &mut Scratch) -> Option<(Vec<[f64; 2]>, f64)> {
        self.filled(alpha, &mut sc.outside, &mut sc.stack);
        let outside = &sc.outside;
        let inside = |t: u32| t != NONE && !outside[t as usize];
        let boundary = |t: u32, i: usize| !inside(self.nbr[t as usize][i]);
        let mut seen = vec![false; self.tris.len() * 3];
        let mut best: Option<(Vec<u32>, f64)> = None;
        let mut cur: Vec<u32> = Vec::new();
        for t0 in 0..self.tris.len() as u32 {
            if !inside(t0) {
                continue;
            }
            for i0 in 0..3 {
                if seen[t0 as usize * 3 + i0] || !boundary(t0, i0) {
                    continue;
                }
                cur.clear();
                let (mut t, mut i) = (t0, i0);
                let mut area2 = 0.0;
                let mut guard = 0usize;
                loop {
                    seen[t as usize * 3 + i] = true;
                    let tri = self.tris[t as usize];
                    let (a, v) = (tri[i], tri[(i + 1) % 3]);
                    cur.push(a);
                    let (pa, pv) = (self.pts[a as usize], self.pts[v as usize]);
                    area2 += pa[0] * pv[1] - pv[0] * pa[1];
                    // Turn counter-clockwise around v through the outside until the shape resumes.
                    let mut x = self.nbr[t as usize][i];
                    // The edge of `x` (or of the hull) arriving at v, as (triangle, edge index).
                    let mut prev_u = a;
                    let mut next: Option<(u32, usize)> = None;
                    for _ in 0..256 {
                        let (s_t, s_i) = if x == NONE {
                            // Across the outer face: the hull edge that starts at v.
                            let h = self.hull_start[v as usize];
                            if h == NONE {
                                break;
                            }
                            (h / 3, (h % 3) as usize)
                        } else {
                            // In x the shared edge runs v -> prev_u; the next edge around v
                            // (counter-clockwise) arrives at v from the third vertex.
                            let xt = self.tris[x as usize];
                            let Some(p) = xt.iter().position(|q| *q == v) else {
                                break;
                            };
                            let z = xt[(p + 2) % 3];
                            debug_assert_eq!(xt[(p + 1) % 3], prev_u);
                            let y = self.nbr[x as usize][(p + 2) % 3];
                            prev_u = z;
                            if y == NONE {
                                x = NONE;
                                continue;
                            }
                            let yt = self.tris[y as usize];
                            let Some(q) = yt.iter().position(|w| *w == v) else {
                                break;
                            };
                            (y, q)
                        };
                        if inside(s_t) {
                            next = Some((s_t, s_i));
                            break;
                        }
                        x = s_t;
                        prev_u = self.tris[s_t as usize][(s_i + 1) % 3];
                    }
                    let Some((nt, ni)) = next else { break };
                    t = nt;
                    i = ni;
                    guard += 1;
                    if seen[t as usize * 3 + i] || guard > seen.len() {
                        break;
                    }
                }
                let area = area2 / 2.0;
                if best.as_ref().is_none_or(|b| area > b.1) {
                    best = Some((cur.clone(), area));
                }
            }
        }
        best.filter(|b| b.0.len() >= 3 && b.1 > 0.0)
            .map(|(ids, area)| (ids.iter().map(|i| self.pts[*i as usize]).collect(), area))
    }
}

/// Curvature of each vertex of a closed contour: `λ_min / (λ_min + λ_max)` of the covariance of the
/// vertex and its `k` neighbours on each side (0 on a straight run, up to 0.5 where the contour
/// scatters equally in all directions).
pub fn vertex_curvature(contour: &[[f64; 2]], k: usize) -> Vec<f64> {
    let m = contour.len();
    if m < 3 {
        return vec![0.0; m];
    }
    let k = k.max(1).min((m - 1) / 2).max(1);
    let w = (2 * k + 1) as f64;
    (0..m)
        .map(|i| {
            let (mut sx, mut sy) = (0.0, 0.0);
            let c = contour[i];
            let nb = |j: isize| contour[((i as isize + j).rem_euclid(m as isize)) as usize];
            for j in -(k as isize)..=(k as isize) {
                let p = nb(j);
                sx += p[0] - c[0];
                sy += p[1] - c[1];
            }
            let (mx, my) = (sx / w, sy / w);
            let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
            for j in -(k as isize)..=(k as isize) {
                let p = nb(j);
                let (dx, dy) = (p[0] - c[0] - mx, p[1] - c[1] - my);
                xx += dx * dx;
                xy += dx * dy;
                yy += dy * dy;
            }
            let tr = xx + yy;
            if tr <= 0.0 {
                return 0.0;
            }
            let det = xx * yy - xy * xy;
            let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
            let lmin = (tr / 2.0 - disc).max(0.0);
            lmin / tr
        })
        .collect()
}

/// How many following alphas of the curvature complexity curve the settle test looks ahead.
const SETTLE_WINDOW: usize = 3;

/// Where the curvature complexity curve (`[alpha, complexity]`, alpha rising) has settled: the
/// first alpha whose complexity is within `settle` of the curve's drop (its maximum minus) above
/// the lowest complexity of the next [`SETTLE_WINDOW`] alphas. A curve that levels off and falls
/// again much later (large alphas bridge reflex corners, and the outline gets simpler by cutting
/// across them) settles where it levelled, not at the end of the second fall; a curve that keeps
/// falling settles where it stops, as with the curve's global minimum.
fn settled(curve: &[[f64; 2]], settle: f64) -> usize {
    let cmax = curve.iter().map(|c| c[1]).fold(f64::MIN, f64::max);
    (0..curve.len())
        .find(|&i| {
            let lo = curve[i..(i + SETTLE_WINDOW + 1).min(curve.len())]
                .iter()
                .map(|c| c[1])
                .fold(f64::MAX, f64::min);
            curve[i][1] <= lo + settle * (cmax - lo) + 1e-12
        })
        .unwrap_or(0)
}

/// Curvature complexity of a closed contour: the share of its vertices whose curvature
/// ([`vertex_curvature`]) exceeds `threshold`.
pub fn complexity(contour: &[[f64; 2]], k: usize, threshold: f64) -> f64 {
    if contour.is_empty() {
        return 0.0;
    }
    let c = vertex_curvature(contour, k);
    c.iter().filter(|x| **x > threshold).count() as f64 / c.len() as f64
}

/// The chosen alpha shape.
pub(crate) struct Shape {
    /// Outer boundary at the chosen alpha, local coordinates, counter-clockwise.
    pub outline: Vec<[f64; 2]>,
    pub chosen: f64,
    pub boundary_check: f64,
    pub curve: Vec<[f64; 2]>,
}

/// Adaptive alpha: boundary condition checking, then curvature complexity analysis.
pub(crate) fn adaptive(pts: &Prepared, opts: &ContourOptions) -> Result<Shape> {
    let mesh = Mesh::new(&pts.pts, &pts.is_wall, opts.wall_link * pts.cell, opts.wall_gap)?;
    let n = mesh.pts.len();
    let need = ((1.0 - opts.small_component_share) * n as f64).ceil() as usize;
    let need = need.clamp(1, n);
    let alpha1 = match mesh.boundary_check(need, opts.alpha_min, opts.alpha_max) {
        Some((a, _)) => a,
        None => {
            // No alpha in range joins the points: go on with the largest piece at alpha_max when it
            // is most of the points, else the input is not one floor.
            let mut sc = Scratch::default();
            let k = mesh.count_at(opts.alpha_max);
            if k > 0 && mesh.largest_filled(opts.alpha_max, &mut sc) * 2 >= n {
                opts.alpha_max
            } else {
                return Err(Error::stage(
                    STAGE,
                    format!(
                        "the floor/wall points do not form one region for any alpha up to {} m \
                         (no piece holds half of the {n} grid points)",
                        opts.alpha_max
                    ),
                ));
            }
        }
    };

    // Curvature complexity curve from alpha1 upwards.
    let mut sc = Scratch::default();
    let mut curve = Vec::new();
    let mut counts = Vec::new();
    let mut area0 = None;
    let mut a = alpha1;
    for step in 0..opts.curve_steps.max(1) {
        if step > 0 && a > opts.alpha_max {
            break;
        }
        let k = mesh.count_at(a);
        let Some((outline, area)) = mesh.outer_loop(a, &mut sc) else {
            break;
        };
        let a0 = *area0.get_or_insert(area);
        if step > 0 && area > a0 * (1.0 + opts.max_area_growth) {
            break;
        }
        let c = complexity(&outline, opts.curvature_neighbors, opts.curvature_threshold);
        if counts.last() != Some(&k) {
            curve.push([a, c]);
            counts.push(k);
        }
        a *= opts.curve_ratio;
    }
    if curve.is_empty() {
        return Err(Error::stage(
            STAGE,
            format!("the alpha shape at alpha {alpha1:.4} m has no outline"),
        ));
    }
    let pick = settled(&curve, opts.settle);
    let chosen = curve[pick][0];
    let (outline, _) = mesh
        .outer_loop(chosen, &mut sc)
        .ok_or_else(|| Error::Internal("alpha shape outline vanished".into()))?;
    Ok(Shape {
        outline,
        chosen,
        boundary_check: alpha1,
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The curve of cross-s19 at 1M points: level from the third alpha on, then falling again at
    /// the last two, where the outline cuts across a reflex corner. The global minimum picked the
    /// last alpha (0.40 m, 14× the boundary check's; the corner came out as a 0.73 m arc, 18.8 cm
    /// off); the curve settled at the third.
    #[test]
    fn a_curve_settles_where_it_levels_not_where_it_falls_again() {
        let c = [
            0.0704, 0.0667, 0.0556, 0.0560, 0.0562, 0.0599, 0.0599, 0.0599, 0.0601, 0.0574, 0.0579, 0.0585,
            0.0590, 0.0599, 0.0609, 0.0633, 0.0662, 0.0620, 0.0504, 0.0418,
        ];
        let curve: Vec<[f64; 2]> = c
            .iter()
            .enumerate()
            .map(|(i, &v)| [0.028 * 1.15f64.powi(i as i32), v])
            .collect();
        assert_eq!(settled(&curve, 0.1), 2);
        // a curve that keeps falling settles where it stops
        let falling: Vec<[f64; 2]> = [0.10, 0.09, 0.08, 0.07, 0.06, 0.05, 0.04, 0.04, 0.041]
            .iter()
            .enumerate()
            .map(|(i, &v)| [i as f64, v])
            .collect();
        assert_eq!(settled(&falling, 0.1), 6);
        // a flat curve at once
        assert_eq!(settled(&[[0.01, 0.05], [0.02, 0.05], [0.03, 0.05]], 0.1), 0);
    }
}
