//! The well's design: every dimension and object of a sample well drawn from the seed, in the
//! design frame (junction centre at the plan origin, floor at z = 0, walls axis-aligned).
//!
//! Each part draws from its own random stream of the seed, so the shell does not change when the
//! cable model changes, and toggling a defect never moves anything else.

use super::geom::{point_segment, segment_segment, v2, v3, V2, V3};
use super::outline::{Outline, Piece};
use super::path::{arc_lengths2, arc_lengths3, fillet, min_bend_radius, Profile};
use super::scene::Pit;
use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::types::WellKind;
use std::f64::consts::PI;

/// Plan distance the cable model continues behind an end wall (the duct), hidden from the scanner.
pub const WALL_DEPTH: f64 = 0.12;
/// Sampling of plan paths and profiles.
const PLAN_STEP: f64 = 0.004;
/// Spacing of the cable centreline polyline (3-D) used for ray casting and the truth.
pub const CABLE_STEP: f64 = 0.015;
/// Smallest bend radius a cable may have.
pub const MIN_BEND: f64 = 0.4;

#[derive(Debug, Clone)]
pub struct Arm {
    /// Outward unit direction (axis-aligned).
    pub dir: V2,
    pub end_center: V2,
    pub width: f64,
    /// Distance from the junction centre to the end wall.
    pub length: f64,
}

