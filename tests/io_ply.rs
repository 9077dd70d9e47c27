//! PLY reader/writer: round trip, ascii / big-endian / float variants, extra properties, bad input.

#![allow(clippy::needless_range_loop)]

use std::path::Path;
use wellbim::io::{read, write_ply, Format, ReadOptions};
use wellbim::{Error, PointCloud, Position};

fn sample_cloud(n: usize) -> PointCloud {
    let mut c = PointCloud::from_positions(
        (0..n)
            .map(|i| {
                let t = i as f64;
                [1234567.123456789 + t * 0.001, -0.1 * t, 1e-9 * t * t]
            })
            .collect(),
    );
    c.intensity = Some((0..n).map(|i| (i % 101) as f32 / 100.0).collect());
    c.rgb = Some(
        (0..n)
            .map(|i| [(i % 256) as u8, (i * 7 % 256) as u8, 255])
            .collect(),
    );
    c.scan_id = Some((0..n).map(|i| (i % 3) as u16).collect());
    c.set_extra("label", (0..n).map(|i| (i % 5) as f32).collect());
    c.set_extra("my normal x", (0..n).map(|i| i as f32 * 0.5).collect());
    c
}

fn keep() -> ReadOptions {
    ReadOptions {
        keep_extras: true,
        ..Default::default()
    }
}

fn format_pos(e: &Error) -> (String, Position) {
    match e {
        Error::Format { pos, .. } => (e.to_string(), *pos),
        other => panic!("expected a format error, got {other:?}"),
    }
}

#[test]
fn binary_round_trip_is_exact() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.ply");
    let c = sample_cloud(3000);
    write_ply(&p, &c).unwrap();
    assert_eq!(Format::detect(&p).unwrap(), Format::Ply);
    let s = read(&p, &keep()).unwrap();
    assert_eq!(s.meta.format, Format::Ply);
    assert_eq!(s.meta.points, 3000);
    assert_eq!(s.cloud.positions, c.positions);
    assert_eq!(s.cloud.intensity, c.intensity);
    assert_eq!(s.cloud.rgb, c.rgb);
    assert_eq!(s.cloud.scan_id, c.scan_id);
    assert_eq!(s.cloud.extra("label"), c.extra("label"));
    // Whitespace in attribute names is made PLY-safe.
    assert_eq!(s.cloud.extra("my_normal_x"), c.extra("my normal x"));
    assert_eq!(s.meta.header["ply_format"], "binary_little_endian");
    // Without keep_extras the extra properties are skipped.
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert!(s.cloud.extras.is_empty());
    assert_eq!(s.cloud.positions, c.positions);
}

#[test]
fn empty_cloud_round_trips() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("e.ply");
    write_ply(&p, &PointCloud::new()).unwrap();
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.len(), 0);
}

#[test]
fn ascii_with_faces_and_extras() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.ply");
    std::fs::write(
        &p,
        "ply\r\nformat ascii 1.0\r\ncomment hello\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\n\
         property float z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n\
         property float nx\r\nproperty list uchar int idx\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n\
         0 0 0 255 0 0 0.5 2 1 2\r\n1.5 2 3 0 255 0 0.25 0\r\n\r\n-1 -2 -3e2 0 0 255 1 1 7\r\n3 0 1 2\r\n",
    )
    .unwrap();
    let s = read(&p, &keep()).unwrap();
    assert_eq!(
        s.cloud.positions,
        vec![[0.0, 0.0, 0.0], [1.5, 2.0, 3.0], [-1.0, -2.0, -300.0]]
    );
    assert_eq!(s.cloud.rgb.as_ref().unwrap()[1], [0, 255, 0]);
    assert_eq!(s.cloud.extra("nx").unwrap(), &[0.5, 0.25, 1.0]);
    assert_eq!(s.meta.header["ply_format"], "ascii");
    assert!(s.cloud.intensity.is_none());
}

fn binary_file(big: bool, double: bool, n: usize, claimed: usize) -> Vec<u8> {
    let ty = if double { "double" } else { "float" };
    let enc = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = format!(
        "ply\nformat {enc} 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex {claimed}\n\
         property {ty} x\nproperty {ty} y\nproperty {ty} z\nproperty ushort intensity\nproperty short flag\nend_header\n"
    )
    .into_bytes();
    // One triangle before the vertices (must be skipped).
    b.push(3);
    for k in 0..3i32 {
        b.extend_from_slice(&if big { k.to_be_bytes() } else { k.to_le_bytes() });
    }
    for i in 0..n {
        for c in [i as f64 * 0.5, -(i as f64), 2.25] {
            if double {
                b.extend_from_slice(&if big { c.to_be_bytes() } else { c.to_le_bytes() });
            } else {
                let c = c as f32;
                b.extend_from_slice(&if big { c.to_be_bytes() } else { c.to_le_bytes() });
            }
        }
        let it = (i as u16) * 1000;
        b.extend_from_slice(&if big { it.to_be_bytes() } else { it.to_le_bytes() });
        let f = -(i as i16);
        b.extend_from_slice(&if big { f.to_be_bytes() } else { f.to_le_bytes() });
    }
    b
}

