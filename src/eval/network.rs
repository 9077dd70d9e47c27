//! Links and runs of an imported sample network against its truth (`wellbim demo`, the network
//! tests).
//!
//! The pipeline names its cables C1, C2, … per well, the truth c0, c1, …; a pipeline cable end is
//! identified with the end of the true cable it lies on: the end point within
//! [`END_ON_CABLE`] of that cable's centreline, and within [`END_NEAR_WALL_END`] of the true wall
//! end it heads for (the one its end direction points to along the true cable; a cable the stage
//! cut short of its wall still marks its duct's place in the cross-section, and its port is
//! continued to the wall). A port whose end is farther from its wall end (carried along its
//! bundle round a bend, [`crate::db::scan_ports`]) is identified by its cable and the true wall end
//! within [`PORT_NEAR_WALL_END`] of the port (its cable: the last [`END_STRETCH`] of centreline
//! before the end lies on it, as the end itself may hook off it). Ports that match no true end are named `?ID`, so
//! every link through them counts as false.

use crate::db::assets::AssetSet;
use crate::pipeline::types::{Cable, Reconstruction};
use crate::sample::network::NetworkTruth;
use crate::sample::truth::{Truth, TruthCable};
use crate::skeleton::geom::dist as d3;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Largest distance (m) of a pipeline cable end from the true centreline it is identified with.
pub const END_ON_CABLE: f64 = 0.05;
/// Largest distance (m) of a pipeline cable end from the true cable's nearer wall end: as far as a
/// port is continued to its wall ([`crate::db::PORT_MAX_EXTRAPOLATION`]), and a little.
pub const END_NEAR_WALL_END: f64 = crate::db::PORT_MAX_EXTRAPOLATION + 0.1;
/// Largest distance (m) of a port from the true wall end it is identified with, when its cable end
/// is farther than [`END_NEAR_WALL_END`].
pub const PORT_NEAR_WALL_END: f64 = 0.5;

/// Arc length (m) back from a cable end along which its cable must lie on the true cable whose
/// wall end a port is identified with (when the end itself did not match).
pub const END_STRETCH: f64 = 1.0;

/// The port id the database gives end `end` (0 or 1) of cable `cable` of well `well`.
pub fn port_id(well: &str, cable: &str, end: usize) -> String {
    crate::db::port_name(&format!("{well}/{cable}"), end)
}

/// Pipeline port id → true port id, for the reconstruction `rec` of well `well` (scan frame, as
/// `truth`): a cable end matched as the module says; and a port its end did not match (the end
/// lost in the middle of the chamber, the port carried along its bundle to the wall) when the end
/// or the cable's last [`END_STRETCH`] before it lies on a true cable and the port within
/// [`PORT_NEAR_WALL_END`] of that cable's wall end.
pub fn match_ports(well: &str, rec: &Reconstruction, truth: &Truth) -> BTreeMap<String, String> {
    let mut out = match_cable_ends(well, &rec.cables, &truth.cables);
    for sp in crate::db::scan_ports(&rec.chamber.contour, &rec.cables) {
        let c = &rec.cables[sp.cable];
        let id = port_id(well, &c.id, sp.end);
        if out.contains_key(&id) {
            continue;
        }
        // the cable's last metre before this end (its end may hook off the cable, the port is
        // then continued from the straight stretch before the hook)
        let near_end = last_stretch(&c.centerline, sp.end, END_STRETCH);
        let hit = truth
            .cables
            .iter()
            .filter(|tc| tc.centerline.len() >= 2)
            .filter(|tc| {
                near_end
                    .iter()
                    .any(|p| tc.centerline.iter().any(|q| d3(*q, *p) < END_ON_CABLE))
            })
            .flat_map(|tc| {
                let n = tc.centerline.len();
                [(tc, 0, tc.centerline[0]), (tc, 1, tc.centerline[n - 1])]
            })
            .map(|(tc, te, w)| (d3(w, sp.position), tc, te))
            .filter(|x| x.0 <= PORT_NEAR_WALL_END)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, tc, te)) = hit {
            out.insert(id, port_id(well, &tc.id, te));
        }
    }
    out
}

