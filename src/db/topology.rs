//! Network topology: which port of one well joins which port of another (a duct), and how the
//! links chain cables into runs through several wells.
//!
//! Matching works in two steps. A pair of ports (p in well A, q in well B) is a *candidate* when a
//! straight duct could join them: both face each other (the horizontal line p→q within
//! `max_angle_deg` of p's outward direction, and q→p of q's), the slope and radii agree, and the
//! line does not pass through a third well. Then, per pair of wells, the candidates are matched one
//! to one as a *bundle*: ports are placed in the duct's cross-section (lateral offset, height) and
//! paired so that the two cross-sections agree up to one common translation (a duct bank keeps its
//! layout from one well to the next, whatever the slope; see [`match_bundle`]). The translation is
//! found by consensus over all candidate pairs, so a port missing on one side (an empty duct, a
//! cable the scan did not capture) does not disturb the others. A pair whose cross-section residual
//! exceeds `bundle_tolerance` is dropped. Finally the best pairs win greedily over all well pairs,
//! so every port has at most one link.
//!
//! Confidence (0..1) of a link: how well its angles, cross-section residual and radius difference
//! fit the expected port errors (`angle_sigma_deg`, `position_sigma`, `radius_sigma`; the geometric
//! mean of the four likelihoods), times how distinct the pairing is from the best alternative for
//! either port — within the chosen layout and against other layouts of the bundle. Two equally
//! good explanations give about 0.5: such a link should be confirmed by the user
//! (`wellbim network link`).

use super::assets::{CableAsset, CableRun, LinkAsset, PortAsset};
use super::build::seg_dist;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinkOptions {
    /// Longest duct (horizontal metres) between two ports.
    pub max_distance: f64,
    /// Largest angle between a port's outward direction and the duct line (degrees, in plan).
    pub max_angle_deg: f64,
    /// Largest duct slope |ΔH| / distance.
    pub max_slope: f64,
    /// Radii agree when |ra − rb| ≤ max(radius_abs_tol, radius_rel_tol · max(ra, rb)).
    pub radius_abs_tol: f64,
    pub radius_rel_tol: f64,
    /// Largest mismatch of a port's place in the duct cross-section between the two wells (m).
    pub bundle_tolerance: f64,
    /// Links below this confidence are not stored.
    pub min_confidence: f64,
    /// Expected error of a port's position (m, per axis): scales the cross-section residual in the
    /// confidence.
    pub position_sigma: f64,
    /// Expected error of a port's direction (degrees): scales the duct-line angles in the confidence.
    pub angle_sigma_deg: f64,
    /// Expected error of a port's radius (m): scales the radius difference in the confidence.
    pub radius_sigma: f64,
}

impl Default for LinkOptions {
    fn default() -> Self {
        LinkOptions {
            max_distance: 150.0,
            // 2.5 σ of a port direction's error at 6° (ports extrapolated from cables the scan saw
            // only up to a metre or two before their wall): 12° lost 11 of 100 true links there
            max_angle_deg: 15.0,
            max_slope: 0.15,
            // wide: a cables stage measures radii to a few mm, and sample radii span 20–45 mm, so
            // the radius is soft evidence (in the confidence), the gate only drops clear misfits
            radius_abs_tol: 0.03,
            radius_rel_tol: 0.5,
            bundle_tolerance: 0.1,
            min_confidence: 0.02,
            position_sigma: 0.015,
            angle_sigma_deg: 4.0,
            radius_sigma: 0.005,
        }
    }
}

/// How much a port's unseen stretch (the continuation of its cable to the wall that the scan did not
/// see, [`PortAsset::unseen`]) loosens what the matching expects of it. Over an unseen stretch a
/// cable may still turn (a bend, a crossing under a rack, an S-bend before its duct), so its true
/// entry lies sideways of the continued one by up to about `UNSEEN_LATERAL` metres per metre
/// unseen (≈ 20°), and its direction is off by up to `UNSEEN_ANGLE_DEG` more than a seen port's
/// (reached at `UNSEEN_FULL` metres unseen). Heights move less: cables keep their rack level.
const UNSEEN_LATERAL: f64 = 0.35;
const UNSEEN_VERTICAL: f64 = 0.1;
const UNSEEN_ANGLE_DEG: f64 = 15.0;
const UNSEEN_FULL: f64 = 1.0;

