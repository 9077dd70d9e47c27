//! A street network of sample wells: wells of mixed kinds at the crossings and along the streets of
//! a (rotated, irregular) street grid, cable runs that pass through several wells in duct banks,
//! each well scanned in its own scanner frame, with surveyed control points and the true network.
//!
//! The ducts line up: a run's cable leaves well A through an arm at a lateral offset and height and
//! enters the next well B through the facing arm at the same place in the duct bank's cross-section
//! (the generator places the cables through these ducts, see [`super::design::CableSpec`]).

use super::design::CableSpec;
use super::{generate, Sample, SampleOptions};
use crate::error::{Error, Result};
use crate::georef::{ControlPoint, Transform};
use crate::rng::Rng;
use crate::types::WellKind;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

pub const NETWORK_SCHEMA: &str = "wellbim.network-truth/1";

#[derive(Debug, Clone)]
pub struct NetworkOptions {
    pub wells: usize,
    pub seed: u64,
    pub epsg: u32,
    /// World position (E, N, H of the floor) of the first crossing.
    pub origin: [f64; 3],
    /// Street spacing range (m).
    pub spacing: [f64; 2],
    /// Standard deviation of the control-point survey noise (m, per axis).
    pub control_noise: f64,
    /// Per-well sample options (kind, seed and cables are set per well).
    pub sample: SampleOptions,
}

impl Default for NetworkOptions {
    fn default() -> Self {
        NetworkOptions {
            wells: 8,
            seed: 1,
            epsg: 4547,
            origin: [500_000.0, 3_400_000.0, 18.0],
            spacing: [28.0, 55.0],
            control_noise: 0.003,
            sample: SampleOptions {
                points: 40_000,
                ..Default::default()
            },
        }
    }
}

/// A well's true placement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WellPose {
    pub id: String,
    pub kind: WellKind,
    pub seed: u64,
    /// Grid cell of the crossing (column, row).
    pub cell: [i32; 2],
    /// Scan frame → world (CRS).
    pub scan_to_world: Transform,
    /// Floor elevation (H).
    pub floor_elevation: f64,
}

/// One duct between two wells carrying one cable of a run: (well, cable id, end index 0/1) pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthLink {
    pub well_a: String,
    pub cable_a: String,
    pub end_a: usize,
    pub well_b: String,
    pub cable_b: String,
    pub end_b: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthRun {
    pub id: String,
    pub wells: Vec<String>,
    /// Cable ids (as in each well's truth) in order.
    pub cables: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkTruth {
    pub schema: String,
    pub epsg: u32,
    pub seed: u64,
    pub wells: Vec<WellPose>,
    pub links: Vec<TruthLink>,
    pub runs: Vec<TruthRun>,
}

pub struct NetworkWell {
    pub id: String,
    pub sample: Sample,
    pub control_points: Vec<ControlPoint>,
}

pub struct Network {
    pub wells: Vec<NetworkWell>,
    pub truth: NetworkTruth,
}

const DIRS: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];
/// Design-frame arm directions (quarter turns from +x) per kind, in the generator's arm order.
fn design_quarters(kind: WellKind) -> &'static [usize] {
    match kind {
        WellKind::Straight => &[0, 2],
        WellKind::Corner => &[0, 1],
        WellKind::Tee => &[0, 1, 2],
        _ => &[0, 1, 2, 3],
    }
}
/// Wells a run passes before it prefers to leave the network through a stub.
const MAX_RUN_WELLS: usize = 7;
/// Duct-bank slots: (lateral offset m, extra height m).
const SLOTS: [(f64, f64); 5] = [(-0.25, 0.0), (0.05, 0.3), (0.28, 0.0), (-0.12, 0.55), (0.2, 0.6)];

/// A run's pass through a well: entry and exit quarter, lateral entry/exit, height entry/exit, run.
type Pass = (usize, usize, f64, f64, f64, f64, usize);

struct Node {
    cell: (i32, i32),
    /// Quarter directions with a street edge.
    edges: Vec<usize>,
    stubs: Vec<usize>,
    kind: WellKind,
    /// rotation (quarters) design → grid
    rot: usize,
}

