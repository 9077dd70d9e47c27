//! Accuracy of a reconstruction against ground truth (a sample's `NAME.truth.json` or a surveyed
//! outline in the same format): contour IoU, symmetric Hausdorff distance, the share of contour
//! vertices near the true outline, the share of the true outline near the contour, height, floor
//! level, neck and kind.

pub mod cables;
pub mod dir;
pub mod network;

use crate::pipeline::types::Reconstruction;
use crate::sample::truth::Truth;
use crate::types::WellKind;
use geo::{Area, BooleanOps, Coord, LineString, Polygon};
use serde::{Deserialize, Serialize};

/// Distance (metres) within which a contour vertex or a piece of the true outline counts as right.
pub const TOLERANCE: f64 = 0.03;

/// The issue-3 targets every scan must meet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    pub min_iou: f64,
    pub max_hausdorff: f64,
    pub min_vertices_within: f64,
    pub min_outline_within: f64,
    pub max_height_error: f64,
    pub max_floor_error: f64,
}

impl Default for Targets {
    fn default() -> Self {
        Targets {
            min_iou: 0.99,
            max_hausdorff: 0.03,
            min_vertices_within: 0.97,
            min_outline_within: 0.98,
            max_height_error: 0.01,
            max_floor_error: 0.01,
        }
    }
}

/// Accuracy of one reconstruction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub name: String,
    pub kind_truth: WellKind,
    pub kind: WellKind,
    pub kind_ok: bool,
    /// Intersection over union of the contour polygon and the true outline polygon.
    pub iou: f64,
    /// Symmetric Hausdorff distance between the two boundaries (metres).
    pub hausdorff: f64,
    /// Share of contour vertices within [`TOLERANCE`] of the true outline.
    pub vertices_within: f64,
    /// Share of the true outline's length within [`TOLERANCE`] of the contour.
    pub outline_within: f64,
    /// |reconstructed − true| (metres).
    pub height_error: f64,
    pub floor_error: f64,
    /// Distance between the neck centres and |radius difference| (metres), when both have a neck.
    pub neck_center_error: Option<f64>,
    pub neck_radius_error: Option<f64>,
    pub contour_vertices: usize,
    pub points: usize,
    /// Total reconstruction time (sum of the stages, milliseconds).
    pub ms: f64,
    /// The cables against the true cables, when the cables were reconstructed and the truth has
    /// them (`None` with `wellbim eval --no-cables` or a truth file without a `cables` list).
    #[serde(default)]
    pub cables: Option<CableSummary>,
}

/// The issue-4 targets for the cables of one scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CableTargets {
    /// Every true cable: at least this share of its length within max(2 cm, R) of a centreline.
    pub min_coverage: f64,
    pub max_median_error: f64,
    pub max_radius_error: f64,
    /// At most this share of reconstructed centreline farther than 3 cm from every true cable.
    pub max_ghost_fraction: f64,
}

impl Default for CableTargets {
    fn default() -> Self {
        CableTargets {
            min_coverage: 0.95,
            max_median_error: 0.005,
            max_radius_error: 0.005,
            max_ghost_fraction: 0.05,
        }
    }
}

/// Cable accuracy of one scan, summarised from [`cables::cable_metrics`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CableSummary {
    pub true_count: usize,
    pub found_count: usize,
    /// Mean and minimum over the true cables of the covered share of their length.
    pub mean_coverage: f64,
    pub min_coverage: f64,
    /// True cables with coverage ≥ the target (95 %).
    pub covered: usize,
    /// True cables that came out in more than one piece.
    pub split: usize,
    /// True cables no reconstructed cable covers at all.
    pub missed: usize,
    /// Mean over the true cables of the share of their length the scan has points of them on
    /// (`cables::observed_fraction`, from the points that survived outlier removal): the ceiling
    /// of the coverage. `None` when the scan has no per-point cable labels (`label`/`instance`,
    /// as `wellbim sample` writes them to PLY and LAS).
    pub mean_observed: Option<f64>,
    /// Median centreline error over all matched samples (metres).
    pub median_error: f64,
    /// Median over matched true cables of |radius error| (metres), and the largest.
    pub median_radius_error: f64,
    pub max_radius_error: f64,
    pub ghost_fraction: f64,
    /// The per-true-cable scores.
    pub per_cable: Vec<cables::TrueCableScore>,
}

