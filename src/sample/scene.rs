//! The scene a simulated scanner sees, in the well's design frame (floor at z = 0), and the ray
//! caster: an analytic shell (floor with sump pit, walls, ceiling with manhole opening, neck shaft)
//! plus a bounding-volume hierarchy over the objects inside (cable capsules, ladder, brackets,
//! clutter). The nearest hit along a ray wins, which gives occlusion (shadows), back-face removal
//! and one-sided cables for free.

use super::geom::{v3, V2, V3};
use super::outline::Outline;
use super::truth::label;

/// A rectangular pit let into the floor (a sump).
#[derive(Debug, Clone, Copy)]
pub struct Pit {
    pub min: V2,
    pub max: V2,
    pub depth: f64,
}

/// The chamber shell.
#[derive(Debug, Clone)]
pub struct Shell {
    pub outline: Outline,
    pub height: f64,
    pub neck_center: V2,
    pub neck_radius: f64,
    pub neck_top: f64,
    pub pit: Option<Pit>,
}

#[derive(Debug, Clone, Copy)]
pub enum Shape {
    /// A segment `a`–`b` swept by a sphere of radius `r`.
    Capsule { a: V3, b: V3, r: f64 },
    /// An axis-aligned box.
    Box { min: V3, max: V3 },
    /// An axis-aligned ellipsoid.
    Ellipsoid { c: V3, radii: V3 },
}

/// An object inside the chamber.
#[derive(Debug, Clone, Copy)]
pub struct Prim {
    pub shape: Shape,
    pub label: u8,
    /// Cable index or -1.
    pub instance: i32,
    /// For cable capsules: truth arc length at `a` and the segment length.
    pub s0: f64,
    pub len: f64,
    /// Diffuse reflectance 0..1 (for intensity).
    pub reflectance: f32,
}

impl Prim {
    fn bounds(&self) -> (V3, V3) {
        match self.shape {
            Shape::Capsule { a, b, r } => (
                v3(a.x.min(b.x) - r, a.y.min(b.y) - r, a.z.min(b.z) - r),
                v3(a.x.max(b.x) + r, a.y.max(b.y) + r, a.z.max(b.z) + r),
            ),
            Shape::Box { min, max } => (min, max),
            Shape::Ellipsoid { c, radii } => (c - radii, c + radii),
        }
    }
}

/// What a ray hit.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub t: f64,
    /// Unit surface normal facing the ray's origin side.
    pub normal: V3,
    pub label: u8,
    pub instance: i32,
    /// Cable arc length of the hit (truth centreline), NaN for other objects.
    pub s: f64,
    pub reflectance: f32,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: V3,
    max: V3,
    /// Leaf: first primitive index; inner: index of the right child (left is next).
    index: u32,
    /// Leaf: primitive count (> 0); inner: 0.
    count: u32,
}

/// A scene ready for ray casting.
#[derive(Debug, Clone)]
pub struct Scene {
    pub shell: Shell,
    pub prims: Vec<Prim>,
    nodes: Vec<Node>,
    /// Gaps per cable (truth arc-length intervals): rays pass through these stretches.
    pub gaps: Vec<Vec<[f64; 2]>>,
}

const EPS: f64 = 1e-9;

impl Scene {
    pub fn new(shell: Shell, mut prims: Vec<Prim>, gaps: Vec<Vec<[f64; 2]>>) -> Scene {
        let mut nodes = Vec::with_capacity(2 * prims.len() / 2 + 1);
        if !prims.is_empty() {
            let mut items: Vec<(Prim, V3, V3, V3)> = prims
                .drain(..)
                .map(|p| {
                    let (lo, hi) = p.bounds();
                    (p, lo, hi, (lo + hi) * 0.5)
                })
                .collect();
            build(&mut items, &mut nodes);
            prims = items.into_iter().map(|(p, ..)| p).collect();
        }
        Scene {
            shell,
            prims,
            nodes,
            gaps,
        }
    }

