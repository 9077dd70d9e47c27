//! LAS / LAZ through the `las` crate (with its `laz` feature): versions 1.0–1.4, every point
//! format, scale and offset applied in f64. Points are read one at a time into the columns.

use super::{check_finite, check_max, fmt_err, open_input, reservation, ReadOptions};
use crate::cloud::{Attribute, PointCloud};
use crate::error::{Error, Position, Result};
use serde_json::{json, Map, Value};
use std::io::{BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

/// How [`write_las`] quantises coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct LasWriteOptions {
    /// Scale per axis (metres per integer step); 0.1 mm by default.
    pub scale: [f64; 3],
    /// Offset per axis; `None` = the bounds' minimum rounded down to a whole metre.
    pub offset: Option<[f64; 3]>,
}

impl Default for LasWriteOptions {
    fn default() -> Self {
        LasWriteOptions {
            scale: [1e-4; 3],
            offset: None,
        }
    }
}

const EXTRA_BYTES_USER: &str = "LASF_Spec";
const EXTRA_BYTES_RECORD: u16 = 4;

/// One described extra-bytes field (LAS 1.4 "Extra Bytes" VLR).
#[derive(Debug, Clone)]
struct ExtraField {
    name: String,
    /// Byte offset within the point's extra bytes.
    offset: usize,
    /// 1..=10 as in the spec; 0 = undocumented bytes (skipped).
    data_type: u8,
    size: usize,
    scale: f64,
    offset_value: f64,
}

fn parse_extra_bytes_vlr(data: &[u8]) -> Vec<ExtraField> {
    let mut fields = Vec::new();
    let mut at = 0usize;
    for d in data.chunks_exact(192) {
        let data_type = d[2];
        let options = d[3];
        let name_raw = &d[4..36];
        let end = name_raw.iter().position(|&b| b == 0).unwrap_or(32);
        let name = String::from_utf8_lossy(&name_raw[..end]).trim().to_string();
        let size = match data_type {
            0 => options as usize,
            1 | 2 => 1,
            3 | 4 => 2,
            5 | 6 | 9 => 4,
            7 | 8 | 10 => 8,
            // Deprecated array types: stop describing, the rest stays undecoded.
            _ => break,
        };
        let f64_at = |o: usize| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&d[o..o + 8]);
            f64::from_le_bytes(a)
        };
        let scale = if options & 0x08 != 0 { f64_at(112) } else { 1.0 };
        let offset_value = if options & 0x10 != 0 { f64_at(136) } else { 0.0 };
        fields.push(ExtraField {
            name: if name.is_empty() {
                format!("extra_{}", fields.len())
            } else {
                name
            },
            offset: at,
            data_type,
            size,
            scale,
            offset_value,
        });
        at += size;
    }
    fields
}

fn decode_extra(f: &ExtraField, bytes: &[u8]) -> Option<f64> {
    let b = bytes.get(f.offset..f.offset + f.size)?;
    macro_rules! le {
        ($t:ty) => {{
            let mut a = [0u8; std::mem::size_of::<$t>()];
            a.copy_from_slice(b);
            <$t>::from_le_bytes(a) as f64
        }};
    }
    let raw = match f.data_type {
        1 => b[0] as f64,
        2 => b[0] as i8 as f64,
        3 => le!(u16),
        4 => le!(i16),
        5 => le!(u32),
        6 => le!(i32),
        7 => le!(u64),
        8 => le!(i64),
        9 => le!(f32),
        10 => le!(f64),
        _ => return None,
    };
    Some(raw * f.scale + f.offset_value)
}