impl CableSummary {
    /// Summarises `found` against `truth`; `observed` holds per true cable its observed share.
    pub fn new(
        found: &[crate::pipeline::types::Cable],
        truth: &[crate::sample::truth::TruthCable],
        observed: Option<Vec<f64>>,
    ) -> CableSummary {
        let m = cables::cable_metrics(found, truth);
        let t = CableTargets::default();
        let n = m.cables.len();
        let mean = |v: &mut dyn Iterator<Item = f64>| {
            let (s, k) = v.fold((0.0, 0usize), |(s, k), x| (s + x, k + 1));
            if k == 0 {
                f64::NAN
            } else {
                s / k as f64
            }
        };
        let mut radius: Vec<f64> = m
            .cables
            .iter()
            .filter(|c| c.matched.is_some())
            .map(|c| c.radius_error)
            .collect();
        radius.sort_by(f64::total_cmp);
        let max_radius_error = radius.last().copied().unwrap_or(f64::NAN);
        let median_radius_error = radius.get(radius.len() / 2).copied().unwrap_or(f64::NAN);
        CableSummary {
            true_count: m.true_count,
            found_count: m.found_count,
            mean_coverage: if n == 0 {
                1.0
            } else {
                mean(&mut m.cables.iter().map(|c| c.coverage))
            },
            min_coverage: m.min_coverage,
            covered: m.cables.iter().filter(|c| c.coverage >= t.min_coverage).count(),
            split: m.cables.iter().filter(|c| c.pieces > 1).count(),
            missed: m.cables.iter().filter(|c| c.matched.is_none()).count(),
            mean_observed: observed.map(|o| {
                if o.is_empty() {
                    1.0
                } else {
                    mean(&mut o.into_iter())
                }
            }),
            median_error: m.median_error,
            median_radius_error,
            max_radius_error,
            ghost_fraction: m.ghost_fraction,
            per_cable: m.cables,
        }
    }

    /// The cable targets this scan misses (empty = all met).
    pub fn failures(&self, t: &CableTargets) -> Vec<String> {
        let mut f = Vec::new();
        if self.found_count != self.true_count {
            f.push(format!(
                "{} cables found of {}",
                self.found_count, self.true_count
            ));
        }
        if self.true_count > 0 && (self.min_coverage.is_nan() || self.min_coverage < t.min_coverage) {
            f.push(format!(
                "{} of {} cables covered ≥ {:.0} %",
                self.covered,
                self.true_count,
                100.0 * t.min_coverage
            ));
        }
        if self.true_count > 0 && (self.median_error.is_nan() || self.median_error > t.max_median_error) {
            f.push(format!(
                "median centreline error {:.1} mm",
                self.median_error * 1e3
            ));
        }
        if self.true_count > 0
            && (self.max_radius_error.is_nan() || self.max_radius_error > t.max_radius_error)
        {
            f.push(format!(
                "radius error up to {:.1} mm",
                self.max_radius_error * 1e3
            ));
        }
        if self.ghost_fraction.is_nan() || self.ghost_fraction > t.max_ghost_fraction {
            f.push(format!("ghosts {:.1} %", self.ghost_fraction * 100.0));
        }
        f
    }
}

/// One line per scan that misses a cable target (empty = all met, or no cables evaluated).
pub fn missed_cable_targets(rows: &[Metrics], t: &CableTargets) -> Vec<String> {
    rows.iter()
        .filter_map(|m| {
            let f = m.cables.as_ref()?.failures(t);
            (!f.is_empty()).then(|| format!("{}: {}", m.name, f.join(", ")))
        })
        .collect()
}