impl Arm {
    /// Left-hand lateral unit vector (seen looking outward).
    pub fn lat(&self) -> V2 {
        self.dir.perp()
    }
    /// Signed distance of a plan point behind the end wall (positive = inside the wall / duct).
    pub fn behind(&self, p: V2) -> f64 {
        (p - self.end_center).dot(self.dir)
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Aabb {
    pub min: V3,
    pub max: V3,
}

impl Aabb {
    pub fn distance(&self, p: V3) -> f64 {
        let dx = (self.min.x - p.x).max(0.0).max(p.x - self.max.x);
        let dy = (self.min.y - p.y).max(0.0).max(p.y - self.max.y);
        let dz = (self.min.z - p.z).max(0.0).max(p.z - self.max.z);
        (dx * dx + dy * dy + dz * dz).sqrt()
    }
    fn plan_distance(&self, p: V2) -> f64 {
        let dx = (self.min.x - p.x).max(0.0).max(p.x - self.max.x);
        let dy = (self.min.y - p.y).max(0.0).max(p.y - self.max.y);
        (dx * dx + dy * dy).sqrt()
    }
    fn contains_plan(&self, p: V2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Capsule {
    pub a: V3,
    pub b: V3,
    pub r: f64,
}

/// A cable rack on a side wall: vertical posts with horizontal arms at the well's rack levels.
#[derive(Debug, Clone)]
pub struct Rack {
    pub a: V2,
    pub b: V2,
    /// Inward unit normal of the wall.
    pub normal: V2,
    /// Positions of the posts along the wall from `a` (m).
    pub posts: Vec<f64>,
}

/// A bracket arm (the part cables rest on).
#[derive(Debug, Clone, Copy)]
pub struct BracketArm {
    pub bx: Aabb,
    pub top: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Drops from its ducts and lies on the floor.
    Floor,
    /// Rests on bracket arms along a wall, sagging between them.
    Rack,
    /// Hangs freely from duct to duct with a catenary-like sag.
    Hanging,
}

impl Mode {
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Floor => "floor",
            Mode::Rack => "rack",
            Mode::Hanging => "hanging",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Cable {
    pub radius: f64,
    /// Centreline polyline used for ray casting (continues `WALL_DEPTH` into both end walls).
    pub points: Vec<V3>,
    /// Truth arc length at each of `points` (negative before the first wall crossing).
    pub s: Vec<f64>,
    /// The centreline clipped at the end walls (the truth).
    pub truth: Vec<V3>,
    pub length: f64,
    pub gaps: Vec<[f64; 2]>,
    pub arms: [usize; 2],
    pub mode: Mode,
    /// The cable this one lies against (bundle partner), if any.
    pub partner: Option<usize>,
}

#[derive(Debug, Clone, Copy)]
pub struct Station {
    pub pos: V3,
    /// Azimuth of the scanner's zero direction in the design frame (rad).
    pub heading: f64,
}

#[derive(Debug, Clone)]
pub struct Design {
    pub kind: WellKind,
    pub height: f64,
    pub outline: Outline,
    pub arms: Vec<Arm>,
    pub neck_center: V2,
    pub neck_radius: f64,
    pub neck_top: f64,
    pub ladder: Vec<Capsule>,
    pub racks: Vec<Rack>,
    pub rack_levels: Vec<f64>,
    pub rack_depth: f64,
    /// Posts (flat against the wall) and arms, all as boxes.
    pub bracket_boxes: Vec<Aabb>,
    pub bracket_arms: Vec<BracketArm>,
    pub pit: Option<Pit>,
    pub floor_box: Option<Aabb>,
    /// Debris blobs: centre and semi-axes.
    pub blobs: Vec<(V3, V3)>,
    pub cables: Vec<Cable>,
    pub stations: Vec<Station>,
}

fn arm_len(rng: &mut Rng, min: f64) -> f64 {
    let u = rng.f64();
    (1.3 + 3.2 * u.powf(1.8)).clamp(min, 4.5)
}

/// Draws the whole design of a well of `kind` from `seed`.
pub fn design(kind: WellKind, seed: u64, stations: Option<usize>) -> Result<Design> {
    if !WellKind::SAMPLE_KINDS.contains(&kind) {
        return Err(Error::Invalid(format!(
            "wellbim sample cannot make a `{kind}` well (use straight, corner, tee or cross)"
        )));
    }
    if let Some(n) = stations {
        if !(1..=2).contains(&n) {
            return Err(Error::Invalid(format!("--stations must be 1 or 2, got {n}")));
        }
    }
    // Each kind gets its own wells for the same seed.
    let kind_no = WellKind::SAMPLE_KINDS
        .iter()
        .position(|k| *k == kind)
        .unwrap_or(0) as u64;
    let seed = seed ^ (kind_no + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rs = Rng::stream(seed, 1);
    let wx = rs.range(1.1, 1.8);
    let wy = rs.range(1.1, 1.8);
    let height = rs.range(1.8, 2.6);
    let (hx, hy) = (0.5 * wx, 0.5 * wy);
    let (vertices, radii, arms): (Vec<V2>, Vec<f64>, Vec<Arm>);
    let mk = |dir: V2, length: f64, width: f64| Arm {
        dir,
        end_center: dir * length,
        width,
        length,
    };
    let (ex, ey) = (v2(1.0, 0.0), v2(0.0, 1.0));
    match kind {
        WellKind::Straight => {
            let l0 = arm_len(&mut rs, 1.3);
            let l1 = arm_len(&mut rs, 1.3);
            vertices = vec![v2(-l1, -hx), v2(l0, -hx), v2(l0, hx), v2(-l1, hx)];
            radii = vec![0.0; 4];
            arms = vec![mk(ex, l0, wx), mk(-ex, l1, wx)];
        }
        WellKind::Corner => {
            let l0 = arm_len(&mut rs, hy + 0.8);
            let l1 = arm_len(&mut rs, hx + 0.8);
            let ro = rs.range(0.3, (0.6 * wx.min(wy)).min(0.8));
            let r_in = rs.range(0.1, 0.3);
            vertices = vec![
                v2(-hy, -hx),
                v2(l0, -hx),
                v2(l0, hx),
                v2(hy, hx),
                v2(hy, l1),
                v2(-hy, l1),
            ];
            radii = vec![ro, 0.0, 0.0, r_in, 0.0, 0.0];
            arms = vec![mk(ex, l0, wx), mk(ey, l1, wy)];
        }
        WellKind::Tee => {
            let l0 = arm_len(&mut rs, hy + 0.8);
            let l1 = arm_len(&mut rs, hx + 0.8);
            let l2 = arm_len(&mut rs, hy + 0.8);
            let (r1, r2) = (rs.range(0.1, 0.3), rs.range(0.1, 0.3));
            vertices = vec![
                v2(-l2, -hx),
                v2(l0, -hx),
                v2(l0, hx),
                v2(hy, hx),
                v2(hy, l1),
                v2(-hy, l1),
                v2(-hy, hx),
                v2(-l2, hx),
            ];
            radii = vec![0.0, 0.0, 0.0, r1, 0.0, 0.0, r2, 0.0];
            arms = vec![mk(ex, l0, wx), mk(ey, l1, wy), mk(-ex, l2, wx)];
        }
        _ => {
            let l0 = arm_len(&mut rs, hy + 0.8);
            let l1 = arm_len(&mut rs, hx + 0.8);
            let l2 = arm_len(&mut rs, hy + 0.8);
            let l3 = arm_len(&mut rs, hx + 0.8);
            let r: Vec<f64> = (0..4).map(|_| rs.range(0.1, 0.3)).collect();
            vertices = vec![
                v2(-l2, -hx),
                v2(-hy, -hx),
                v2(-hy, -l3),
                v2(hy, -l3),
                v2(hy, -hx),
                v2(l0, -hx),
                v2(l0, hx),
                v2(hy, hx),
                v2(hy, l1),
                v2(-hy, l1),
                v2(-hy, hx),
                v2(-l2, hx),
            ];
            radii = vec![0.0, r[0], 0.0, 0.0, r[1], 0.0, 0.0, r[2], 0.0, 0.0, r[3], 0.0];
            arms = vec![mk(ex, l0, wx), mk(ey, l1, wy), mk(-ex, l2, wx), mk(-ey, l3, wy)];
        }
    }
    let outline = Outline::rounded(&vertices, &radii);

    let mut d = Design {
        kind,
        height,
        outline,
        arms,
        neck_center: v2(0.0, 0.0),
        neck_radius: 0.35,
        neck_top: height + 0.5,
        ladder: Vec::new(),
        racks: Vec::new(),
        rack_levels: Vec::new(),
        rack_depth: 0.3,
        bracket_boxes: Vec::new(),
        bracket_arms: Vec::new(),
        pit: None,
        floor_box: None,
        blobs: Vec::new(),
        cables: Vec::new(),
        stations: Vec::new(),
    };
    place_neck_and_ladder(&mut d, &mut Rng::stream(seed, 2));
    place_racks(&mut d, &mut Rng::stream(seed, 3));
    place_cables(&mut d, &mut Rng::stream(seed, 4));
    place_clutter(&mut d, &mut Rng::stream(seed, 5));
    let mut rst = Rng::stream(seed, 6);
    let n_st = stations.unwrap_or_else(|| if rst.chance(0.4) { 2 } else { 1 });
    place_stations(&mut d, &mut rst, n_st);
    Ok(d)
}

fn bbox(outline: &Outline) -> (V2, V2) {
    let mut lo = v2(f64::INFINITY, f64::INFINITY);
    let mut hi = v2(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in &outline.polygon {
        lo = v2(lo.x.min(p.x), lo.y.min(p.y));
        hi = v2(hi.x.max(p.x), hi.y.max(p.y));
    }
    (lo, hi)
}

fn place_neck_and_ladder(d: &mut Design, rng: &mut Rng) {
    let rn = rng.range(0.3, 0.4);
    let (lo, hi) = bbox(&d.outline);
    let mut found = None;
    for _ in 0..2000 {
        let c = v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
        let sd = d.outline.signed_distance(c);
        if sd < rn + 0.06 || sd > rn + 0.3 {
            continue;
        }
        let (pi, _) = d.outline.nearest_piece(c);
        if let Piece::Line { a, b } = d.outline.pieces[pi] {
            // Keep the shaft away from the end walls (where the cables come in).
            if d.arms.iter().any(|arm| arm.behind(c) > -(rn + 0.25)) {
                continue;
            }
            found = Some((c, a, b));
            break;
        }
    }
    let (c, a, b) = found.unwrap_or_else(|| {
        // Fallback that always fits: halfway along arm 0, near its right-hand wall.
        let arm = &d.arms[0];
        let c = arm.dir * (0.5 * arm.length) - arm.lat() * (0.5 * arm.width - rn - 0.1);
        let a = arm.dir * arm.length - arm.lat() * (0.5 * arm.width);
        (c, a, a - arm.dir)
    });
    d.neck_center = c;
    d.neck_radius = rn;
    d.neck_top = d.height + 0.5;
    // Ladder between the shaft centre and its wall, in a plane parallel to that wall.
    let t = (b - a).unit();
    let n_in = t.perp();
    let off = rng.range(0.08, 0.15);
    let q = c - n_in * off;
    let rail_r = 0.02;
    let hw = rng
        .range(0.17, 0.2)
        .min(((rn - 0.045).powi(2) - off * off).max(0.01).sqrt());
    let top = d.neck_top - 0.05;
    let r0 = q + t * hw;
    let r1 = q - t * hw;
    d.ladder.push(Capsule {
        a: r0.with_z(0.0),
        b: r0.with_z(top),
        r: rail_r,
    });
    d.ladder.push(Capsule {
        a: r1.with_z(0.0),
        b: r1.with_z(top),
        r: rail_r,
    });
    let pitch = rng.range(0.25, 0.3);
    let mut z = rng.range(0.25, 0.35);
    while z < top - 0.1 {
        d.ladder.push(Capsule {
            a: r0.with_z(z),
            b: r1.with_z(z),
            r: 0.013,
        });
        z += pitch;
    }
}

/// True when a cable of radius `r` through `p` cuts into the bracket `bx` (2 mm of contact allowed:
/// rack cables rest on the arms).
fn bracket_blocks(bx: &Aabb, p: V3, r: f64) -> bool {
    bx.distance(p) < r - 0.002
}

/// True when a cable of radius `r` along `pts` keeps clear of every ladder rail and rung.
fn ladder_clear(d: &Design, pts: &[V3], r: f64) -> bool {
    d.ladder
        .iter()
        .all(|c| clear_of(pts, &[c.a, c.b], r + c.r + 0.02))
}

fn capsule_box_distance(c: &Capsule, bx: &Aabb) -> f64 {
    let n = (((c.b - c.a).norm() / 0.02).ceil() as usize).max(1);
    (0..=n)
        .map(|k| bx.distance(c.a + (c.b - c.a) * (k as f64 / n as f64)) - c.r)
        .fold(f64::INFINITY, f64::min)
}

fn place_racks(d: &mut Design, rng: &mut Rng) {
    if rng.chance(0.12) {
        return; // some wells have no racks at all
    }
    let n_lev = 1 + rng.below(3);
    let mut levels = Vec::new();
    let mut z = rng.range(0.35, 0.6);
    for _ in 0..n_lev {
        if z > d.height - 0.45 {
            break;
        }
        levels.push(z);
        z += rng.range(0.28, 0.4);
    }
    let depth = rng.range(0.22, 0.38);
    let spacing = rng.range(0.55, 0.9);
    d.rack_levels = levels.clone();
    d.rack_depth = depth;
    // Candidate walls: straight pieces that are not end walls.
    let mut walls: Vec<(V2, V2)> = Vec::new();
    for pc in &d.outline.pieces {
        if let Piece::Line { a, b } = *pc {
            let len = (b - a).norm();
            let n_in = (b - a).unit().perp();
            let mid = (a + b) * 0.5;
            let end_wall = d
                .arms
                .iter()
                .any(|arm| arm.behind(mid).abs() < 1e-6 && n_in.dot(arm.dir) < -0.99);
            if !end_wall && len >= 0.9 {
                walls.push((a, b));
            }
        }
    }
    let mut chosen: Vec<usize> = (0..walls.len()).filter(|_| rng.chance(0.55)).collect();
    if chosen.is_empty() && !walls.is_empty() {
        let longest = (0..walls.len())
            .max_by(|&i, &j| {
                let li = (walls[i].1 - walls[i].0).norm();
                let lj = (walls[j].1 - walls[j].0).norm();
                li.total_cmp(&lj)
            })
            .unwrap_or(0);
        chosen.push(longest);
    }
    for wi in chosen {
        let (a, b) = walls[wi];
        let len = (b - a).norm();
        let t = (b - a).unit();
        let n_in = t.perp();
        let usable = len - 0.3;
        let np = (usable / spacing).floor() as usize + 1;
        let start = 0.15 + 0.5 * (usable - (np - 1) as f64 * spacing);
        let mut posts = Vec::new();
        for k in 0..np {
            let pos = start + k as f64 * spacing;
            let base = a + t * pos;
            let rect = |w: f64, d0: f64, d1: f64, z0: f64, z1: f64| {
                let p0 = base - t * (0.5 * w) + n_in * d0;
                let p1 = base + t * (0.5 * w) + n_in * d1;
                Aabb {
                    min: v3(p0.x.min(p1.x), p0.y.min(p1.y), z0),
                    max: v3(p0.x.max(p1.x), p0.y.max(p1.y), z1),
                }
            };
            let post = rect(0.05, -0.01, 0.03, 0.15, d.height - 0.12);
            let arms: Vec<BracketArm> = levels
                .iter()
                .map(|&top| BracketArm {
                    bx: rect(0.04, 0.0, depth, top - 0.03, top),
                    top,
                })
                .collect();
            let clear = d.ladder.iter().all(|c| {
                capsule_box_distance(c, &post) > 0.05
                    && arms.iter().all(|ba| capsule_box_distance(c, &ba.bx) > 0.05)
            });
            if !clear {
                continue;
            }
            posts.push(pos);
            d.bracket_boxes.push(post);
            for ba in arms {
                d.bracket_boxes.push(ba.bx);
                d.bracket_arms.push(ba);
            }
        }
        if !posts.is_empty() {
            d.racks.push(Rack {
                a,
                b,
                normal: n_in,
                posts,
            });
        }
    }
}

/// A candidate cable before validation: dense plan path, heights and plan arc lengths.
struct Route {
    plan: Vec<V2>,
    z: Vec<f64>,
    arms: [usize; 2],
    mode: Mode,
    radius: f64,
    /// For rack cables: a point on the rack wall and its inward normal.
    rack_line: Option<(V2, V2)>,
}

impl Route {
    fn dense3(&self) -> Vec<V3> {
        self.plan.iter().zip(&self.z).map(|(p, &z)| p.with_z(z)).collect()
    }
}

/// `jog` is the angle of a straight well's lateral jog and where along the free length it starts
/// (0..1); `margin` the straight run kept from each end wall before a jog.
#[allow(clippy::too_many_arguments)]
fn plan_path(
    d: &Design,
    a: usize,
    b: usize,
    ua: f64,
    ub: f64,
    rp: f64,
    jog: (f64, f64),
    margin: f64,
) -> Option<Vec<V2>> {
    let (aa, ab) = (&d.arms[a], &d.arms[b]);
    let a0 = aa.end_center + aa.lat() * ua;
    let b0 = ab.end_center + ab.lat() * ub;
    let start = a0 + aa.dir * WALL_DEPTH;
    let end = b0 + ab.dir * WALL_DEPTH;
    let ctrl: Vec<V2>;
    let radii: Vec<f64>;
    if aa.dir.dot(ab.dir) < -0.99 {
        let delta = (b0 - a0).dot(aa.lat());
        if delta.abs() < 1e-9 {
            ctrl = vec![start, end];
            radii = vec![];
        } else {
            let dax = (a0 - b0).dot(aa.dir);
            let jl = delta.abs() / jog.0.tan();
            let room = dax - jl - 2.0 * margin;
            if room <= 0.0 {
                return None;
            }
            let x1 = margin + room * jog.1;
            let j1 = a0 - aa.dir * x1;
            let j2 = j1 - aa.dir * jl + aa.lat() * delta;
            ctrl = vec![start, j1, j2, end];
            radii = vec![rp, rp];
        }
    } else {
        let denom = aa.dir.dot(ab.lat());
        if denom.abs() < 1e-9 {
            return None;
        }
        let t = (b0 - a0).dot(ab.lat()) / denom;
        let c = a0 + aa.dir * t;
        if aa.behind(c) > -(0.25 + 0.5 * rp) || ab.behind(c) > -(0.25 + 0.5 * rp) {
            return None;
        }
        ctrl = vec![start, c, end];
        radii = vec![rp];
    }
    fillet(&ctrl, &radii, PLAN_STEP)
}

/// sin² sag between consecutive supports (plan arc lengths) with amplitude `k·span²` (≤ `cap`).
fn sag_at(s: f64, supports: &[f64], k: f64, cap: f64) -> f64 {
    let i = supports.partition_point(|&x| x <= s);
    if i == 0 || i >= supports.len() {
        return 0.0;
    }
    let (s0, s1) = (supports[i - 1], supports[i]);
    let span = s1 - s0;
    if span <= 0.0 {
        return 0.0;
    }
    let amp = (k * span * span).min(cap);
    let u = (s - s0) / span;
    -amp * (PI * u).sin().powi(2)
}

fn random_lateral(rng: &mut Rng, arm: &Arm, r: f64) -> f64 {
    let h = 0.5 * arm.width - r - 0.03;
    rng.range(-h, h)
}

fn make_route(d: &Design, rng: &mut Rng, r: f64) -> Option<Route> {
    let n_arms = d.arms.len();
    let a = rng.below(n_arms);
    let mut b = rng.below(n_arms - 1);
    if b >= a {
        b += 1;
    }
    let roll = rng.f64();
    let mode = if roll < 0.45 {
        Mode::Floor
    } else if roll < 0.75 && !d.racks.is_empty() && !d.rack_levels.is_empty() {
        Mode::Rack
    } else {
        Mode::Hanging
    };
    let rp = rng.range(0.45, 1.2);
    let jog = (rng.range(25f64.to_radians(), 50f64.to_radians()), rng.f64());
    let h = d.height;
    match mode {
        Mode::Rack => {
            // Pick a rack wall parallel to an arm, run along it at one level.
            let rack = &d.racks[rng.below(d.racks.len())];
            let level = d.rack_levels[rng.below(d.rack_levels.len())];
            let lo = 0.03 + r + 0.01;
            let hi = d.rack_depth - 0.03;
            if hi <= lo {
                return None;
            }
            let e = rng.range(lo, hi);
            let t = (rack.b - rack.a).unit();
            let mid = (rack.a + rack.b) * 0.5;
            let cands: Vec<usize> = (0..n_arms)
                .filter(|&i| d.arms[i].dir.dot(t).abs() > 0.99 && mid.dot(d.arms[i].dir) > -0.5)
                .collect();
            if cands.is_empty() {
                return None;
            }
            let a = cands[rng.below(cands.len())];
            let mut b = rng.below(n_arms - 1);
            if b >= a {
                b += 1;
            }
            let line_pt = rack.a + rack.normal * e;
            let ua = (line_pt - d.arms[a].end_center).dot(d.arms[a].lat());
            let ub = if d.arms[a].dir.dot(d.arms[b].dir) < -0.99 {
                (line_pt - d.arms[b].end_center).dot(d.arms[b].lat())
            } else {
                // Prefer a rack wall of arm b; else anywhere across it.
                let tb = d.arms[b].dir;
                let other: Vec<&Rack> = d
                    .racks
                    .iter()
                    .filter(|rk| (rk.b - rk.a).unit().dot(tb).abs() > 0.99)
                    .collect();
                if !other.is_empty() && rng.chance(0.7) {
                    let rk = other[rng.below(other.len())];
                    (rk.a + rk.normal * e - d.arms[b].end_center).dot(d.arms[b].lat())
                } else {
                    random_lateral(rng, &d.arms[b], r)
                }
            };
            let lim = |arm: &Arm, u: f64| u.abs() <= 0.5 * arm.width - r;
            if !lim(&d.arms[a], ua) || !lim(&d.arms[b], ub) {
                return None;
            }
            let plan = plan_path(d, a, b, ua, ub, rp, jog, 0.35)?;
            let s = arc_lengths2(&plan);
            let total = *s.last()?;
            let zc = level + r;
            // Supports: bracket arms at this level under the path.
            let mut supports = vec![WALL_DEPTH];
            for ba in &d.bracket_arms {
                if (ba.top - level).abs() > 1e-9 {
                    continue;
                }
                let (mut acc, mut n) = (0.0, 0usize);
                for (p, &si) in plan.iter().zip(&s) {
                    if ba.bx.contains_plan(*p) {
                        acc += si;
                        n += 1;
                    }
                }
                if n > 0 {
                    supports.push(acc / n as f64);
                }
            }
            supports.push(total - WALL_DEPTH);
            supports.sort_by(f64::total_cmp);
            let k = rng.range(0.008, 0.03);
            let cap = (zc - r - 0.05).min(0.25);
            let z = s.iter().map(|&si| zc + sag_at(si, &supports, k, cap)).collect();
            Some(Route {
                plan,
                z,
                arms: [a, b],
                mode,
                radius: r,
                rack_line: Some((rack.a, rack.normal)),
            })
        }
        Mode::Floor | Mode::Hanging => {
            let ua = if mode == Mode::Floor && rng.chance(0.25) {
                let side = if rng.chance(0.5) { 1.0 } else { -1.0 };
                side * (0.5 * d.arms[a].width - r)
            } else {
                random_lateral(rng, &d.arms[a], r)
            };
            let ub = if d.arms[a].dir.dot(d.arms[b].dir) < -0.99 && rng.chance(0.6) {
                // Straight through.
                (d.arms[a].end_center + d.arms[a].lat() * ua - d.arms[b].end_center).dot(d.arms[b].lat())
            } else {
                random_lateral(rng, &d.arms[b], r)
            };
            if ub.abs() > 0.5 * d.arms[b].width - r {
                return None;
            }
            let plan = plan_path(d, a, b, ua, ub, rp, jog, 0.35)?;
            let s = arc_lengths2(&plan);
            let total = *s.last()?;
            let z: Vec<f64> = if mode == Mode::Floor {
                let duct = |rng: &mut Rng| {
                    if rng.chance(0.2) {
                        r
                    } else {
                        rng.range(r + 0.2, (h - 0.4).min(1.0))
                    }
                };
                let z0 = duct(rng);
                let z1 = duct(rng);
                let rv = rng.range(0.42, 0.8);
                let mut ctrl = vec![v2(0.0, z0)];
                let mut radii = Vec::new();
                let sa = WALL_DEPTH + rng.range(0.02, 0.2);
                let sb = WALL_DEPTH + rng.range(0.02, 0.2);
                let phi0 = rng.range(40f64.to_radians(), 75f64.to_radians());
                let phi1 = rng.range(40f64.to_radians(), 75f64.to_radians());
                if z0 > r + 1e-9 {
                    let c1 = sa + rv * (0.5 * phi0).tan();
                    ctrl.push(v2(c1, z0));
                    ctrl.push(v2(c1 + (z0 - r) / phi0.tan(), r));
                    radii.extend([rv, rv]);
                }
                if z1 > r + 1e-9 {
                    let c4 = total - sb - rv * (0.5 * phi1).tan();
                    ctrl.push(v2(c4 - (z1 - r) / phi1.tan(), r));
                    ctrl.push(v2(c4, z1));
                    radii.extend([rv, rv]);
                }
                ctrl.push(v2(total, z1));
                if ctrl.windows(2).any(|w| w[1].x <= w[0].x) {
                    return None;
                }
                let prof = Profile::new(fillet(&ctrl, &radii, PLAN_STEP)?)?;
                s.iter().map(|&si| prof.z(si)).collect()
            } else {
                let zlo = (r + 0.35).max(0.4);
                let zhi = h - 0.3 - r;
                if zhi <= zlo {
                    return None;
                }
                let z0 = rng.range(zlo, zhi);
                let z1 = rng.range(zlo, zhi);
                let rv = rng.range(0.6, 1.5);
                let c1 = WALL_DEPTH + rng.range(0.05, 0.25) + 0.3;
                let c2 = total - WALL_DEPTH - rng.range(0.05, 0.25) - 0.3;
                if c2 <= c1 + 0.1 {
                    return None;
                }
                let ctrl = vec![v2(0.0, z0), v2(c1, z0), v2(c2, z1), v2(total, z1)];
                let prof = Profile::new(fillet(&ctrl, &[rv, rv], PLAN_STEP)?)?;
                let span = total - 2.0 * WALL_DEPTH;
                let amp = (span * rng.range(0.02, 0.07)).min(z0.min(z1) - r - 0.1);
                let supports = [WALL_DEPTH, total - WALL_DEPTH];
                let k = amp.max(0.0) / (span * span);
                s.iter()
                    .map(|&si| prof.z(si) + sag_at(si, &supports, k, 1.0))
                    .collect()
            };
            Some(Route {
                plan,
                z,
                arms: [a, b],
                mode,
                radius: r,
                rack_line: None,
            })
        }
    }
}

/// A cable lying against `lead` (tangent, parallel): same path offset sideways.
fn companion(lead: &Route, r2: f64, side: f64) -> Route {
    let r1 = lead.radius;
    let (dl, dz) = match lead.mode {
        Mode::Hanging => (r1 + r2, 0.0),
        _ => (2.0 * (r1 * r2).sqrt(), r2 - r1),
    };
    let n = lead.plan.len();
    let plan = (0..n)
        .map(|i| {
            let a = lead.plan[i.saturating_sub(1)];
            let b = lead.plan[(i + 1).min(n - 1)];
            let nrm = (b - a).unit().perp();
            lead.plan[i] + nrm * (side * dl)
        })
        .collect();
    Route {
        plan,
        z: lead.z.iter().map(|z| z + dz).collect(),
        arms: lead.arms,
        mode: lead.mode,
        radius: r2,
        rack_line: lead.rack_line,
    }
}

/// Keeps dense samples about `CABLE_STEP` apart, never more than 2 cm (dense steps are shorter).
fn decimate(dense: &[V3]) -> Vec<V3> {
    let n = dense.len();
    let mut out = vec![dense[0]];
    let mut acc = 0.0;
    for i in 1..n {
        acc += (dense[i] - dense[i - 1]).norm();
        let next = if i + 1 < n {
            (dense[i + 1] - dense[i]).norm()
        } else {
            0.0
        };
        if i == n - 1 {
            if acc < 0.2 * CABLE_STEP && out.len() > 1 {
                out.pop();
            }
            out.push(dense[i]);
        } else if acc >= CABLE_STEP || acc + next > 0.02 {
            out.push(dense[i]);
            acc = 0.0;
        }
    }
    out
}

/// Chunked polyline clearance test: true when every pair of points of `a` and `b` is ≥ `thr` apart.
fn clear_of(a: &[V3], b: &[V3], thr: f64) -> bool {
    const C: usize = 16;
    let chunk_box = |p: &[V3], i: usize| {
        let end = (i + C + 1).min(p.len());
        let mut lo = p[i];
        let mut hi = p[i];
        for q in &p[i..end] {
            lo = v3(lo.x.min(q.x), lo.y.min(q.y), lo.z.min(q.z));
            hi = v3(hi.x.max(q.x), hi.y.max(q.y), hi.z.max(q.z));
        }
        (lo, hi, end)
    };
    let ca: Vec<_> = (0..a.len().saturating_sub(1))
        .step_by(C)
        .map(|i| (i, chunk_box(a, i)))
        .collect();
    let cb: Vec<_> = (0..b.len().saturating_sub(1))
        .step_by(C)
        .map(|i| (i, chunk_box(b, i)))
        .collect();
    for &(ia, (la, ha, ea)) in &ca {
        for &(ib, (lb, hb, eb)) in &cb {
            let gx = (lb.x - ha.x).max(la.x - hb.x).max(0.0);
            let gy = (lb.y - ha.y).max(la.y - hb.y).max(0.0);
            let gz = (lb.z - ha.z).max(la.z - hb.z).max(0.0);
            if gx * gx + gy * gy + gz * gz >= thr * thr {
                continue;
            }
            for i in ia..ea - 1 {
                for j in ib..eb - 1 {
                    if segment_segment(a[i], a[i + 1], b[j], b[j + 1]) < thr {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// Checks a route against the chamber and everything placed so far; returns the cable on success.
fn accept(d: &Design, route: &Route, partner: Option<usize>) -> Option<Cable> {
    accept_among(d, route, partner, true)
}

/// [`accept`], checking the ladder and the brackets only when `clutter` is set.
fn accept_among(d: &Design, route: &Route, partner: Option<usize>, clutter: bool) -> Option<Cable> {
    let r = route.radius;
    let dense = route.dense3();
    let s_dense = arc_lengths3(&dense);
    if min_bend_radius(&dense, &s_dense, 0.05) < MIN_BEND - 1e-3 {
        return None;
    }
    let pts = decimate(&dense);
    let (arm_a, arm_b) = (&d.arms[route.arms[0]], &d.arms[route.arms[1]]);
    for p in &pts {
        if p.z - r < -1e-9 || p.z + r > d.height - 0.05 {
            return None;
        }
        let q = p.xy();
        let near_a = arm_a.behind(q) > -(r + 0.02);
        let near_b = arm_b.behind(q) > -(r + 0.02);
        if near_a || near_b {
            let arm = if near_a { arm_a } else { arm_b };
            if (q - arm.end_center).dot(arm.lat()).abs() > 0.5 * arm.width - r + 1e-9 {
                return None;
            }
            if arm.behind(q) < 0.0 && d.outline.signed_distance(q) < -1e-9 {
                return None;
            }
        } else if d.outline.signed_distance(q) < r - 1e-6 {
            return None;
        }
        if clutter && d.bracket_boxes.iter().any(|bx| bracket_blocks(bx, *p, r)) {
            return None;
        }
    }
    if clutter && !ladder_clear(d, &pts, r) {
        return None;
    }
    for (i, other) in d.cables.iter().enumerate() {
        if Some(i) == partner {
            continue;
        }
        if !clear_of(&pts, &other.points, r + other.radius + 0.01) {
            return None;
        }
    }
    // Clip at the end walls.
    let s3 = arc_lengths3(&pts);
    let n = pts.len();
    let fa: Vec<f64> = pts.iter().map(|p| arm_a.behind(p.xy())).collect();
    let fb: Vec<f64> = pts.iter().map(|p| arm_b.behind(p.xy())).collect();
    let i0 = fa.iter().position(|&f| f <= 0.0)?;
    let i1 = fb.iter().rposition(|&f| f <= 0.0)?;
    if i0 == 0 || i1 + 1 >= n || i1 <= i0 {
        return None;
    }
    let lam0 = fa[i0 - 1] / (fa[i0 - 1] - fa[i0]);
    let x0 = pts[i0 - 1] + (pts[i0] - pts[i0 - 1]) * lam0;
    let s_start = s3[i0 - 1] + (s3[i0] - s3[i0 - 1]) * lam0;
    let lam1 = fb[i1] / (fb[i1] - fb[i1 + 1]);
    let x1 = pts[i1] + (pts[i1 + 1] - pts[i1]) * lam1;
    let s_end = s3[i1] + (s3[i1 + 1] - s3[i1]) * lam1;
    let mut truth = vec![x0];
    for p in &pts[i0..=i1] {
        if (*p - *truth.last()?).norm() > 1e-6 {
            truth.push(*p);
        }
    }
    if (x1 - *truth.last()?).norm() > 1e-6 {
        truth.push(x1);
    }
    Some(Cable {
        radius: r,
        s: s3.iter().map(|s| s - s_start).collect(),
        points: pts,
        truth,
        length: s_end - s_start,
        gaps: Vec::new(),
        arms: route.arms,
        mode: route.mode,
        partner,
    })
}

fn draw_radius(rng: &mut Rng) -> f64 {
    0.02 + 0.04 * rng.f64().powf(1.3)
}

fn place_cables(d: &mut Design, rng: &mut Rng) {
    let target = 3 + rng.below(6);
    let mut attempts = 0;
    while d.cables.len() < target && attempts < 600 {
        attempts += 1;
        let r = draw_radius(rng);
        let Some(route) = make_route(d, rng, r) else {
            continue;
        };
        let Some(cable) = accept(d, &route, None) else {
            continue;
        };
        let lead_index = d.cables.len();
        d.cables.push(cable);
        // Bundle: a companion lying against it.
        if d.cables.len() < target && rng.chance(0.45) {
            let r2 = draw_radius(rng);
            let sides = if rng.chance(0.5) { [1.0, -1.0] } else { [-1.0, 1.0] };
            for side in sides {
                let comp = companion(&route, r2, side);
                if let Some((wp, wn)) = comp.rack_line {
                    // Rack cables: the companion must rest on the arms as well.
                    let k = (((WALL_DEPTH + 0.3) / PLAN_STEP) as usize).min(comp.plan.len() / 2);
                    let e2 = (comp.plan[k] - wp).dot(wn);
                    if e2 < 0.03 + r2 + 0.005 || e2 > d.rack_depth - 0.01 {
                        continue;
                    }
                }
                if let Some(mut c) = accept(d, &comp, Some(lead_index)) {
                    c.partner = Some(lead_index);
                    d.cables[lead_index].partner = Some(d.cables.len());
                    d.cables.push(c);
                    break;
                }
            }
        }
    }
    // Gaps: missing stretches, most often at bends.
    for c in &mut d.cables {
        let k = if rng.chance(0.35) {
            0
        } else if rng.chance(0.7) {
            1
        } else {
            2
        };
        let s = arc_lengths3(&c.truth);
        let bends: Vec<f64> = {
            let mut v = Vec::new();
            let n = c.truth.len();
            #[allow(clippy::needless_range_loop)]
            for i in 4..n.saturating_sub(4) {
                let (a, b, e) = (c.truth[i - 4], c.truth[i], c.truth[i + 4]);
                let cr = (a - b).cross(e - b).norm();
                if cr > 1e-12 {
                    let rad = (a - b).norm() * (e - b).norm() * (e - a).norm() / (2.0 * cr);
                    if rad < 1.5 {
                        v.push(s[i]);
                    }
                }
            }
            v
        };
        for _ in 0..k {
            let len = rng.range(0.05, 0.3);
            let centre = if !bends.is_empty() && rng.chance(0.65) {
                bends[rng.below(bends.len())]
            } else {
                rng.range(0.0, c.length)
            };
            let g0 = (centre - 0.5 * len).max(0.05);
            let g1 = (centre + 0.5 * len).min(c.length - 0.05);
            if g1 - g0 < 0.03 {
                continue;
            }
            if c.gaps.iter().any(|g| g0 < g[1] + 0.05 && g1 > g[0] - 0.05) {
                continue;
            }
            c.gaps.push([g0, g1]);
        }
        c.gaps.sort_by(|a, b| a[0].total_cmp(&b[0]));
    }
}

fn cable_plan_clear(d: &Design, q: V2, margin: f64, floor_only: bool) -> bool {
    d.cables.iter().all(|c| {
        c.points
            .iter()
            .all(|p| (floor_only && p.z - c.radius > 0.02) || (p.xy() - q).norm() >= c.radius + margin)
    })
}

fn place_clutter(d: &mut Design, rng: &mut Rng) {
    let (lo, hi) = bbox(&d.outline);
    let ladder_feet: Vec<V2> = d.ladder.iter().take(2).map(|c| c.a.xy()).collect();
    let roll = rng.f64();
    if roll < 0.55 {
        let (sa, sb) = (rng.range(0.3, 0.5), rng.range(0.3, 0.5));
        let depth = rng.range(0.15, 0.35);
        for _ in 0..300 {
            let c = v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
            let pit = Pit {
                min: v2(c.x - 0.5 * sa, c.y - 0.5 * sb),
                max: v2(c.x + 0.5 * sa, c.y + 0.5 * sb),
                depth,
            };
            let corners = [
                pit.min,
                pit.max,
                v2(pit.min.x, pit.max.y),
                v2(pit.max.x, pit.min.y),
            ];
            if corners.iter().any(|&q| d.outline.signed_distance(q) < 0.08) {
                continue;
            }
            let rect = Aabb {
                min: pit.min.with_z(-1.0),
                max: pit.max.with_z(1.0),
            };
            let clear_cables = d.cables.iter().all(|cb| {
                cb.points
                    .iter()
                    .all(|p| p.z - cb.radius > 0.03 || rect.plan_distance(p.xy()) >= cb.radius + 0.03)
            });
            if !clear_cables || ladder_feet.iter().any(|&f| rect.plan_distance(f) < 0.08) {
                continue;
            }
            d.pit = Some(pit);
            break;
        }
    } else if roll < 0.85 {
        let (sa, sb, sc) = (rng.range(0.2, 0.45), rng.range(0.15, 0.35), rng.range(0.1, 0.3));
        for _ in 0..300 {
            let c = v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
            let bx = Aabb {
                min: v3(c.x - 0.5 * sa, c.y - 0.5 * sb, 0.0),
                max: v3(c.x + 0.5 * sa, c.y + 0.5 * sb, sc),
            };
            let corners = [
                bx.min.xy(),
                bx.max.xy(),
                v2(bx.min.x, bx.max.y),
                v2(bx.max.x, bx.min.y),
            ];
            if corners.iter().any(|&q| d.outline.signed_distance(q) < 0.02) {
                continue;
            }
            let clear = d
                .cables
                .iter()
                .all(|cb| cb.points.iter().all(|p| bx.distance(*p) >= cb.radius + 0.01))
                && d.ladder.iter().all(|l| capsule_box_distance(l, &bx) > 0.03)
                && d.bracket_boxes.iter().all(|b| {
                    b.min.x > bx.max.x + 0.02
                        || b.max.x < bx.min.x - 0.02
                        || b.min.y > bx.max.y + 0.02
                        || b.max.y < bx.min.y - 0.02
                        || b.min.z > bx.max.z + 0.02
                });
            if clear {
                d.floor_box = Some(bx);
                break;
            }
        }
    }
    let n_blobs = 2 + rng.below(5);
    let mut tries = 0;
    while d.blobs.len() < n_blobs && tries < 400 {
        tries += 1;
        let radii = v3(
            rng.range(0.03, 0.12),
            rng.range(0.03, 0.12),
            rng.range(0.02, 0.07),
        );
        let c = v3(
            rng.range(lo.x, hi.x),
            rng.range(lo.y, hi.y),
            radii.z * rng.range(-0.5, 0.2),
        );
        let reach = radii.x.max(radii.y);
        let q = c.xy();
        if d.outline.signed_distance(q) < reach + 0.01 {
            continue;
        }
        if !cable_plan_clear(d, q, reach + 0.01, true) {
            continue;
        }
        if d.cables.iter().any(|cb| {
            cb.points
                .iter()
                .any(|p| (*p - c).norm() < cb.radius + reach + 0.01)
        }) {
            continue;
        }
        if let Some(p) = d.pit {
            let rect = Aabb {
                min: p.min.with_z(-1.0),
                max: p.max.with_z(1.0),
            };
            if rect.plan_distance(q) < reach + 0.02 {
                continue;
            }
        }
        if let Some(bx) = d.floor_box {
            if bx.plan_distance(q) < reach + 0.02 {
                continue;
            }
        }
        if ladder_feet.iter().any(|&f| (f - q).norm() < reach + 0.05) {
            continue;
        }
        if d.blobs
            .iter()
            .any(|(c2, r2)| (c2.xy() - q).norm() < reach + r2.x.max(r2.y) + 0.02)
        {
            continue;
        }
        d.blobs.push((c, radii));
    }
}

fn station_ok(d: &Design, p: V3, strict: f64) -> bool {
    let q = p.xy();
    if d.outline.signed_distance(q) < 0.3 * strict {
        return false;
    }
    if d.cables.iter().any(|c| {
        c.points
            .iter()
            .any(|cp| (*cp - p).norm() < c.radius + 0.12 * strict)
    }) {
        return false;
    }
    if d.ladder
        .iter()
        .any(|c| point_segment(p, c.a, c.b).0 < c.r + 0.15 * strict)
    {
        return false;
    }
    if d.bracket_boxes.iter().any(|b| b.distance(p) < 0.12 * strict) {
        return false;
    }
    if let Some(pit) = d.pit {
        let rect = Aabb {
            min: pit.min.with_z(-1.0),
            max: pit.max.with_z(1.0),
        };
        if rect.plan_distance(q) < 0.3 * strict {
            return false;
        }
    }
    if let Some(bx) = d.floor_box {
        if bx.plan_distance(q) < 0.3 * strict {
            return false;
        }
    }
    !d.blobs
        .iter()
        .any(|(c, r)| (c.xy() - q).norm() < r.x.max(r.y) + 0.25 * strict)
}

fn place_stations(d: &mut Design, rng: &mut Rng, n: usize) {
    let hmax = 1.6f64.min(d.height - 0.3);
    let centre = match d.kind {
        WellKind::Straight => {
            let (l0, l1) = (d.arms[0].length, d.arms[1].length);
            v2(0.5 * (l0 - l1), 0.0)
        }
        _ => v2(0.0, 0.0),
    };
    let s1 = pick_station(d, rng, centre, v2(0.35, 0.25), hmax);
    d.stations.push(Station {
        pos: s1,
        heading: rng.range(0.0, 2.0 * PI),
    });
    if n >= 2 {
        // In the arm whose end is farthest from the first station.
        let far = (0..d.arms.len())
            .max_by(|&i, &j| {
                let di = (d.arms[i].end_center - s1.xy()).norm();
                let dj = (d.arms[j].end_center - s1.xy()).norm();
                di.total_cmp(&dj)
            })
            .unwrap_or(0);
        let arm = d.arms[far].clone();
        let f = rng.range(0.55, 0.75);
        let around = arm.dir * (arm.length * f);
        let spread = if arm.dir.x.abs() > 0.5 {
            v2(0.2, 0.2 * arm.width)
        } else {
            v2(0.2 * arm.width, 0.2)
        };
        let s2 = pick_station(d, rng, around, spread, hmax);
        d.stations.push(Station {
            pos: s2,
            heading: rng.range(0.0, 2.0 * PI),
        });
    }
}

fn pick_station(d: &Design, rng: &mut Rng, around: V2, spread: V2, hmax: f64) -> V3 {
    let mut last = around.with_z(1.3f64.min(hmax));
    for strict in [1.0, 0.6, 0.3, 0.0] {
        for _ in 0..200 {
            let q = around + v2(rng.range(-spread.x, spread.x), rng.range(-spread.y, spread.y));
            let p = q.with_z(rng.range(1.2, hmax));
            if d.outline.contains(q) && station_ok(d, p, strict) {
                return p;
            }
            if d.outline.contains(q) {
                last = p;
            }
        }
    }
    last
}

/// A cable with a prescribed duct entry and exit (street networks: the ducts of neighbouring
/// wells must line up). `lateral` is the offset (m) left of each arm's outward direction at its end
/// wall, `height` the centreline height above the floor there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableSpec {
    pub arms: [usize; 2],
    pub lateral: [f64; 2],
    pub height: [f64; 2],
    pub radius: f64,
}

/// The route of a fixed cable through its two ducts: plan by [`plan_path`], heights from each
/// duct's height, ramping in between, or with `rise` up 0.3 m over the cables at duct level in the
/// middle (not down: the floor clutter is placed already); bends of a radius drawn from `rv` (the
/// generator, low, high) once the plan exists.
fn fixed_route(
    d: &Design,
    sp: &CableSpec,
    rp: f64,
    jog: (f64, f64),
    margin: f64,
    rv: (&mut Rng, f64, f64),
    rise: bool,
) -> Option<Route> {
    let [a, b] = sp.arms;
    let plan = plan_path(d, a, b, sp.lateral[0], sp.lateral[1], rp, jog, margin)?;
    let s = arc_lengths2(&plan);
    let total = *s.last()?;
    let (z0, z1) = (sp.height[0], sp.height[1]);
    let rv = rv.0.range(rv.1, rv.2);
    let c1 = WALL_DEPTH + 0.3;
    let c2 = total - WALL_DEPTH - 0.3;
    if c2 <= c1 + 0.1 {
        return None;
    }
    let ctrl = if !rise {
        vec![v2(0.0, z0), v2(c1, z0), v2(c2, z1), v2(total, z1)]
    } else {
        let zm = (z0.max(z1) + 0.3).min(d.height - 0.1 - sp.radius);
        let m = 0.5 * (c1 + c2);
        let w = (0.25 * (c2 - c1)).min(0.3);
        vec![
            v2(0.0, z0),
            v2(c1, z0),
            v2(m - w, zm),
            v2(m + w, zm),
            v2(c2, z1),
            v2(total, z1),
        ]
    };
    let radii = vec![rv; ctrl.len() - 2];
    let prof = Profile::new(fillet(&ctrl, &radii, PLAN_STEP)?)?;
    Some(Route {
        z: s.iter().map(|&si| prof.z(si)).collect(),
        plan,
        arms: [a, b],
        mode: Mode::Hanging,
        radius: sp.radius,
        rack_line: None,
    })
}

/// Replaces the design's cables by cables through the given ducts (hanging between them, routed like
/// the generator's own). Returns, per spec, the index of the placed cable, or None when no route
/// fits the chamber.
pub fn place_fixed_cables(d: &mut Design, specs: &[CableSpec], seed: u64) -> Vec<Option<usize>> {
    d.cables.clear();
    // The surveyor sets the tripod where the cables leave room: stations again after the cables.
    let n_stations = d.stations.len().max(1);
    d.stations.clear();
    let mut rng = Rng::stream(seed, 40);
    let mut placed = Vec::with_capacity(specs.len());
    for sp in specs {
        let [a, b] = sp.arms;
        if a >= d.arms.len() || b >= d.arms.len() || a == b {
            placed.push(None);
            continue;
        }
        let mut got = None;
        for attempt in 0..24 {
            let rp = 0.45 + 0.05 * attempt as f64;
            let jog = (
                (25.0 + (attempt % 6) as f64 * 5.0).to_radians(),
                0.2 + 0.1 * (attempt % 7) as f64,
            );
            let Some(route) = fixed_route(d, sp, rp, jog, 0.35, (&mut rng, 0.6, 1.2), false) else {
                continue;
            };
            if let Some(c) = accept(d, &route, None) {
                got = Some(d.cables.len());
                d.cables.push(c);
                break;
            }
        }
        if got.is_none() {
            // The ducts are given (the neighbouring wells' cables arrive there), so the cable must
            // get through: a cable that vanished inside a duct would make the network's truth
            // impossible. Steeper and shallower jogs, a rise over the cables in the way, and the
            // ladder and brackets give way (removed where they block).
            let mut frng = Rng::stream(seed, 41);
            'fallback: for attempt in 0..70 {
                // small jog angles for small lateral changes (two bends of radius rp need a jog
                // of at least about rp·angle²), steep ones for large changes in short wells
                let rp = 0.45 + 0.1 * ((attempt / 7) % 5) as f64;
                let jog = (
                    (10.0 + (attempt % 7) as f64 * 10.0).to_radians(),
                    0.1 + 0.2 * (attempt % 5) as f64,
                );
                let rise = attempt >= 35;
                let Some(route) = fixed_route(d, sp, rp, jog, 0.15, (&mut frng, 0.45, 0.7), rise) else {
                    continue;
                };
                if let Some(c) = accept_among(d, &route, None, false) {
                    if !ladder_clear(d, &c.points, sp.radius) {
                        d.ladder.clear();
                    }
                    d.bracket_boxes
                        .retain(|bx| !c.points.iter().any(|p| bracket_blocks(bx, *p, sp.radius)));
                    got = Some(d.cables.len());
                    d.cables.push(c);
                    break 'fallback;
                }
            }
        }
        placed.push(got);
    }
    place_stations(d, &mut Rng::stream(seed, 42), n_stations);
    placed
}
