//! Least-squares primitives: total-least-squares lines, geometric circles, and fillet arcs
//! constrained tangent to two lines.

/// An infinite line through `p` with unit direction `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Line {
    pub p: [f64; 2],
    pub d: [f64; 2],
}

impl Line {
    /// Signed distance of `q` (positive on the left of `d`).
    pub fn side(&self, q: [f64; 2]) -> f64 {
        cross(self.d, sub(q, self.p))
    }
    /// Position of the foot of `q` along `d`.
    pub fn at(&self, q: [f64; 2]) -> f64 {
        dot(self.d, sub(q, self.p))
    }
    pub fn point(&self, t: f64) -> [f64; 2] {
        [self.p[0] + t * self.d[0], self.p[1] + t * self.d[1]]
    }
    pub fn foot(&self, q: [f64; 2]) -> [f64; 2] {
        self.point(self.at(q))
    }
    /// Left normal.
    pub fn normal(&self) -> [f64; 2] {
        [-self.d[1], self.d[0]]
    }
    /// Intersection with another line, `None` when (nearly) parallel.
    pub fn intersect(&self, o: &Line, min_sin: f64) -> Option<[f64; 2]> {
        let den = cross(self.d, o.d);
        if den.abs() < min_sin {
            return None;
        }
        let t = cross(sub(o.p, self.p), o.d) / den;
        Some(self.point(t))
    }
}

pub(crate) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
pub(crate) fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
pub(crate) fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
pub(crate) fn norm(a: [f64; 2]) -> f64 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

/// Fit quality: root mean square and largest absolute residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quality {
    pub rms: f64,
    pub max: f64,
}

fn quality(res: impl Iterator<Item = f64>) -> Quality {
    let (mut s, mut m, mut n) = (0.0, 0.0f64, 0usize);
    for r in res {
        s += r * r;
        m = m.max(r.abs());
        n += 1;
    }
    Quality {
        rms: if n > 0 { (s / n as f64).sqrt() } else { 0.0 },
        max: m,
    }
}

/// Total least squares line (principal axis of the points), oriented along `hint` when given.
pub(crate) fn fit_line(pts: &[[f64; 2]], hint: Option<[f64; 2]>) -> Option<(Line, Quality)> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for p in pts {
        mx += p[0];
        my += p[1];
    }
    mx /= n;
    my /= n;
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        xx += dx * dx;
        xy += dx * dy;
        yy += dy * dy;
    }
    if xx + yy <= 0.0 {
        return None;
    }
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy);
    let mut d = [theta.cos(), theta.sin()];
    let hint = hint.unwrap_or(sub(pts[pts.len() - 1], pts[0]));
    if dot(d, hint) < 0.0 {
        d = [-d[0], -d[1]];
    }
    let line = Line { p: [mx, my], d };
    let q = quality(pts.iter().map(|p| line.side(*p)));
    Some((line, q))
}

/// Median absolute value.
/// Median of the absolute values (0 for none); reorders `v`.
pub(crate) fn mad(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    for x in v.iter_mut() {
        *x = x.abs();
    }
    let k = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *m
}

/// Trimming rounds of [`fit_line_robust`] and their cut in robust standard deviations. Two rounds
/// at 3 σ left a wall's line where the first least-squares fit put it when brackets on the wall
/// and the fillet at its end were in the support (rotated by a centimetre, its σ doubled); five
/// rounds at 2.5 σ reach the wall's own points. (At 2 σ a line can settle on one cluster.)
const LINE_TRIM_ROUNDS: usize = 5;
const LINE_TRIM_CUT: f64 = 2.5;

/// A line fitted robustly: [`LINE_TRIM_ROUNDS`] rounds of dropping points beyond
/// [`LINE_TRIM_CUT`] robust sigmas (at least `floor`) and refitting the rest.
pub(crate) fn fit_line_robust(pts: &[[f64; 2]], hint: [f64; 2], floor: f64) -> Option<Line> {
    let (start, _) = fit_line(pts, Some(hint))?;
    trim_line(pts, start, hint, floor).map(|(line, _)| line)
}

