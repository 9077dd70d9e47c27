//! Exporters: IFC ([`ifc`]), CityGML ([`citygml`]) and glTF ([`gltf`]).
//!
//! Each is a plain function `write(path, &AssetSet, &Options) -> Result<ExportStats>` that writes
//! the file atomically (temporary name, then rename), plus an in-memory variant. All of them first
//! run [`prepare`]: it checks the asset set (not empty, finite numbers, unique ids, references that
//! resolve) and builds the chamber solids and cleaned centrelines the formats share, so the three
//! files describe exactly the same geometry.

pub mod citygml;
pub mod gltf;
pub mod ifc;
pub mod sample;

use crate::db::assets::{AssetSet, CableAsset, CableRun, LinkAsset, PortAsset, WellAsset};
use crate::error::{Error, Result};
use crate::model::chamber::{chamber_shape, chamber_structure, ChamberOptions, ChamberShape, Structure};
use crate::model::tube::{clean_polyline, sweepable};
use crate::model::{Mesh, PolySolid};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ExportStats {
    pub format: String,
    pub wells: usize,
    pub cables: usize,
    pub ports: usize,
    pub links: usize,
    pub runs: usize,
    /// Links, ports or run members left out because what they refer to is not in the selection.
    pub skipped: Vec<String>,
    pub bytes: u64,
}

/// A well ready for export: the asset, its cleaned shape and solid.
#[cfg(test)]
mod tests {
    #[test]
    fn numbers_format_short_and_exact() {
        let f = |v: f64, d: usize| {
            let mut s = String::new();
            super::fmt_num(&mut s, v, d);
            s
        };
        assert_eq!(f(500000.12345, 4), "500000.1235");
        assert_eq!(f(-0.00004, 4), "0");
        assert_eq!(f(-1.5, 4), "-1.5");
        assert_eq!(f(2.0, 4), "2");
        assert_eq!(f(0.0305, 4), "0.0305");
        assert_eq!(f(3400000.0001, 4), "3400000.0001");
        assert_eq!(f(1e300, 4).len(), 301);
    }
}

#[derive(Debug, Clone)]
pub struct PreparedWell<'a> {
    pub asset: &'a WellAsset,
    pub shape: ChamberShape,
    pub solid: PolySolid,
    pub mesh: Mesh,
    /// Volume of the closed solid (m³).
    pub volume: f64,
    /// The concrete structure, when the well has a wall thickness, and its closed mesh.
    pub structure: Option<(Structure, Mesh)>,
}

#[derive(Debug, Clone)]
pub struct PreparedCable<'a> {
    pub asset: &'a CableAsset,
    /// Centreline without repeated points.
    pub line: Vec<[f64; 3]>,
    /// Index of the run it belongs to (in [`Prepared::runs`]).
    pub run: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct PreparedPort<'a> {
    pub asset: &'a PortAsset,
    pub well: usize,
    pub cable: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct PreparedLink<'a> {
    pub asset: &'a LinkAsset,
    pub a: usize,
    pub b: usize,
}

#[derive(Debug, Clone)]
pub struct PreparedRun<'a> {
    pub asset: &'a CableRun,
    pub cables: Vec<usize>,
    pub wells: Vec<usize>,
}

/// The checked, resolved asset set every exporter works from.
#[derive(Debug, Clone)]
pub struct Prepared<'a> {
    pub set: &'a AssetSet,
    pub wells: Vec<PreparedWell<'a>>,
    pub cables: Vec<PreparedCable<'a>>,
    pub ports: Vec<PreparedPort<'a>>,
    pub links: Vec<PreparedLink<'a>>,
    pub runs: Vec<PreparedRun<'a>>,
    pub skipped: Vec<String>,
    /// Local origin (E, N, H) for formats that want small coordinates: the centre of the data's
    /// plan bounding box rounded to whole metres, and the lowest floor rounded down to a metre.
    pub origin: [f64; 3],
    /// Bounding box (min, max) of all geometry in map coordinates.
    pub bounds: ([f64; 3], [f64; 3]),
}

impl Prepared<'_> {
    pub fn stats(&self, format: &str, bytes: u64) -> ExportStats {
        ExportStats {
            format: format.to_string(),
            wells: self.wells.len(),
            cables: self.cables.len(),
            ports: self.ports.len(),
            links: self.links.len(),
            runs: self.runs.len(),
            skipped: self.skipped.clone(),
            bytes,
        }
    }
}

fn check_id(kind: &str, id: &str, seen: &mut HashMap<String, &'static str>, k: &'static str) -> Result<()> {
    if id.trim().is_empty() {
        return Err(Error::Invalid(format!("a {kind} has an empty id")));
    }
    if let Some(prev) = seen.insert(id.to_string(), k) {
        return Err(Error::Invalid(format!(
            "id `{id}` is used twice (as a {prev} and as a {kind}); asset ids must be unique"
        )));
    }
    Ok(())
}