/// The heights (low, high) a port's duct may have: its position's, or up to the height its cable
/// came from when it was lost climbing or descending ([`PortAsset::level`]).
fn height_range(p: &PortAsset) -> (f64, f64) {
    let z = p.position[2];
    match p.level {
        Some(l) if l.is_finite() => (z.min(l), z.max(l)),
        _ => (z, z),
    }
}

/// The extra angle (degrees) a port's direction may be off for its unseen stretch.
fn unseen_angle(unseen: f64) -> f64 {
    UNSEEN_ANGLE_DEG * (unseen.max(0.0) / UNSEEN_FULL).min(1.0)
}

/// A link found by matching.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundLink {
    pub port_a: String,
    pub port_b: String,
    pub well_a: String,
    pub well_b: String,
    pub confidence: f64,
    pub distance: f64,
    /// The larger of the two ports' angles to the duct line (degrees).
    pub angle_deg: f64,
    /// Cross-section residual (m).
    pub offset: f64,
}

/// Canonical id of the link between two ports (order-independent).
pub fn link_id(a: &str, b: &str) -> String {
    let (x, y) = if a <= b { (a, b) } else { (b, a) };
    format!("L:{x}={y}")
}

fn unit2(v: [f64; 2]) -> Option<[f64; 2]> {
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
    (n > 1e-9).then(|| [v[0] / n, v[1] / n])
}

fn angle_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]).clamp(-1.0, 1.0).acos().to_degrees()
}

fn segments_cross(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let o =
        |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let d1 = o(q1, q2, p1);
    let d2 = o(q1, q2, p2);
    let d3 = o(p1, p2, q1);
    let d4 = o(p1, p2, q2);
    (d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0)
}

/// True when the segment a–b enters the polygon (crosses its boundary or lies inside it).
fn segment_hits_polygon(poly: &[[f64; 2]], a: [f64; 2], b: [f64; 2]) -> bool {
    let n = poly.len();
    if super::build::point_in_polygon(poly, a) || super::build::point_in_polygon(poly, b) {
        return true;
    }
    (0..n).any(|i| segments_cross(a, b, poly[i], poly[(i + 1) % n]))
}

/// A well id, its footprint bbox [minx, maxx, miny, maxy] and its outline.
type FootBox<'a> = (&'a String, [f64; 4], &'a Vec<[f64; 2]>);

struct Candidate {
    p: usize,
    q: usize,
    distance: f64,
    /// The larger of the two ports' angles to the duct line (degrees).
    angle: f64,
    angle_p: f64,
    angle_q: f64,
    dradius: f64,
    /// Both ports face the duct line within `max_angle_deg` (without their unseen stretches'
    /// allowance): only such pairs vote on a bundle's layout.
    strict: bool,
}