    /// The nearest surface hit along the unit ray `o + t·d`, t > `t_min`; `None` when the ray
    /// escapes through the top of the neck shaft. Cable hits that fall in a gap of that cable are
    /// ignored together with the rest of that cable (the ray passes through it).
    pub fn cast(&self, o: V3, d: V3, t_min: f64) -> Option<Hit> {
        let shell = self.cast_shell(o, d, t_min);
        let limit = shell.map_or(f64::INFINITY, |h| h.t);
        let mut excluded: u64 = 0;
        loop {
            let inner = self.cast_objects(o, d, t_min, limit, excluded);
            match inner {
                Some(h) if h.instance >= 0 && self.in_gap(h.instance as usize, h.s) => {
                    let bit = 1u64 << (h.instance as u64 % 64);
                    if excluded & bit != 0 {
                        return shell;
                    }
                    excluded |= bit;
                }
                Some(h) => return Some(h),
                None => return shell,
            }
        }
    }

    fn in_gap(&self, cable: usize, s: f64) -> bool {
        self.gaps
            .get(cable)
            .is_some_and(|g| g.iter().any(|&[a, b]| s >= a && s <= b))
    }

    fn cast_shell(&self, o: V3, d: V3, t_min: f64) -> Option<Hit> {
        let sh = &self.shell;
        let mut t_plane = f64::INFINITY;
        let mut up = false;
        if d.z < 0.0 {
            t_plane = -o.z / d.z;
        } else if d.z > 0.0 {
            t_plane = (sh.height - o.z) / d.z;
            up = true;
        }
        let dxy = d.xy();
        if let Some((tw, n)) = sh.outline.cast(o.xy(), dxy, t_min) {
            if tw < t_plane {
                return Some(Hit {
                    t: tw,
                    normal: n.with_z(0.0),
                    label: label::WALL,
                    instance: -1,
                    s: f64::NAN,
                    reflectance: 0.55,
                });
            }
        }
        if !t_plane.is_finite() {
            return None;
        }
        let p = o + d * t_plane;
        if !up {
            if let Some(pit) = sh.pit {
                if p.x > pit.min.x && p.x < pit.max.x && p.y > pit.min.y && p.y < pit.max.y {
                    // Inside the pit: exit through a side or the bottom.
                    let mut t = f64::INFINITY;
                    let mut n = v3(0.0, 0.0, 1.0);
                    if d.x > 0.0 {
                        let tx = (pit.max.x - o.x) / d.x;
                        if tx < t {
                            t = tx;
                            n = v3(-1.0, 0.0, 0.0);
                        }
                    } else if d.x < 0.0 {
                        let tx = (pit.min.x - o.x) / d.x;
                        if tx < t {
                            t = tx;
                            n = v3(1.0, 0.0, 0.0);
                        }
                    }
                    if d.y > 0.0 {
                        let ty = (pit.max.y - o.y) / d.y;
                        if ty < t {
                            t = ty;
                            n = v3(0.0, -1.0, 0.0);
                        }
                    } else if d.y < 0.0 {
                        let ty = (pit.min.y - o.y) / d.y;
                        if ty < t {
                            t = ty;
                            n = v3(0.0, 1.0, 0.0);
                        }
                    }
                    let tz = (-pit.depth - o.z) / d.z;
                    if tz < t {
                        t = tz;
                        n = v3(0.0, 0.0, 1.0);
                    }
                    return Some(Hit {
                        t,
                        normal: n,
                        label: label::CLUTTER,
                        instance: -1,
                        s: f64::NAN,
                        reflectance: 0.35,
                    });
                }
            }
            return Some(Hit {
                t: t_plane,
                normal: v3(0.0, 0.0, 1.0),
                label: label::FLOOR,
                instance: -1,
                s: f64::NAN,
                reflectance: 0.45,
            });
        }
        let rel = p.xy() - sh.neck_center;
        if rel.norm() >= sh.neck_radius {
            return Some(Hit {
                t: t_plane,
                normal: v3(0.0, 0.0, -1.0),
                label: label::CEILING,
                instance: -1,
                s: f64::NAN,
                reflectance: 0.6,
            });
        }
        // Up the neck: leave the cylinder from the inside (far root).
        let oc = o.xy() - sh.neck_center;
        let a = dxy.dot(dxy);
        if a < 1e-300 {
            return None; // straight up through the opening
        }
        let b = oc.dot(dxy);
        let c = oc.dot(oc) - sh.neck_radius * sh.neck_radius;
        let h = b * b - a * c;
        if h < 0.0 {
            return None;
        }
        let t = (-b + h.sqrt()) / a;
        let z = o.z + d.z * t;
        if z > sh.neck_top {
            return None;
        }
        let q = (o + d * t).xy();
        let n = (sh.neck_center - q).unit();
        Some(Hit {
            t,
            normal: n.with_z(0.0),
            label: label::NECK,
            instance: -1,
            s: f64::NAN,
            reflectance: 0.5,
        })
    }