fn finite3(p: &[f64; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

fn prepare_well<'a>(w: &'a WellAsset, chamber: &ChamberOptions) -> Result<PreparedWell<'a>> {
    let what = format!("well {}", w.id);
    let shape = chamber_shape(
        &what,
        &w.footprint,
        w.floor_elevation,
        w.ceiling_elevation,
        w.neck.as_ref(),
        chamber,
    )?;
    let solid = shape
        .solid()
        .map_err(|e| Error::Invalid(format!("{what}: {e}")))?;
    let mesh = solid
        .to_mesh()
        .map_err(|e| Error::Invalid(format!("{what}: {e}")))?;
    if !mesh.is_closed() {
        return Err(Error::Internal(format!("{what}: chamber solid is not closed")));
    }
    let volume = mesh.volume();
    let structure = match w.wall_thickness {
        // 0 reads as "not known" (a scan from inside does not measure it)
        Some(t) if t != 0.0 => {
            let st = chamber_structure(&what, &shape, t, w.neck.as_ref())?;
            let m = st
                .solid(&shape)
                .and_then(|s| s.to_mesh())
                .map_err(|e| Error::Invalid(format!("{what}: structure: {e}")))?;
            if !m.is_closed() {
                return Err(Error::Internal(format!("{what}: structure solid is not closed")));
            }
            Some((st, m))
        }
        _ => None,
    };
    Ok(PreparedWell {
        asset: w,
        shape,
        solid,
        mesh,
        volume,
        structure,
    })
}

/// Checks and resolves an asset set for export. Errors when there is nothing to export, when ids
/// repeat, or when a well's or cable's geometry is unusable (named in the message).
pub fn prepare<'a>(set: &'a AssetSet, chamber: &ChamberOptions) -> Result<Prepared<'a>> {
    if set.wells.is_empty() && set.cables.is_empty() {
        return Err(Error::Invalid(
            "nothing to export: the selection contains no wells and no cables".into(),
        ));
    }
    if set.crs.epsg == 0 {
        return Err(Error::Invalid(
            "the asset set has no EPSG code: exports need a georeferenced CRS".into(),
        ));
    }
    let mut seen = HashMap::new();
    let mut well_ix: HashMap<&str, usize> = HashMap::new();
    for w in &set.wells {
        check_id("well", &w.id, &mut seen, "well")?;
        well_ix.insert(&w.id, well_ix.len());
    }
    // the solids are independent: build them on all cores (order kept, so output is deterministic)
    let wells = set
        .wells
        .par_iter()
        .map(|w| prepare_well(w, chamber))
        .collect::<Result<Vec<_>>>()?;
    let mut skipped = Vec::new();
    // runs first so cables can point at them
    let mut run_of_cable: HashMap<&str, usize> = HashMap::new();
    let mut cable_ix: HashMap<&str, usize> = HashMap::new();
    let mut cables = Vec::with_capacity(set.cables.len());
    for c in &set.cables {
        check_id("cable", &c.id, &mut seen, "cable")?;
        let what = format!("cable {}", c.id);
        if !(c.radius.is_finite() && c.radius > 0.0) {
            return Err(Error::Invalid(format!(
                "{what}: radius {} is not positive",
                c.radius
            )));
        }
        let line = sweepable(
            &clean_polyline(&what, &c.centerline, chamber.tolerance)?,
            c.radius,
        );
        cable_ix.insert(&c.id, cables.len());
        cables.push(PreparedCable {
            asset: c,
            line,
            run: None,
        });
    }
    let mut ports = Vec::with_capacity(set.ports.len());
    let mut port_ix: HashMap<&str, usize> = HashMap::new();
    for p in &set.ports {
        check_id("port", &p.id, &mut seen, "port")?;
        if !finite3(&p.position) || !finite3(&p.direction) {
            return Err(Error::Invalid(format!(
                "port {}: non-finite position or direction",
                p.id
            )));
        }
        let Some(&well) = well_ix.get(p.well_id.as_str()) else {
            skipped.push(format!("port {} (well {} not selected)", p.id, p.well_id));
            continue;
        };
        let cable = cable_ix.get(p.cable_id.as_str()).copied();
        port_ix.insert(&p.id, ports.len());
        ports.push(PreparedPort {
            asset: p,
            well,
            cable,
        });
    }
    let mut links = Vec::with_capacity(set.links.len());
    for l in &set.links {
        check_id("link", &l.id, &mut seen, "link")?;
        match (port_ix.get(l.port_a.as_str()), port_ix.get(l.port_b.as_str())) {
            (Some(&a), Some(&b)) if a != b => links.push(PreparedLink { asset: l, a, b }),
            (Some(_), Some(_)) => {
                return Err(Error::Invalid(format!(
                    "link {} connects port {} to itself",
                    l.id, l.port_a
                )))
            }
            _ => skipped.push(format!(
                "link {} (port {} or {} not selected)",
                l.id, l.port_a, l.port_b
            )),
        }
    }
    let mut runs = Vec::with_capacity(set.runs.len());
    for r in &set.runs {
        check_id("run", &r.id, &mut seen, "run")?;
        let mut rc = Vec::new();
        for c in &r.cables {
            match cable_ix.get(c.as_str()) {
                Some(&i) if !rc.contains(&i) => rc.push(i),
                Some(_) => {}
                None => skipped.push(format!("run {} member cable {c} (not selected)", r.id)),
            }
        }
        let mut rw = Vec::new();
        for w in &r.wells {
            match well_ix.get(w.as_str()) {
                Some(&i) if !rw.contains(&i) => rw.push(i),
                Some(_) => {}
                None => skipped.push(format!("run {} member well {w} (not selected)", r.id)),
            }
        }
        if rc.is_empty() && rw.is_empty() {
            skipped.push(format!("run {} (no member selected)", r.id));
            continue;
        }
        for &c in &rc {
            run_of_cable
                .entry(cables[c].asset.id.as_str())
                .or_insert(runs.len());
        }
        runs.push(PreparedRun {
            asset: r,
            cables: rc,
            wells: rw,
        });
    }
    for c in cables.iter_mut() {
        c.run = run_of_cable.get(c.asset.id.as_str()).copied().or_else(|| {
            c.asset
                .run_id
                .as_deref()
                .and_then(|id| runs.iter().position(|r| r.asset.id == id))
        });
    }
    // bounds and origin
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut grow = |p: &[f64; 3]| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    for w in &wells {
        w.solid.vertices.iter().for_each(&mut grow);
    }
    for c in &cables {
        let r = c.asset.radius;
        for p in &c.line {
            grow(&[p[0] - r, p[1] - r, p[2] - r]);
            grow(&[p[0] + r, p[1] + r, p[2] + r]);
        }
    }
    let min_floor = wells.iter().map(|w| w.shape.floor).fold(f64::INFINITY, f64::min);
    let h0 = if min_floor.is_finite() { min_floor } else { lo[2] };
    let origin = [
        ((lo[0] + hi[0]) / 2.0).round(),
        ((lo[1] + hi[1]) / 2.0).round(),
        h0.floor(),
    ];
    Ok(Prepared {
        set,
        wells,
        cables,
        ports,
        links,
        runs,
        skipped,
        origin,
        bounds: (lo, hi),
    })
}

