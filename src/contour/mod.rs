//! Floor contour: the outline of the chamber floor from plan points.
//!
//! The method is the paper's (Delaunay triangulation + alpha shape with an adaptive alpha found by
//! boundary condition checking and curvature complexity analysis), followed by what real scans need
//! beyond it: the wall points' footprint joins the floor points, interior holes (cable shadows,
//! ladder, sump, neck) are filled, small components are ignored, and the outline is vectorised into
//! least-squares lines and circular arcs joined at their intersections and tangent points.
//! See `docs/algorithms/contour.md` for the definitions and equations.
//!
//! [`extract`] is the stage function; [`classify_kind`] tells the well kind from the outline.

mod alpha;
pub(crate) mod fit;
mod grid;
mod kind;
pub mod metrics;
pub mod synth;
mod vectorize;

pub use alpha::{complexity, vertex_curvature};
pub use kind::{classify_kind, corners, Corner};

use crate::error::{Error, Result};
use crate::pipeline::types::{AlphaInfo, Segment};
use crate::types::{Neck, WellKind};

pub(crate) const STAGE: &str = "contour";

/// What the contour stage works on: plan (x, y) positions in the scan's input frame.
#[derive(Debug, Clone, Copy)]
pub struct ContourInput<'a> {
    /// Floor points (may be full of holes: cable shadows, clutter, ladder, sump, neck).
    pub floor: &'a [[f64; 2]],
    /// Wall points; their footprint is the outline.
    pub walls: &'a [[f64; 2]],
    /// Typical point spacing (metres); 0 or not finite lets the stage estimate it.
    pub spacing: f64,
    /// The manhole neck, when known: wall points on its shaft circle are not chamber walls.
    pub neck: Option<Neck>,
}

/// Options of [`extract`]. `Default` gives the paper's values where the paper has one.
#[derive(Debug, Clone, PartialEq)]
pub struct ContourOptions {
    /// Lower end of the alpha search (metres; paper: 0.001).
    pub alpha_min: f64,
    /// Upper end of the alpha search (metres; paper: 1.0).
    pub alpha_max: f64,
    /// Per-vertex curvature above which a contour vertex counts as "complex" (paper: 0.1).
    pub curvature_threshold: f64,
    /// Contour neighbours on each side used for a vertex's curvature (PCA window half-width).
    pub curvature_neighbors: usize,
    /// Ratio between consecutive alphas of the curvature complexity curve.
    pub curve_ratio: f64,
    /// Maximum number of alphas on the curve.
    pub curve_steps: usize,
    /// The curve has settled at the first alpha whose complexity is within this share of the total
    /// drop above the curve's minimum.
    pub settle: f64,
    /// The curve stops when the outline's area has grown by more than this share over the area at
    /// the boundary-check alpha (larger alphas start filling concave corners).
    pub max_area_growth: f64,
    /// Share of the points that may stay outside the one component (small components, strays);
    /// 0 is the paper's strict "every point on the boundary or inside".
    pub small_component_share: f64,
    /// Wall points closer than this many grid cells are joined by a solid link the alpha disc
    /// cannot pass (their footprint is the outline); 0 treats wall points like floor points.
    pub wall_link: f64,
    /// Gaps in the walls' footprint up to this length (metres) are bridged when the wall runs on
    /// straight across them; keep it below the narrowest arm.
    pub wall_gap: f64,
    /// Grid cell for the 2-D downsampling before triangulation (metres); `None` = automatic.
    pub grid: Option<f64>,
    /// Target number of grid points for the automatic grid cell.
    pub target_points: usize,
    /// Largest distance of the alpha outline's vertices from a line or arc that still belongs to
    /// it (metres).
    pub tolerance: f64,
    /// Distance from the rough outline within which wall points support a line or arc (metres).
    pub fit_band: f64,
    /// Arcs with a larger radius are treated as lines (metres).
    pub max_arc_radius: f64,
}

