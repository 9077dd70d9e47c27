//! CityGML export: 2.0 with the Utility Network ADE 0.9.9 ([`v2`]) or 3.0 with the construction
//! and generics modules ([`v3`]). Coordinates are map coordinates (E, N, H) with 0.1 mm
//! resolution; the srsName is the EPSG URN; gml:ids come from the asset ids, so they are stable.

pub mod v2;
pub mod v3;

use super::{fmt_num, prepare, write_bytes, ExportStats, Prepared};
use crate::db::assets::AssetSet;
use crate::error::Result;
use crate::model::ChamberOptions;
use std::path::Path;

/// CityGML version to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CityGmlVersion {
    /// CityGML 2.0 + Utility Network ADE 0.9.9 (the default).
    #[default]
    V2Utility,
    /// CityGML 3.0 (construction / generics modules), for consumers without the ADE.
    V3,
}

impl std::str::FromStr for CityGmlVersion {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim() {
            "2" | "2.0" => Ok(CityGmlVersion::V2Utility),
            "3" | "3.0" => Ok(CityGmlVersion::V3),
            _ => Err(format!("unknown CityGML version `{s}` (expected 2.0 or 3.0)")),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct CityGmlOptions {
    pub version: CityGmlVersion,
    /// Name of the city model and the network.
    pub name: String,
    pub chamber: ChamberOptions,
}

impl Default for CityGmlOptions {
    fn default() -> Self {
        CityGmlOptions {
            version: CityGmlVersion::default(),
            name: "wellbim cable well network".into(),
            chamber: ChamberOptions::default(),
        }
    }
}

/// The CityGML document as a string.
pub fn to_string(set: &AssetSet, opts: &CityGmlOptions) -> Result<(String, ExportStats)> {
    let prep = prepare(set, &opts.chamber)?;
    let text = match opts.version {
        CityGmlVersion::V2Utility => v2::build(&prep, opts),
        CityGmlVersion::V3 => v3::build(&prep, opts),
    };
    let stats = prep.stats(
        match opts.version {
            CityGmlVersion::V2Utility => "citygml-2.0",
            CityGmlVersion::V3 => "citygml-3.0",
        },
        text.len() as u64,
    );
    Ok((text, stats))
}

/// Writes `path` atomically.
pub fn write(path: &Path, set: &AssetSet, opts: &CityGmlOptions) -> Result<ExportStats> {
    let (text, mut stats) = to_string(set, opts)?;
    stats.bytes = write_bytes(path, text.as_bytes())?;
    Ok(stats)
}

// ---------------------------------------------------------------- shared XML helpers

/// Escapes text for element content and attribute values.
pub(crate) fn esc(out: &mut String, s: &str) {
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // XML 1.0 forbids most control characters
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' && c != '\r' => out.push(' '),
            c => out.push(c),
        }
    }
}

pub(crate) fn escaped(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    esc(&mut o, s);
    o
}

pub(crate) const DECIMALS: usize = 4;

pub(crate) fn pos(out: &mut String, p: [f64; 3]) {
    fmt_num(out, p[0], DECIMALS);
    out.push(' ');
    fmt_num(out, p[1], DECIMALS);
    out.push(' ');
    fmt_num(out, p[2], DECIMALS);
}

pub(crate) fn pos_list(out: &mut String, pts: impl Iterator<Item = [f64; 3]>) {
    let mut first = true;
    for p in pts {
        if !first {
            out.push(' ');
        }
        first = false;
        pos(out, p);
    }
}

pub(crate) fn num(v: f64) -> String {
    let mut s = String::new();
    fmt_num(&mut s, v, 6);
    s
}

/// `urn:ogc:def:crs:EPSG::<code>`.
pub(crate) fn srs_name(prep: &Prepared) -> String {
    format!("urn:ogc:def:crs:EPSG::{}", prep.set.crs.epsg)
}

/// A date for xs:date when the survey date is one (YYYY-MM-DD prefix).
pub(crate) fn xs_date(s: &str) -> Option<&str> {
    let b = s.as_bytes();
    let ok = b.len() >= 10
        && b[..10].iter().enumerate().all(|(i, c)| {
            if i == 4 || i == 7 {
                *c == b'-'
            } else {
                c.is_ascii_digit()
            }
        });
    ok.then(|| &s[..10])
}

/// The envelope, a little larger than the data so rounding never puts a coordinate outside.
pub(crate) fn envelope(out: &mut String, prep: &Prepared, gml_prefix_dims: bool) {
    let (lo, hi) = prep.bounds;
    let m = 1e-3;
    out.push_str("  <gml:boundedBy>\n    <gml:Envelope srsName=\"");
    out.push_str(&srs_name(prep));
    out.push('"');
    if gml_prefix_dims {
        out.push_str(" srsDimension=\"3\"");
    }
    out.push_str(">\n      <gml:lowerCorner>");
    pos(out, [lo[0] - m, lo[1] - m, lo[2] - m]);
    out.push_str("</gml:lowerCorner>\n      <gml:upperCorner>");
    pos(out, [hi[0] + m, hi[1] + m, hi[2] + m]);
    out.push_str("</gml:upperCorner>\n    </gml:Envelope>\n  </gml:boundedBy>\n");
}

/// Writes the polygons of a solid's faces as `<gml:surfaceMember>`s; `poly_id` gives each polygon's
/// gml:id (CityGML 3.0 / GML 3.2 requires one).
pub(crate) fn surface_members(
    out: &mut String,
    solid: &crate::model::PolySolid,
    indent: &str,
    poly_id: Option<&str>,
) {
    for (k, f) in solid.faces.iter().enumerate() {
        out.push_str(indent);
        out.push_str("<gml:surfaceMember><gml:Polygon");
        if let Some(id) = poly_id {
            out.push_str(" gml:id=\"");
            out.push_str(id);
            out.push_str("_f");
            out.push_str(&k.to_string());
            out.push('"');
        }
        out.push_str("><gml:exterior><gml:LinearRing><gml:posList srsDimension=\"3\">");
        pos_list(
            out,
            f.iter()
                .chain(std::iter::once(&f[0]))
                .map(|&i| solid.vertices[i as usize]),
        );
        out.push_str("</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember>\n");
    }
}