/// The points of `centerline` within arc length `span` of its end `end` (0: first, else last).
fn last_stretch(centerline: &[[f64; 3]], end: usize, span: f64) -> Vec<[f64; 3]> {
    let pts = crate::db::from_end(centerline, end);
    let mut acc = 0.0;
    let mut n = pts.len().min(1);
    while n < pts.len() {
        acc += d3(pts[n - 1], pts[n]);
        if acc > span {
            break;
        }
        n += 1;
    }
    pts[..n].to_vec()
}

/// The true cable (`well/cable`) a pipeline cable `cable` (`well/C…`) is, by either of its ends'
/// true port names (`port_name`: pipeline port id → true port id); None when neither matched.
pub fn true_cable(port_name: impl Fn(&str) -> Option<String>, cable: &str) -> Option<String> {
    port_name(&format!("{cable}:a"))
        .or_else(|| port_name(&format!("{cable}:b")))
        .map(|p| p[..p.rfind(':').unwrap_or(p.len())].to_string())
}

fn match_cable_ends(well: &str, cables: &[Cable], truth: &[TruthCable]) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for c in cables {
        for (k, e) in c.ends.iter().enumerate() {
            let d3 = |p: [f64; 3]| {
                ((p[0] - e.point[0]).powi(2) + (p[1] - e.point[1]).powi(2) + (p[2] - e.point[2]).powi(2))
                    .sqrt()
            };
            let nearest = truth
                .iter()
                .filter(|tc| !tc.centerline.is_empty())
                .map(|tc| {
                    let (i, d) = tc
                        .centerline
                        .iter()
                        .enumerate()
                        .map(|(i, p)| (i, d3(*p)))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap_or((0, f64::INFINITY));
                    (d, i, tc)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((d, i, tc)) = nearest {
                let n = tc.centerline.len();
                // the true end the pipeline end heads for: along the true cable's direction at
                // the nearest point (index order a → b) or against it
                let (prev, next) = (
                    tc.centerline[i.saturating_sub(1)],
                    tc.centerline[(i + 1).min(n - 1)],
                );
                let forward: f64 = (0..3).map(|k| (next[k] - prev[k]) * e.direction[k]).sum();
                let te = if n < 2 || forward == 0.0 {
                    usize::from(i >= n / 2)
                } else {
                    usize::from(forward > 0.0)
                };
                let wall_end = tc.centerline[if te == 0 { 0 } else { n - 1 }];
                if d < END_ON_CABLE && d3(wall_end) < END_NEAR_WALL_END {
                    out.insert(port_id(well, &c.id, k), port_id(well, &tc.id, te));
                }
            }
        }
    }
    out
}

/// The found links and runs of a network, scored against its truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkScore {
    pub true_links: usize,
    pub found_links: usize,
    /// Found links that join the two true ports of a true link.
    pub correct_links: usize,
    /// Found links that are not true (true port ids; `?ID` for a port that is no true end).
    pub false_links: Vec<(String, String)>,
    /// True links not found.
    pub missed_links: Vec<(String, String)>,
    pub true_runs: usize,
    pub found_runs: usize,
    /// Found runs equal to a true run (same wells and cables, in order).
    pub correct_runs: usize,
    /// Found runs that are a consecutive part of a true run (a missed link splits a run; the
    /// pieces are right as far as they go). Includes `correct_runs`.
    pub partial_runs: usize,
}

/// `part` (≥ 1 member) occurs in `whole` as consecutive members, in either direction.
fn is_piece(part: &[String], whole: &[String]) -> bool {
    let rev: Vec<String> = part.iter().rev().cloned().collect();
    !part.is_empty()
        && whole
            .windows(part.len())
            .any(|w| w == part || w == rev.as_slice())
}

/// A link as an order-independent pair of port ids (the smaller first).
pub fn pair(x: String, y: String) -> (String, String) {
    if x <= y {
        (x, y)
    } else {
        (y, x)
    }
}

/// A run as a sequence of `well/cable` ids in one canonical direction (first ≤ last).
pub fn canon(mut v: Vec<String>) -> Vec<String> {
    if v.first() > v.last() {
        v.reverse();
    }
    v
}