impl Default for ContourOptions {
    fn default() -> Self {
        ContourOptions {
            alpha_min: 0.001,
            alpha_max: 1.0,
            curvature_threshold: 0.1,
            curvature_neighbors: 4,
            curve_ratio: 1.15,
            curve_steps: 20,
            settle: 0.05,
            max_area_growth: 0.05,
            small_component_share: 0.01,
            wall_link: 3.0,
            wall_gap: 0.4,
            grid: None,
            target_points: 12_000,
            tolerance: 0.008,
            fit_band: 0.04,
            max_arc_radius: 5.0,
        }
    }
}

/// The floor outline.
#[derive(Debug, Clone, PartialEq)]
pub struct ContourResult {
    /// The vectorised outline sampled: lines by their ends, arcs every few centimetres;
    /// counter-clockwise, simple, not repeated at the end.
    pub contour: Vec<[f64; 2]>,
    /// The outline as lines and arcs, in order; the end of one is the start of the next.
    pub segments: Vec<Segment>,
    pub alpha: AlphaInfo,
    pub area: f64,
    pub perimeter: f64,
    pub kind: WellKind,
    /// The alpha-shape outline at the chosen alpha before vectorisation (holes filled; grid
    /// centroids), counter-clockwise: for plots and diagnostics.
    pub raw: Vec<[f64; 2]>,
}

/// Extracts the floor contour. Errors (never panics) when the points cannot make an outline.
pub fn extract(input: &ContourInput, opts: &ContourOptions) -> Result<ContourResult> {
    check_options(opts)?;
    let pts = grid::Prepared::new(input, opts)?;
    let shape = alpha::adaptive(&pts, opts)?;
    let out = vectorize::vectorize(&pts, &shape.outline, opts)?;
    let o = pts.origin;
    let contour: Vec<[f64; 2]> = out.contour.iter().map(|p| [p[0] + o[0], p[1] + o[1]]).collect();
    let mut segments: Vec<Segment> = out.segments.iter().map(|s| s.shifted(o)).collect();
    let mut contour = contour;
    let tidy = tidy_segments(&segments, opts.tolerance * 0.5);
    if tidy.len() >= 3 && tidy.len() < segments.len() {
        let mut c = Vec::new();
        for s in &tidy {
            s.sample(vectorize::ARC_STEP, &mut c);
        }
        if metrics::area(&c) > 0.0 && metrics::is_simple(&c) {
            contour = c;
            segments = tidy;
        }
    }
    let area = metrics::area(&contour);
    let perimeter = metrics::perimeter_of_segments(&segments);
    let kind = classify_kind(&contour, &segments);
    Ok(ContourResult {
        contour,
        segments,
        alpha: AlphaInfo {
            chosen: shape.chosen,
            boundary_check: shape.boundary_check,
            curve: shape.curve,
        },
        area,
        perimeter,
        kind,
        raw: shape.outline.iter().map(|p| [p[0] + o[0], p[1] + o[1]]).collect(),
    })
}

/// Drops pieces shorter than a millimetre and merges consecutive lines that continue each other
/// (their shared vertex within `tol` of the line through their outer ends): the vectoriser can
/// leave a wall split in two by a degenerate piece, and the kind needs whole walls.
fn tidy_segments(segs: &[Segment], tol: f64) -> Vec<Segment> {
    let mut v: Vec<Segment> = segs.to_vec();
    let n0 = v.len();
    // Degenerate pieces.
    let mut i = 0;
    while v.len() > 3 && i < v.len() {
        if v[i].length() < 1e-3 {
            let s = v[i].start();
            v.remove(i);
            let j = if i < v.len() { i } else { 0 };
            set_start(&mut v[j], s);
        } else {
            i += 1;
        }
    }
    // Collinear lines.
    let mut changed = true;
    while changed && v.len() > 3 {
        changed = false;
        let n = v.len();
        for i in 0..n {
            let j = (i + 1) % n;
            if let (Segment::Line { start: a, end: m }, Segment::Line { start: _, end: b }) = (&v[i], &v[j]) {
                let (a, m, b) = (*a, *m, *b);
                let la = metrics::dist(a, m);
                let lb = metrics::dist(m, b);
                let cos =
                    ((m[0] - a[0]) * (b[0] - m[0]) + (m[1] - a[1]) * (b[1] - m[1])) / (la * lb).max(1e-300);
                if cos > 0.9986 && metrics::point_segment_dist(m, a, b) <= tol {
                    v[i] = Segment::Line { start: a, end: b };
                    v.remove(j);
                    changed = true;
                    break;
                }
            }
        }
    }
    let v = bridge_junk(v);
    if v.len() == n0 {
        return segs.to_vec();
    }
    v
}