/// Builds the network: layout, runs, one sample per well with its cables through the run ducts.
pub fn generate_network(opts: &NetworkOptions) -> Result<Network> {
    if !(2..=500).contains(&opts.wells) {
        return Err(Error::Invalid(format!(
            "--network needs 2 to 500 wells, got {}",
            opts.wells
        )));
    }
    let mut rng = Rng::stream(opts.seed, 900);
    // 1. a tree on the grid
    let mut nodes: Vec<Node> = vec![Node {
        cell: (0, 0),
        edges: vec![],
        stubs: vec![],
        kind: WellKind::Straight,
        rot: 0,
    }];
    let mut at: HashMap<(i32, i32), usize> = HashMap::from([((0, 0), 0)]);
    let mut guard = 0;
    while nodes.len() < opts.wells && guard < 100_000 {
        guard += 1;
        let i = rng.below(nodes.len());
        if nodes[i].edges.len() >= 3 && rng.chance(0.7) {
            continue;
        }
        let q = rng.below(4);
        let (dx, dy) = DIRS[q];
        let c = (nodes[i].cell.0 + dx, nodes[i].cell.1 + dy);
        if at.contains_key(&c) || nodes[i].edges.contains(&q) {
            continue;
        }
        let j = nodes.len();
        nodes.push(Node {
            cell: c,
            edges: vec![(q + 2) % 4],
            stubs: vec![],
            kind: WellKind::Straight,
            rot: 0,
        });
        nodes[i].edges.push(q);
        at.insert(c, j);
    }
    let ray_clear = |cell: (i32, i32), q: usize, at: &HashMap<(i32, i32), usize>| {
        let (dx, dy) = DIRS[q];
        (1..64).all(|k| !at.contains_key(&(cell.0 + dx * k, cell.1 + dy * k)))
    };
    // 2. kinds and stubs (a stub leads out of the network: to a building)
    for n in nodes.iter_mut() {
        n.edges.sort_unstable();
        if n.edges.len() == 1 {
            let e = n.edges[0];
            let mut options = [(e + 2) % 4, (e + 1) % 4, (e + 3) % 4];
            if rng.chance(0.5) {
                options.swap(0, 1 + rng.below(2));
            }
            let s = options
                .iter()
                .copied()
                .find(|&q| ray_clear(n.cell, q, &at))
                .unwrap_or(options[0]);
            n.stubs.push(s);
        }
        let mut all: Vec<usize> = n.edges.iter().chain(&n.stubs).copied().collect();
        all.sort_unstable();
        n.kind = match all.len() {
            2 if (all[1] - all[0]) == 2 => WellKind::Straight,
            2 => WellKind::Corner,
            3 => WellKind::Tee,
            _ => WellKind::Cross,
        };
        let design = design_quarters(n.kind);
        n.rot = (0..4)
            .find(|r| {
                let mut v: Vec<usize> = design.iter().map(|d| (d + r) % 4).collect();
                v.sort_unstable();
                v == all
            })
            .ok_or_else(|| Error::Internal(format!("no rotation of a {} fits arms {all:?}", n.kind)))?;
    }
    // 3. geometry: irregular street spacing, rotated grid
    let (mut cmin, mut cmax, mut rmin, mut rmax) = (0, 0, 0, 0);
    for n in &nodes {
        cmin = cmin.min(n.cell.0);
        cmax = cmax.max(n.cell.0);
        rmin = rmin.min(n.cell.1);
        rmax = rmax.max(n.cell.1);
    }
    let mut xs: BTreeMap<i32, f64> = BTreeMap::new();
    let mut acc = 0.0;
    for c in cmin..=cmax {
        xs.insert(c, acc);
        acc += rng.range(opts.spacing[0], opts.spacing[1]);
    }
    let mut ys: BTreeMap<i32, f64> = BTreeMap::new();
    acc = 0.0;
    for r in rmin..=rmax {
        ys.insert(r, acc);
        acc += rng.range(opts.spacing[0], opts.spacing[1]);
    }
    let street_deg = rng.range(-40.0, 40.0);
    let (ss, cs) = street_deg.to_radians().sin_cos();
    let world_of = |cell: (i32, i32)| {
        let x = xs[&cell.0];
        let y = ys[&cell.1];
        [opts.origin[0] + cs * x - ss * y, opts.origin[1] + ss * x + cs * y]
    };
    let ids: Vec<String> = (0..nodes.len()).map(|i| format!("W-{:03}", i + 1)).collect();
    let floors: Vec<f64> = (0..nodes.len())
        .map(|_| opts.origin[2] + rng.range(0.0, 0.6))
        .collect();
    // 4. runs: walks from a stub through the tree to a stub
    // per node: list of (entry quarter, exit quarter, lateral entry, lateral exit, height entry, height exit, run index)
    let mut passes: Vec<Vec<Pass>> = vec![Vec::new(); nodes.len()];
    let mut edge_use: HashMap<(usize, usize), usize> = HashMap::new(); // (node, quarter) -> slots used
                                                                       // the well across the street leaving node j through quarter q, and the street's duct-bank key
                                                                       // (from its lower-numbered end, shared by both ends)
    let street = |j: usize, q: usize| {
        let (dx, dy) = DIRS[q];
        let o = at[&(nodes[j].cell.0 + dx, nodes[j].cell.1 + dy)];
        (o, if j < o { (j, q) } else { (o, (q + 2) % 4) })
    };
    let free = |key: (usize, usize), edge_use: &HashMap<(usize, usize), usize>| {
        edge_use.get(&key).copied().unwrap_or(0) < SLOTS.len()
    };
    // node j, entered through quarter `from`, has an exit left (a stub, or a street with a free slot)
    let has_way_on = |j: usize, from: usize, edge_use: &HashMap<(usize, usize), usize>| {
        let n = &nodes[j];
        n.stubs.iter().any(|&q| q != from)
            || n.edges
                .iter()
                .any(|&q| q != from && free(street(j, q).1, edge_use))
    };
    let leaves: Vec<usize> = (0..nodes.len()).filter(|&i| !nodes[i].stubs.is_empty()).collect();
    let n_runs = (nodes.len() / 2 + 2).min(3 * leaves.len());
    let mut runs_nodes: Vec<Vec<usize>> = Vec::new();
    // one cable per run: the same radius in every well it passes
    let mut run_radius: Vec<f64> = Vec::new();
    for _ in 0..n_runs {
        run_radius.push(rng.range(0.02, 0.045));
        let start = leaves[rng.below(leaves.len())];
        let mut entry = nodes[start].stubs[0];
        let mut cur = start;
        let mut visit: Vec<(usize, usize, usize, f64, f64)> = Vec::new(); // node, entry q, exit q, lat entry, h entry
        let mut lat_in = rng.range(-0.3, 0.3);
        let mut h_in = rng.range(0.5, 1.1);
        loop {
            let n = &nodes[cur];
            let mut exits: Vec<usize> = n
                .edges
                .iter()
                .chain(&n.stubs)
                .copied()
                .filter(|&q| {
                    if q == entry {
                        return false;
                    }
                    if !n.edges.contains(&q) {
                        return true;
                    }
                    // a free duct on the street, and the next well has a way on (a stub or a
                    // street with a free duct): a cable that enters a well must leave it, not
                    // end inside its duct
                    let (other, key) = street(cur, q);
                    free(key, &edge_use) && has_way_on(other, (q + 2) % 4, &edge_use)
                })
                .collect();
            if exits.is_empty() {
                break;
            }
            // prefer continuing along edges (longer runs); a run that is long already leaves
            // through a stub where there is one
            let long = visit.len() + 1 >= MAX_RUN_WELLS;
            // sort key false first: streets first, or stubs first once the run is long
            exits.sort_unstable_by_key(|q| n.edges.contains(q) == long);
            let street_first = n.edges.contains(&exits[0]);
            let pick = if (long && !street_first) || (exits.len() > 1 && street_first && rng.chance(0.75)) {
                0
            } else {
                rng.below(exits.len())
            };
            let exit = exits[pick];
            visit.push((cur, entry, exit, lat_in, h_in));
            if !n.edges.contains(&exit) || visit.len() >= 6 * MAX_RUN_WELLS {
                break;
            }
            // the duct bank slot on this street (shared by both ends)
            let (next, key) = street(cur, exit);
            let k = edge_use.entry(key).or_insert(0);
            let slot = SLOTS[*k];
            *k += 1;
            // lateral: left of the outward direction; the facing wall sees it mirrored
            let lat_out = if cur < next { slot.0 } else { -slot.0 };
            let h_out = 0.55 + slot.1;
            passes[cur].push((entry, exit, lat_in, lat_out, h_in, h_out, runs_nodes.len()));
            lat_in = -lat_out;
            h_in = h_out;
            entry = (exit + 2) % 4;
            cur = next;
        }
        // the last node of the walk exits through a stub (or the walk stopped)
        if let Some(&(node, ein, eout, lat, h)) = visit.last() {
            if !nodes[node].edges.contains(&eout) || visit.len() >= 6 * MAX_RUN_WELLS {
                let out_lat = if nodes[node].edges.contains(&eout) {
                    0.0
                } else {
                    rng.range(-0.3, 0.3)
                };
                if nodes[node].edges.contains(&eout) {
                    // stopped on length: leave through this edge's duct is not wanted; drop the pass
                    visit.pop();
                } else {
                    passes[node].push((ein, eout, lat, out_lat, h, rng.range(0.5, 1.1), runs_nodes.len()));
                }
            }
        }
        runs_nodes.push(visit.iter().map(|v| v.0).collect());
    }
    // 5. samples
    let mut wells = Vec::with_capacity(nodes.len());
    let mut poses = Vec::with_capacity(nodes.len());
    // (run, node) -> (cable id)
    let mut cable_of: HashMap<(usize, usize), String> = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        let design = design_quarters(n.kind);
        let arm_of = |q: usize| design.iter().position(|d| (d + n.rot) % 4 == q);
        let mut specs = Vec::new();
        let mut spec_run = Vec::new();
        for p in &passes[i] {
            let (Some(a), Some(b)) = (arm_of(p.0), arm_of(p.1)) else {
                continue;
            };
            specs.push(CableSpec {
                arms: [a, b],
                lateral: [p.2, p.3],
                height: [p.4, p.5],
                // the run's cable: the same radius in every well it passes through
                radius: run_radius[p.6],
            });
            spec_run.push(p.6);
        }
        let seed = opts.seed.wrapping_mul(1000).wrapping_add(i as u64 + 1);
        let so = SampleOptions {
            kind: n.kind,
            seed,
            cables: Some(specs),
            ..opts.sample.clone()
        };
        let mut sample = generate(&so)?;
        sample.truth.name = ids[i].clone();
        for (k, placed) in sample.fixed_cables.iter().enumerate() {
            if let Some(ci) = placed {
                cable_of.insert((spec_run[k], i), sample.truth.cables[*ci].id.clone());
            }
        }
        // scan → world: the arm axes' junction goes to the crossing, arm 0 to its street direction
        let t = &sample.truth;
        let a0 = &t.arms[0];
        let yaw_s = a0.direction[1].atan2(a0.direction[0]);
        let junction = if t.arms.len() >= 2
            && (a0.direction[0] * t.arms[1].direction[0] + a0.direction[1] * t.arms[1].direction[1]).abs()
                < 0.5
        {
            // intersection of the axes of arms 0 and 1
            let (p, d) = (a0.end_center, a0.direction);
            let (q, e) = (t.arms[1].end_center, t.arms[1].direction);
            let den = d[0] * e[1] - d[1] * e[0];
            let s = ((q[0] - p[0]) * e[1] - (q[1] - p[1]) * e[0]) / den;
            [p[0] + s * d[0], p[1] + s * d[1]]
        } else {
            let b = &t.arms[1.min(t.arms.len() - 1)];
            [
                (a0.end_center[0] + b.end_center[0]) / 2.0,
                (a0.end_center[1] + b.end_center[1]) / 2.0,
            ]
        };
        let world_dir = street_deg.to_radians() + (n.rot as f64) * std::f64::consts::FRAC_PI_2;
        let yaw = (world_dir - yaw_s).to_degrees();
        let mut pose = Transform::from_origin_yaw([0.0, 0.0, 0.0], yaw);
        let pj = pose.apply_point([junction[0], junction[1], 0.0]);
        let w = world_of(n.cell);
        pose.translation = [w[0] - pj[0], w[1] - pj[1], floors[i] - t.floor_z];
        // control points on the walls
        let mut cr = Rng::stream(seed, 77);
        // targets spread evenly along the walls (by perimeter, not by vertex: rounded corners have
        // many vertices), at rising heights
        let m = t.outline.len();
        let edge = |i: usize| {
            let (a, b) = (t.outline[i], t.outline[(i + 1) % m]);
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
        };
        let perimeter: f64 = (0..m).map(edge).sum();
        let on_wall = |s: f64| {
            let mut s = s.rem_euclid(perimeter.max(1e-9));
            for i in 0..m {
                let l = edge(i);
                if s <= l || i + 1 == m {
                    let (a, b) = (t.outline[i], t.outline[(i + 1) % m]);
                    let f = if l > 0.0 { (s / l).min(1.0) } else { 0.0 };
                    return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                }
                s -= l;
            }
            t.outline[0]
        };
        let control_points = (0..6)
            .map(|k| {
                let v = on_wall(perimeter * (k as f64 + 0.5) / 6.0);
                let scan = [v[0], v[1], t.floor_z + 0.3 + 0.25 * k as f64];
                let wp = pose.apply_point(scan);
                ControlPoint {
                    id: format!("{}-T{k}", ids[i]),
                    scan,
                    world: [
                        wp[0] + cr.gauss(0.0, opts.control_noise),
                        wp[1] + cr.gauss(0.0, opts.control_noise),
                        wp[2] + cr.gauss(0.0, opts.control_noise),
                    ],
                }
            })
            .collect();
        poses.push(WellPose {
            id: ids[i].clone(),
            kind: n.kind,
            seed,
            cell: [n.cell.0, n.cell.1],
            scan_to_world: pose,
            floor_elevation: floors[i],
        });
        wells.push(NetworkWell {
            id: ids[i].clone(),
            sample,
            control_points,
        });
    }
    // 6. the true runs and links (only cables that were placed in every well of a stretch)
    let mut runs = Vec::new();
    let mut links = Vec::new();
    for (r, path) in runs_nodes.iter().enumerate() {
        // split the run where a cable could not be placed
        let mut cur: Vec<(usize, String)> = Vec::new();
        let flush = |cur: &mut Vec<(usize, String)>, runs: &mut Vec<TruthRun>, links: &mut Vec<TruthLink>| {
            if cur.len() >= 2 {
                for w in cur.windows(2) {
                    links.push(TruthLink {
                        well_a: ids[w[0].0].clone(),
                        cable_a: w[0].1.clone(),
                        end_a: 1,
                        well_b: ids[w[1].0].clone(),
                        cable_b: w[1].1.clone(),
                        end_b: 0,
                    });
                }
                runs.push(TruthRun {
                    id: format!("run-{}", runs.len() + 1),
                    wells: cur.iter().map(|(n, _)| ids[*n].clone()).collect(),
                    cables: cur.iter().map(|(_, c)| c.clone()).collect(),
                });
            }
            cur.clear();
        };
        for &node in path {
            match cable_of.get(&(r, node)) {
                Some(c) => cur.push((node, c.clone())),
                None => flush(&mut cur, &mut runs, &mut links),
            }
        }
        flush(&mut cur, &mut runs, &mut links);
    }
    Ok(Network {
        wells,
        truth: NetworkTruth {
            schema: NETWORK_SCHEMA.into(),
            epsg: opts.epsg,
            seed: opts.seed,
            wells: poses,
            links,
            runs,
        },
    })
}

