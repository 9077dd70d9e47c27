//! A cable end the scan lost sight of, continued along the cables it runs with.
//!
//! Cables in a well run in bundles: on one rack or tray, side by side, through the same bends into
//! the same duct bank. When the scan sees a cable only up to some point in the middle of the
//! chamber (its far side in the scanner's shadow, its points too sparse at range), the straight
//! continuation of its last stretch is a guess that fails where the bundle turns: in a corner well
//! it runs into the corner's outer wall, a metre or more from the duct the cable enters, and faces
//! 90° off. A neighbour that was seen along the same route and on past the end shows where the
//! route goes. The end is carried along that neighbour's path (its centreline and its own
//! continuation to its port) at the same lateral offset, to the wall the neighbour enters.
//!
//! The rule applies only when the neighbours agree: every cable that ran alongside the end over its
//! last stretch and goes on to a port must end in the same direction. Where a bundle splits (a tee,
//! cables going on and turning off) and the lost cable could have taken either way, the caller keeps
//! the straight continuation.

use super::build::{boundary_distance, from_end, point_along};
use crate::skeleton::geom::dist as dist3;

/// Largest plan distance (m) between the lost end and a neighbour's path: cables on one rack lie
/// within a few diameters of each other.
pub const BUNDLE_REACH: f64 = 0.3;
/// How much the plan distance to the neighbour may change over the end's last stretch (m): the two
/// must run parallel, not merely pass each other.
const PARALLEL_TOLERANCE: f64 = 0.05;
/// The stretch before the end over which the neighbour must run alongside (m of the end's arc).
const ALONGSIDE: f64 = 0.6;
/// The neighbour's direction at the end's foot point agrees with the end's within this (degrees).
const DIRECTION_TOLERANCE_DEG: f64 = 15.0;
/// The neighbour must go on past the end's foot point by at least this (m).
const MIN_FOLLOW: f64 = 0.3;
/// A neighbour guides only to a port it was seen to reach: its unseen continuation to it at most
/// this (m).
pub const MAX_GUIDE_UNSEEN: f64 = 0.5;
/// ... or one continued straight from at least this much straight cable seen before its end (m).
pub const MIN_GUIDE_STRAIGHT: f64 = 1.0;
/// Neighbours whose ports face directions further apart than this (degrees) disagree.
pub const AGREEMENT_DEG: f64 = 20.0;

/// One cable's route in the well: its port at the start (if any), its centreline, its port at the
/// end (if any); with the outward direction at each port.
#[derive(Debug, Clone)]
pub struct Route {
    pub points: Vec<[f64; 3]>,
    /// Outward unit direction at the first point when it is a port.
    pub start_port: Option<[f64; 3]>,
    /// Outward unit direction at the last point when it is a port.
    pub end_port: Option<[f64; 3]>,
}

/// Where a lost end meets the wall when carried along its bundle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Followed {
    pub position: [f64; 3],
    /// Outward direction (the neighbour's at its port).
    pub direction: [f64; 3],
    /// Length (m) of the neighbour's route from the end's foot point to its port: the stretch the
    /// lost cable is assumed to run unseen.
    pub length: f64,
}

fn plan(p: [f64; 3]) -> [f64; 2] {
    [p[0], p[1]]
}

fn unit_plan(d: [f64; 3]) -> Option<[f64; 2]> {
    let h = d[0].hypot(d[1]);
    (h > 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() && h > 1e-12).then(|| [d[0] / h, d[1] / h])
}

/// The foot of `q` on the route: (segment index, parameter on it, plan distance).
fn foot(pts: &[[f64; 3]], q: [f64; 2]) -> Option<(usize, f64, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for (i, w) in pts.windows(2).enumerate() {
        let (a, b) = (plan(w[0]), plan(w[1]));
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        if l2 < 1e-18 {
            continue;
        }
        let t = (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0);
        let dd = (a[0] + t * d[0] - q[0]).hypot(a[1] + t * d[1] - q[1]);
        if best.is_none_or(|x| dd < x.2) {
            best = Some((i, t, dd));
        }
    }
    best
}

/// Plan points of the centreline back from its end `end` (0: first) at arc lengths 0, ¼·ALONGSIDE,
/// … ALONGSIDE; None when the centreline is shorter than half of ALONGSIDE.
fn stretch_before_end(centerline: &[[f64; 3]], end: usize) -> Option<Vec<[f64; 2]>> {
    let pts = from_end(centerline, end);
    point_along(&pts, 0.5 * ALONGSIDE)?;
    let out: Vec<[f64; 2]> = std::iter::once(*pts.first()?)
        .chain((1..=4).map_while(|k| point_along(&pts, 0.25 * ALONGSIDE * k as f64)))
        .map(plan)
        .collect();
    Some(out)
}

