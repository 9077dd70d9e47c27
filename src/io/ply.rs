//! PLY: our own streaming parser and writer.
//!
//! Why not `ply-rs-bw`: it parses every element into a per-record key map of boxed properties
//! (hundreds of bytes per point, several allocations each), which breaks the "≤ 2× the point data in
//! memory" rule and is slow for 10M-point scans. Here the header is parsed once into a record
//! layout, and the body is decoded record by record straight into the cloud's columns: binary
//! files in 1 MiB chunks with fixed offsets, ascii files line by line.

use super::{check_finite, check_max, fmt_err, open_input, reservation, ReadOptions};
use crate::cloud::{Attribute, PointCloud};
use crate::error::{Error, Position, Result};
use serde_json::{json, Map, Value};
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Ty::F32 | Ty::F64)
    }

    /// The largest value of an integer type (for normalising intensities and colours).
    fn int_max(self) -> f64 {
        match self {
            Ty::I8 => 127.0,
            Ty::U8 => 255.0,
            Ty::I16 => 32767.0,
            Ty::U16 => 65535.0,
            Ty::I32 => 2147483647.0,
            Ty::U32 => 4294967295.0,
            Ty::F32 | Ty::F64 => 1.0,
        }
    }

    #[inline(always)]
    fn decode(self, b: &[u8], be: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if be {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 => b[0] as f64,
            Ty::I16 => get!(i16, 2),
            Ty::U16 => get!(u16, 2),
            Ty::I32 => get!(i32, 4),
            Ty::U32 => get!(u32, 4),
            Ty::F32 => get!(f32, 4),
            Ty::F64 => get!(f64, 8),
        }
    }
}