/// Writes every well's scan and truth (`W-001.ply`, `W-001.truth.json`), its control points
/// (`W-001.control.csv`: `id,x,y,z,E,N,H`) and the true network (`network.json`) into `dir`.
pub fn write_network(
    dir: &std::path::Path,
    net: &Network,
    format: crate::io::Format,
) -> Result<Vec<std::path::PathBuf>> {
    use crate::io::atomic::{io_err, write_atomic};
    let mut files = Vec::new();
    for w in &net.wells {
        files.extend(super::write_sample(dir, &w.sample, format)?);
        let p = dir.join(format!("{}.control.csv", w.id));
        write_atomic(&p, |f| {
            writeln!(f, "id,x,y,z,E,N,H").map_err(io_err(&p))?;
            for c in &w.control_points {
                writeln!(
                    f,
                    "{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                    c.id, c.scan[0], c.scan[1], c.scan[2], c.world[0], c.world[1], c.world[2]
                )
                .map_err(io_err(&p))?;
            }
            Ok(())
        })?;
        files.push(p);
    }
    let p = dir.join("network.json");
    let json =
        serde_json::to_vec_pretty(&net.truth).map_err(|e| Error::Internal(format!("network JSON: {e}")))?;
    write_atomic(&p, |f| f.write_all(&json).map_err(io_err(&p)))?;
    files.push(p);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Big networks route more runs along one street than its duct bank has slots: those runs
    /// must turn elsewhere or end, not index past the bank (this panicked at 20+ wells).
    /// A network of sparse scans (the generator's logic does not depend on the point count).
    fn sparse_network(wells: usize, seed: u64) -> Network {
        generate_network(&NetworkOptions {
            wells,
            seed,
            sample: SampleOptions {
                points: 1500,
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn large_networks_keep_within_the_duct_banks() {
        for (wells, seed) in [(20, 1), (50, 2), (100, 3)] {
            let net = sparse_network(wells, seed);
            assert_eq!(net.wells.len(), wells);
            assert!(!net.truth.runs.is_empty());
            // every duct joins two distinct wells
            for l in &net.truth.links {
                assert_ne!(l.well_a, l.well_b);
            }
        }
    }

    /// The truth is physical: a cable end whose arm faces another well (its duct leads down that
    /// street) is linked to that well's cable. Only cables that fit nowhere in a well (their run
    /// is split there) leave such dead ends; before session 18 a fifth of all cable ends did.
    #[test]
    fn cables_leaving_through_a_street_arrive_in_the_next_well() {
        let (mut ends, mut dead) = (0usize, 0usize);
        for (wells, seed) in [(8, 1), (10, 2), (12, 3), (10, 4), (10, 5), (20, 6)] {
            let net = sparse_network(wells, seed);
            let centre = |w: &NetworkWell, pose: &Transform| {
                let o = &w.sample.truth.outline;
                let n = o.len() as f64;
                let c = o
                    .iter()
                    .fold([0.0, 0.0], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
                pose.apply_point([c[0], c[1], 0.0])
            };
            let poses: Vec<&Transform> = net.truth.wells.iter().map(|p| &p.scan_to_world).collect();
            let centres: Vec<[f64; 3]> = net.wells.iter().zip(&poses).map(|(w, p)| centre(w, p)).collect();
            let linked: std::collections::HashSet<(String, String, usize)> = net
                .truth
                .links
                .iter()
                .flat_map(|l| {
                    [
                        (l.well_a.clone(), l.cable_a.clone(), l.end_a),
                        (l.well_b.clone(), l.cable_b.clone(), l.end_b),
                    ]
                })
                .collect();
            let mut net_dead = 0;
            let mut net_ends = 0;
            for (i, w) in net.wells.iter().enumerate() {
                let t = &w.sample.truth;
                for c in &t.cables {
                    for (k, &arm) in c.arms.iter().enumerate() {
                        net_ends += 1;
                        let d = poses[i].apply_direction([
                            t.arms[arm].direction[0],
                            t.arms[arm].direction[1],
                            0.0,
                        ]);
                        // a well down this arm's street
                        let faces_a_well = (0..net.wells.len()).any(|j| {
                            let v = [centres[j][0] - centres[i][0], centres[j][1] - centres[i][1]];
                            let l = v[0].hypot(v[1]);
                            j != i && l < 80.0 && (v[0] * d[0] + v[1] * d[1]) > l * 20f64.to_radians().cos()
                        });
                        if faces_a_well && !linked.contains(&(w.id.clone(), c.id.clone(), k)) {
                            net_dead += 1;
                        }
                    }
                }
            }
            assert!(
                net_dead * 10 <= net_ends,
                "seed {seed}: {net_dead} dead ends of {net_ends}"
            );
            ends += net_ends;
            dead += net_dead;
        }
        assert!(dead * 20 <= ends, "{dead} dead ends of {ends} cable ends");
    }
}