fn las_err(path: &Path, pos: Position, what: &str, e: las::Error) -> Error {
    match e {
        las::Error::Io(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => Error::io(path, io),
        las::Error::Io(_) => fmt_err(path, pos, format!("truncated file: {what}")),
        other => fmt_err(path, pos, format!("{what}: {other}")),
    }
}

/// The point count of a raw header: the legacy field unless it is 0 (LAS 1.4, R15 §2.4).
fn raw_point_count(raw: &las::raw::Header) -> u64 {
    match (raw.number_of_point_records, &raw.large_file) {
        (0, Some(l)) => l.number_of_point_records,
        (n, _) => n as u64,
    }
}

/// Checks what the `las` crate would trust before it allocates or does arithmetic on it: the point
/// count (against `max_points` and overflow), and the one EVLR it reads, whose 64-bit length it
/// would allocate as claimed.
fn precheck(
    path: &Path,
    raw: &las::raw::Header,
    file: &mut std::fs::File,
    file_len: u64,
    opts: &ReadOptions,
) -> Result<()> {
    use std::io::Read as _;
    let n = raw_point_count(raw);
    check_max(path, n, opts, Position::Byte(107))?;
    let record_len = raw.point_data_record_length as u64;
    if n.checked_mul(record_len)
        .and_then(|b| b.checked_add(raw.offset_to_point_data as u64))
        .is_none()
    {
        return Err(fmt_err(
            path,
            Position::Byte(107),
            format!("the header claims {n} points of {record_len} bytes: more than any file can hold"),
        ));
    }
    let compressed = raw.point_data_record_format & 0xC0 != 0;
    let data_start = raw.offset_to_point_data as u64;
    let need = data_start.saturating_add(n.saturating_mul(record_len));
    if !compressed && need > file_len {
        return Err(fmt_err(
            path,
            Position::Byte(data_start),
            format!(
                "truncated file or header lying about the count: {n} points of {record_len} bytes from byte {data_start} need {need} bytes, the file has {file_len}"
            ),
        ));
    }
    if compressed {
        check_chunk_table(path, raw, file, file_len)?;
        file.seek(SeekFrom::Start(0)).map_err(|e| Error::io(path, e))?;
        // The header with its VLRs, without creating the decoder.
        let h = las::Header::new(BufReader::new(&mut *file))
            .map_err(|e| las_err(path, Position::Byte(0), "cannot read the LAS header and VLRs", e))?;
        let vlr = h.laz_vlr().map_err(|e| {
            las_err(
                path,
                Position::Byte(0),
                "compressed point format without a usable LASzip VLR",
                e,
            )
        })?;
        if vlr.items().is_empty() {
            return Err(fmt_err(
                path,
                Position::Byte(0),
                "the LASzip VLR describes no point items",
            ));
        }
        check_layered_chunks(path, raw, vlr.items(), n, file, file_len)?;
    }
    if let Some(e) = &raw.evlr {
        let start = e.start_of_first_evlr;
        const EVLR_HEADER: u64 = 60;
        if start.checked_add(EVLR_HEADER).is_none_or(|end| end > file_len) {
            return Err(fmt_err(
                path,
                Position::Byte(235),
                format!(
                    "the header puts the first extended VLR at byte {start}, past the end of the {file_len}-byte file"
                ),
            ));
        }
        let mut h = [0u8; EVLR_HEADER as usize];
        file.seek(SeekFrom::Start(start))
            .map_err(|e| Error::io(path, e))?;
        file.read_exact(&mut h).map_err(|e| Error::io(path, e))?;
        let mut len = [0u8; 8];
        len.copy_from_slice(&h[20..28]);
        let len = u64::from_le_bytes(len);
        let have = file_len - start - EVLR_HEADER;
        if len > have {
            return Err(fmt_err(
                path,
                Position::Byte(start + 20),
                format!("extended VLR claims {len} bytes of data, only {have} follow"),
            ));
        }
    }
    Ok(())
}

/// LASzip 1.4 ("layered") chunks start with the chunk's first point raw, its point count and one
/// 32-bit byte count per layer; the decoder allocates each layer as claimed before reading it. So
/// every chunk's layers must fit in the file: walked chunk by chunk (a chunk's layers end where
/// the next chunk starts), at most as many chunks as the header's points need.
fn check_layered_chunks(
    path: &Path,
    raw: &las::raw::Header,
    items: &[laz::LazItem],
    points: u64,
    file: &mut std::fs::File,
    file_len: u64,
) -> Result<()> {
    use laz::LazItemType as T;
    use std::io::Read as _;
    if !items.iter().all(|i| matches!(i.version(), 3 | 4)) {
        return Ok(()); // point-wise (LAS ≤ 1.3) compression: no per-layer sizes
    }
    let raw_point: u64 = items.iter().map(|i| i.size() as u64).sum();
    let mut layers = 0u64;
    for i in items {
        layers += match i.item_type() {
            T::Point14 => 9,
            T::RGB14 | T::WavePacket14 => 1,
            T::RGBNIR14 => 2,
            T::Byte14(n) => n as u64,
            _ => return Ok(()), // the decoder refuses these itself
        };
    }
    let mut r = BufReader::with_capacity(1 << 16, &mut *file);
    let mut pos = raw.offset_to_point_data as u64 + 8;
    let mut left = points;
    let mut sizes = vec![0u8; 4 * layers as usize];
    while left > 0 && pos < file_len {
        let start = pos;
        let count_at = pos + raw_point;
        let mut b4 = [0u8; 4];
        if r.seek(SeekFrom::Start(count_at)).is_err()
            || r.read_exact(&mut b4).is_err()
            || r.read_exact(&mut sizes).is_err()
        {
            return Ok(()); // truncated: the decoder reports it
        }
        let count = u32::from_le_bytes(b4) as u64;
        let data: u64 = sizes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64)
            .sum();
        let data_start = count_at + 4 + 4 * layers;
        if data > file_len.saturating_sub(data_start) {
            return Err(fmt_err(
                path,
                Position::Byte(count_at + 4),
                format!(
                    "the LAZ chunk at byte {start} claims {data} bytes of compressed layers, only {} follow",
                    file_len.saturating_sub(data_start)
                ),
            ));
        }
        if count == 0 {
            return Ok(());
        }
        left = left.saturating_sub(count);
        pos = data_start + data;
    }
    Ok(())
}