/// Carry the end `end` of `centerline` (at `point`, outward `direction`) along the routes of the
/// other cables of its well (`routes`, the end's own cable excluded by the caller) to the wall of
/// `contour`. None when no neighbour ran alongside and went on to a port, or when the neighbours
/// that did disagree on where they go.
pub fn follow_bundle(
    contour: &[[f64; 2]],
    routes: &[&Route],
    centerline: &[[f64; 3]],
    end: usize,
    point: [f64; 3],
    direction: [f64; 3],
) -> Option<Followed> {
    let d = unit_plan(direction)?;
    let p = plan(point);
    let stretch = stretch_before_end(centerline, end)?;
    let cos_dir = DIRECTION_TOLERANCE_DEG.to_radians().cos();
    let mut found: Vec<(f64, Followed)> = Vec::new();
    for r in routes {
        let pts = &r.points;
        let Some((i, s, d0)) = foot(pts, p) else {
            continue;
        };
        if d0 > BUNDLE_REACH {
            continue;
        }
        let Some(t) = unit_plan([pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1], 0.0]) else {
            continue;
        };
        let along = t[0] * d[0] + t[1] * d[1];
        if along.abs() < cos_dir {
            continue;
        }
        // the neighbour ran alongside over the end's last stretch, at about the same distance
        let parallel = stretch.iter().all(|q| {
            let dq = foot(pts, *q).map_or(f64::INFINITY, |(_, _, d)| d);
            dq <= BUNDLE_REACH && (dq - d0).abs() <= PARALLEL_TOLERANCE
        });
        if !parallel {
            continue;
        }
        // walk on in the end's direction to the neighbour's port
        let forward = along > 0.0;
        let (port, port_dir) = if forward {
            (*pts.last()?, r.end_port)
        } else {
            (pts[0], r.start_port)
        };
        let Some(port_dir) = port_dir else {
            continue; // the neighbour is lost too
        };
        let f = [
            pts[i][0] + s * (pts[i + 1][0] - pts[i][0]),
            pts[i][1] + s * (pts[i + 1][1] - pts[i][1]),
            pts[i][2] + s * (pts[i + 1][2] - pts[i][2]),
        ];
        let length = if forward {
            dist3(f, pts[i + 1]) + pts[i + 1..].windows(2).map(|w| dist3(w[0], w[1])).sum::<f64>()
        } else {
            dist3(f, pts[i]) + pts[..=i].windows(2).map(|w| dist3(w[0], w[1])).sum::<f64>()
        };
        if length < MIN_FOLLOW {
            continue;
        }
        // the lateral offset, kept in the neighbour's frame from the foot to the port
        let tf = if forward { t } else { [-t[0], -t[1]] };
        let across = (p[0] - f[0]) * -tf[1] + (p[1] - f[1]) * tf[0];
        let Some(tb) = unit_plan(port_dir) else {
            continue;
        };
        let q = [port[0] - across * tb[1], port[1] + across * tb[0]];
        // onto the wall: the neighbour's port is on it; the offset moves along it
        let start = [q[0] - 0.5 * tb[0], q[1] - 0.5 * tb[1]];
        let on_wall = match super::build::ray_to_boundary(contour, start, tb) {
            Some(h) if h <= 1.0 => [start[0] + h * tb[0], start[1] + h * tb[1]],
            _ if boundary_distance(contour, q) <= PARALLEL_TOLERANCE => q,
            _ => continue,
        };
        let position = [on_wall[0], on_wall[1], point[2] + (port[2] - f[2])];
        found.push((
            d0,
            Followed {
                position,
                direction: port_dir,
                length,
            },
        ));
    }
    let cos_agree = AGREEMENT_DEG.to_radians().cos();
    let agree = found.iter().all(|(_, a)| {
        found.iter().all(|(_, b)| {
            let (Some(u), Some(v)) = (unit_plan(a.direction), unit_plan(b.direction)) else {
                return false;
            };
            u[0] * v[0] + u[1] * v[1] >= cos_agree
        })
    });
    if !agree {
        return None;
    }
    found
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, f)| f)
}

/// An end whose tangent is at least this far (degrees) from the chord over its last
/// [`ALONGSIDE`] metres was lost in a bend.
const IN_A_BEND_DEG: f64 = 20.0;
/// Largest further turn (degrees) a cable lost in a bend is assumed to make.
const MAX_FURTHER_TURN_DEG: f64 = 60.0;