/// The trimming of [`fit_line_robust`] from `line`, with the median absolute residual of all
/// `pts` from the result.
fn trim_line(pts: &[[f64; 2]], mut line: Line, hint: [f64; 2], floor: f64) -> Option<(Line, f64)> {
    let mut trim = Trim::new(pts.len(), false);
    for round in 0..LINE_TRIM_ROUNDS {
        let same = trim.round(pts, |p| line.side(p), LINE_TRIM_CUT, floor) && round > 0;
        if trim.keep.len() < 2 || same {
            break;
        }
        line = fit_line(&trim.keep, Some(hint))?.0;
    }
    let mut res: Vec<f64> = Vec::with_capacity(pts.len());
    res.extend(pts.iter().map(|p| line.side(*p)));
    Some((line, mad(&mut res)))
}

/// The line of [`fit_line_robust`] started from the least-squares line of all the points and from
/// that of each third of them along it: the one with the smallest median absolute residual. From
/// the first fit alone the trimming is stuck where a clump off the wall at one end of the points
/// (a bracket, a cable at the start of a notch: a fifth of them 3 cm out) tilts that fit: the
/// residuals along the wall grow to a centimetre at the ends, the cut widens with them and keeps
/// the clump, and the wall looks bent. A third of the points is mostly on the wall, and its line
/// is the wall's. (Only for asking whether points are straight: on a sparse wall a dense clump
/// can hold a third and win.)
pub(crate) fn fit_line_restarted(pts: &[[f64; 2]], hint: [f64; 2], floor: f64) -> Option<Line> {
    let (start, _) = fit_line(pts, Some(hint))?;
    let mut best = trim_line(pts, start, hint, floor)?;
    let mut by_t: Vec<(f64, [f64; 2])> = pts.iter().map(|p| (start.at(*p), *p)).collect();
    by_t.sort_by(|a, b| a.0.total_cmp(&b.0));
    let third = by_t.len() / 3;
    if third < 2 {
        return Some(best.0);
    }
    let mut part: Vec<[f64; 2]> = Vec::with_capacity(by_t.len() - 2 * third);
    for k in 0..3 {
        let hi = if k == 2 { by_t.len() } else { (k + 1) * third };
        part.clear();
        part.extend(by_t[k * third..hi].iter().map(|(_, p)| *p));
        let Some((from, _)) = fit_line(&part, Some(hint)) else {
            continue;
        };
        if let Some(cand) = trim_line(pts, from, hint, floor) {
            if cand.1 < best.1 {
                best = cand;
            }
        }
    }
    Some(best.0)
}

/// A circle: centre and radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Circle {
    pub c: [f64; 2],
    pub r: f64,
}

impl Circle {
    pub fn residual(&self, q: [f64; 2]) -> f64 {
        norm(sub(q, self.c)) - self.r
    }

    /// Distance from `q` to the arc of this circle from `a` to `b` (points on it, the short way
    /// round): to the circle where `q` lies in the arc's sweep, else to the nearer end.
    pub fn arc_dist(&self, a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
        let (va, vb, v) = (sub(a, self.c), sub(b, self.c), sub(q, self.c));
        let turn = cross(va, vb).signum();
        if cross(va, v) * turn >= 0.0 && cross(v, vb) * turn >= 0.0 {
            self.residual(q).abs()
        } else {
            norm(sub(q, a)).min(norm(sub(q, b)))
        }
    }
}

