//! GeoPackage geometry blobs: the `GP` header (version 0, little-endian, XYZ envelope) followed by
//! ISO WKB with Z (POINT Z 1001, LINESTRING Z 1002, POLYGON Z 1003, MULTIPOLYGON Z 1006), and the
//! `ST_*` SQL functions the spec's R-tree triggers call.

use crate::error::{Error, Result};

pub type Ring = Vec<[f64; 3]>;

/// The geometries wellbim stores.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    Point([f64; 3]),
    LineString(Vec<[f64; 3]>),
    /// Rings closed (first = last); the first ring is the exterior.
    Polygon(Vec<Ring>),
    MultiPolygon(Vec<Vec<Ring>>),
}

const WKB_POINT_Z: u32 = 1001;
const WKB_LINESTRING_Z: u32 = 1002;
const WKB_POLYGON_Z: u32 = 1003;
const WKB_MULTIPOLYGON_Z: u32 = 1006;

/// Closes a ring by repeating its first point at the end (if not closed already).
pub fn closed(ring: &[[f64; 3]]) -> Ring {
    let mut r = ring.to_vec();
    if let (Some(f), Some(l)) = (r.first().copied(), r.last().copied()) {
        if f != l {
            r.push(f);
        }
    }
    r
}

impl Geometry {
    fn for_each_point(&self, f: &mut impl FnMut(&[f64; 3])) {
        match self {
            Geometry::Point(p) => f(p),
            Geometry::LineString(l) => l.iter().for_each(f),
            Geometry::Polygon(rs) => rs.iter().flatten().for_each(f),
            Geometry::MultiPolygon(ps) => ps.iter().flatten().flatten().for_each(f),
        }
    }

    /// [minx, maxx, miny, maxy, minz, maxz], or None when empty.
    pub fn envelope(&self) -> Option<[f64; 6]> {
        let mut e = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut any = false;
        self.for_each_point(&mut |p| {
            any = true;
            e[0] = e[0].min(p[0]);
            e[1] = e[1].max(p[0]);
            e[2] = e[2].min(p[1]);
            e[3] = e[3].max(p[1]);
            e[4] = e[4].min(p[2]);
            e[5] = e[5].max(p[2]);
        });
        any.then_some(e)
    }

    /// Encodes as a GeoPackage geometry blob in `srs_id`.
    pub fn to_gpkg(&self, srs_id: i32) -> Vec<u8> {
        let mut b = Vec::with_capacity(64);
        b.extend_from_slice(b"GP");
        b.push(0);
        match self.envelope() {
            Some(env) => {
                // little-endian (bit 0), envelope XYZ (indicator 2 in bits 1-3)
                b.push(0b0000_0101);
                b.extend_from_slice(&srs_id.to_le_bytes());
                for v in env {
                    b.extend_from_slice(&v.to_le_bytes());
                }
            }
            None => {
                // empty flag (bit 4), no envelope
                b.push(0b0001_0001);
                b.extend_from_slice(&srs_id.to_le_bytes());
            }
        }
        self.write_wkb(&mut b);
        b
    }