impl Metrics {
    /// The targets this scan misses, by name (empty = all met).
    pub fn failures(&self, t: &Targets) -> Vec<String> {
        let mut f = Vec::new();
        if !self.kind_ok {
            f.push(format!("kind {} (truth {})", self.kind, self.kind_truth));
        }
        if self.iou.is_nan() || self.iou < t.min_iou {
            f.push(format!("IoU {:.4} < {}", self.iou, t.min_iou));
        }
        if self.hausdorff.is_nan() || self.hausdorff > t.max_hausdorff {
            f.push(format!("Hausdorff {:.3} m > {}", self.hausdorff, t.max_hausdorff));
        }
        if self.vertices_within.is_nan() || self.vertices_within < t.min_vertices_within {
            f.push(format!(
                "vertices within 3 cm {:.1} %",
                100.0 * self.vertices_within
            ));
        }
        if self.outline_within.is_nan() || self.outline_within < t.min_outline_within {
            f.push(format!(
                "outline within 3 cm {:.1} %",
                100.0 * self.outline_within
            ));
        }
        if self.height_error.is_nan() || self.height_error > t.max_height_error {
            f.push(format!("height error {:.4} m", self.height_error));
        }
        if self.floor_error.is_nan() || self.floor_error > t.max_floor_error {
            f.push(format!("floor error {:.4} m", self.floor_error));
        }
        f
    }
}

/// One line per scan that misses a target: `NAME: target, target, ...` (empty = all met).
pub fn missed_targets(rows: &[Metrics], t: &Targets) -> Vec<String> {
    rows.iter()
        .filter_map(|m| {
            let f = m.failures(t);
            (!f.is_empty()).then(|| format!("{}: {}", m.name, f.join(", ")))
        })
        .collect()
}

fn polygon(ring: &[[f64; 2]]) -> Polygon<f64> {
    Polygon::new(
        LineString::from(
            ring.iter()
                .map(|p| Coord { x: p[0], y: p[1] })
                .collect::<Vec<_>>(),
        ),
        vec![],
    )
}