/// Geometric least squares circle: algebraic (Kåsa) start, then Gauss–Newton on the distances.
pub(crate) fn fit_circle(pts: &[[f64; 2]]) -> Option<(Circle, Quality)> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for p in pts {
        mx += p[0];
        my += p[1];
    }
    mx /= n;
    my /= n;
    // Kåsa: minimise sum (u^2 + v^2 + D u + E v + F)^2 in centred coordinates.
    let (mut suu, mut suv, mut svv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut suz, mut svz, mut sz) = (0.0, 0.0, 0.0);
    for p in pts {
        let (u, v) = (p[0] - mx, p[1] - my);
        let z = u * u + v * v;
        suu += u * u;
        suv += u * v;
        svv += v * v;
        su += u;
        sv += v;
        suz += u * z;
        svz += v * z;
        sz += z;
    }
    let a = nalgebra::Matrix3::new(suu, suv, su, suv, svv, sv, su, sv, n);
    let b = nalgebra::Vector3::new(-suz, -svz, -sz);
    let s = a.lu().solve(&b)?;
    let (cu, cv) = (-s[0] / 2.0, -s[1] / 2.0);
    let r2 = cu * cu + cv * cv - s[2];
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return None;
    }
    let mut c = [cu, cv];
    let mut r = r2.sqrt();
    // Gauss–Newton on (cx, cy, r).
    for _ in 0..10 {
        // The normal equations' sums, term by term (J = [-dx/d, -dy/d, -1]; JᵀJ is symmetric).
        let (mut axx, mut axy, mut axr, mut ayy, mut ayr) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        let (mut bx, mut by, mut br) = (0.0f64, 0.0, 0.0);
        for p in pts {
            let (dx, dy) = (p[0] - mx - c[0], p[1] - my - c[1]);
            let d = (dx * dx + dy * dy).sqrt().max(1e-12);
            let e = d - r;
            let (jx, jy) = (-dx / d, -dy / d);
            axx += jx * jx;
            axy += jx * jy;
            axr -= jx;
            ayy += jy * jy;
            ayr -= jy;
            bx += jx * e;
            by += jy * e;
            br -= e;
        }
        // (the radius' diagonal term sums 1 per point: n)
        let jtj = nalgebra::Matrix3::new(axx, axy, axr, axy, ayy, ayr, axr, ayr, n);
        let jte = nalgebra::Vector3::new(bx, by, br);
        let Some(step) = jtj.lu().solve(&(-jte)) else {
            break;
        };
        c[0] += step[0];
        c[1] += step[1];
        r += step[2];
        if step.norm() < 1e-9 {
            break;
        }
    }
    if !(r > 0.0 && r.is_finite()) {
        return None;
    }
    let circle = Circle {
        c: [c[0] + mx, c[1] + my],
        r,
    };
    let q = quality(pts.iter().map(|p| circle.residual(*p)));
    Some((circle, q))
}

/// A circle fitted robustly (two trimming rounds like [`fit_line_robust`]).
pub(crate) fn fit_circle_robust(pts: &[[f64; 2]], floor: f64) -> Option<Circle> {
    let (mut circle, _) = fit_circle(pts)?;
    // (all points made the first fit)
    let mut trim = Trim::new(pts.len(), true);
    for _ in 0..2 {
        let same = trim.round(pts, |p| circle.residual(p), 3.0, floor);
        if trim.keep.len() < 3 || same {
            break;
        }
        circle = fit_circle(&trim.keep)?.0;
    }
    Some(circle)
}

/// The bookkeeping of the trimming rounds of [`trim_line`] and [`fit_circle_robust`].
struct Trim {
    /// Each point's residual from the current fit, and a copy that the median reorders.
    resid: Vec<f64>,
    scratch: Vec<f64>,
    /// Which points the last round kept, and those points.
    kept: Vec<bool>,
    keep: Vec<[f64; 2]>,
}

impl Trim {
    /// For `n` points, all taken as kept before the first round or none.
    fn new(n: usize, all_kept: bool) -> Self {
        Trim {
            resid: Vec::with_capacity(n),
            scratch: Vec::with_capacity(n),
            kept: vec![all_kept; n],
            keep: Vec::with_capacity(n),
        }
    }

    /// Keeps the points within `k` robust sigmas (1.4826 × the median absolute residual, at
    /// least `floor`) of the fit whose residuals `residual` gives. True when they are the points
    /// the round before kept: the refit would give the same fit, and every later round would
    /// repeat this one.
    fn round(&mut self, pts: &[[f64; 2]], residual: impl Fn([f64; 2]) -> f64, k: f64, floor: f64) -> bool {
        self.resid.clear();
        self.resid.extend(pts.iter().map(|p| residual(*p)));
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.resid);
        let cut = (k * 1.4826 * mad(&mut self.scratch)).max(floor);
        let mut same = true;
        self.keep.clear();
        for ((p, e), was) in pts.iter().zip(&self.resid).zip(self.kept.iter_mut()) {
            let inside = e.abs() <= cut;
            same &= inside == *was;
            *was = inside;
            if inside {
                self.keep.push(*p);
            }
        }
        same
    }
}

const FILLET_SCAN_STEPS: usize = 64;
const FILLET_SCAN_POINTS: usize = 2000;