/// Finds duct links between ports of different wells.
///
/// `footprints` holds every well's outline (for the "a duct does not pass through a third well"
/// rule); `fixed` are user-confirmed links (their ports are not matched again) and `rejected`
/// pairs the user unlinked (never proposed again).
pub fn find_links(
    ports: &[PortAsset],
    footprints: &BTreeMap<String, Vec<[f64; 2]>>,
    fixed: &[(String, String)],
    rejected: &HashSet<String>,
    opts: &LinkOptions,
) -> Vec<FoundLink> {
    let taken: HashSet<&str> = fixed.iter().flat_map(|(a, b)| [a.as_str(), b.as_str()]).collect();
    let usable: Vec<usize> = (0..ports.len())
        .filter(|&i| {
            !taken.contains(ports[i].id.as_str())
                && unit2([ports[i].direction[0], ports[i].direction[1]]).is_some()
        })
        .collect();
    // Uniform grid over port positions, cell = max distance.
    let cell = opts.max_distance.max(1.0);
    let key = |p: &[f64; 3]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for &i in &usable {
        grid.entry(key(&ports[i].position)).or_default().push(i);
    }
    let boxes: Vec<FootBox> = footprints
        .iter()
        .filter(|(_, f)| f.len() >= 3)
        .map(|(id, f)| {
            let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
            for p in f {
                b[0] = b[0].min(p[0]);
                b[1] = b[1].max(p[0]);
                b[2] = b[2].min(p[1]);
                b[3] = b[3].max(p[1]);
            }
            (id, b, f)
        })
        .collect();
    // Grid over the footprint boxes (same cell size) for the "passes through a third well" test.
    let mut box_grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, (_, b, _)) in boxes.iter().enumerate() {
        for gx in (b[0] / cell).floor() as i64..=(b[1] / cell).floor() as i64 {
            for gy in (b[2] / cell).floor() as i64..=(b[3] / cell).floor() as i64 {
                box_grid.entry((gx, gy)).or_default().push(k);
            }
        }
    }
    let cos_max = opts.max_angle_deg.to_radians().cos();
    let cos_loose = |u: f64| {
        (opts.max_angle_deg + unseen_angle(u))
            .min(89.0)
            .to_radians()
            .cos()
    };
    let mut cands: Vec<Candidate> = Vec::new();
    for &i in &usable {
        let p = &ports[i];
        let (kx, ky) = key(&p.position);
        let pd = match unit2([p.direction[0], p.direction[1]]) {
            Some(d) => d,
            None => continue,
        };
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = grid.get(&(kx + dx, ky + dy)) else {
                    continue;
                };
                for &j in list {
                    if j <= i {
                        continue;
                    }
                    let q = &ports[j];
                    if q.well_id == p.well_id || rejected.contains(&link_id(&p.id, &q.id)) {
                        continue;
                    }
                    let d = [q.position[0] - p.position[0], q.position[1] - p.position[1]];
                    let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
                    if !(dist > 0.05 && dist <= opts.max_distance) {
                        continue;
                    }
                    let u = [d[0] / dist, d[1] / dist];
                    let qd = match unit2([q.direction[0], q.direction[1]]) {
                        Some(d) => d,
                        None => continue,
                    };
                    let cp = pd[0] * u[0] + pd[1] * u[1];
                    let cq = -(qd[0] * u[0] + qd[1] * u[1]);
                    if cp < cos_loose(p.unseen) || cq < cos_loose(q.unseen) {
                        continue;
                    }
                    let strict = cp >= cos_max && cq >= cos_max;
                    let dh = q.position[2] - p.position[2];
                    if dh.abs() > opts.max_slope * dist + 0.05 {
                        continue;
                    }
                    let dr = (p.radius - q.radius).abs();
                    if dr
                        > opts
                            .radius_abs_tol
                            .max(opts.radius_rel_tol * p.radius.max(q.radius))
                    {
                        continue;
                    }
                    let a = [p.position[0], p.position[1]];
                    let b = [q.position[0], q.position[1]];
                    let sb = [a[0].min(b[0]), a[0].max(b[0]), a[1].min(b[1]), a[1].max(b[1])];
                    let mut near_boxes: Vec<usize> = Vec::new();
                    for gx in (sb[0] / cell).floor() as i64..=(sb[1] / cell).floor() as i64 {
                        for gy in (sb[2] / cell).floor() as i64..=(sb[3] / cell).floor() as i64 {
                            if let Some(v) = box_grid.get(&(gx, gy)) {
                                near_boxes.extend(v);
                            }
                        }
                    }
                    near_boxes.sort_unstable();
                    near_boxes.dedup();
                    let blocked = near_boxes.iter().any(|&k| {
                        let (id, bb, poly) = &boxes[k];
                        **id != p.well_id
                            && **id != q.well_id
                            && bb[0] <= sb[1]
                            && bb[1] >= sb[0]
                            && bb[2] <= sb[3]
                            && bb[3] >= sb[2]
                            && segment_hits_polygon(poly, a, b)
                    });
                    if blocked {
                        continue;
                    }
                    let angle_p = angle_deg(pd, u);
                    let angle_q = angle_deg(qd, [-u[0], -u[1]]);
                    cands.push(Candidate {
                        p: i,
                        q: j,
                        distance: dist,
                        angle: angle_p.max(angle_q),
                        angle_p,
                        angle_q,
                        dradius: dr,
                        strict,
                    });
                }
            }
        }
    }
    // Per well pair: bundle matching in the duct cross-section.
    let mut groups: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
    for (k, c) in cands.iter().enumerate() {
        let (a, b) = (&ports[c.p].well_id, &ports[c.q].well_id);
        let g = if a <= b {
            (a.clone(), b.clone())
        } else {
            (b.clone(), a.clone())
        };
        groups.entry(g).or_default().push(k);
    }
    let mut scored: Vec<Scored> = Vec::new();
    for ((wa, _), ks) in &groups {
        scored.extend(match_bundle(ports, &cands, ks, wa, opts));
    }
    // Best pairs first over all well pairs; every port keeps at most one link.
    scored.sort_by(|a, b| {
        b.confidence
            .total_cmp(&a.confidence)
            .then_with(|| cands[a.cand].distance.total_cmp(&cands[b.cand].distance))
    });
    let mut used: HashSet<usize> = HashSet::new();
    let mut out = Vec::new();
    for s in scored {
        let c = &cands[s.cand];
        if used.contains(&c.p) || used.contains(&c.q) || s.confidence < opts.min_confidence {
            continue;
        }
        used.insert(c.p);
        used.insert(c.q);
        let (p, q) = if ports[c.p].id <= ports[c.q].id {
            (&ports[c.p], &ports[c.q])
        } else {
            (&ports[c.q], &ports[c.p])
        };
        out.push(FoundLink {
            port_a: p.id.clone(),
            port_b: q.id.clone(),
            well_a: p.well_id.clone(),
            well_b: q.well_id.clone(),
            confidence: s.confidence,
            distance: c.distance,
            angle_deg: c.angle,
            offset: s.offset,
        });
    }
    out.sort_by(|a, b| a.port_a.cmp(&b.port_a));
    out
}