    fn write_wkb(&self, b: &mut Vec<u8>) {
        fn pt(b: &mut Vec<u8>, p: &[f64; 3]) {
            for v in p {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        fn head(b: &mut Vec<u8>, t: u32) {
            b.push(1);
            b.extend_from_slice(&t.to_le_bytes());
        }
        fn rings(b: &mut Vec<u8>, rs: &[Ring]) {
            b.extend_from_slice(&(rs.len() as u32).to_le_bytes());
            for r in rs {
                b.extend_from_slice(&(r.len() as u32).to_le_bytes());
                r.iter().for_each(|p| pt(b, p));
            }
        }
        match self {
            Geometry::Point(p) => {
                head(b, WKB_POINT_Z);
                pt(b, p);
            }
            Geometry::LineString(l) => {
                head(b, WKB_LINESTRING_Z);
                b.extend_from_slice(&(l.len() as u32).to_le_bytes());
                l.iter().for_each(|p| pt(b, p));
            }
            Geometry::Polygon(rs) => {
                head(b, WKB_POLYGON_Z);
                rings(b, rs);
            }
            Geometry::MultiPolygon(ps) => {
                head(b, WKB_MULTIPOLYGON_Z);
                b.extend_from_slice(&(ps.len() as u32).to_le_bytes());
                for p in ps {
                    head(b, WKB_POLYGON_Z);
                    rings(b, p);
                }
            }
        }
    }

    /// Decodes a GeoPackage blob (any byte order, with or without envelope, 2D or Z).
    pub fn from_gpkg(blob: &[u8]) -> Result<Geometry> {
        let h = Header::parse(blob).ok_or_else(|| bad("not a GeoPackage geometry blob"))?;
        let mut r = Reader {
            b: blob,
            pos: h.wkb_offset,
        };
        r.geometry()
    }
}

fn bad(msg: &str) -> Error {
    Error::Internal(format!("geometry blob: {msg}"))
}

/// The parsed `GP` header.
#[derive(Debug, Clone, Copy)]
pub struct Header {
    pub srs_id: i32,
    pub empty: bool,
    /// [minx, maxx, miny, maxy] when the header has an envelope.
    pub envelope: Option<[f64; 4]>,
    pub wkb_offset: usize,
}

impl Header {
    pub fn parse(b: &[u8]) -> Option<Header> {
        if b.len() < 8 || &b[..2] != b"GP" || b[2] != 0 {
            return None;
        }
        let flags = b[3];
        let le = flags & 1 == 1;
        let ind = (flags >> 1) & 7;
        let empty = (flags >> 4) & 1 == 1;
        let rd_i32 = |s: &[u8]| {
            let a = [s[0], s[1], s[2], s[3]];
            if le {
                i32::from_le_bytes(a)
            } else {
                i32::from_be_bytes(a)
            }
        };
        let rd_f64 = |s: &[u8]| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&s[..8]);
            if le {
                f64::from_le_bytes(a)
            } else {
                f64::from_be_bytes(a)
            }
        };
        let srs_id = rd_i32(&b[4..8]);
        let n = match ind {
            0 => 0,
            1 => 4,
            2 | 3 => 6,
            4 => 8,
            _ => return None,
        };
        if b.len() < 8 + 8 * n {
            return None;
        }
        let envelope = (n >= 4).then(|| {
            [
                rd_f64(&b[8..]),
                rd_f64(&b[16..]),
                rd_f64(&b[24..]),
                rd_f64(&b[32..]),
            ]
        });
        Some(Header {
            srs_id,
            empty,
            envelope,
            wkb_offset: 8 + 8 * n,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        let s = self
            .b
            .get(self.pos..self.pos + n)
            .ok_or_else(|| bad("truncated WKB"))?;
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, le: bool) -> Result<u32> {
        let s = self.take(4)?;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if le {
            u32::from_le_bytes(a)
        } else {
            u32::from_be_bytes(a)
        })
    }
    fn f64(&mut self, le: bool) -> Result<f64> {
        let s = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(if le {
            f64::from_le_bytes(a)
        } else {
            f64::from_be_bytes(a)
        })
    }
    fn point(&mut self, le: bool, z: bool) -> Result<[f64; 3]> {
        let x = self.f64(le)?;
        let y = self.f64(le)?;
        let zz = if z { self.f64(le)? } else { 0.0 };
        Ok([x, y, zz])
    }
    fn points(&mut self, le: bool, z: bool) -> Result<Vec<[f64; 3]>> {
        let n = self.u32(le)? as usize;
        if n > self.b.len() / 16 {
            return Err(bad("point count exceeds blob size"));
        }
        (0..n).map(|_| self.point(le, z)).collect()
    }
    fn rings(&mut self, le: bool, z: bool) -> Result<Vec<Ring>> {
        let n = self.u32(le)? as usize;
        if n > self.b.len() / 4 {
            return Err(bad("ring count exceeds blob size"));
        }
        (0..n).map(|_| self.points(le, z)).collect()
    }
    fn geometry(&mut self) -> Result<Geometry> {
        let le = self.take(1)?[0] == 1;
        let t = self.u32(le)?;
        // ISO (1000 + type for Z) and EWKB-style Z flag.
        let (base, z) = if t & 0x8000_0000 != 0 {
            (t & 0xffff, true)
        } else {
            (t % 1000, (1000..2000).contains(&t) || (3000..4000).contains(&t))
        };
        if (2000..3000).contains(&t) || (3000..4000).contains(&t) {
            return Err(bad("M coordinates are not supported"));
        }
        match base {
            1 => Ok(Geometry::Point(self.point(le, z)?)),
            2 => Ok(Geometry::LineString(self.points(le, z)?)),
            3 => Ok(Geometry::Polygon(self.rings(le, z)?)),
            6 => {
                let n = self.u32(le)? as usize;
                if n > self.b.len() / 9 {
                    return Err(bad("polygon count exceeds blob size"));
                }
                let mut ps = Vec::with_capacity(n);
                for _ in 0..n {
                    match self.geometry()? {
                        Geometry::Polygon(p) => ps.push(p),
                        _ => return Err(bad("multipolygon member is not a polygon")),
                    }
                }
                Ok(Geometry::MultiPolygon(ps))
            }
            _ => Err(bad(&format!("unsupported WKB type {t}"))),
        }
    }
}

/// The 2D envelope [minx, maxx, miny, maxy] of a blob: from its header, or by decoding the WKB.
/// None for empty geometries and non-geometry values.
pub fn blob_envelope(blob: &[u8]) -> Option<[f64; 4]> {
    let h = Header::parse(blob)?;
    if h.empty {
        return None;
    }
    if let Some(e) = h.envelope {
        return Some(e);
    }
    let g = Geometry::from_gpkg(blob).ok()?;
    g.envelope().map(|e| [e[0], e[1], e[2], e[3]])
}

/// Registers `ST_MinX`, `ST_MaxX`, `ST_MinY`, `ST_MaxY` and `ST_IsEmpty` on a connection: the
/// GeoPackage R-tree triggers call them on every insert, update and delete.
pub fn register_functions(conn: &rusqlite::Connection) -> rusqlite::Result<()> {
    use rusqlite::functions::FunctionFlags;
    use rusqlite::types::ValueRef;
    let flags =
        FunctionFlags::SQLITE_UTF8 | FunctionFlags::SQLITE_DETERMINISTIC | FunctionFlags::SQLITE_INNOCUOUS;
    for (name, k) in [
        ("ST_MinX", 0usize),
        ("ST_MaxX", 1),
        ("ST_MinY", 2),
        ("ST_MaxY", 3),
    ] {
        conn.create_scalar_function(name, 1, flags, move |ctx| {
            Ok(match ctx.get_raw(0) {
                ValueRef::Blob(b) => blob_envelope(b).map(|e| e[k]),
                _ => None,
            })
        })?;
    }
    conn.create_scalar_function("ST_IsEmpty", 1, flags, |ctx| {
        Ok(match ctx.get_raw(0) {
            ValueRef::Blob(b) => Header::parse(b).map(|h| h.empty as i64),
            _ => None,
        })
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_envelope() {
        let ring = closed(&[[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 3.0, 1.5]]);
        for g in [
            Geometry::Point([1.0, 2.0, 3.0]),
            Geometry::LineString(vec![[0.0, 0.0, 0.0], [1.0, -1.0, 2.0]]),
            Geometry::Polygon(vec![ring.clone()]),
            Geometry::MultiPolygon(vec![vec![ring.clone()], vec![ring.clone()]]),
        ] {
            let b = g.to_gpkg(4547);
            assert_eq!(&b[..2], b"GP");
            let h = Header::parse(&b).unwrap();
            assert_eq!(h.srs_id, 4547);
            assert_eq!(Geometry::from_gpkg(&b).unwrap(), g);
            let e = g.envelope().unwrap();
            assert_eq!(blob_envelope(&b).unwrap(), [e[0], e[1], e[2], e[3]]);
        }
        assert!(Geometry::from_gpkg(b"XX").is_err());
    }
}