    fn cast_objects(&self, o: V3, d: V3, t_min: f64, t_max: f64, excluded: u64) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = v3(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let mut best_t = t_max;
        let mut best: Option<(usize, f64)> = None;
        let mut stack = [0u32; 64];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let ni = stack[sp] as usize;
            let node = &self.nodes[ni];
            if !slab(o, inv, node.min, node.max, best_t) {
                continue;
            }
            if node.count > 0 {
                let first = node.index as usize;
                for pi in first..first + node.count as usize {
                    let p = &self.prims[pi];
                    if p.instance >= 0 && excluded & (1u64 << (p.instance as u64 % 64)) != 0 {
                        continue;
                    }
                    if let Some(t) = intersect(&p.shape, o, d) {
                        if t > t_min && t < best_t {
                            best_t = t;
                            best = Some((pi, t));
                        }
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = node.index;
                stack[sp + 1] = ni as u32 + 1;
                sp += 2;
            }
        }
        let (pi, t) = best?;
        let p = &self.prims[pi];
        let x = o + d * t;
        let (normal, s) = match p.shape {
            Shape::Capsule { a, b, .. } => {
                let (_, u) = super::geom::point_segment(x, a, b);
                let c = a + (b - a) * u;
                ((x - c).unit(), p.s0 + u * p.len)
            }
            Shape::Box { min, max } => {
                let mut n = v3(0.0, 0.0, 1.0);
                let mut best = f64::INFINITY;
                for k in 0..3 {
                    for (face, sign) in [(min.get(k), -1.0), (max.get(k), 1.0)] {
                        let e = (x.get(k) - face).abs();
                        if e < best {
                            best = e;
                            n = match k {
                                0 => v3(sign, 0.0, 0.0),
                                1 => v3(0.0, sign, 0.0),
                                _ => v3(0.0, 0.0, sign),
                            };
                        }
                    }
                }
                (n, f64::NAN)
            }
            Shape::Ellipsoid { c, radii } => {
                let r = x - c;
                (
                    v3(
                        r.x / (radii.x * radii.x),
                        r.y / (radii.y * radii.y),
                        r.z / (radii.z * radii.z),
                    )
                    .unit(),
                    f64::NAN,
                )
            }
        };
        Some(Hit {
            t,
            normal,
            label: p.label,
            instance: p.instance,
            s,
            reflectance: p.reflectance,
        })
    }
}

fn build(items: &mut [(Prim, V3, V3, V3)], nodes: &mut Vec<Node>) {
    // Iterative-free recursion on slices; the items slice is reordered in place so that each
    // leaf refers to a contiguous range.
    fn rec(items: &mut [(Prim, V3, V3, V3)], offset: usize, nodes: &mut Vec<Node>) {
        let mut lo = items[0].1;
        let mut hi = items[0].2;
        let mut clo = items[0].3;
        let mut chi = items[0].3;
        for it in items.iter() {
            lo = v3(lo.x.min(it.1.x), lo.y.min(it.1.y), lo.z.min(it.1.z));
            hi = v3(hi.x.max(it.2.x), hi.y.max(it.2.y), hi.z.max(it.2.z));
            clo = v3(clo.x.min(it.3.x), clo.y.min(it.3.y), clo.z.min(it.3.z));
            chi = v3(chi.x.max(it.3.x), chi.y.max(it.3.y), chi.z.max(it.3.z));
        }
        let me = nodes.len();
        nodes.push(Node {
            min: lo,
            max: hi,
            index: offset as u32,
            count: items.len() as u32,
        });
        if items.len() <= 4 {
            return;
        }
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| a.3.get(axis).total_cmp(&b.3.get(axis)));
        let (left, right) = items.split_at_mut(mid);
        rec(left, offset, nodes);
        let right_index = nodes.len();
        rec(right, offset + mid, nodes);
        nodes[me].index = right_index as u32;
        nodes[me].count = 0;
    }
    rec(items, 0, nodes);
}