/// Makes XML `gml:id`s (NCName) from asset ids: `PREFIX_id` when the id is already safe, else the
/// id with unsafe characters replaced plus a short hash of the original, so ids stay unique (asset
/// ids are unique, checked by [`prepare`]), stable and readable. Stateless, so it can be shared by
/// threads.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct XmlIds;

impl XmlIds {
    /// The id for asset `id` of kind `prefix` ("W", "C", "P", ...).
    pub fn get(&self, prefix: &str, id: &str) -> String {
        use sha2::{Digest, Sha256};
        let mut s = String::with_capacity(prefix.len() + 1 + id.len() + 9);
        s.push_str(prefix);
        s.push('_');
        let mut changed = false;
        for ch in id.chars() {
            if ch.is_ascii_alphanumeric() || ch == '-' || ch == '.' {
                s.push(ch);
            } else {
                // '_' is replaced too, so "a_b" and "a b" cannot meet
                s.push('_');
                changed = true;
            }
        }
        if changed {
            let h = Sha256::digest(id.as_bytes());
            s.push('_');
            for b in &h[..4] {
                s.push_str(&format!("{b:02x}"));
            }
        }
        s
    }
}

/// Formats a number with at most `decimals` (≤ 9) decimals, without trailing zeros. Fast path
/// through integers (exports write millions of coordinates); falls back to `format!` for huge or
/// non-finite values.
pub(crate) fn fmt_num(out: &mut String, v: f64, decimals: usize) {
    use std::fmt::Write;
    const POW: [f64; 10] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
    let d = decimals.min(9);
    let scaled = (v * POW[d]).round();
    if !scaled.is_finite() || scaled.abs() >= 9.0e15 {
        let start = out.len();
        let _ = write!(out, "{v:.d$}");
        if out[start..].contains('.') {
            while out.ends_with('0') {
                out.pop();
            }
            if out.ends_with('.') {
                out.pop();
            }
        }
        return;
    }
    let mut n = scaled as i64;
    if n == 0 {
        out.push('0');
        return;
    }
    if n < 0 {
        out.push('-');
        n = -n;
    }
    let unit = POW[d] as i64;
    let int = n / unit;
    let mut frac = n % unit;
    let _ = write!(out, "{int}");
    if frac != 0 {
        let mut width = d;
        while frac % 10 == 0 {
            frac /= 10;
            width -= 1;
        }
        let _ = write!(out, ".{frac:0width$}");
    }
}

/// Writes `bytes` to `path` atomically and returns the byte count.
pub(crate) fn write_bytes(path: &std::path::Path, bytes: &[u8]) -> Result<u64> {
    crate::io::atomic::write_atomic(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, e)))?;
    Ok(bytes.len() as u64)
}