/// The LAZ chunk table's entry count, which the `laz` crate reserves memory for as claimed (16
/// bytes each): every chunk holds at least a few bytes of compressed points between the start of
/// the point data and the table, so a count the file cannot hold is refused. The table is found
/// as `laz` finds it: the offset at the start of the point data, else the file's last 8 bytes.
fn check_chunk_table(
    path: &Path,
    raw: &las::raw::Header,
    file: &mut std::fs::File,
    file_len: u64,
) -> Result<()> {
    use std::io::Read as _;
    let data_start = raw.offset_to_point_data as u64;
    let mut read_i64_at = |at: u64| -> Option<i64> {
        let mut b = [0u8; 8];
        file.seek(SeekFrom::Start(at)).ok()?;
        file.read_exact(&mut b).ok()?;
        Some(i64::from_le_bytes(b))
    };
    let Some(mut table) = read_i64_at(data_start) else {
        return Ok(()); // no room for the offset: the LAZ reader reports the truncation
    };
    if table <= data_start as i64 {
        match file_len.checked_sub(8).and_then(&mut read_i64_at) {
            Some(t) if t > data_start as i64 => table = t,
            _ => return Ok(()), // no chunk table: only some compressors can do without
        }
    }
    let table = table as u64;
    let Some(head) = read_i64_at(table) else {
        return Err(fmt_err(
            path,
            Position::Byte(data_start),
            format!("the LAZ chunk table offset {table} is beyond the end of the {file_len}-byte file"),
        ));
    };
    let chunks = (head as u64) >> 32;
    // 4 bytes: the smallest chunk (a point count, or an arithmetic coder's first bytes).
    let most = (table - data_start) / 4 + 1;
    if chunks > most {
        return Err(fmt_err(
            path,
            Position::Byte(table + 4),
            format!(
                "the LAZ chunk table claims {chunks} chunks, but the {} bytes of compressed points can hold at most {most}",
                table - data_start
            ),
        ));
    }
    Ok(())
}

