//! E57 through the `e57` crate: every scan of the file, its pose applied, merged into one cloud
//! with a scan id per point. Spherical scans are converted to Cartesian, points without a valid
//! Cartesian position (direction-only or invalid) are dropped, intensity is normalised to 0..1 by
//! the scan's intensity limits (the crate falls back to the record type's range), colour by the
//! colour limits.

use super::{check_finite, check_max, fmt_err, open_input, reservation, Pose, ReadOptions, ScanInfo};
use crate::cloud::PointCloud;
use crate::error::{Error, Position, Result};
use e57::{CartesianCoordinate, E57Reader, E57Writer, Record, RecordValue};
use serde_json::{json, Map, Value};
use std::io::BufReader;
use std::path::Path;

fn e57_err(path: &Path, what: &str, e: e57::Error) -> Error {
    fmt_err(path, Position::None, format!("{what}: {e}"))
}

fn to_pose(t: &e57::Transform) -> Pose {
    Pose {
        rotation: [t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z],
        translation: [t.translation.x, t.translation.y, t.translation.z],
    }
}

/// Checks the file header's section offsets and lengths against the file before the `e57` crate
/// seeks to them and allocates the XML section as claimed.
fn precheck(path: &Path, file: &mut std::fs::File, file_len: u64) -> Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    let mut h = [0u8; 48];
    if file.read_exact(&mut h).is_err() {
        return Err(fmt_err(
            path,
            Position::Byte(0),
            format!("truncated E57 file header: {file_len} bytes, the header alone has 48"),
        ));
    }
    file.seek(SeekFrom::Start(0)).map_err(|e| Error::io(path, e))?;
    if &h[..8] != b"ASTM-E57" {
        return Err(fmt_err(
            path,
            Position::Byte(0),
            "wrong magic: an E57 file must start with `ASTM-E57`",
        ));
    }
    let u = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&h[o..o + 8]);
        u64::from_le_bytes(b)
    };
    let (xml_offset, xml_len) = (u(24), u(32));
    if xml_offset >= file_len || xml_len > file_len {
        return Err(fmt_err(
            path,
            Position::Byte(24),
            format!(
                "the header puts {xml_len} bytes of XML at byte {xml_offset}, beyond the {file_len}-byte file (truncated or corrupt)"
            ),
        ));
    }
    Ok(())
}

pub(super) fn read(
    path: &Path,
    opts: &ReadOptions,
    meta: &mut Map<String, Value>,
) -> Result<(PointCloud, Vec<ScanInfo>)> {
    let (mut file, file_len) = open_input(path)?;
    precheck(path, &mut file, file_len)?;
    let mut reader = E57Reader::new(BufReader::with_capacity(1 << 20, file)).map_err(|e| {
        let msg = e.to_string();
        if msg.contains("signature") || msg.contains("Signature") {
            fmt_err(
                path,
                Position::Byte(0),
                "wrong magic: an E57 file must start with `ASTM-E57`",
            )
        } else {
            e57_err(
                path,
                "not a readable E57 file (truncated or corrupt header/XML)",
                e,
            )
        }
    })?;
    let h = reader.header();
    meta.insert("version".into(), json!(format!("{}.{}", h.major, h.minor)));
    meta.insert("guid".into(), json!(reader.guid()));
    if let Some(v) = reader.library_version() {
        meta.insert("library_version".into(), json!(v));
    }
    if let Some(c) = reader.coordinate_metadata() {
        if !c.is_empty() {
            meta.insert("coordinate_metadata".into(), json!(c));
        }
    }
    let pcs = reader.pointclouds();
    if pcs.is_empty() {
        return Err(fmt_err(
            path,
            Position::None,
            "E57 file has no scans (its data3D list is empty)",
        ));
    }
    let claimed: u64 = pcs.iter().map(|p| p.records).sum();
    check_max(path, claimed, opts, Position::None)?;
    meta.insert("scans".into(), json!(pcs.len()));
    meta.insert("header_points".into(), json!(claimed));
    // Even scaled-integer coordinates need a few bytes per point.
    let reserve = reservation(claimed, file_len, 3);
    let mut cloud = PointCloud::with_capacity(reserve);
    let any_intensity = pcs.iter().any(|p| p.has_intensity());
    let any_color = pcs.iter().any(|p| p.has_color());
    if any_intensity {
        cloud.intensity = Some(Vec::with_capacity(reserve));
    }
    if any_color {
        cloud.rgb = Some(Vec::with_capacity(reserve));
    }
    cloud.scan_id = Some(Vec::with_capacity(reserve));
    let mut scans = Vec::with_capacity(pcs.len());
    let mut dropped = 0u64;
    let mut total = 0u64;
    if pcs.len() > u16::MAX as usize + 1 {
        return Err(fmt_err(
            path,
            Position::None,
            format!("{} scans: more than a scan id can number", pcs.len()),
        ));
    }
    for (k, pc) in pcs.iter().enumerate() {
        let name = pc
            .name
            .clone()
            .filter(|n| !n.is_empty())
            .or_else(|| pc.guid.clone())
            .unwrap_or_else(|| format!("scan {k}"));
        let has_i = pc.has_intensity();
        let has_c = pc.has_color();
        let mut it = reader
            .pointcloud_simple(pc)
            .map_err(|e| e57_err(path, &format!("cannot read scan {k} `{name}`"), e))?;
        it.apply_pose(true);
        it.spherical_to_cartesian(true);
        it.intensity_to_color(false);
        it.normalize_intensity(true);
        it.normalize_color(true);
        let mut n = 0usize;
        for (j, p) in it.enumerate() {
            let p = p.map_err(|e| {
                e57_err(
                    path,
                    &format!("truncated or corrupt point data in scan {k} `{name}` at point {j}"),
                    e,
                )
            })?;
            let CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                dropped += 1;
                continue;
            };
            let xyz = [x, y, z];
            check_finite(path, &xyz, total, Position::Record(total)).map_err(|_| {
                fmt_err(
                    path,
                    Position::Record(j as u64),
                    format!("scan {k} `{name}`: point {j} has a non-finite coordinate ({x}, {y}, {z})"),
                )
            })?;
            cloud.positions.push(xyz);
            if let Some(v) = cloud.intensity.as_mut() {
                v.push(if has_i {
                    p.intensity.unwrap_or(0.0).clamp(0.0, 1.0)
                } else {
                    0.0
                });
            }
            if let Some(v) = cloud.rgb.as_mut() {
                let c = if has_c { p.color } else { None };
                v.push(match c {
                    Some(c) => [
                        (c.red.clamp(0.0, 1.0) * 255.0).round() as u8,
                        (c.green.clamp(0.0, 1.0) * 255.0).round() as u8,
                        (c.blue.clamp(0.0, 1.0) * 255.0).round() as u8,
                    ],
                    None => [0, 0, 0],
                });
            }
            if let Some(v) = cloud.scan_id.as_mut() {
                v.push(k as u16);
            }
            n += 1;
            total += 1;
            check_max(path, total, opts, Position::Record(total))?;
        }
        scans.push(ScanInfo {
            name,
            points: n,
            pose: pc.transform.as_ref().map(to_pose),
        });
    }
    meta.insert("invalid_points_dropped".into(), json!(dropped));
    Ok((cloud, scans))
}

