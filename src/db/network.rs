//! Network queries over the stored topology: trace a run, find a path between wells, list a
//! well's neighbours.

use super::assets::{CableRun, LinkAsset};
use super::sql_err;
use super::Database;
use crate::error::{Error, Result};
use rusqlite::{params, Connection, OptionalExtension};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, VecDeque};

pub(crate) fn load_runs(c: &Connection) -> rusqlite::Result<Vec<CableRun>> {
    let mut st =
        c.prepare_cached("SELECT run_id, cable_id, well_id FROM cable_run_members ORDER BY run_id, seq")?;
    let rows = st.query_map([], |r| {
        Ok((
            r.get::<_, String>(0)?,
            r.get::<_, String>(1)?,
            r.get::<_, String>(2)?,
        ))
    })?;
    let mut runs: Vec<CableRun> = Vec::new();
    for row in rows {
        let (id, cable, well) = row?;
        match runs.last_mut() {
            Some(r) if r.id == id => {
                r.cables.push(cable);
                r.wells.push(well);
            }
            _ => runs.push(CableRun {
                id,
                cables: vec![cable],
                wells: vec![well],
            }),
        }
    }
    Ok(runs)
}

/// A run traced through the network: its cables and wells in order and the links between them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    pub run: CableRun,
    pub links: Vec<LinkAsset>,
    /// Cable lengths inside wells plus duct lengths between them (m).
    pub length: f64,
}

/// One hop of a well-to-well path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathStep {
    pub from: String,
    pub to: String,
    /// The links (ducts) between the two wells.
    pub links: Vec<String>,
    pub distance: f64,
}

/// A stored link with what the matching measured, for review (`wellbim network links`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkRow {
    pub id: String,
    pub port_a: String,
    pub port_b: String,
    pub well_a: String,
    pub well_b: String,
    /// "active" or "rejected" (unlinked by the user; not proposed again).
    pub state: String,
    /// "auto" or "user".
    pub origin: String,
    pub confidence: f64,
    /// Duct length in plan (m).
    pub distance: f64,
    /// The larger of the two ports' angles to the duct line (degrees).
    pub angle_deg: f64,
    /// Cross-section residual of the pair in its duct bank (m).
    pub lateral_offset: f64,
}

/// A well linked to another one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Neighbour {
    pub well: String,
    pub links: Vec<LinkAsset>,
    /// Mean duct length (m).
    pub distance: f64,
}

struct Edge {
    other: String,
    link: LinkAsset,
    distance: f64,
}

impl Database {
    fn well_graph(&self) -> Result<BTreeMap<String, Vec<Edge>>> {
        let c = self.conn();
        let e = sql_err(self.path());
        let mut st = c
            .prepare("SELECT link_id, port_a, port_b, confidence, origin, well_a, well_b, distance FROM links WHERE state='active' ORDER BY link_id")
            .map_err(e)?;
        let rows = st
            .query_map([], |r| {
                Ok((
                    LinkAsset {
                        id: r.get(0)?,
                        port_a: r.get(1)?,
                        port_b: r.get(2)?,
                        confidence: r.get(3)?,
                        origin: r.get(4)?,
                    },
                    r.get::<_, String>(5)?,
                    r.get::<_, String>(6)?,
                    r.get::<_, f64>(7)?,
                ))
            })
            .map_err(e)?;
        let mut g: BTreeMap<String, Vec<Edge>> = BTreeMap::new();
        for row in rows {
            let (l, a, b, d) = row.map_err(e)?;
            g.entry(a.clone()).or_default().push(Edge {
                other: b.clone(),
                link: l.clone(),
                distance: d,
            });
            g.entry(b).or_default().push(Edge {
                other: a,
                link: l,
                distance: d,
            });
        }
        Ok(g)
    }

    fn require_well(&self, id: &str) -> Result<()> {
        let n: i64 = self
            .conn()
            .query_row(
                "SELECT count(*) FROM wells WHERE well_id = ?1",
                params![id],
                |r| r.get(0),
            )
            .map_err(|x| Error::Database {
                path: self.path().to_path_buf(),
                msg: format!("SQLite: {x}"),
            })?;
        if n == 0 {
            return Err(Error::Invalid(format!(
                "no well `{id}` in {}",
                self.path().display()
            )));
        }
        Ok(())
    }

    /// All runs, in id order.
    pub fn runs(&self) -> Result<Vec<CableRun>> {
        load_runs(self.conn()).map_err(|x| Error::Database {
            path: self.path().to_path_buf(),
            msg: format!("SQLite: {x}"),
        })
    }

    /// Traces a run given its id or the id of one of its cables.
    pub fn trace(&self, run_or_cable: &str) -> Result<Trace> {
        let c = self.conn();
        let e = sql_err(self.path());
        let run_id: Option<String> = c
            .query_row(
                "SELECT run_id FROM cable_runs WHERE run_id = ?1
                 UNION SELECT run_id FROM cable_run_members WHERE cable_id = ?1 LIMIT 1",
                params![run_or_cable],
                |r| r.get(0),
            )
            .optional()
            .map_err(e)?;
        let Some(run_id) = run_id else {
            let is_cable: i64 = c
                .query_row(
                    "SELECT count(*) FROM cables WHERE cable_id = ?1",
                    params![run_or_cable],
                    |r| r.get(0),
                )
                .map_err(e)?;
            return Err(Error::Invalid(if is_cable > 0 {
                format!("cable `{run_or_cable}` is not linked to any other well (it forms no run)")
            } else {
                format!(
                    "no run or cable `{run_or_cable}` in {} (run ids look like RUN:W-001/c0)",
                    self.path().display()
                )
            }));
        };
        let run = self
            .runs()?
            .into_iter()
            .find(|r| r.id == run_id)
            .ok_or_else(|| Error::Internal(format!("run {run_id} has no members")))?;
        let length: f64 = c
            .query_row(
                "SELECT length FROM cable_runs WHERE run_id = ?1",
                params![run_id],
                |r| r.get(0),
            )
            .map_err(e)?;
        let mut links = Vec::new();
        for w in run.cables.windows(2) {
            let l: Option<LinkAsset> = c
                .query_row(
                    "SELECT l.link_id, l.port_a, l.port_b, l.confidence, l.origin FROM links l
                     JOIN ports pa ON pa.port_id = l.port_a JOIN ports pb ON pb.port_id = l.port_b
                     WHERE l.state = 'active' AND ((pa.cable_id = ?1 AND pb.cable_id = ?2) OR (pa.cable_id = ?2 AND pb.cable_id = ?1))",
                    params![w[0], w[1]],
                    |r| Ok(LinkAsset { id: r.get(0)?, port_a: r.get(1)?, port_b: r.get(2)?, confidence: r.get(3)?, origin: r.get(4)? }),
                )
                .optional()
                .map_err(e)?;
            links.extend(l);
        }
        Ok(Trace { run, links, length })
    }