/// A candidate pair that survived bundle matching, with its confidence.
struct Scored {
    cand: usize,
    offset: f64,
    confidence: f64,
}

/// One-to-one matching of the candidate pairs between two wells (`ks`, side A = ports of well
/// `wa`) in the duct bank's cross-section.
///
/// Each port gets cross-section coordinates (lateral along the horizontal normal of the line
/// between the two sides' port centroids, and height), in one common frame for both sides. A duct
/// bank keeps its layout from one well to the next, so for the true pairs the coordinates differ by
/// one common translation (the bank's slope and any error of the line's direction), whatever ports
/// are missing on either side. Every candidate pair proposes that translation; the proposal whose
/// one-to-one assignment has the largest support (pairs within `bundle_tolerance`, weighted by their
/// residual) wins, refined to the mean of its pairs. Only strict pairs (both ports facing the duct
/// line within `max_angle_deg`) vote on the layout, with the residual of seen ports.
///
/// Ports the layout leaves unpaired may then still pair under that same layout when their cables
/// were continued to the wall over unseen stretches ([`PortAsset::unseen`]): the residual a pair
/// may have widens with its ports' unseen lengths (and a port's direction may be off by more, see
/// [`UNSEEN_LATERAL`]). Such a pair cannot move the layout nor take a port from a pair it chose.
fn match_bundle(
    ports: &[PortAsset],
    cands: &[Candidate],
    all: &[usize],
    wa: &str,
    opts: &LinkOptions,
) -> Vec<Scored> {
    let ks: Vec<usize> = all.iter().copied().filter(|&k| cands[k].strict).collect();
    if ks.is_empty() {
        return Vec::new();
    }
    let side = |k: usize| -> (usize, usize) {
        let c = &cands[k];
        if ports[c.p].well_id == wa {
            (c.p, c.q)
        } else {
            (c.q, c.p)
        }
    };
    let mut pa: Vec<usize> = ks.iter().map(|&k| side(k).0).collect();
    let mut pb: Vec<usize> = ks.iter().map(|&k| side(k).1).collect();
    pa.sort_unstable();
    pa.dedup();
    pb.sort_unstable();
    pb.dedup();
    let mean = |v: &[usize]| {
        let n = v.len() as f64;
        let s = v.iter().fold([0.0; 2], |s, &i| {
            let p = ports[i].position;
            [s[0] + p[0], s[1] + p[1]]
        });
        [s[0] / n, s[1] / n]
    };
    let ca = mean(&pa);
    let cb = mean(&pb);
    let Some(u) = unit2([cb[0] - ca[0], cb[1] - ca[1]]) else {
        return Vec::new();
    };
    let v = [-u[1], u[0]];
    let xs = |i: usize| {
        let p = ports[i].position;
        [(p[0] - ca[0]) * v[0] + (p[1] - ca[1]) * v[1], p[2]]
    };
    // per candidate: the translation it proposes (B minus A in the cross-section)
    let diff: Vec<[f64; 2]> = ks
        .iter()
        .map(|&k| {
            let (i, j) = side(k);
            let (a, b) = (xs(i), xs(j));
            [b[0] - a[0], b[1] - a[1]]
        })
        .collect();
    let tol = opts.bundle_tolerance;
    let sig_p = std::f64::consts::SQRT_2 * opts.position_sigma.max(1e-4);
    let sig_a = opts.angle_sigma_deg.max(1e-3);
    let sig_r = std::f64::consts::SQRT_2 * opts.radius_sigma.max(1e-4);
    let resid = |m: usize, t: [f64; 2]| ((diff[m][0] - t[0]).powi(2) + (diff[m][1] - t[1]).powi(2)).sqrt();
    // how well a candidate's angles and radii fit a duct (independent of the translation)
    let fit: Vec<f64> = ks
        .iter()
        .map(|&k| {
            let c = &cands[k];
            (-0.5 * ((c.angle_p / sig_a).powi(2) + (c.angle_q / sig_a).powi(2) + (c.dradius / sig_r).powi(2)))
                .exp()
        })
        .collect();
    // greedy one-to-one assignment under translation t: (score, chosen candidates as ks positions)
    // layout support of an assignment: its pairs weighted by their residual only
    // (Tukey's biweight of the residual: a pair at the tolerance counts nothing)
    let weight = |r: f64| (1.0 - (r / tol).powi(2)).max(0.0).powi(2);
    let support =
        |t: [f64; 2], chosen: &[usize]| -> f64 { chosen.iter().map(|&m| weight(resid(m, t))).sum() };
    let assign = |t: [f64; 2]| -> (f64, Vec<usize>) {
        let mut order: Vec<(f64, usize)> = (0..ks.len())
            .filter(|&m| resid(m, t) <= tol)
            // the layout decides (a pair within tolerance counts up to one); angles and radii
            // cannot tell neighbouring ducts of a bank apart (a few tenths of a degree, the same
            // radius class), but a pair whose ends do not face each other or whose radii differ
            // is weaker evidence for a layout: it counts up to 40 % less
            .map(|m| (weight(resid(m, t)) * (0.6 + 0.4 * fit[m]), m))
            .collect();
        order.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut used: HashSet<usize> = HashSet::new();
        let mut chosen = Vec::new();
        let mut score = 0.0;
        for (w, m) in order {
            let (i, j) = side(ks[m]);
            if used.contains(&i) || used.contains(&j) {
                continue;
            }
            used.insert(i);
            used.insert(j);
            chosen.push(m);
            score += w;
        }
        (score, chosen)
    };
    // every candidate proposes a translation, refined to the mean of its assignment
    // (score, translation, assignment, layout support)
    let mut hyps: Vec<(f64, [f64; 2], Vec<usize>, f64)> = Vec::new();
    for seed in 0..ks.len() {
        let mut t = diff[seed];
        let mut result = assign(t);
        for _ in 0..2 {
            if result.1.is_empty() {
                break;
            }
            let n = result.1.len() as f64;
            t = result
                .1
                .iter()
                .fold([0.0, 0.0], |s, &m| [s[0] + diff[m][0] / n, s[1] + diff[m][1] / n]);
            result = assign(t);
        }
        let sup = support(t, &result.1);
        hyps.push((result.0, t, result.1, sup));
    }
    let Some(bi) = (0..hyps.len()).max_by(|&x, &y| hyps[x].0.total_cmp(&hyps[y].0).then(y.cmp(&x))) else {
        return Vec::new();
    };
    let (_, t, chosen, best_support) = hyps[bi].clone();
    const KAPPA: i32 = 4;
    let mut out: Vec<Scored> = chosen
        .iter()
        .map(|&m| {
            let k = ks[m];
            let (i, j) = side(k);
            let r = resid(m, t);
            // the best alternative for either port under the same translation
            let r_alt = (0..ks.len())
                .filter(|&o| o != m)
                .filter(|&o| {
                    let (x, y) = side(ks[o]);
                    x == i || y == j
                })
                .map(|o| resid(o, t))
                .fold(f64::INFINITY, f64::min);
            let like = |r: f64| (-0.5 * (r / sig_p).powi(2)).exp();
            let distinct = like(r) / (like(r) + like(r_alt)).max(1e-300);
            // the best other layout of the bundle that pairs either port differently: two
            // layouts with the same support are a coin flip (angles and radii, which only broke
            // the tie, cannot tell neighbouring ducts apart)
            let rival = hyps
                .iter()
                .filter(|h| !h.2.contains(&m))
                .filter(|h| {
                    h.2.iter().any(|&o| {
                        let (x, y) = side(ks[o]);
                        x == i || y == j
                    })
                })
                .map(|h| h.3)
                .fold(0.0, f64::max);
            let unique =
                best_support.powi(KAPPA) / (best_support.powi(KAPPA) + rival.powi(KAPPA)).max(1e-300);
            // goodness of fit: the mean of the four terms' log-likelihoods (angles at both ends,
            // radius, cross-section residual), so that one 3σ term does not make a link unlikely
            // when nothing else explains its ports
            let geometric = ((fit[m] * like(r)).max(1e-300).ln() / 4.0).exp();
            Scored {
                cand: k,
                offset: r,
                confidence: geometric * distinct * unique,
            }
        })
        .collect();
    // Ports left unpaired: pairs through unseen stretches, under the chosen layout.
    let mut paired: HashSet<usize> = chosen
        .iter()
        .flat_map(|&m| {
            let (i, j) = side(ks[m]);
            [i, j]
        })
        .collect();
    let unseen = |i: usize| ports[i].unseen.max(0.0);
    // per remaining candidate: (residual in units of a seen pair's, metres, fit)
    let loose: Vec<(usize, f64, f64, f64)> = all
        .iter()
        .filter_map(|&k| {
            let (i, j) = side(k);
            if paired.contains(&i) || paired.contains(&j) || unseen(i) + unseen(j) <= 0.0 {
                return None;
            }
            let (a, b) = (xs(i), xs(j));
            // height: how far the layout's shift lies from the shifts the two ports' height
            // ranges allow ([`PortAsset::level`]; one shift when neither has a range)
            let ((alo, ahi), (blo, bhi)) = (height_range(&ports[i]), height_range(&ports[j]));
            let dz = (blo - ahi).max((bhi - alo).min(t[1])) - t[1];
            let d = [b[0] - a[0] - t[0], dz];
            let spread =
                |f: f64| (tol * tol + (f * unseen(i)).powi(2) + (f * unseen(j)).powi(2)).sqrt() / tol;
            let r = (d[0] / spread(UNSEEN_LATERAL)).hypot(d[1] / spread(UNSEEN_VERTICAL));
            if r > tol {
                return None;
            }
            let c = &cands[k];
            let sa = |u: f64| sig_a.hypot(unseen_angle(u) / 2.0);
            let f = (-0.5
                * ((c.angle_p / sa(ports[c.p].unseen)).powi(2)
                    + (c.angle_q / sa(ports[c.q].unseen)).powi(2)
                    + (c.dradius / sig_r).powi(2)))
            .exp();
            Some((k, r, d[0].hypot(d[1]), f))
        })
        .collect();
    let mut order: Vec<usize> = (0..loose.len()).collect();
    let w = |n: usize| weight(loose[n].1) * (0.6 + 0.4 * loose[n].3);
    order.sort_by(|&x, &y| w(y).total_cmp(&w(x)).then(x.cmp(&y)));
    let like = |r: f64| (-0.5 * (r / sig_p).powi(2)).exp();
    // a loose pair is as sure as the layout it joins: against the best layout that pairs any port
    // differently
    let mut mine = chosen.clone();
    mine.sort_unstable();
    let rival_layout = hyps
        .iter()
        .filter(|h| {
            let mut o = h.2.clone();
            o.sort_unstable();
            o != mine
        })
        .map(|h| h.3)
        .fold(0.0, f64::max);
    let layout_unique =
        best_support.powi(KAPPA) / (best_support.powi(KAPPA) + rival_layout.powi(KAPPA)).max(1e-300);
    for n in order {
        let (k, r, metres, f) = loose[n];
        let (i, j) = side(k);
        if paired.contains(&i) || paired.contains(&j) {
            continue;
        }
        paired.insert(i);
        paired.insert(j);
        // the best alternative for either port among the other loose pairs
        let r_alt = loose
            .iter()
            .filter(|o| o.0 != k)
            .filter(|o| {
                let (x, y) = side(o.0);
                x == i || y == j
            })
            .map(|o| o.1)
            .fold(f64::INFINITY, f64::min);
        let distinct = like(r) / (like(r) + like(r_alt)).max(1e-300);
        let geometric = ((f * like(r)).max(1e-300).ln() / 4.0).exp();
        out.push(Scored {
            cand: k,
            offset: metres,
            confidence: geometric * distinct * layout_unique,
        });
    }
    out
}