/// A stable GUID-like id from the content (E57 wants one per file and per scan).
fn guid(seed: &str, scans: &[(PointCloud, Option<Pose>)]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(seed.as_bytes());
    for (c, p) in scans {
        h.update((c.len() as u64).to_le_bytes());
        if let Some(b) = c.bounds() {
            for v in b.min.iter().chain(b.max.iter()) {
                h.update(v.to_le_bytes());
            }
        }
        if let Some(p) = p {
            for v in p.rotation.iter().chain(p.translation.iter()) {
                h.update(v.to_le_bytes());
            }
        }
    }
    let d = h.finalize();
    let x: Vec<String> = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    let s = x.join("");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// Writes an E57 file with one scan per cloud. Each cloud holds that scan's points in its own
/// (scanner) frame and the pose maps them into the file's frame; readers (ours included) apply it.
/// Written per point: Cartesian x y z as f64, intensity (unit float) and 8-bit RGB when present.
/// Extra attributes and the clouds' own scan ids are not stored (the scan is the scan id).
/// Atomic (temporary file + rename).
pub fn write_e57(path: &Path, scans: &[(PointCloud, Option<Pose>)]) -> Result<()> {
    for (k, (c, _)) in scans.iter().enumerate() {
        if let Some(i) = c.positions.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::Invalid(format!(
                "scan {k}: point {i} has a non-finite coordinate, cannot write E57"
            )));
        }
    }
    let file_guid = guid("file", scans);
    super::atomic::write_atomic_file(path, |file| {
        let werr = |e: e57::Error| match e {
            e57::Error::Write { .. } | e57::Error::Read { .. } => {
                Error::io(path, std::io::Error::other(e.to_string()))
            }
            other => Error::Internal(format!("{}: E57 writer: {other}", path.display())),
        };
        let mut w = E57Writer::new(file, &file_guid).map_err(werr)?;
        for (k, (c, pose)) in scans.iter().enumerate() {
            let mut proto = vec![
                Record::CARTESIAN_X_F64,
                Record::CARTESIAN_Y_F64,
                Record::CARTESIAN_Z_F64,
            ];
            if c.intensity.is_some() {
                proto.push(Record::INTENSITY_UNIT_F32);
            }
            if c.rgb.is_some() {
                proto.extend([
                    Record::COLOR_RED_U8,
                    Record::COLOR_GREEN_U8,
                    Record::COLOR_BLUE_U8,
                ]);
            }
            let scan_guid = guid(&format!("scan {k}"), std::slice::from_ref(&scans[k]));
            let mut pw = w.add_pointcloud(&scan_guid, proto).map_err(werr)?;
            pw.set_name(Some(format!("scan {k}")));
            pw.set_transform(pose.map(|p| e57::Transform {
                rotation: e57::Quaternion {
                    w: p.rotation[0],
                    x: p.rotation[1],
                    y: p.rotation[2],
                    z: p.rotation[3],
                },
                translation: e57::Translation {
                    x: p.translation[0],
                    y: p.translation[1],
                    z: p.translation[2],
                },
            }));
            for i in 0..c.len() {
                let p = c.positions[i];
                let mut v = Vec::with_capacity(7);
                v.extend([
                    RecordValue::Double(p[0]),
                    RecordValue::Double(p[1]),
                    RecordValue::Double(p[2]),
                ]);
                if let Some(it) = &c.intensity {
                    v.push(RecordValue::Single(it[i].clamp(0.0, 1.0)));
                }
                if let Some(rgb) = &c.rgb {
                    v.extend(rgb[i].iter().map(|&x| RecordValue::Integer(x as i64)));
                }
                pw.add_point(v).map_err(werr)?;
            }
            pw.finalize().map_err(werr)?;
        }
        w.finalize().map_err(werr)?;
        Ok(())
    })
}