    /// The shortest well-to-well path (fewest hops, then shortest ducts) through linked wells.
    pub fn path_between(&self, a: &str, b: &str) -> Result<Vec<PathStep>> {
        self.require_well(a)?;
        self.require_well(b)?;
        if a == b {
            return Ok(Vec::new());
        }
        let g = self.well_graph()?;
        // Dijkstra on (hops, distance)
        let mut best: HashMap<String, (usize, f64)> = HashMap::new();
        let mut prev: HashMap<String, String> = HashMap::new();
        let mut queue: VecDeque<String> = VecDeque::new();
        best.insert(a.to_string(), (0, 0.0));
        queue.push_back(a.to_string());
        while let Some(u) = queue.pop_front() {
            let (h, d) = best[&u];
            for edge in g.get(&u).map(|v| v.as_slice()).unwrap_or(&[]) {
                let cand = (h + 1, d + edge.distance);
                let better = match best.get(&edge.other) {
                    None => true,
                    Some(&(bh, bd)) => cand.0 < bh || (cand.0 == bh && cand.1 < bd - 1e-9),
                };
                if better {
                    best.insert(edge.other.clone(), cand);
                    prev.insert(edge.other.clone(), u.clone());
                    queue.push_back(edge.other.clone());
                }
            }
        }
        if !best.contains_key(b) {
            return Err(Error::Invalid(format!(
                "no linked path from well {a} to well {b}"
            )));
        }
        let mut seq = vec![b.to_string()];
        while let Some(p) = prev.get(seq.last().map(|s| s.as_str()).unwrap_or("")) {
            seq.push(p.clone());
            if p == a {
                break;
            }
        }
        seq.reverse();
        Ok(seq
            .windows(2)
            .map(|w| {
                let edges: Vec<&Edge> = g
                    .get(&w[0])
                    .map(|v| v.iter().filter(|e| e.other == w[1]).collect())
                    .unwrap_or_default();
                let distance = edges.iter().map(|e| e.distance).sum::<f64>() / edges.len().max(1) as f64;
                PathStep {
                    from: w[0].clone(),
                    to: w[1].clone(),
                    links: edges.iter().map(|e| e.link.id.clone()).collect(),
                    distance,
                }
            })
            .collect())
    }

    /// The wells linked to `well`, with the links.
    /// The links for review, least confident first: active ones, and the rejected ones too when
    /// `rejected`; only those below `below` confidence when given, and only those at `well` when
    /// given (an unknown well is an error).
    pub fn links(&self, below: Option<f64>, well: Option<&str>, rejected: bool) -> Result<Vec<LinkRow>> {
        if let Some(w) = well {
            self.require_well(w)?;
        }
        let c = self.conn();
        let e = sql_err(self.path());
        let mut st = c
            .prepare(
                "SELECT link_id, port_a, port_b, well_a, well_b, state, origin, confidence, distance,
                        angle_deg, lateral_offset
                 FROM links
                 WHERE (state = 'active' OR ?1)
                   AND (?2 IS NULL OR confidence < ?2)
                   AND (?3 IS NULL OR well_a = ?3 OR well_b = ?3)
                 ORDER BY confidence, link_id",
            )
            .map_err(e)?;
        let rows = st
            .query_map(params![rejected, below, well], |r| {
                Ok(LinkRow {
                    id: r.get(0)?,
                    port_a: r.get(1)?,
                    port_b: r.get(2)?,
                    well_a: r.get(3)?,
                    well_b: r.get(4)?,
                    state: r.get(5)?,
                    origin: r.get(6)?,
                    confidence: r.get(7)?,
                    distance: r.get(8)?,
                    angle_deg: r.get(9)?,
                    lateral_offset: r.get(10)?,
                })
            })
            .map_err(sql_err(self.path()))?;
        rows.collect::<rusqlite::Result<Vec<_>>>()
            .map_err(sql_err(self.path()))
    }

    pub fn neighbours(&self, well: &str) -> Result<Vec<Neighbour>> {
        self.require_well(well)?;
        let g = self.well_graph()?;
        let mut by: BTreeMap<String, Vec<&Edge>> = BTreeMap::new();
        for e in g.get(well).map(|v| v.as_slice()).unwrap_or(&[]) {
            by.entry(e.other.clone()).or_default().push(e);
        }
        Ok(by
            .into_iter()
            .map(|(w, es)| Neighbour {
                well: w,
                distance: es.iter().map(|e| e.distance).sum::<f64>() / es.len() as f64,
                links: es.iter().map(|e| e.link.clone()).collect(),
            })
            .collect())
    }
}