#[derive(Debug, Clone)]
enum PropKind {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

#[derive(Debug, Clone)]
struct Prop {
    name: String,
    kind: PropKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Prop>,
    /// 1-based line of the `element` line, for messages.
    line: u64,
}

impl Element {
    /// The record size when every property is a scalar.
    fn fixed_size(&self) -> Option<usize> {
        self.props
            .iter()
            .map(|p| match p.kind {
                PropKind::Scalar(t) => Some(t.size()),
                PropKind::List { .. } => None,
            })
            .sum()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

struct Header {
    encoding: Encoding,
    version: String,
    elements: Vec<Element>,
    comments: Vec<String>,
    /// Bytes up to and including the `end_header` line.
    len: u64,
    /// Lines up to and including `end_header`.
    lines: u64,
}

const MAX_HEADER: u64 = 1 << 20;

fn read_header<R: BufRead>(path: &Path, r: &mut R) -> Result<Header> {
    let mut line = Vec::new();
    let mut offset = 0u64;
    let mut lineno = 0u64;
    let mut encoding = None;
    let mut version = String::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut comments = Vec::new();
    loop {
        line.clear();
        let n = r.read_until(b'\n', &mut line).map_err(|e| Error::io(path, e))? as u64;
        if n == 0 {
            return Err(fmt_err(
                path,
                Position::Byte(offset),
                "truncated PLY header: file ends before `end_header`",
            ));
        }
        let start = offset;
        offset += n;
        lineno += 1;
        if offset > MAX_HEADER {
            return Err(fmt_err(
                path,
                Position::Byte(start),
                "PLY header longer than 1 MiB without `end_header`",
            ));
        }
        let text = String::from_utf8_lossy(&line);
        let text = text.trim_end_matches(['\n', '\r']).trim();
        let mut tok = text.split_whitespace();
        let Some(kw) = tok.next() else {
            continue;
        };
        let bad = |msg: String| fmt_err(path, Position::Line(lineno), msg);
        if lineno == 1 {
            if text != "ply" {
                return Err(fmt_err(
                    path,
                    Position::Byte(0),
                    "wrong magic: a PLY file must start with the line `ply`",
                ));
            }
            continue;
        }
        match kw {
            "format" => {
                let enc = tok.next().unwrap_or("");
                encoding = Some(match enc {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    other => return Err(bad(format!("unknown PLY format `{other}`"))),
                });
                version = tok.next().unwrap_or("").to_string();
            }
            "comment" | "obj_info" => {
                if kw == "comment" {
                    comments.push(text["comment".len()..].trim().to_string());
                }
            }
            "element" => {
                let name = tok.next().ok_or_else(|| bad("`element` without a name".into()))?;
                let count = tok
                    .next()
                    .and_then(|c| c.parse::<u64>().ok())
                    .ok_or_else(|| bad(format!("element `{name}` without a valid count")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                    line: lineno,
                });
            }
            "property" => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| bad("`property` before any `element`".into()))?;
                let t = tok.next().unwrap_or("");
                let kind = if t == "list" {
                    let c = tok.next().unwrap_or("");
                    let i = tok.next().unwrap_or("");
                    let count = Ty::parse(c)
                        .filter(|t| !t.is_float())
                        .ok_or_else(|| bad(format!("bad list count type `{c}`")))?;
                    let item = Ty::parse(i).ok_or_else(|| bad(format!("unknown property type `{i}`")))?;
                    PropKind::List { count, item }
                } else {
                    PropKind::Scalar(Ty::parse(t).ok_or_else(|| bad(format!("unknown property type `{t}`")))?)
                };
                let name = tok.next().ok_or_else(|| bad("property without a name".into()))?;
                el.props.push(Prop {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => {
                let encoding = encoding.ok_or_else(|| bad("PLY header without a `format` line".into()))?;
                return Ok(Header {
                    encoding,
                    version,
                    elements,
                    comments,
                    len: offset,
                    lines: lineno,
                });
            }
            other => return Err(bad(format!("unexpected PLY header keyword `{other}`"))),
        }
    }
}

/// Where a vertex property goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    X,
    Y,
    Z,
    Intensity,
    Red,
    Green,
    Blue,
    ScanId,
    Extra(usize),
    Skip,
}

fn target_of(name: &str) -> Option<Target> {
    Some(match name.to_ascii_lowercase().as_str() {
        "x" => Target::X,
        "y" => Target::Y,
        "z" => Target::Z,
        "intensity" | "scalar_intensity" | "i" | "reflectance" => Target::Intensity,
        "red" | "r" | "diffuse_red" => Target::Red,
        "green" | "g" | "diffuse_green" => Target::Green,
        "blue" | "b" | "diffuse_blue" => Target::Blue,
        "scan_id" | "scanid" | "scan_index" | "scalar_scan_id" => Target::ScanId,
        _ => return None,
    })
}

/// The per-vertex plan: one slot per property, and the columns to fill.
struct Plan {
    slots: Vec<(Target, PropKind)>,
    intensity_ty: Option<Ty>,
    color_ty: [Option<Ty>; 3],
    has_scan: bool,
    extra_names: Vec<String>,
}

fn plan(path: &Path, el: &Element, keep_extras: bool) -> Result<Plan> {
    let mut slots = Vec::with_capacity(el.props.len());
    let mut seen = [false; 3];
    let mut intensity_ty = None;
    let mut color_ty = [None; 3];
    let mut has_scan = false;
    let mut extra_names = Vec::new();
    for p in &el.props {
        let t = match (&p.kind, target_of(&p.name)) {
            (PropKind::List { .. }, _) => Target::Skip,
            (PropKind::Scalar(ty), Some(t)) => {
                let dup = match t {
                    Target::X => std::mem::replace(&mut seen[0], true),
                    Target::Y => std::mem::replace(&mut seen[1], true),
                    Target::Z => std::mem::replace(&mut seen[2], true),
                    Target::Intensity => intensity_ty.replace(*ty).is_some(),
                    Target::Red => color_ty[0].replace(*ty).is_some(),
                    Target::Green => color_ty[1].replace(*ty).is_some(),
                    Target::Blue => color_ty[2].replace(*ty).is_some(),
                    Target::ScanId => std::mem::replace(&mut has_scan, true),
                    _ => false,
                };
                if dup {
                    Target::Skip
                } else {
                    t
                }
            }
            (PropKind::Scalar(_), None) if keep_extras => {
                extra_names.push(p.name.clone());
                Target::Extra(extra_names.len() - 1)
            }
            _ => Target::Skip,
        };
        slots.push((t, p.kind.clone()));
    }
    if !seen.iter().all(|&s| s) {
        let missing: Vec<&str> = ["x", "y", "z"]
            .iter()
            .zip(seen)
            .filter(|(_, s)| !s)
            .map(|(n, _)| *n)
            .collect();
        return Err(fmt_err(
            path,
            Position::Line(el.line),
            format!("PLY vertex element has no {} property", missing.join("/")),
        ));
    }
    // Colour only when all three channels are there.
    if color_ty.iter().any(|c| c.is_none()) {
        for s in &mut slots {
            if matches!(s.0, Target::Red | Target::Green | Target::Blue) {
                s.0 = Target::Skip;
            }
        }
        color_ty = [None; 3];
    }
    Ok(Plan {
        slots,
        intensity_ty,
        color_ty,
        has_scan,
        extra_names,
    })
}

/// Collects one vertex at a time into the cloud's columns.
struct Sink {
    cloud: PointCloud,
    p: [f64; 3],
    rgb: [u8; 3],
    intensity: f32,
    scan: u16,
    extras: Vec<f32>,
    int_scale: f64,
    int_float: bool,
    col_scale: [f64; 3],
    col_float: [bool; 3],
}

impl Sink {
    fn new(plan: &Plan, reserve: usize) -> Sink {
        let mut cloud = PointCloud::with_capacity(reserve);
        if plan.intensity_ty.is_some() {
            cloud.intensity = Some(Vec::with_capacity(reserve));
        }
        if plan.color_ty[0].is_some() {
            cloud.rgb = Some(Vec::with_capacity(reserve));
        }
        if plan.has_scan {
            cloud.scan_id = Some(Vec::with_capacity(reserve));
        }
        cloud.extras = plan
            .extra_names
            .iter()
            .map(|n| Attribute {
                name: n.clone(),
                values: Vec::with_capacity(reserve),
            })
            .collect();
        let it = plan.intensity_ty.unwrap_or(Ty::F32);
        let mut col_scale = [1.0; 3];
        let mut col_float = [false; 3];
        for k in 0..3 {
            let t = plan.color_ty[k].unwrap_or(Ty::U8);
            col_float[k] = t.is_float();
            col_scale[k] = if t.is_float() { 255.0 } else { 255.0 / t.int_max() };
        }
        Sink {
            cloud,
            p: [0.0; 3],
            rgb: [0; 3],
            intensity: 0.0,
            scan: 0,
            extras: vec![0.0; plan.extra_names.len()],
            int_scale: 1.0 / it.int_max(),
            int_float: it.is_float(),
            col_scale,
            col_float,
        }
    }

    #[inline(always)]
    fn set(&mut self, t: Target, v: f64) {
        match t {
            Target::X => self.p[0] = v,
            Target::Y => self.p[1] = v,
            Target::Z => self.p[2] = v,
            Target::Intensity => {
                self.intensity = if self.int_float {
                    v as f32
                } else {
                    (v * self.int_scale).clamp(0.0, 1.0) as f32
                }
            }
            Target::Red | Target::Green | Target::Blue => {
                let k = match t {
                    Target::Red => 0,
                    Target::Green => 1,
                    _ => 2,
                };
                // Float-to-int casts saturate (and map NaN to 0); `+ 0.5` rounds the non-negative
                // values without a libm call.
                let c = if self.col_float[k] && v > 1.0 {
                    v + 0.5
                } else {
                    v * self.col_scale[k] + 0.5
                };
                self.rgb[k] = c as u8;
            }
            Target::ScanId => self.scan = v.clamp(0.0, u16::MAX as f64) as u16,
            Target::Extra(i) => self.extras[i] = v as f32,
            Target::Skip => {}
        }
    }

    #[inline(always)]
    fn push(&mut self) {
        self.cloud.positions.push(self.p);
        if let Some(v) = self.cloud.intensity.as_mut() {
            v.push(self.intensity);
        }
        if let Some(v) = self.cloud.rgb.as_mut() {
            v.push(self.rgb);
        }
        if let Some(v) = self.cloud.scan_id.as_mut() {
            v.push(self.scan);
        }
        for (a, &x) in self.cloud.extras.iter_mut().zip(&self.extras) {
            a.values.push(x);
        }
    }

    fn finish(mut self, header: &mut Map<String, Value>) -> PointCloud {
        if self.int_float {
            if let Some(v) = self.cloud.intensity.as_mut() {
                if let Some((lo, hi)) = super::normalise_unit(v) {
                    header.insert("intensity_range".into(), json!([lo, hi]));
                }
            }
        }
        self.cloud
    }
}

pub(super) fn read(path: &Path, opts: &ReadOptions, meta: &mut Map<String, Value>) -> Result<PointCloud> {
    let (file, file_len) = open_input(path)?;
    let mut r = BufReader::with_capacity(1 << 20, file);
    let h = read_header(path, &mut r)?;
    meta.insert(
        "ply_format".into(),
        json!(match h.encoding {
            Encoding::Ascii => "ascii",
            Encoding::BinaryLe => "binary_little_endian",
            Encoding::BinaryBe => "binary_big_endian",
        }),
    );
    meta.insert("version".into(), json!(h.version));
    meta.insert(
        "elements".into(),
        Value::Array(
            h.elements
                .iter()
                .map(|e| json!({"name": e.name, "count": e.count, "properties": e.props.iter().map(|p| p.name.clone()).collect::<Vec<_>>()}))
                .collect(),
        ),
    );
    if !h.comments.is_empty() {
        meta.insert("comments".into(), json!(h.comments));
    }
    let Some(vi) = h.elements.iter().position(|e| e.name == "vertex") else {
        return Err(fmt_err(
            path,
            Position::Byte(0),
            "PLY file has no `vertex` element",
        ));
    };
    let vertex = &h.elements[vi];
    let plan = plan(path, vertex, opts.keep_extras)?;
    check_max(path, vertex.count, opts, Position::Line(vertex.line))?;
    match h.encoding {
        Encoding::Ascii => read_ascii(path, r, &h, vi, &plan, file_len, meta),
        Encoding::BinaryLe | Encoding::BinaryBe => read_binary(path, r, &h, vi, &plan, file_len, meta),
    }
}

fn read_binary(
    path: &Path,
    mut r: BufReader<std::fs::File>,
    h: &Header,
    vi: usize,
    plan: &Plan,
    file_len: u64,
    meta: &mut Map<String, Value>,
) -> Result<PointCloud> {
    let be = h.encoding == Encoding::BinaryBe;
    let mut offset = h.len;
    // Skip the elements before the vertices.
    for el in &h.elements[..vi] {
        offset = skip_binary_element(path, &mut r, el, offset, file_len, be)?;
    }
    let vertex = &h.elements[vi];
    let count = vertex.count;
    let eof = |offset: u64, i: u64| {
        fmt_err(
            path,
            Position::Byte(offset),
            format!("truncated file: ends inside vertex {i} of {count} (the header claims {count})"),
        )
    };
    if let Some(stride) = vertex.fixed_size() {
        let stride = stride as u64;
        let need = count.saturating_mul(stride);
        let have = file_len.saturating_sub(offset);
        if need > have {
            return Err(fmt_err(
                path,
                Position::Byte(offset),
                format!(
                    "truncated file or header lying about the count: {count} vertices of {stride} bytes need {need} bytes, but only {have} follow the header"
                ),
            ));
        }
        let mut sink = Sink::new(plan, reservation(count, have, stride));
        // Fixed offsets of the properties within a record.
        let mut fields = Vec::new();
        let mut off = 0usize;
        for (t, k) in &plan.slots {
            if let PropKind::Scalar(ty) = k {
                if *t != Target::Skip {
                    fields.push((*t, *ty, off));
                }
                off += ty.size();
            }
        }
        let stride = stride as usize;
        let per_chunk = ((1usize << 20) / stride.max(1)).max(1);
        let mut buf = vec![0u8; per_chunk * stride];
        let mut done = 0u64;
        while done < count {
            let n = per_chunk.min((count - done) as usize);
            let chunk = &mut buf[..n * stride];
            if let Err(e) = r.read_exact(chunk) {
                return Err(if e.kind() == std::io::ErrorKind::UnexpectedEof {
                    eof(offset + done * stride as u64, done)
                } else {
                    Error::io(path, e)
                });
            }
            for (j, rec) in chunk.chunks_exact(stride).enumerate() {
                for &(t, ty, o) in &fields {
                    sink.set(t, ty.decode(&rec[o..], be));
                }
                let i = done + j as u64;
                check_finite(path, &sink.p, i, Position::Byte(offset + i * stride as u64))?;
                sink.push();
            }
            done += n as u64;
        }
        Ok(sink.finish(meta))
    } else {
        // Variable-size records (list properties on vertices): value by value.
        let min_record: u64 = vertex
            .props
            .iter()
            .map(|p| match p.kind {
                PropKind::Scalar(t) => t.size() as u64,
                PropKind::List { count, .. } => count.size() as u64,
            })
            .sum();
        let mut sink = Sink::new(
            plan,
            reservation(count, file_len.saturating_sub(offset), min_record),
        );
        let mut b = [0u8; 8];
        for i in 0..count {
            let rec_start = offset;
            for (t, k) in &plan.slots {
                match k {
                    PropKind::Scalar(ty) => {
                        let s = ty.size();
                        r.read_exact(&mut b[..s])
                            .map_err(|e| map_eof(path, e, eof(offset, i)))?;
                        offset += s as u64;
                        sink.set(*t, ty.decode(&b, be));
                    }
                    PropKind::List { count: ct, item } => {
                        let s = ct.size();
                        r.read_exact(&mut b[..s])
                            .map_err(|e| map_eof(path, e, eof(offset, i)))?;
                        offset += s as u64;
                        let n = ct.decode(&b, be).max(0.0) as u64;
                        let skip = n * item.size() as u64;
                        skip_bytes(path, &mut r, skip, offset, file_len).map_err(|_| eof(offset, i))?;
                        offset += skip;
                    }
                }
            }
            check_finite(path, &sink.p, i, Position::Byte(rec_start))?;
            sink.push();
        }
        Ok(sink.finish(meta))
    }
}

fn map_eof(path: &Path, e: std::io::Error, eof: Error) -> Error {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        eof
    } else {
        Error::io(path, e)
    }
}

fn skip_bytes<R: Read + Seek>(path: &Path, r: &mut R, n: u64, offset: u64, file_len: u64) -> Result<()> {
    if offset + n > file_len {
        return Err(fmt_err(path, Position::Byte(offset), "truncated file"));
    }
    r.seek(SeekFrom::Current(n as i64))
        .map_err(|e| Error::io(path, e))?;
    Ok(())
}

fn skip_binary_element(
    path: &Path,
    r: &mut BufReader<std::fs::File>,
    el: &Element,
    mut offset: u64,
    file_len: u64,
    be: bool,
) -> Result<u64> {
    let trunc = |o: u64| {
        fmt_err(
            path,
            Position::Byte(o),
            format!(
                "truncated file: ends inside element `{}` (header claims {})",
                el.name, el.count
            ),
        )
    };
    if let Some(s) = el.fixed_size() {
        let n = el.count.saturating_mul(s as u64);
        if offset.saturating_add(n) > file_len {
            return Err(trunc(offset));
        }
        r.seek_relative(n as i64).map_err(|e| Error::io(path, e))?;
        return Ok(offset + n);
    }
    let mut b = [0u8; 8];
    for _ in 0..el.count {
        for p in &el.props {
            match p.kind {
                PropKind::Scalar(t) => {
                    let n = t.size() as u64;
                    if offset + n > file_len {
                        return Err(trunc(offset));
                    }
                    r.seek_relative(n as i64).map_err(|e| Error::io(path, e))?;
                    offset += n;
                }
                PropKind::List { count, item } => {
                    let s = count.size();
                    r.read_exact(&mut b[..s])
                        .map_err(|e| map_eof(path, e, trunc(offset)))?;
                    offset += s as u64;
                    let n = count.decode(&b, be).max(0.0) as u64 * item.size() as u64;
                    if offset + n > file_len {
                        return Err(trunc(offset));
                    }
                    r.seek_relative(n as i64).map_err(|e| Error::io(path, e))?;
                    offset += n;
                }
            }
        }
    }
    Ok(offset)
}

fn read_ascii(
    path: &Path,
    mut r: BufReader<std::fs::File>,
    h: &Header,
    vi: usize,
    plan: &Plan,
    file_len: u64,
    meta: &mut Map<String, Value>,
) -> Result<PointCloud> {
    let mut line = String::new();
    let mut lineno = h.lines;
    // Reads the next non-empty line; false at end of file.
    let mut next = |line: &mut String, lineno: &mut u64| -> Result<bool> {
        loop {
            line.clear();
            let n = r.read_line(line).map_err(|e| match e.kind() {
                std::io::ErrorKind::InvalidData => fmt_err(
                    path,
                    Position::Line(*lineno + 1),
                    "not valid text in an ascii PLY",
                ),
                _ => Error::io(path, e),
            })?;
            if n == 0 {
                return Ok(false);
            }
            *lineno += 1;
            if !line.trim().is_empty() {
                return Ok(true);
            }
        }
    };
    let number = |tok: Option<&str>, lineno: u64, what: &str| -> Result<f64> {
        let t = tok.ok_or_else(|| {
            fmt_err(
                path,
                Position::Line(lineno),
                format!("too few values: missing {what}"),
            )
        })?;
        t.parse::<f64>().map_err(|_| {
            fmt_err(
                path,
                Position::Line(lineno),
                format!("`{t}` is not a number ({what})"),
            )
        })
    };
    for el in &h.elements[..vi] {
        for i in 0..el.count {
            if !next(&mut line, &mut lineno)? {
                return Err(fmt_err(
                    path,
                    Position::Line(lineno),
                    format!(
                        "truncated file: ends after {i} of {} `{}` records the header claims",
                        el.count, el.name
                    ),
                ));
            }
        }
    }
    let vertex = &h.elements[vi];
    // At least one character and a separator per value ("0 0 0\n" for x y z): the reservation,
    // every extra column's included, never exceeds what the body could hold.
    let min_line = 2 * vertex.props.len().max(3) as u64;
    let mut sink = Sink::new(
        plan,
        reservation(vertex.count, file_len.saturating_sub(h.len), min_line),
    );
    for i in 0..vertex.count {
        if !next(&mut line, &mut lineno)? {
            return Err(fmt_err(
                path,
                Position::Line(lineno),
                format!(
                    "truncated file or header lying about the count: ends after {i} of the {} vertices the header claims",
                    vertex.count
                ),
            ));
        }
        let mut tok = line.split_ascii_whitespace();
        for ((t, k), p) in plan.slots.iter().zip(&vertex.props) {
            match k {
                PropKind::Scalar(_) => {
                    let v = number(tok.next(), lineno, &p.name)?;
                    sink.set(*t, v);
                }
                PropKind::List { .. } => {
                    let n = number(tok.next(), lineno, &p.name)?;
                    for _ in 0..(n.max(0.0) as u64) {
                        number(tok.next(), lineno, &p.name)?;
                    }
                }
            }
        }
        check_finite(path, &sink.p, i, Position::Line(lineno))?;
        sink.push();
    }
    Ok(sink.finish(meta))
}

// ---------------------------------------------------------------------------------------------
// Writer

/// Writes a binary little-endian PLY: `double x y z`, then `float intensity`, `uchar red green blue`,
/// `ushort scan_id` when present, then one `float` property per extra attribute (names made
/// PLY-safe, see `docs/formats.md`). Non-finite coordinates are refused. Atomic (temporary file +
/// rename).
pub fn write_ply(path: &Path, cloud: &PointCloud) -> Result<()> {
    let n = cloud.len();
    for (k, a) in cloud.extras.iter().enumerate() {
        if a.values.len() != n {
            return Err(Error::Invalid(format!(
                "extra attribute {k} `{}` has {} values for {n} points",
                a.name,
                a.values.len()
            )));
        }
    }
    if let Some(k) = cloud
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::Invalid(format!(
            "point {k} has a non-finite coordinate, cannot write PLY"
        )));
    }
    let col_ok = |l: Option<usize>| l.is_none_or(|l| l == n);
    if !col_ok(cloud.intensity.as_ref().map(|v| v.len()))
        || !col_ok(cloud.rgb.as_ref().map(|v| v.len()))
        || !col_ok(cloud.scan_id.as_ref().map(|v| v.len()))
    {
        return Err(Error::Invalid("a point-cloud column has the wrong length".into()));
    }
    let mut names: Vec<String> = Vec::new();
    for a in &cloud.extras {
        let mut s = super::attribute_name(&a.name);
        while names.contains(&s) {
            s.push('_');
        }
        names.push(s);
    }
    let mut head = String::new();
    head.push_str("ply\nformat binary_little_endian 1.0\n");
    head.push_str(&format!(
        "comment written by wellbim {}\n",
        env!("CARGO_PKG_VERSION")
    ));
    head.push_str(&format!("element vertex {n}\n"));
    head.push_str("property double x\nproperty double y\nproperty double z\n");
    if cloud.intensity.is_some() {
        head.push_str("property float intensity\n");
    }
    if cloud.rgb.is_some() {
        head.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if cloud.scan_id.is_some() {
        head.push_str("property ushort scan_id\n");
    }
    for name in &names {
        head.push_str(&format!("property float {name}\n"));
    }
    head.push_str("end_header\n");
    super::atomic::write_atomic(path, |w| {
        let io = super::atomic::io_err(path);
        w.write_all(head.as_bytes()).map_err(&io)?;
        let mut buf: Vec<u8> = Vec::with_capacity(1 << 20);
        for i in 0..n {
            let p = cloud.positions[i];
            for c in p {
                buf.extend_from_slice(&c.to_le_bytes());
            }
            if let Some(v) = &cloud.intensity {
                buf.extend_from_slice(&v[i].to_le_bytes());
            }
            if let Some(v) = &cloud.rgb {
                buf.extend_from_slice(&v[i]);
            }
            if let Some(v) = &cloud.scan_id {
                buf.extend_from_slice(&v[i].to_le_bytes());
            }
            for a in &cloud.extras {
                buf.extend_from_slice(&a.values[i].to_le_bytes());
            }
            if buf.len() >= (1 << 20) - 256 {
                w.write_all(&buf).map_err(&io)?;
                buf.clear();
            }
        }
        w.write_all(&buf).map_err(&io)?;
        Ok(())
    })
}