/// A cable lost in the middle of a bend (its last stretch curving, so no straight continuation
/// applies): it finishes its turn into the direction of a duct bank of the well — the nearest of
/// `headings` (the outward directions of ports other cables were seen to reach) that lies ahead in
/// the bend's sense within [`MAX_FURTHER_TURN_DEG`] — and runs straight on to the wall, at most
/// `reach` metres. The turn is taken at once (the bend's remaining radius is not known; a cable
/// lost mid-bend is near its end).
pub fn finish_turn(
    contour: &[[f64; 2]],
    centerline: &[[f64; 3]],
    end: usize,
    point: [f64; 3],
    direction: [f64; 3],
    headings: &[[f64; 3]],
    reach: f64,
) -> Option<Followed> {
    let d = unit_plan(direction)?;
    let stretch = stretch_before_end(centerline, end)?;
    let (p, q) = (stretch[0], *stretch.last()?);
    let c = [p[0] - q[0], p[1] - q[1]];
    let cl = c[0].hypot(c[1]);
    if cl < 0.5 * ALONGSIDE {
        return None;
    }
    let c = [c[0] / cl, c[1] / cl];
    let sense = c[0] * d[1] - c[1] * d[0];
    if (c[0] * d[0] + c[1] * d[1]) > IN_A_BEND_DEG.to_radians().cos() {
        return None; // straight: not lost in a bend
    }
    let (u, _) = headings
        .iter()
        .filter_map(|h| unit_plan(*h))
        .map(|u| {
            let turn = (d[0] * u[1] - d[1] * u[0]).atan2(d[0] * u[0] + d[1] * u[1]);
            (u, turn)
        })
        .filter(|(_, turn)| {
            turn.signum() == sense.signum() && turn.abs() <= MAX_FURTHER_TURN_DEG.to_radians()
        })
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    let t = super::build::ray_to_boundary(contour, p, u)?;
    (t <= reach).then(|| Followed {
        position: [p[0] + t * u[0], p[1] + t * u[1], point[2]],
        direction: [u[0], u[1], 0.0],
        length: t,
    })
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// An L-shaped well: an arm along y (x in -0.5…1, its end wall at y = -3) turning into an arm
    /// along +x (y in 0…1.5, its end wall at x = 3); CCW.
    pub(in crate::db) const L: [[f64; 2]; 6] = [
        [-0.5, -3.0],
        [1.0, -3.0],
        [1.0, 0.0],
        [3.0, 0.0],
        [3.0, 1.5],
        [-0.5, 1.5],
    ];

    pub(in crate::db) fn line(pts: &[[f64; 2]], z: f64) -> Vec<[f64; 3]> {
        // densified every 5 cm, like a traced centreline
        let mut out = vec![[pts[0][0], pts[0][1], z]];
        for w in pts.windows(2) {
            let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            let n = (l / 0.05).ceil() as usize;
            for i in 1..=n {
                let s = i as f64 / n as f64;
                out.push([
                    w[0][0] + s * (w[1][0] - w[0][0]),
                    w[0][1] + s * (w[1][1] - w[0][1]),
                    z,
                ]);
            }
        }
        out
    }

    /// The guide: seen from the arm's end wall up along x = 0.5, round the bend, to the +x wall.
    fn guide() -> Route {
        Route {
            points: line(&[[0.5, -3.0], [0.5, 0.5], [1.0, 0.75], [3.0, 0.75]], -0.4),
            start_port: Some([0.0, -1.0, 0.0]),
            end_port: Some([1.0, 0.0, 0.0]),
        }
    }

    /// The lost cable: seen along x = 0.25 from y = -2 to y = -0.5 only.
    fn lost() -> Vec<[f64; 3]> {
        line(&[[0.25, -2.0], [0.25, -0.5]], -0.7)
    }

    #[test]
    fn a_lost_end_follows_its_neighbour_round_the_bend_at_the_same_offset() {
        let g = guide();
        let c = lost();
        let f = follow_bundle(&L, &[&g], &c, 1, *c.last().unwrap(), [0.0, 1.0, 0.0]).unwrap();
        // 0.25 m to the left of the guide before the bend, so 0.25 m to its left after it
        assert!(
            (f.position[0] - 3.0).abs() < 1e-9 && (f.position[1] - 1.0).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.position[2] + 0.7).abs() < 1e-9, "keeps its own height: {f:?}");
        assert_eq!(f.direction, [1.0, 0.0, 0.0]);
        let along = 1.0 + 0.5f64.hypot(0.25) + 2.0;
        assert!((f.length - along).abs() < 1e-6, "{} vs {along}", f.length);
        // the other end heads back down the arm, where the guide goes too (no bend: same answer
        // as going straight)
        let f = follow_bundle(&L, &[&g], &c, 0, c[0], [0.0, -1.0, 0.0]).unwrap();
        assert!(
            (f.position[0] - 0.25).abs() < 1e-9 && (f.position[1] + 3.0).abs() < 1e-9,
            "{f:?}"
        );
    }

    #[test]
    fn neighbours_that_part_ways_give_no_answer() {
        let g = guide();
        // a second neighbour, on the other side, goes on straight to the top wall
        let straight = Route {
            points: line(&[[0.0, -3.0], [0.0, 1.5]], -0.4),
            start_port: Some([0.0, -1.0, 0.0]),
            end_port: Some([0.0, 1.0, 0.0]),
        };
        let c = lost();
        assert!(follow_bundle(&L, &[&g, &straight], &c, 1, *c.last().unwrap(), [0.0, 1.0, 0.0]).is_none());
        // either one alone answers
        assert!(follow_bundle(&L, &[&straight], &c, 1, *c.last().unwrap(), [0.0, 1.0, 0.0]).is_some());
    }

    #[test]
    fn only_a_neighbour_running_alongside_to_a_port_guides() {
        let c = lost();
        let end = *c.last().unwrap();
        // lost too: no port where it goes
        let mut g = guide();
        g.end_port = None;
        assert!(follow_bundle(&L, &[&g], &c, 1, end, [0.0, 1.0, 0.0]).is_none());
        // a cable crossing the end (along x) does not run alongside it
        let across = Route {
            points: line(&[[-0.5, -0.45], [1.0, -0.45]], -0.4),
            start_port: Some([-1.0, 0.0, 0.0]),
            end_port: Some([1.0, 0.0, 0.0]),
        };
        assert!(follow_bundle(&L, &[&across], &c, 1, end, [0.0, 1.0, 0.0]).is_none());
        // one converging on the end (0.3 m off where the stretch starts, 5 cm at the end)
        let converging = Route {
            points: line(&[[0.55, -3.0], [0.3, -0.5], [0.3, 1.5]], -0.4),
            start_port: Some([0.0, -1.0, 0.0]),
            end_port: Some([0.0, 1.0, 0.0]),
        };
        assert!(follow_bundle(&L, &[&converging], &c, 1, end, [0.0, 1.0, 0.0]).is_none());
        // far off: beyond the bundle's reach
        let far = Route {
            points: line(&[[0.9, -3.0], [0.9, 1.5]], -0.4),
            start_port: Some([0.0, -1.0, 0.0]),
            end_port: Some([0.0, 1.0, 0.0]),
        };
        assert!(follow_bundle(&L, &[&far], &c, 1, end, [0.0, 1.0, 0.0]).is_none());
        // a piece too short to say it runs alongside anything
        let short = line(&[[0.25, -0.7], [0.25, -0.5]], -0.7);
        assert!(follow_bundle(&L, &[&guide()], &short, 1, end, [0.0, 1.0, 0.0]).is_none());
    }

    /// A cable coming down the y arm of [`L`] and lost a quarter of the way round its bend into
    /// the +x arm (a 0.5 m radius about (1.0, 0.0)), heading 30° off the arm.
    fn lost_in_the_bend() -> Vec<[f64; 3]> {
        let mut c = line(&[[0.5, -3.0], [0.5, 0.0]], -0.6);
        c.extend((1..=6).map(|i| {
            let a = std::f64::consts::PI - (i as f64 * 10.0).to_radians();
            [1.0 + 0.5 * a.cos(), 0.5 * a.sin(), -0.6]
        }));
        c
    }

    #[test]
    fn a_cable_lost_in_a_bend_finishes_its_turn_into_a_duct_bank() {
        let c = lost_in_the_bend();
        let p = *c.last().unwrap();
        let d = [60f64.to_radians().sin(), 60f64.to_radians().cos(), 0.0]; // 60° round from +y
        let banks = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
        let f = finish_turn(&L, &c, 1, p, d, &banks, 2.5).unwrap();
        assert_eq!(f.direction, [1.0, 0.0, 0.0]);
        assert!(
            (f.position[0] - 3.0).abs() < 1e-9 && (f.position[1] - p[1]).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.length - (3.0 - p[0])).abs() < 1e-9);
        // no bank ahead in the bend's sense within 60°: no answer (not back, not the other way)
        assert!(finish_turn(&L, &c, 1, p, d, &[[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]], 2.5).is_none());
        assert!(
            finish_turn(&L, &c, 1, p, d, &[[1.0, 0.0, 0.0]], 1.0).is_none(),
            "beyond reach"
        );
        // a straight end is no bend
        let s = lost();
        let e = *s.last().unwrap();
        assert!(finish_turn(&L, &s, 1, e, [0.0, 1.0, 0.0], &banks, 2.5).is_none());
    }
}