/// The fillet between `l1` (arriving) and `l2` (leaving): the circle tangent to both, on the inner
/// side of the turn, whose radius fits `pts` best (least squares on the distances). Returns the
/// circle and the two tangent points.
pub(crate) fn fit_fillet(
    l1: &Line,
    l2: &Line,
    pts: &[[f64; 2]],
    r0: f64,
    floor: f64,
    scan: Option<(f64, f64)>,
) -> Option<(Circle, [f64; 2], [f64; 2])> {
    let corner = l1.intersect(l2, 0.05)?;
    let s = if cross(l1.d, l2.d) > 0.0 { 1.0 } else { -1.0 };
    // u solves n1.u = s, n2.u = s: the centre is corner + r u.
    let (n1, n2) = (l1.normal(), l2.normal());
    let det = cross(n1, n2);
    if det.abs() < 1e-9 {
        return None;
    }
    let u = [s * (n2[1] - n1[1]) / det, s * (n1[0] - n2[0]) / det];
    let centre = |r: f64| [corner[0] + r * u[0], corner[1] + r * u[1]];
    let r0 = r0.max(1e-3);
    let mut r = r0;
    let mut keep: Vec<[f64; 2]> = pts.to_vec();
    if let Some((lo, hi)) = scan {
        let step = pts.len().div_ceil(FILLET_SCAN_POINTS).max(1);
        let mut res: Vec<f64> = Vec::with_capacity(pts.len().min(FILLET_SCAN_POINTS) + 1);
        // A point counts by its distance to the fillet's arc, not to its whole circle: a small
        // fillet's circle also passes behind the arc, through the walls.
        let mut score = |r: f64| {
            let c = centre(r);
            let (circle, a, b) = (Circle { c, r }, l1.foot(c), l2.foot(c));
            res.clear();
            res.extend(pts.iter().step_by(step).map(|p| circle.arc_dist(a, b, *p)));
            mad(&mut res)
        };
        let (lo, hi) = (lo.max(1e-3), hi.max(lo.max(1e-3)));
        let mut best = score(r0);
        for k in 0..=FILLET_SCAN_STEPS {
            let cand = lo * (hi / lo).powf(k as f64 / FILLET_SCAN_STEPS as f64);
            let m = score(cand);
            if m < best {
                (r, best) = (cand, m);
            }
        }
        let start = Circle { c: centre(r), r };
        let cut = (3.0 * 1.4826 * best).max(floor);
        keep = pts
            .iter()
            .copied()
            .filter(|p| start.residual(*p).abs() <= cut)
            .collect();
        if keep.len() < 3 {
            keep = pts.to_vec();
        }
    }
    for round in 0..3 {
        for _ in 0..30 {
            let c = centre(r);
            let (mut jj, mut je) = (0.0, 0.0);
            for p in &keep {
                let q = sub(*p, c);
                let d = norm(q).max(1e-12);
                let e = d - r;
                let j = -dot(q, u) / d - 1.0;
                jj += j * j;
                je += j * e;
            }
            if jj <= 0.0 {
                return None;
            }
            let step = -je / jj;
            r = (r + step).max(1e-4);
            if step.abs() < 1e-9 {
                break;
            }
        }
        if round < 2 {
            let circle = Circle { c: centre(r), r };
            let mut res: Vec<f64> = keep.iter().map(|p| circle.residual(*p)).collect();
            let cut = (3.0 * 1.4826 * mad(&mut res)).max(floor);
            let next: Vec<[f64; 2]> = pts
                .iter()
                .copied()
                .filter(|p| circle.residual(*p).abs() <= cut)
                .collect();
            if next.len() < 3 {
                break;
            }
            keep = next;
        }
    }
    let c = centre(r);
    Some((Circle { c, r }, l1.foot(c), l2.foot(c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.35 m fillet between the x axis (arriving) and the y axis (leaving), 300 wall points on
    /// it with ±1 mm of scatter, and a clump of 150 points of clutter inside the turn (a cable
    /// bundle in the corner: corner seeds 28 and 29). Least squares over all of them, started from
    /// the free circle's radius, settles on a radius the clump pulls (0.435 m against 0.352 on
    /// corner seed 28, 3.5 cm off); the scan finds the radius most points agree on.
    #[test]
    fn the_fillet_scan_is_not_pulled_by_clutter_in_the_turn() {
        let (la, lb) = (
            Line {
                p: [-1.0, 0.0],
                d: [1.0, 0.0],
            },
            Line {
                p: [0.0, -1.0],
                d: [0.0, 1.0],
            },
        );
        let (c, r) = ([-0.35, 0.35], 0.35);
        let mut pts: Vec<[f64; 2]> = (0..300)
            .map(|k| {
                let t = (-90.0 + 90.0 * k as f64 / 299.0f64).to_radians();
                let e = if k % 2 == 0 { 0.001 } else { -0.001 };
                [c[0] + (r + e) * t.cos(), c[1] + (r + e) * t.sin()]
            })
            .collect();
        pts.extend((0..150).map(|k| {
            let (a, b) = ((k % 15) as f64 * 0.004, (k / 15) as f64 * 0.004);
            [-0.32 + a, 0.08 + b]
        }));
        let r0 = fit_circle(&pts).map(|c| c.0.r).unwrap().min(0.8);
        let (plain, ..) = fit_fillet(&la, &lb, &pts, r0, 0.002, None).unwrap();
        assert!(
            (plain.r - r).abs() > 0.02,
            "premise: plain fit r {} (r0 {r0})",
            plain.r
        );
        let (scanned, t1, t2) = fit_fillet(&la, &lb, &pts, r0, 0.002, Some((0.01, 0.8))).unwrap();
        assert!((scanned.r - r).abs() < 0.003, "scanned r {}", scanned.r);
        assert!(
            dist2(t1, [-r, 0.0]) < 0.003 && dist2(t2, [0.0, r]) < 0.003,
            "{t1:?} {t2:?}"
        );
    }

    /// A 0.108 m reflex fillet (the x axis arriving, turning right onto the negative y axis) whose
    /// turn shows only two clumps of wall points (cross seed 62: 41 points, 1.2 cm band). A 2.2 cm
    /// fillet's circle passes through both clumps too, behind its arc (inside the wall), and least
    /// squares from the free circle's small radius stays there (3.6 cm off); by their distance
    /// to the arc itself no point is on it, and the scan finds the true radius.
    #[test]
    fn two_clumps_on_a_fillet_are_not_on_a_small_circle_behind_it() {
        let (la, lb) = (
            Line {
                p: [-1.0, 0.0],
                d: [1.0, 0.0],
            },
            Line {
                p: [0.0, 1.0],
                d: [0.0, -1.0],
            },
        );
        let mut pts = Vec::new();
        for (k, centre) in [[-0.043, -0.022], [-0.020, -0.047]].iter().enumerate() {
            pts.extend((0..20).map(|i| {
                let e = [
                    ((i * 7 + k) % 5) as f64 * 0.0007 - 0.0014,
                    ((i * 3) % 5) as f64 * 0.0007 - 0.0014,
                ];
                [centre[0] + e[0], centre[1] + e[1]]
            }));
        }
        let (small, a, b) = fit_fillet(&la, &lb, &pts, 0.02, 0.002, None).unwrap();
        assert!((small.r - 0.022).abs() < 0.004, "premise: small r {}", small.r);
        assert!(
            pts.iter().all(|q| small.residual(*q).abs() < 0.006),
            "premise: on its circle"
        );
        assert!(
            pts.iter().all(|q| small.arc_dist(a, b, *q) > 0.012),
            "premise: not on its arc"
        );
        let (big, a, b) = fit_fillet(&la, &lb, &pts, 0.02, 0.002, Some((0.01, 0.8))).unwrap();
        assert!((big.r - 0.108).abs() < 0.004, "scanned r {}", big.r);
        assert!(pts.iter().all(|q| big.arc_dist(a, b, *q) < 0.004));
    }

    #[test]
    fn arc_distance_is_to_the_arc_not_the_circle() {
        let c = Circle {
            c: [0.0, 0.0],
            r: 1.0,
        };
        let (a, b) = ([1.0, 0.0], [0.0, 1.0]);
        assert!((c.arc_dist(a, b, [0.8, 0.8]) - (0.8f64.hypot(0.8) - 1.0)).abs() < 1e-12);
        assert!((c.arc_dist(b, a, [0.8, 0.8]) - (0.8f64.hypot(0.8) - 1.0)).abs() < 1e-12);
        // on the circle, behind the arc: as far as the nearer end
        assert!((c.arc_dist(a, b, [-1.0, 0.0]) - 1.0f64.hypot(1.0)).abs() < 1e-12);
        assert!((c.arc_dist(a, b, [0.0, -1.0]) - 1.0f64.hypot(1.0)).abs() < 1e-12);
    }

    fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
        norm(sub(a, b))
    }
}