/// Chains cables through links into runs (≥ 2 cables). A cable continues through the port at its
/// other end; run ids are `RUN:<first cable>` with the run oriented so its first cable id sorts
/// before its last. Cycles start at their smallest cable id.
pub fn chain_runs(cables: &[CableAsset], ports: &[PortAsset], links: &[LinkAsset]) -> Vec<CableRun> {
    let cable_well: HashMap<&str, &str> = cables
        .iter()
        .map(|c| (c.id.as_str(), c.well_id.as_str()))
        .collect();
    let port_cable: HashMap<&str, &str> = ports
        .iter()
        .filter(|p| cable_well.contains_key(p.cable_id.as_str()))
        .map(|p| (p.id.as_str(), p.cable_id.as_str()))
        .collect();
    let mut other: HashMap<&str, &str> = HashMap::new();
    for l in links {
        if port_cable.contains_key(l.port_a.as_str()) && port_cable.contains_key(l.port_b.as_str()) {
            other.insert(l.port_a.as_str(), l.port_b.as_str());
            other.insert(l.port_b.as_str(), l.port_a.as_str());
        }
    }
    // each cable's linked ports, sorted for determinism
    let mut linked: HashMap<&str, Vec<&str>> = HashMap::new();
    for (&p, &c) in &port_cable {
        if other.contains_key(p) {
            linked.entry(c).or_default().push(p);
        }
    }
    for v in linked.values_mut() {
        v.sort_unstable();
    }
    let mut ids: Vec<&str> = linked.keys().copied().collect();
    ids.sort_unstable();
    let mut visited: HashSet<&str> = HashSet::new();
    let mut runs = Vec::new();
    // open chains from their ends first, then cycles
    for pass in 0..2 {
        for &c in &ids {
            if visited.contains(c) {
                continue;
            }
            let degree = linked.get(c).map_or(0, |v| v.len());
            if pass == 0 && degree != 1 {
                continue;
            }
            let mut chain = walk(c, &linked, &other, &port_cable, &mut visited);
            if chain.len() < 2 {
                continue;
            }
            if chain.first() > chain.last() {
                chain.reverse();
            }
            runs.push(CableRun {
                id: format!("RUN:{}", chain[0]),
                wells: chain
                    .iter()
                    .map(|c| cable_well.get(c.as_str()).copied().unwrap_or("").to_string())
                    .collect(),
                cables: chain,
            });
        }
    }
    runs.sort_by(|a, b| a.id.cmp(&b.id));
    runs
}