/// Scores `assets` (as loaded from the database) against `truth`; `ports` maps pipeline port ids
/// to true ones ([`match_ports`] over every well).
pub fn score_network(
    truth: &NetworkTruth,
    assets: &AssetSet,
    ports: &BTreeMap<String, String>,
) -> NetworkScore {
    let true_links: BTreeSet<(String, String)> = truth
        .links
        .iter()
        .map(|l| {
            pair(
                port_id(&l.well_a, &l.cable_a, l.end_a),
                port_id(&l.well_b, &l.cable_b, l.end_b),
            )
        })
        .collect();
    let name = |p: &str| ports.get(p).cloned().unwrap_or_else(|| format!("?{p}"));
    let found: BTreeSet<(String, String)> = assets
        .links
        .iter()
        .map(|l| pair(name(&l.port_a), name(&l.port_b)))
        .collect();
    let true_runs: BTreeSet<Vec<String>> = truth
        .runs
        .iter()
        .map(|r| {
            canon(
                r.wells
                    .iter()
                    .zip(&r.cables)
                    .map(|(w, c)| format!("{w}/{c}"))
                    .collect(),
            )
        })
        .collect();
    // a pipeline cable is its true cable when one of its ends was matched
    let cable = |c: &str| true_cable(|p| ports.get(p).cloned(), c).unwrap_or_else(|| format!("?{c}"));
    let found_runs: Vec<Vec<String>> = assets
        .runs
        .iter()
        .map(|r| canon(r.cables.iter().map(|c| cable(c)).collect()))
        .collect();
    NetworkScore {
        true_links: true_links.len(),
        found_links: assets.links.len(),
        correct_links: found.intersection(&true_links).count(),
        false_links: found.difference(&true_links).cloned().collect(),
        missed_links: true_links.difference(&found).cloned().collect(),
        true_runs: true_runs.len(),
        found_runs: found_runs.len(),
        correct_runs: found_runs.iter().filter(|r| true_runs.contains(*r)).count(),
        partial_runs: found_runs
            .iter()
            .filter(|r| true_runs.iter().any(|t| is_piece(r, t)))
            .count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cable_end_is_named_after_the_true_end_it_heads_for() {
        use crate::pipeline::types::{Cable, CableEnd};
        // a true cable from y = -1.5 to 4, sparse at its a end: the index half lies at y ≈ 1.7
        let mut cl: Vec<[f64; 3]> = [-1.5, -1.0].iter().map(|&y| [0.2, y, -0.5]).collect();
        cl.extend((0..=450).map(|i| [0.2, -0.5 + i as f64 * 0.01, -0.5]));
        let tc = TruthCable {
            id: "c0".into(),
            radius: 0.03,
            centerline: cl,
            gaps: vec![],
            arms: [0, 1],
            support: "floor".into(),
            touching: vec![],
        };
        let end = |y: f64, dy: f64| CableEnd {
            point: [0.2, y, -0.5],
            wall: None,
            direction: [0.0, dy, 0.0],
            unseen: 0.0,
        };
        // seen from y = 1.9 to 3.5: the end at 1.9 heads for the a end (3.4 m on), the other for b
        let c = Cable {
            id: "C1".into(),
            radius: 0.03,
            length: 1.6,
            centerline: vec![[0.2, 1.9, -0.5], [0.2, 3.5, -0.5]],
            ends: vec![end(1.9, -1.0), end(3.5, 1.0)],
        };
        let m = match_cable_ends("W", &[c], &[tc]);
        assert_eq!(m.get("W/C1:a").map(String::as_str), Some("W/c0:a"), "{m:?}");
        assert_eq!(m.get("W/C1:b").map(String::as_str), Some("W/c0:b"), "{m:?}");
    }

    #[test]
    fn pieces_of_a_run_in_either_direction() {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let run = v(&["A/c0", "B/c1", "C/c0", "D/c2"]);
        assert!(is_piece(&v(&["B/c1", "C/c0"]), &run));
        assert!(is_piece(&v(&["C/c0", "B/c1"]), &run));
        assert!(is_piece(&run, &run));
        assert!(!is_piece(&v(&["A/c0", "C/c0"]), &run));
        assert!(!is_piece(&v(&["B/c1", "X/c0"]), &run));
        assert!(!is_piece(&[], &run));
        assert_eq!(port_id("W-001", "C2", 1), "W-001/C2:b");
    }
}