fn slab(o: V3, inv: V3, lo: V3, hi: V3, t_max: f64) -> bool {
    let mut t0: f64 = 0.0;
    let mut t1 = t_max;
    for k in 0..3 {
        let (ok, ik, lk, hk) = (o.get(k), inv.get(k), lo.get(k), hi.get(k));
        let mut a = (lk - ok) * ik;
        let mut b = (hk - ok) * ik;
        if a.is_nan() || b.is_nan() {
            // Ray parallel to this slab and on its boundary: treat as inside.
            if ok < lk || ok > hk {
                return false;
            }
            continue;
        }
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        t0 = t0.max(a);
        t1 = t1.min(b);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Entry distance of the unit ray into a shape (from outside), if any.
pub fn intersect(shape: &Shape, o: V3, d: V3) -> Option<f64> {
    match *shape {
        Shape::Capsule { a, b, r } => capsule(o, d, a, b, r),
        Shape::Box { min, max } => {
            let mut t0 = f64::NEG_INFINITY;
            let mut t1 = f64::INFINITY;
            for k in 0..3 {
                let (ok, dk) = (o.get(k), d.get(k));
                if dk.abs() < 1e-300 {
                    if ok < min.get(k) || ok > max.get(k) {
                        return None;
                    }
                    continue;
                }
                let mut a = (min.get(k) - ok) / dk;
                let mut b = (max.get(k) - ok) / dk;
                if a > b {
                    std::mem::swap(&mut a, &mut b);
                }
                t0 = t0.max(a);
                t1 = t1.min(b);
            }
            (t0 <= t1 && t0 > EPS).then_some(t0)
        }
        Shape::Ellipsoid { c, radii } => {
            let oc = o - c;
            let o2 = v3(oc.x / radii.x, oc.y / radii.y, oc.z / radii.z);
            let d2 = v3(d.x / radii.x, d.y / radii.y, d.z / radii.z);
            let aa = d2.dot(d2);
            let bb = o2.dot(d2);
            let cc = o2.dot(o2) - 1.0;
            let h = bb * bb - aa * cc;
            if h < 0.0 || cc < 0.0 {
                return None;
            }
            let t = (-bb - h.sqrt()) / aa;
            (t > EPS).then_some(t)
        }
    }
}

fn sphere(o: V3, d: V3, c: V3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(d);
    let cc = oc.dot(oc) - r * r;
    let h = b * b - cc;
    if h < 0.0 || cc < 0.0 {
        return None;
    }
    let t = -b - h.sqrt();
    (t > EPS).then_some(t)
}

/// Ray–capsule entry distance (unit `d`).
fn capsule(o: V3, d: V3, pa: V3, pb: V3, r: f64) -> Option<f64> {
    let ba = pb - pa;
    let oa = o - pa;
    let baba = ba.dot(ba);
    let bard = ba.dot(d);
    let baoa = ba.dot(oa);
    let rdoa = d.dot(oa);
    let oaoa = oa.dot(oa);
    let a = baba - bard * bard;
    if a <= 1e-12 * baba.max(1e-300) {
        // Parallel to the axis: only the end spheres can be entered first.
        let ta = sphere(o, d, pa, r);
        let tb = sphere(o, d, pb, r);
        return match (ta, tb) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
    }
    let b = baba * rdoa - baoa * bard;
    let c = baba * oaoa - baoa * baoa - r * r * baba;
    let h = b * b - a * c;
    if h < 0.0 {
        return None;
    }
    let t = (-b - h.sqrt()) / a;
    let y = baoa + t * bard;
    if y > 0.0 && y < baba {
        return (t > EPS).then_some(t);
    }
    let cap = if y <= 0.0 { pa } else { pb };
    sphere(o, d, cap, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_hits() {
        let a = v3(0.0, -1.0, 0.0);
        let b = v3(0.0, 1.0, 0.0);
        let t = capsule(v3(-2.0, 0.0, 0.0), v3(1.0, 0.0, 0.0), a, b, 0.1).unwrap();
        assert!((t - 1.9).abs() < 1e-12);
        let t = capsule(v3(0.0, -3.0, 0.0), v3(0.0, 1.0, 0.0), a, b, 0.1).unwrap();
        assert!((t - 1.9).abs() < 1e-12);
        assert!(capsule(v3(-2.0, 0.0, 0.5), v3(1.0, 0.0, 0.0), a, b, 0.1).is_none());
        let t = capsule(v3(-2.0, 1.05, 0.0), v3(1.0, 0.0, 0.0), a, b, 0.1).unwrap();
        let x = v3(-2.0, 1.05, 0.0) + v3(1.0, 0.0, 0.0) * t;
        assert!(((x - b).norm() - 0.1).abs() < 1e-12);
    }
}