pub(super) fn read(path: &Path, opts: &ReadOptions, meta: &mut Map<String, Value>) -> Result<PointCloud> {
    let (mut file, file_len) = open_input(path)?;
    let mut sig = [0u8; 4];
    use std::io::Read as _;
    if file.read_exact(&mut sig).is_err() || &sig != b"LASF" {
        return Err(fmt_err(
            path,
            Position::Byte(0),
            "wrong magic: a LAS/LAZ file must start with `LASF`",
        ));
    }
    file.seek(SeekFrom::Start(0)).map_err(|e| Error::io(path, e))?;
    let raw = las::raw::Header::read_from(BufReader::new(&mut file))
        .map_err(|e| las_err(path, Position::Byte(0), "cannot read the LAS header", e))?;
    precheck(path, &raw, &mut file, file_len, opts)?;
    file.seek(SeekFrom::Start(0)).map_err(|e| Error::io(path, e))?;
    let reader = las::Reader::new(BufReader::with_capacity(1 << 20, file))
        .map_err(|e| las_err(path, Position::Byte(0), "cannot read the LAS header and VLRs", e))?;
    let mut reader = reader;
    let h = reader.header().clone();
    let n = h.number_of_points();
    let fmt = *h.point_format();
    let record_len = raw.point_data_record_length as u64;
    let data_start = raw.offset_to_point_data as u64;
    let compressed = fmt.is_compressed;
    let t = h.transforms();
    meta.insert(
        "version".into(),
        json!(format!("{}.{}", h.version().major, h.version().minor)),
    );
    meta.insert(
        "point_format".into(),
        json!(fmt.to_u8().unwrap_or(raw.point_data_record_format & 0x3f)),
    );
    meta.insert("compressed".into(), json!(compressed));
    meta.insert("scale".into(), json!([t.x.scale, t.y.scale, t.z.scale]));
    meta.insert("offset".into(), json!([t.x.offset, t.y.offset, t.z.offset]));
    meta.insert("header_points".into(), json!(n));
    meta.insert("record_length".into(), json!(record_len));
    meta.insert("system_identifier".into(), json!(h.system_identifier()));
    meta.insert("generating_software".into(), json!(h.generating_software()));
    meta.insert("has_crs".into(), json!(h.has_crs_vlrs()));
    let b = h.bounds();
    meta.insert(
        "header_bounds".into(),
        json!({"min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z]}),
    );
    check_max(path, n, opts, Position::Byte(107))?;
    if !compressed {
        let need = data_start.saturating_add(n.saturating_mul(record_len));
        if need > file_len {
            return Err(fmt_err(
                path,
                Position::Byte(data_start),
                format!(
                    "truncated file or header lying about the count: {n} points of {record_len} bytes from byte {data_start} need {need} bytes, the file has {file_len}"
                ),
            ));
        }
    }
    let reserve = if compressed {
        reservation(n, file_len, 2)
    } else {
        reservation(n, file_len, record_len.max(1))
    };
    let fields = if opts.keep_extras {
        h.all_vlrs()
            .find(|v| {
                v.user_id.trim_end_matches('\0') == EXTRA_BYTES_USER && v.record_id == EXTRA_BYTES_RECORD
            })
            .map(|v| parse_extra_bytes_vlr(&v.data))
            .unwrap_or_default()
            .into_iter()
            .filter(|f| f.data_type != 0)
            .collect()
    } else {
        Vec::new()
    };
    let mut positions = Vec::with_capacity(reserve);
    let mut intensity: Vec<f32> = Vec::with_capacity(reserve);
    let mut rgb16: Vec<[u16; 3]> = if fmt.has_color {
        Vec::with_capacity(reserve)
    } else {
        Vec::new()
    };
    let mut source: Vec<u16> = Vec::with_capacity(reserve);
    let mut class: Vec<f32> = if opts.keep_extras {
        Vec::with_capacity(reserve)
    } else {
        Vec::new()
    };
    let mut extras: Vec<Vec<f32>> = fields.iter().map(|_| Vec::with_capacity(reserve)).collect();
    let (mut any_i, mut any_src, mut any_class, mut max_c) = (false, false, false, 0u16);
    let mut i = 0u64;
    loop {
        let pos = if compressed {
            Position::Record(i)
        } else {
            Position::Byte(data_start + i * record_len)
        };
        let p = match reader.read_point() {
            Ok(Some(p)) => p,
            Ok(None) => break,
            Err(e) => {
                return Err(las_err(
                    path,
                    pos,
                    &format!("cannot read point {i} of the {n} the header claims"),
                    e,
                ));
            }
        };
        let xyz = [p.x, p.y, p.z];
        check_finite(path, &xyz, i, pos)?;
        positions.push(xyz);
        intensity.push(p.intensity as f32 / 65535.0);
        any_i |= p.intensity != 0;
        source.push(p.point_source_id);
        any_src |= p.point_source_id != 0;
        if fmt.has_color {
            let c = p.color.unwrap_or_default();
            max_c = max_c.max(c.red).max(c.green).max(c.blue);
            rgb16.push([c.red, c.green, c.blue]);
        }
        if opts.keep_extras {
            let c = u8::from(p.classification);
            any_class |= c != 0;
            class.push(c as f32);
            for (f, col) in fields.iter().zip(extras.iter_mut()) {
                col.push(decode_extra(f, &p.extra_bytes).unwrap_or(f64::NAN) as f32);
            }
        }
        i += 1;
        check_max(path, i, opts, pos)?;
    }
    if i < n {
        return Err(fmt_err(
            path,
            Position::Record(i),
            format!("truncated file or header lying about the count: {i} points read, the header claims {n}"),
        ));
    }
    let mut cloud = PointCloud::from_positions(positions);
    if any_i {
        cloud.intensity = Some(intensity);
    }
    if fmt.has_color {
        // LAS colours are 16 bit; some writers store 8-bit values unscaled.
        let shift = if max_c <= 255 { 0 } else { 8 };
        meta.insert("rgb_bits".into(), json!(if shift == 0 { 8 } else { 16 }));
        cloud.rgb = Some(
            rgb16
                .into_iter()
                .map(|c| {
                    [
                        (c[0] >> shift) as u8,
                        (c[1] >> shift) as u8,
                        (c[2] >> shift) as u8,
                    ]
                })
                .collect(),
        );
    }
    if any_src {
        cloud.scan_id = Some(source);
    }
    if any_class {
        cloud.extras.push(Attribute {
            name: "classification".into(),
            values: class,
        });
    }
    for (f, values) in fields.into_iter().zip(extras) {
        cloud.extras.push(Attribute { name: f.name, values });
    }
    Ok(cloud)
}

fn extra_bytes_vlr(names: &[String]) -> las::Vlr {
    let mut data = Vec::with_capacity(192 * names.len());
    for name in names {
        let mut d = [0u8; 192];
        d[2] = 9; // float
        let nb = name.as_bytes();
        let k = nb.len().min(31);
        d[4..4 + k].copy_from_slice(&nb[..k]);
        let desc = b"wellbim attribute";
        d[160..160 + desc.len()].copy_from_slice(desc);
        data.extend_from_slice(&d);
    }
    las::Vlr {
        user_id: EXTRA_BYTES_USER.into(),
        record_id: EXTRA_BYTES_RECORD,
        description: "wellbim extra attributes".into(),
        data,
    }
}

/// Writes LAS 1.4 point format 7 (xyz, intensity, RGB, GPS time; format 6 when the cloud has no
/// colour), LAZ-compressed when the path ends
/// in `.laz`. Intensity 0..1 → 0..65535, RGB 8 → 16 bit, scan id → point source id, extra
/// attributes → f32 extra bytes described by an Extra Bytes VLR. Atomic (temporary file + rename).
pub fn write_las(path: &Path, cloud: &PointCloud, opts: &LasWriteOptions) -> Result<()> {
    let n = cloud.len();
    if cloud.extras.iter().any(|a| a.values.len() != n) {
        return Err(Error::Invalid("an extra attribute has the wrong length".into()));
    }
    if opts.scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::Invalid(format!(
            "LAS scale must be positive, got {:?}",
            opts.scale
        )));
    }
    if let Some(k) = cloud
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::Invalid(format!(
            "point {k} has a non-finite coordinate, cannot write LAS"
        )));
    }
    let bounds = cloud.bounds();
    let offset = opts.offset.unwrap_or_else(|| match &bounds {
        Some(b) => [b.min[0].floor(), b.min[1].floor(), b.min[2].floor()],
        None => [0.0; 3],
    });
    if let Some(b) = &bounds {
        for (k, &off) in offset.iter().enumerate() {
            for v in [b.min[k], b.max[k]] {
                let q = ((v - off) / opts.scale[k]).round();
                if q > i32::MAX as f64 || q < i32::MIN as f64 {
                    return Err(Error::Invalid(format!(
                        "coordinate {v} does not fit LAS with scale {} and offset {} (axis {k}); use a larger scale",
                        opts.scale[k], off
                    )));
                }
            }
        }
    }
    let compress = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("laz"));
    let mut names: Vec<String> = Vec::new();
    for a in &cloud.extras {
        let mut s = super::attribute_name(&a.name);
        s.truncate(31);
        while names.contains(&s) {
            s.pop();
            s.push('_');
            if names.contains(&s) {
                s = format!("extra_{}", names.len());
            }
        }
        names.push(s);
    }
    let mut builder = las::Builder::from((1, 4));
    // Format 7 (with RGB) when the cloud has colour, else 6 (so absent colour stays absent).
    let format_id = if cloud.rgb.is_some() { 7 } else { 6 };
    let mut fmt = las::point::Format::new(format_id).map_err(|e| Error::Internal(e.to_string()))?;
    fmt.extra_bytes = (4 * names.len()) as u16;
    fmt.is_compressed = compress;
    builder.point_format = fmt;
    builder.system_identifier = "wellbim".into();
    builder.generating_software = format!("wellbim {}", env!("CARGO_PKG_VERSION"));
    builder.transforms = las::Vector {
        x: las::Transform {
            scale: opts.scale[0],
            offset: offset[0],
        },
        y: las::Transform {
            scale: opts.scale[1],
            offset: offset[1],
        },
        z: las::Transform {
            scale: opts.scale[2],
            offset: offset[2],
        },
    };
    if !names.is_empty() {
        builder.vlrs.push(extra_bytes_vlr(&names));
    }
    let header = builder
        .into_header()
        .map_err(|e| Error::Internal(format!("LAS header: {e}")))?;
    super::atomic::write_atomic_file(path, |file| {
        let werr = |e: las::Error| match e {
            las::Error::Io(io) => Error::io(path, io),
            other => Error::Internal(format!("{}: LAS writer: {other}", path.display())),
        };
        let mut w = las::Writer::new(BufWriter::with_capacity(1 << 20, file), header).map_err(werr)?;
        for i in 0..n {
            let p = cloud.positions[i];
            let mut extra = Vec::with_capacity(4 * cloud.extras.len());
            for a in &cloud.extras {
                extra.extend_from_slice(&a.values[i].to_le_bytes());
            }
            let point = las::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                intensity: cloud
                    .intensity
                    .as_ref()
                    .map(|v| (v[i].clamp(0.0, 1.0) as f64 * 65535.0).round() as u16)
                    .unwrap_or(0),
                return_number: 1,
                number_of_returns: 1,
                point_source_id: cloud.scan_id.as_ref().map(|v| v[i]).unwrap_or(0),
                gps_time: Some(0.0),
                color: cloud.rgb.as_ref().map(|v| {
                    let c = v[i];
                    las::Color::new(c[0] as u16 * 257, c[1] as u16 * 257, c[2] as u16 * 257)
                }),
                extra_bytes: extra,
                ..Default::default()
            };
            w.write_point(point).map_err(werr)?;
        }
        let mut inner = w.into_inner().map_err(werr)?;
        inner.flush().map_err(|e| Error::io(path, e))?;
        Ok(())
    })
}
