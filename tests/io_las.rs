//! LAS / LAZ: writer → reader round trips within the scale, header facts, bad input.

#![allow(clippy::needless_range_loop)]

use wellbim::io::{read, write_las, Format, LasWriteOptions, ReadOptions};
use wellbim::{Error, PointCloud, Position};

fn cloud(n: usize, rgb: bool) -> PointCloud {
    let mut c = PointCloud::from_positions(
        (0..n)
            .map(|i| {
                let t = i as f64;
                [
                    500_000.123_456 + (t * 0.37).sin() * 3.0,
                    5_700_000.5 + t * 0.0013,
                    12.3 - (t * 0.11).cos(),
                ]
            })
            .collect(),
    );
    c.intensity = Some((0..n).map(|i| ((i * 37) % 1000) as f32 / 999.0).collect());
    if rgb {
        c.rgb = Some(
            (0..n)
                .map(|i| [(i % 256) as u8, 255 - (i % 256) as u8, 7])
                .collect(),
        );
    }
    c.scan_id = Some((0..n).map(|i| (i % 4) as u16 + 1).collect());
    c.set_extra("label", (0..n).map(|i| (i % 9) as f32).collect());
    c.set_extra("curvature", (0..n).map(|i| i as f32 * 1e-3).collect());
    c
}

fn keep() -> ReadOptions {
    ReadOptions {
        keep_extras: true,
        ..Default::default()
    }
}

fn check_round_trip(ext: &str, rgb: bool) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(format!("a.{ext}"));
    let c = cloud(5000, rgb);
    write_las(&p, &c, &LasWriteOptions::default()).unwrap();
    let f = Format::detect(&p).unwrap();
    assert_eq!(f, if ext == "laz" { Format::Laz } else { Format::Las });
    let s = read(&p, &keep()).unwrap();
    assert_eq!(s.meta.format, f);
    assert_eq!(s.cloud.len(), c.len());
    let mut worst = 0.0f64;
    for (a, b) in s.cloud.positions.iter().zip(&c.positions) {
        for k in 0..3 {
            worst = worst.max((a[k] - b[k]).abs());
        }
    }
    assert!(worst <= 0.5e-4 + 1e-9, "worst coordinate error {worst}");
    for (a, b) in s
        .cloud
        .intensity
        .as_ref()
        .unwrap()
        .iter()
        .zip(c.intensity.as_ref().unwrap())
    {
        assert!((a - b).abs() <= 0.5 / 65535.0 + 1e-7);
    }
    assert_eq!(s.cloud.rgb, c.rgb);
    assert_eq!(s.cloud.scan_id, c.scan_id);
    assert_eq!(s.cloud.extra("label"), c.extra("label"));
    assert_eq!(s.cloud.extra("curvature"), c.extra("curvature"));
    let h = &s.meta.header;
    assert_eq!(h["version"], "1.4");
    assert_eq!(h["point_format"], if rgb { 7 } else { 6 });
    assert_eq!(h["scale"][0], 1e-4);
    let b = c.bounds().unwrap();
    assert_eq!(h["offset"][0], b.min[0].floor());
    assert_eq!(h["offset"][1], b.min[1].floor());
    assert_eq!(h["compressed"], ext == "laz");
    // Without keep_extras: no extra attributes.
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert!(s.cloud.extras.is_empty());
}

#[test]
fn las_round_trip_within_scale() {
    check_round_trip("las", true);
}

#[test]
fn laz_round_trip_within_scale() {
    check_round_trip("laz", true);
}

#[test]
fn las_without_colour_stays_without() {
    check_round_trip("las", false);
}

#[test]
fn coarser_scale_and_out_of_range() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("c.las");
    let c = cloud(100, true);
    let o = LasWriteOptions {
        scale: [0.01; 3],
        offset: Some([500_000.0, 5_700_000.0, 0.0]),
    };
    write_las(&p, &c, &o).unwrap();
    let s = read(&p, &ReadOptions::default()).unwrap();
    for (a, b) in s.cloud.positions.iter().zip(&c.positions) {
        assert!((a[0] - b[0]).abs() <= 0.005 + 1e-9);
    }
    assert_eq!(s.meta.header["offset"][1], 5_700_000.0);
    // 1e6 km does not fit i32 steps of 0.1 mm.
    let far = PointCloud::from_positions(vec![[0.0; 3], [1e9, 0.0, 0.0]]);
    let e = write_las(&p, &far, &LasWriteOptions::default()).unwrap_err();
    assert!(e.to_string().contains("larger scale"), "{e}");
}

fn format_err(e: Error) -> (String, Position) {
    match &e {
        Error::Format { pos, .. } => (e.to_string(), *pos),
        other => panic!("expected a format error, got {other:?}"),
    }
}

#[test]
fn truncated_and_lying_headers() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("t.las");
    write_las(&p, &cloud(1000, true), &LasWriteOptions::default()).unwrap();
    let bytes = std::fs::read(&p).unwrap();

    let q = d.path().join("trunc.las");
    std::fs::write(&q, &bytes[..bytes.len() - 17]).unwrap();
    let (msg, pos) = format_err(read(&q, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("trunc.las") && msg.contains("1000 points"), "{msg}");
    assert!(matches!(pos, Position::Byte(_)));

    // The header claims many more points than there are (legacy 32-bit and 1.4 64-bit counts).
    let mut lie = bytes.clone();
    lie[107..111].copy_from_slice(&0u32.to_le_bytes());
    lie[247..255].copy_from_slice(&5_000_000_000u64.to_le_bytes());
    let q = d.path().join("lie.las");
    std::fs::write(&q, &lie).unwrap();
    let (msg, _) = format_err(read(&q, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("5000000000"), "{msg}");

    // Header only.
    let q = d.path().join("hdr.las");
    std::fs::write(&q, &bytes[..200]).unwrap();
    let (msg, _) = format_err(read(&q, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("hdr.las"), "{msg}");

    // LAZ cut in the middle of the compressed points.
    let z = d.path().join("t.laz");
    write_las(&z, &cloud(20000, true), &LasWriteOptions::default()).unwrap();
    let zb = std::fs::read(&z).unwrap();
    let q = d.path().join("trunc.laz");
    std::fs::write(&q, &zb[..zb.len() / 2]).unwrap();
    let e = read(&q, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Format { .. }), "{e:?}");
    assert!(e.to_string().contains("trunc.laz"), "{e}");
}

#[test]
fn wrong_magic_empty_nan_and_max_points() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("m.las");
    std::fs::write(&p, b"LASX and more bytes that are not a LAS header").unwrap();
    let (msg, pos) = format_err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("magic"), "{msg}");
    assert_eq!(pos, Position::Byte(0));

    let p = d.path().join("e.las");
    std::fs::write(&p, b"").unwrap();
    let (msg, _) = format_err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("empty"), "{msg}");

    // A NaN x scale turns every x into NaN.
    let p = d.path().join("n.las");
    write_las(&p, &cloud(10, true), &LasWriteOptions::default()).unwrap();
    let mut b = std::fs::read(&p).unwrap();
    b[131..139].copy_from_slice(&f64::NAN.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let (msg, _) = format_err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("non-finite") && msg.contains("point 0"), "{msg}");

    let p = d.path().join("big.las");
    write_las(&p, &cloud(50, true), &LasWriteOptions::default()).unwrap();
    let o = ReadOptions {
        max_points: Some(10),
        ..Default::default()
    };
    let e = read(&p, &o).unwrap_err();
    assert!(e.to_string().contains("max_points"), "{e}");
}