/// Lines at least this long (metres) are walls for [`bridge_junk`].
const WALL_LEN: f64 = 0.3;

/// Between two consecutive walls (long lines) that continue each other (within 4° and 3 cm), short
/// lines (notches and spikes where a cable or a bracket met the wall) are replaced by one line.
/// (Replacing short lines between walls at an angle by the walls' intersection would also close
/// corners no station saw, but it sharpens fillets that came out as short lines: not done.)
fn bridge_junk(v: Vec<Segment>) -> Vec<Segment> {
    let n = v.len();
    let is_wall = |s: &Segment| matches!(s, Segment::Line { .. }) && s.length() >= WALL_LEN;
    let walls: Vec<usize> = (0..n).filter(|&i| is_wall(&v[i])).collect();
    if walls.len() < 3 {
        return v;
    }
    let dir = |s: &Segment| {
        let (a, b) = (s.start(), s.end());
        let l = metrics::dist(a, b).max(1e-300);
        [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
    };
    let mut drop = vec![false; n];
    let mut new_end: Vec<Option<[f64; 2]>> = vec![None; n];
    let mut merged_into: Vec<Option<usize>> = vec![None; n];
    for w in 0..walls.len() {
        let (a, b) = (walls[w], walls[(w + 1) % walls.len()]);
        let junk: Vec<usize> = (1..n).map(|k| (a + k) % n).take_while(|&k| k != b).collect();
        if junk.is_empty() {
            continue;
        }
        let junk_len: f64 = junk.iter().map(|&k| v[k].length()).sum();
        let any_arc = junk.iter().any(|&k| matches!(v[k], Segment::Arc { .. }));
        if any_arc || junk_len > 0.5 || merged_into[a].is_some() {
            continue;
        }
        let (da, db) = (dir(&v[a]), dir(&v[b]));
        let dot = da[0] * db[0] + da[1] * db[1];
        let (pa, pb) = (v[a].start(), v[b].end());
        if dot > 0.9976 {
            // Collinear (within 4°): one line if b's end lies on a's line.
            let off = (pb[0] - pa[0]) * da[1] - (pb[1] - pa[1]) * da[0];
            if off.abs() <= 0.03 && b != walls[0] {
                for &k in &junk {
                    drop[k] = true;
                }
                drop[b] = true;
                new_end[a] = Some(new_end[b].unwrap_or(pb));
                merged_into[b] = Some(a);
            }
        }
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if drop[i] {
            continue;
        }
        let mut s = v[i].clone();
        if let Segment::Line { end, .. } = &mut s {
            if let Some(p) = new_end[i] {
                *end = p;
            }
        }
        out.push(s);
    }
    // Joins must stay joined: each start is the previous end.
    let m = out.len();
    for i in 0..m {
        let prev_end = out[(i + m - 1) % m].end();
        if metrics::dist(prev_end, out[i].start()) > 1e-9 {
            if let Segment::Line { start, .. } = &mut out[i] {
                *start = prev_end;
            } else {
                return v;
            }
        }
    }
    out
}

fn set_start(s: &mut Segment, p: [f64; 2]) {
    match s {
        Segment::Line { start, .. } | Segment::Arc { start, .. } => *start = p,
    }
}

fn check_options(o: &ContourOptions) -> Result<()> {
    let bad = |what: &str| Err(Error::Invalid(format!("contour options: {what}")));
    if !(o.alpha_min.is_finite() && o.alpha_min > 0.0) {
        return bad("alpha_min must be a positive number");
    }
    if !(o.alpha_max.is_finite() && o.alpha_max >= o.alpha_min) {
        return bad("alpha_max must be a number >= alpha_min");
    }
    if !(o.curve_ratio.is_finite() && o.curve_ratio > 1.0) {
        return bad("curve_ratio must be > 1");
    }
    if !(o.small_component_share >= 0.0 && o.small_component_share < 0.5) {
        return bad("small_component_share must be in [0, 0.5)");
    }
    if let Some(g) = o.grid {
        if !(g.is_finite() && g > 0.0) {
            return bad("grid must be a positive number");
        }
    }
    if !(o.tolerance.is_finite() && o.tolerance > 0.0) {
        return bad("tolerance must be a positive number");
    }
    if !(o.fit_band.is_finite() && o.fit_band > 0.0) {
        return bad("fit_band must be a positive number");
    }
    Ok(())
}

impl Segment {
    /// The segment moved by `o`.
    pub fn shifted(&self, o: [f64; 2]) -> Segment {
        let m = |p: &[f64; 2]| [p[0] + o[0], p[1] + o[1]];
        match self {
            Segment::Line { start, end } => Segment::Line {
                start: m(start),
                end: m(end),
            },
            Segment::Arc {
                start,
                end,
                center,
                radius,
                ccw,
            } => Segment::Arc {
                start: m(start),
                end: m(end),
                center: m(center),
                radius: *radius,
                ccw: *ccw,
            },
        }
    }

    pub fn start(&self) -> [f64; 2] {
        match self {
            Segment::Line { start, .. } | Segment::Arc { start, .. } => *start,
        }
    }

    pub fn end(&self) -> [f64; 2] {
        match self {
            Segment::Line { end, .. } | Segment::Arc { end, .. } => *end,
        }
    }

    /// Signed sweep of an arc (radians, positive counter-clockwise); 0 for a line.
    pub fn sweep(&self) -> f64 {
        match self {
            Segment::Line { .. } => 0.0,
            Segment::Arc {
                start,
                end,
                center,
                ccw,
                ..
            } => {
                let a0 = (start[1] - center[1]).atan2(start[0] - center[0]);
                let a1 = (end[1] - center[1]).atan2(end[0] - center[0]);
                let mut d = a1 - a0;
                let tau = std::f64::consts::TAU;
                if *ccw {
                    while d <= 0.0 {
                        d += tau;
                    }
                    while d > tau {
                        d -= tau;
                    }
                } else {
                    while d >= 0.0 {
                        d -= tau;
                    }
                    while d < -tau {
                        d += tau;
                    }
                }
                d
            }
        }
    }

    /// Length along the segment (metres).
    pub fn length(&self) -> f64 {
        match self {
            Segment::Line { start, end } => metrics::dist(*start, *end),
            Segment::Arc { radius, .. } => radius * self.sweep().abs(),
        }
    }

    /// Points along the segment, the start included and the end excluded; arcs every `step` metres
    /// at most.
    pub fn sample(&self, step: f64, out: &mut Vec<[f64; 2]>) {
        match self {
            Segment::Line { start, .. } => out.push(*start),
            Segment::Arc {
                start,
                center,
                radius,
                ..
            } => {
                let sweep = self.sweep();
                let n = ((radius * sweep.abs()) / step.max(1e-4)).ceil().max(1.0) as usize;
                let a0 = (start[1] - center[1]).atan2(start[0] - center[0]);
                out.push(*start);
                for i in 1..n {
                    let a = a0 + sweep * i as f64 / n as f64;
                    out.push([center[0] + radius * a.cos(), center[1] + radius * a.sin()]);
                }
            }
        }
    }
}
