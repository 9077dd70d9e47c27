//! The plan view of a reconstruction as SVG: thinned points by class, the floor contour, the neck,
//! the cables and a scale bar.

use super::types::Reconstruction;
use crate::segment::SurfaceClass;
use std::fmt::Write;

/// Options of [`plan_svg`].
#[derive(Debug, Clone, PartialEq)]
pub struct SvgOptions {
    /// Pixels per metre.
    pub scale: f64,
    /// At most this many points are drawn (a plan-grid thinning keeps one per cell).
    pub max_points: usize,
    pub margin_px: f64,
}

impl Default for SvgOptions {
    fn default() -> Self {
        SvgOptions {
            scale: 200.0,
            max_points: 12_000,
            margin_px: 40.0,
        }
    }
}

fn class_colour(c: SurfaceClass) -> Option<&'static str> {
    match c {
        SurfaceClass::Floor => Some("#c8c8c8"),
        SurfaceClass::Wall => Some("#6b6b6b"),
        SurfaceClass::Neck => Some("#4a7fd0"),
        SurfaceClass::Interior => Some("#e08a1e"),
        SurfaceClass::Ceiling | SurfaceClass::Outside => None,
    }
}

/// Renders the plan. `points` are plan positions with their class (ceiling and outside points are not
/// drawn: the ceiling would hide the floor).
pub fn plan_svg(rec: &Reconstruction, points: &[([f64; 2], SurfaceClass)], opts: &SvgOptions) -> String {
    let ch = &rec.chamber;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut grow = |p: [f64; 2]| {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    ch.contour.iter().for_each(|&p| grow(p));
    for (p, c) in points {
        if class_colour(*c).is_some() {
            grow(*p);
        }
    }
    if let Some(n) = &ch.neck {
        grow([n.center[0] - n.radius, n.center[1] - n.radius]);
        grow([n.center[0] + n.radius, n.center[1] + n.radius]);
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let s = opts.scale;
    let m = opts.margin_px;
    let w = (hi[0] - lo[0]) * s + 2.0 * m;
    let h = (hi[1] - lo[1]) * s + 2.0 * m + 40.0;
    let tx = |p: [f64; 2]| -> (f64, f64) { (m + (p[0] - lo[0]) * s, m + (hi[1] - p[1]) * s) };

    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.1} {h:.1}">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<title>{} well, {:.2} m high, {:.2} m² ({})</title>"#,
        ch.kind,
        ch.height,
        ch.area,
        xml_escape(&rec.source.path)
    );

    // Thinned points: one per plan cell, the cell sized so that at most max_points remain.
    let drawn: Vec<&([f64; 2], SurfaceClass)> = points
        .iter()
        .filter(|(_, c)| class_colour(*c).is_some())
        .collect();
    let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-6);
    let cell = (area / opts.max_points.max(1) as f64).sqrt().max(0.005);
    let mut seen = std::collections::HashSet::new();
    let _ = writeln!(out, r#"<g stroke="none">"#);
    // Floor first, then walls, neck, interior on top.
    for class in [
        SurfaceClass::Floor,
        SurfaceClass::Wall,
        SurfaceClass::Neck,
        SurfaceClass::Interior,
    ] {
        let Some(col) = class_colour(class) else { continue };
        let _ = write!(out, r#"<g fill="{col}">"#);
        for (p, c) in &drawn {
            if *c != class {
                continue;
            }
            let key = (
                (p[0] / cell).floor() as i64,
                (p[1] / cell).floor() as i64,
                class as u8,
            );
            if !seen.insert(key) {
                continue;
            }
            let (x, y) = tx(*p);
            let _ = write!(
                out,
                r#"<rect x="{:.1}" y="{:.1}" width="1.6" height="1.6"/>"#,
                x - 0.8,
                y - 0.8
            );
        }
        let _ = writeln!(out, "</g>");
    }
    let _ = writeln!(out, "</g>");

    // Contour.
    if ch.contour.len() >= 3 {
        let pts: Vec<String> = ch
            .contour
            .iter()
            .map(|&p| {
                let (x, y) = tx(p);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(
            out,
            r##"<polygon points="{}" fill="none" stroke="#c0102a" stroke-width="2"/>"##,
            pts.join(" ")
        );
        for &p in &ch.contour {
            let (x, y) = tx(p);
            let _ = write!(
                out,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="#c0102a"/>"##
            );
        }
        let _ = writeln!(out);
    }
    // Neck.
    if let Some(n) = &ch.neck {
        let (x, y) = tx(n.center);
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="none" stroke="#1f4fa0" stroke-width="2" stroke-dasharray="6 4"/>"##,
            n.radius * s
        );
    }
    // Cables.
    for c in &rec.cables {
        if c.centerline.len() < 2 {
            continue;
        }
        let pts: Vec<String> = c
            .centerline
            .iter()
            .map(|p| {
                let (x, y) = tx([p[0], p[1]]);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(
            out,
            r##"<polyline points="{}" fill="none" stroke="#1a8f3a" stroke-width="{:.1}" stroke-opacity="0.7"/>"##,
            pts.join(" "),
            (2.0 * c.radius * s).max(1.5)
        );
    }
    // Scale bar: 1 m (or 0.5 m for small plans).
    let bar = if hi[0] - lo[0] >= 2.0 { 1.0 } else { 0.5 };
    let (bx, by) = (m, h - 20.0);
    let _ = writeln!(
        out,
        r##"<g stroke="black" stroke-width="2"><line x1="{bx:.1}" y1="{by:.1}" x2="{:.1}" y2="{by:.1}"/><line x1="{bx:.1}" y1="{:.1}" x2="{bx:.1}" y2="{:.1}"/><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}"/></g><text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="13">{bar} m</text>"##,
        bx + bar * s,
        by - 5.0,
        by + 5.0,
        bx + bar * s,
        by - 5.0,
        bx + bar * s,
        by + 5.0,
        bx + bar * s + 8.0,
        by + 4.0
    );
    let _ = writeln!(
        out,
        r##"<text x="{:.1}" y="20" font-family="sans-serif" font-size="14">{} well · height {:.3} m · area {:.2} m² · alpha {:.3}</text>"##,
        m, ch.kind, ch.height, ch.area, ch.alpha.chosen
    );
    out.push_str("</svg>\n");
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