#[test]
fn binary_variants_float_double_le_be() {
    let d = tempfile::tempdir().unwrap();
    for big in [false, true] {
        for double in [false, true] {
            let p = d.path().join(format!("v_{big}_{double}.ply"));
            std::fs::write(&p, binary_file(big, double, 20, 20)).unwrap();
            let s = read(&p, &keep()).unwrap();
            assert_eq!(s.cloud.len(), 20, "{big} {double}");
            for i in 0..20 {
                assert_eq!(s.cloud.positions[i], [i as f64 * 0.5, -(i as f64), 2.25]);
                let it = s.cloud.intensity.as_ref().unwrap()[i];
                assert!((it - (i as f32 * 1000.0 / 65535.0)).abs() < 1e-6);
                assert_eq!(s.cloud.extra("flag").unwrap()[i], -(i as f32));
            }
        }
    }
}

#[test]
fn header_lying_about_count_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("lie.ply");
    std::fs::write(&p, binary_file(false, true, 10, 1_000_000_000)).unwrap();
    let e = read(&p, &ReadOptions::default()).unwrap_err();
    let (msg, pos) = format_pos(&e);
    assert!(msg.contains("lie.ply") && msg.contains("1000000000"), "{msg}");
    assert!(matches!(pos, Position::Byte(b) if b > 100), "{pos:?}");
    // ascii too
    let p = d.path().join("lie_ascii.ply");
    std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n").unwrap();
    let (msg, pos) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("after 1 of the 4000000000"), "{msg}");
    assert_eq!(pos, Position::Line(8));
}

#[test]
fn truncated_body_and_header() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("t.ply");
    let mut b = binary_file(false, false, 10, 10);
    b.truncate(b.len() - 3);
    std::fs::write(&p, &b).unwrap();
    let (msg, _) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("truncated"), "{msg}");
    std::fs::write(
        &p,
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n",
    )
    .unwrap();
    let (msg, _) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("end_header"), "{msg}");
}

#[test]
fn no_xyz_wrong_magic_empty_nan() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("noxyz.ply");
    std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float w\nend_header\n1 2 3\n").unwrap();
    let (msg, pos) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("no z property"), "{msg}");
    assert_eq!(pos, Position::Line(3));

    let p = d.path().join("magic.ply");
    std::fs::write(&p, "PLX\nformat ascii 1.0\n").unwrap();
    let (msg, pos) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("magic"), "{msg}");
    assert_eq!(pos, Position::Byte(0));
    // Forcing the format still checks the magic.
    let forced = ReadOptions {
        format: Some(Format::Ply),
        ..Default::default()
    };
    assert!(read(&p, &forced).is_err());

    let p = d.path().join("empty.ply");
    std::fs::write(&p, "").unwrap();
    let (msg, _) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("empty"), "{msg}");

    let p = d.path().join("nan.ply");
    std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n1 2 3\n1 nan 3\n").unwrap();
    let (msg, pos) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("point 1") && msg.contains("non-finite"), "{msg}");
    assert_eq!(pos, Position::Line(9));

    let p = d.path().join("inf.ply");
    let mut c = PointCloud::from_positions(vec![[0.0; 3], [1.0, f64::INFINITY, 0.0]]);
    c.intensity = None;
    write_ply(&p, &c).unwrap();
    let (msg, pos) = format_pos(&read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("point 1"), "{msg}");
    assert!(matches!(pos, Position::Byte(_)));
}

#[test]
fn max_points_is_enforced() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("m.ply");
    write_ply(&p, &sample_cloud(100)).unwrap();
    let o = ReadOptions {
        max_points: Some(99),
        ..Default::default()
    };
    let e = read(&p, &o).unwrap_err();
    assert!(e.to_string().contains("99"), "{e}");
    let o = ReadOptions {
        max_points: Some(100),
        ..Default::default()
    };
    assert_eq!(read(&p, &o).unwrap().cloud.len(), 100);
}

#[test]
fn missing_file_and_directory_are_io_errors() {
    let d = tempfile::tempdir().unwrap();
    let e = read(&d.path().join("nope.ply"), &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("nope.ply"));
    let e = read(d.path(), &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("directory"), "{e}");
    let _ = Path::new("");
}