/// Intersection over union of two simple polygons (rings not repeated at the end). 0 when either is
/// degenerate.
pub fn iou(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    if a.len() < 3 || b.len() < 3 {
        return 0.0;
    }
    let (pa, pb) = (polygon(a), polygon(b));
    let inter = pa.intersection(&pb).unsigned_area();
    let uni = pa.union(&pb).unsigned_area();
    if uni > 0.0 {
        inter / uni
    } else {
        0.0
    }
}

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Distance from `p` to the closed ring's boundary.
pub fn distance_to_ring(p: [f64; 2], ring: &[[f64; 2]]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| seg_dist(p, ring[i], ring[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Points along the closed ring every `step` metres (vertices included).
pub fn densify(ring: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let n = ring.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let l = (b[0] - a[0]).hypot(b[1] - a[1]);
        let k = (l / step).ceil().max(1.0) as usize;
        for j in 0..k {
            let t = j as f64 / k as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// Symmetric Hausdorff distance between two closed boundaries (sampled every 5 mm).
pub fn hausdorff(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    if a.len() < 2 || b.len() < 2 {
        return f64::INFINITY;
    }
    let one = |x: &[[f64; 2]], y: &[[f64; 2]]| {
        densify(x, 0.005)
            .iter()
            .map(|&p| distance_to_ring(p, y))
            .fold(0.0, f64::max)
    };
    one(a, b).max(one(b, a))
}

/// Share of the closed ring `a`'s length within `tol` of ring `b` (sampled every 5 mm).
pub fn share_within(a: &[[f64; 2]], b: &[[f64; 2]], tol: f64) -> f64 {
    let s = densify(a, 0.005);
    if s.is_empty() || b.len() < 2 {
        return 0.0;
    }
    s.iter().filter(|&&p| distance_to_ring(p, b) <= tol).count() as f64 / s.len() as f64
}

/// Compares a reconstruction with the truth.
pub fn evaluate(name: &str, rec: &Reconstruction, truth: &Truth) -> Metrics {
    let c = &rec.chamber.contour;
    let o = &truth.outline;
    let vertices_within = if c.is_empty() || o.len() < 2 {
        0.0
    } else {
        c.iter().filter(|&&p| distance_to_ring(p, o) <= TOLERANCE).count() as f64 / c.len() as f64
    };
    let (neck_center_error, neck_radius_error) = match &rec.chamber.neck {
        Some(n) => (
            Some((n.center[0] - truth.neck.center[0]).hypot(n.center[1] - truth.neck.center[1])),
            Some((n.radius - truth.neck.radius).abs()),
        ),
        None => (None, None),
    };
    Metrics {
        name: name.to_string(),
        kind_truth: truth.kind,
        kind: rec.chamber.kind,
        kind_ok: rec.chamber.kind == truth.kind,
        iou: iou(c, o),
        hausdorff: hausdorff(c, o),
        vertices_within,
        outline_within: share_within(o, c, TOLERANCE),
        height_error: (rec.chamber.height - truth.height).abs(),
        floor_error: (rec.chamber.floor_z - truth.floor_z).abs(),
        neck_center_error,
        neck_radius_error,
        contour_vertices: c.len(),
        points: rec.source.points,
        ms: rec.stages.iter().map(|s| s.ms).sum(),
        cables: None,
    }
}

/// Per true cable, the share of its length the scan has its own points on
/// ([`cables::observed_fraction`]), from a cloud with `wellbim sample`'s `label` and `instance`
/// attributes (cable points carry `label::CABLE` and the cable's index). `None` without them.
pub fn observed_shares(
    cloud: &crate::cloud::PointCloud,
    offset: [f64; 3],
    truth: &[crate::sample::truth::TruthCable],
) -> Option<Vec<f64>> {
    let lab = cloud.extra("label")?;
    let inst = cloud.extra("instance")?;
    let mut own: Vec<Vec<[f64; 3]>> = vec![Vec::new(); truth.len()];
    for (p, (l, i)) in cloud.positions.iter().zip(lab.iter().zip(inst)) {
        if *l as u8 == crate::sample::label::CABLE && *i >= 0.0 {
            if let Some(v) = own.get_mut(*i as usize) {
                v.push([p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]);
            }
        }
    }
    Some(
        truth
            .iter()
            .zip(&own)
            .map(|(t, pts)| cables::observed_fraction(t, pts).0)
            .collect(),
    )
}

/// A markdown table of per-scan metrics with a summary row per kind (worst value of each column).
pub fn markdown_table(rows: &[Metrics]) -> String {
    let mut s = String::new();
    s.push_str(
        "| scan | kind | IoU | Hausdorff (cm) | vertices ≤ 3 cm | outline ≤ 3 cm | height err (mm) | floor err (mm) | neck err (mm) | vertices | points | ms |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let row = |m: &Metrics| {
        let kind = if m.kind_ok {
            m.kind.to_string()
        } else {
            format!("**{}** (truth {})", m.kind, m.kind_truth)
        };
        let neck = match m.neck_center_error {
            Some(e) => format!("{:.1}", e * 1e3),
            None => "–".into(),
        };
        format!(
            "| {} | {} | {:.4} | {:.2} | {:.1} % | {:.1} % | {:.1} | {:.1} | {} | {} | {} | {:.0} |\n",
            m.name,
            kind,
            m.iou,
            m.hausdorff * 100.0,
            m.vertices_within * 100.0,
            m.outline_within * 100.0,
            m.height_error * 1e3,
            m.floor_error * 1e3,
            neck,
            m.contour_vertices,
            m.points,
            m.ms
        )
    };
    for m in rows {
        s.push_str(&row(m));
    }
    // Worst case per kind.
    let mut kinds: Vec<WellKind> = rows.iter().map(|m| m.kind_truth).collect();
    kinds.dedup();
    kinds.sort_by_key(|k| k.as_str());
    kinds.dedup();
    if rows.len() > 1 {
        s.push_str("\nWorst case per kind:\n\n");
        s.push_str("| kind | scans | kind correct | min IoU | max Hausdorff (cm) | min vertices ≤ 3 cm | min outline ≤ 3 cm | max height err (mm) | max floor err (mm) |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|\n");
        for k in kinds {
            let r: Vec<&Metrics> = rows.iter().filter(|m| m.kind_truth == k).collect();
            let minf = |f: &dyn Fn(&Metrics) -> f64| r.iter().map(|m| f(m)).fold(f64::INFINITY, f64::min);
            let maxf = |f: &dyn Fn(&Metrics) -> f64| r.iter().map(|m| f(m)).fold(0.0, f64::max);
            s.push_str(&format!(
                "| {} | {} | {}/{} | {:.4} | {:.2} | {:.1} % | {:.1} % | {:.1} | {:.1} |\n",
                k,
                r.len(),
                r.iter().filter(|m| m.kind_ok).count(),
                r.len(),
                minf(&|m| m.iou),
                maxf(&|m| m.hausdorff) * 100.0,
                minf(&|m| m.vertices_within) * 100.0,
                minf(&|m| m.outline_within) * 100.0,
                maxf(&|m| m.height_error) * 1e3,
                maxf(&|m| m.floor_error) * 1e3,
            ));
        }
    }
    s
}

/// A markdown table of the cable metrics (rows without them are left out; empty when none has
/// them), with a total row: counts summed, coverage and ghosts averaged over the scans, errors
/// the worst.
pub fn cable_table(rows: &[Metrics]) -> String {
    let r: Vec<(&str, &CableSummary)> = rows
        .iter()
        .filter_map(|m| m.cables.as_ref().map(|c| (m.name.as_str(), c)))
        .collect();
    if r.is_empty() {
        return String::new();
    }
    let mm = |x: f64| {
        if x.is_finite() {
            format!("{:.1}", x * 1e3)
        } else {
            "–".into()
        }
    };
    let pct = |x: Option<f64>| match x {
        Some(v) if v.is_finite() => format!("{:.0} %", v * 100.0),
        _ => "–".into(),
    };
    let mut s = String::new();
    s.push_str("| scan | true / found | covered ≥ 95 % | mean coverage | observed | split | missed | median error (mm) | radius error median / max (mm) | ghosts |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for (name, c) in &r {
        s.push_str(&format!(
            "| {} | {} / {} | {} of {} | {} | {} | {} | {} | {} | {} / {} | {:.1} % |\n",
            name,
            c.true_count,
            c.found_count,
            c.covered,
            c.true_count,
            pct(Some(c.mean_coverage)),
            pct(c.mean_observed),
            c.split,
            c.missed,
            mm(c.median_error),
            mm(c.median_radius_error),
            mm(c.max_radius_error),
            c.ghost_fraction * 100.0
        ));
    }
    if r.len() > 1 {
        let n = r.len() as f64;
        let sum = |f: &dyn Fn(&CableSummary) -> usize| r.iter().map(|(_, c)| f(c)).sum::<usize>();
        let avg = |f: &dyn Fn(&CableSummary) -> f64| r.iter().map(|(_, c)| f(c)).sum::<f64>() / n;
        let worst = |f: &dyn Fn(&CableSummary) -> f64| {
            r.iter()
                .map(|(_, c)| f(c))
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max)
        };
        let observed = r
            .iter()
            .map(|(_, c)| c.mean_observed)
            .collect::<Option<Vec<f64>>>()
            .map(|v| v.iter().sum::<f64>() / n);
        let exact = r.iter().filter(|(_, c)| c.true_count == c.found_count).count();
        s.push_str(&format!(
            "| **all {}** (count exact on {}) | {} / {} | {} of {} | {} | {} | {} | {} | ≤ {} | ≤ {} / ≤ {} | {:.1} % |\n",
            r.len(),
            exact,
            sum(&|c| c.true_count),
            sum(&|c| c.found_count),
            sum(&|c| c.covered),
            sum(&|c| c.true_count),
            pct(Some(avg(&|c| c.mean_coverage))),
            pct(observed),
            sum(&|c| c.split),
            sum(&|c| c.missed),
            mm(worst(&|c| c.median_error)),
            mm(worst(&|c| c.median_radius_error)),
            mm(worst(&|c| c.max_radius_error)),
            avg(&|c| c.ghost_fraction) * 100.0
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<[f64; 2]> {
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    #[test]
    fn metrics_of_known_shapes() {
        let a = rect(0.0, 0.0, 2.0, 1.0);
        let b = rect(0.0, 0.0, 2.0, 1.02);
        assert!((iou(&a, &a) - 1.0).abs() < 1e-12);
        assert!((iou(&a, &b) - 2.0 / 2.04).abs() < 1e-9);
        assert!((hausdorff(&a, &b) - 0.02).abs() < 1e-9);
        assert_eq!(share_within(&a, &b, 0.03), 1.0);
        let c = rect(0.0, 0.0, 2.0, 1.1);
        // Only the top edge (2 m of 6.2 m) and the upper 10 cm of the sides are further than 3 cm.
        let s = share_within(&c, &a, 0.03);
        assert!((s - (1.0 - (2.0 + 2.0 * 0.07) / 6.2)).abs() < 0.01, "{s}");
        assert_eq!(iou(&a, &rect(5.0, 5.0, 6.0, 6.0)), 0.0);
        assert_eq!(iou(&a, &[]), 0.0);
    }
}