fn walk<'a>(
    start: &'a str,
    linked: &HashMap<&'a str, Vec<&'a str>>,
    other: &HashMap<&'a str, &'a str>,
    port_cable: &HashMap<&'a str, &'a str>,
    visited: &mut HashSet<&'a str>,
) -> Vec<String> {
    let mut chain = vec![start.to_string()];
    visited.insert(start);
    let mut cur = start;
    let mut came_in: Option<&str> = None;
    loop {
        let out_port = linked
            .get(cur)
            .and_then(|v| v.iter().copied().find(|p| Some(*p) != came_in));
        let Some(op) = out_port else { break };
        let Some(&q) = other.get(op) else { break };
        let Some(&qc) = port_cable.get(q) else { break };
        if visited.contains(qc) {
            break;
        }
        visited.insert(qc);
        chain.push(qc.to_string());
        cur = qc;
        came_in = Some(q);
    }
    chain
}

/// Minimum distance from a point to a polyline (plan), used for diagnostics.
pub fn polyline_distance(line: &[[f64; 2]], q: [f64; 2]) -> f64 {
    line.windows(2)
        .map(|w| seg_dist(w[0], w[1], q))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bank of three ducts from well A (ports at x = 0, facing +x) to well B (x = 40, facing
    /// −x); B's cross-section is A's moved by (+5 cm, −20 cm). `third` changes A's third port.
    fn bank(third: impl Fn(&mut PortAsset)) -> Vec<PortAsset> {
        let layout = [(0.0, 0.0, 0.022), (0.3, 0.3, 0.028), (0.15, 0.55, 0.036)];
        let mut ports = Vec::new();
        for (k, &(y, z, r)) in layout.iter().enumerate() {
            let mut a = PortAsset {
                id: format!("A/C{k}:a"),
                well_id: "A".into(),
                cable_id: format!("A/C{k}"),
                position: [0.0, y, 10.0 + z],
                direction: [1.0, 0.0, 0.0],
                radius: r,
                unseen: 0.0,
                level: None,
            };
            if k == 2 {
                third(&mut a);
            }
            ports.push(a);
            ports.push(PortAsset {
                id: format!("B/C{k}:a"),
                well_id: "B".into(),
                cable_id: format!("B/C{k}"),
                position: [40.0, y + 0.05, 9.8 + z],
                direction: [-1.0, 0.0, 0.0],
                radius: r,
                unseen: 0.0,
                level: None,
            });
        }
        ports
    }

    fn links(ports: &[PortAsset]) -> Vec<(String, String)> {
        find_links(
            ports,
            &BTreeMap::new(),
            &[],
            &HashSet::new(),
            &LinkOptions::default(),
        )
        .into_iter()
        .map(|l| (l.port_a, l.port_b))
        .collect()
    }

    fn pair(k: usize) -> (String, String) {
        (format!("A/C{k}:a"), format!("B/C{k}:a"))
    }

    /// The third cable turned where the scan did not see it: its port, continued straight over
    /// 1.3 m, is 40 cm sideways of its duct and 16° off. It still pairs with the one duct left,
    /// and not when the same port claims to have been seen up to the wall.
    #[test]
    fn a_port_continued_over_an_unseen_stretch_pairs_within_its_wider_tolerance() {
        let off = |p: &mut PortAsset, unseen: f64| {
            p.position[1] += 0.4;
            let a = 16f64.to_radians();
            p.direction = [a.cos(), -a.sin(), 0.0];
            p.unseen = unseen;
        };
        assert_eq!(links(&bank(|_| {})), vec![pair(0), pair(1), pair(2)]);
        assert_eq!(links(&bank(|p| off(p, 1.3))), vec![pair(0), pair(1), pair(2)]);
        assert_eq!(links(&bank(|p| off(p, 0.0))), vec![pair(0), pair(1)]);
    }

    /// An unseen stretch widens what a port may pair with, but not the layout: a port at the
    /// height of another rack level (a ghost end, or a duct to somewhere else) stays unpaired, and
    /// a widened port never takes a duct from a pair of seen ports.
    #[test]
    fn an_unseen_stretch_does_not_move_the_layout_or_take_a_seen_pair() {
        let ghost = |p: &mut PortAsset| {
            p.position[2] += 0.35;
            p.unseen = 1.3;
        };
        assert_eq!(links(&bank(ghost)), vec![pair(0), pair(1)]);
        // a widened port beside the second duct, with its radius: the seen pair keeps it
        let mut ports = bank(|_| {});
        ports.push(PortAsset {
            id: "A/C9:a".into(),
            well_id: "A".into(),
            cable_id: "A/C9".into(),
            position: [0.0, 0.32, 10.31],
            direction: [1.0, 0.0, 0.0],
            radius: 0.028,
            unseen: 1.5,
            level: None,
        });
        assert_eq!(links(&ports), vec![pair(0), pair(1), pair(2)]);
    }

    /// The demo's W-001/c2:b: lost at the top of a rise over other cables and continued 3.4 m to
    /// its wall, its port lands far above its duct (here 0.7 m, with a 0.3 m sideways miss). With
    /// the height it rose from as its `level`, the duct lies within its range and it pairs; a port
    /// whose range does not reach the duct (a cable that climbed to another rack) still does not.
    #[test]
    fn a_port_lost_on_a_rise_pairs_within_its_height_range() {
        let risen = |level: Option<f64>| {
            move |p: &mut PortAsset| {
                p.position[1] += 0.3;
                p.position[2] += 0.7;
                p.unseen = 3.4;
                p.level = level;
            }
        };
        assert_eq!(links(&bank(risen(None))), vec![pair(0), pair(1)]);
        assert_eq!(links(&bank(risen(Some(10.5)))), vec![pair(0), pair(1), pair(2)]);
        assert_eq!(links(&bank(risen(Some(11.0)))), vec![pair(0), pair(1)]);
        // a range never moves the layout: a seen port's pair stays its own
        let ranged = |p: &mut PortAsset| {
            p.level = Some(9.5);
        };
        assert_eq!(links(&bank(ranged)), vec![pair(0), pair(1), pair(2)]);
    }
}
