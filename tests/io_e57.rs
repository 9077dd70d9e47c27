//! E57: multi-scan files with poses (written by the e57 crate's writer) merge correctly; bad input.

#![allow(clippy::needless_range_loop)]

use e57::{E57Writer, Record, RecordDataType, RecordName, RecordValue};
use wellbim::io::{read, write_e57, Format, Pose, ReadOptions};
use wellbim::{Error, PointCloud};

fn scan(n: usize, seed: f64) -> PointCloud {
    let mut c = PointCloud::from_positions(
        (0..n)
            .map(|i| {
                let t = i as f64 + seed;
                [(t * 0.3).sin() * 2.0, (t * 0.17).cos() * 1.5, (t * 0.05).sin()]
            })
            .collect(),
    );
    c.intensity = Some((0..n).map(|i| (i % 50) as f32 / 49.0).collect());
    c.rgb = Some((0..n).map(|i| [(i % 256) as u8, 3, 200]).collect());
    c
}

#[test]
fn two_scans_with_poses_merge_into_world_frame() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("two.e57");
    let a = scan(700, 0.0);
    let b = scan(500, 100.0);
    let pa = Pose::yaw(0.7, [10.0, -2.0, 0.5]);
    // A general rotation (not only yaw): normalised quaternion.
    let q = [0.9f64, 0.1, -0.3, 0.2];
    let nq = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
    let pb = Pose {
        rotation: [q[0] / nq, q[1] / nq, q[2] / nq, q[3] / nq],
        translation: [-4.0, 3.0, 1.25],
    };
    write_e57(&p, &[(a.clone(), Some(pa)), (b.clone(), Some(pb))]).unwrap();
    assert_eq!(Format::detect(&p).unwrap(), Format::E57);
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.len(), 1200);
    assert_eq!(s.meta.scans.len(), 2);
    assert_eq!(s.meta.scans[0].points, 700);
    assert_eq!(s.meta.scans[1].points, 500);
    let got_pose = s.meta.scans[1].pose.unwrap();
    for k in 0..4 {
        assert!((got_pose.rotation[k] - pb.rotation[k]).abs() < 1e-12);
    }
    let ids = s.cloud.scan_id.as_ref().unwrap();
    let mut worst = 0.0f64;
    for i in 0..1200 {
        let (src, pose, j, id) = if i < 700 {
            (&a, pa, i, 0)
        } else {
            (&b, pb, i - 700, 1)
        };
        assert_eq!(ids[i], id);
        let want = pose.apply(&src.positions[j]);
        for k in 0..3 {
            worst = worst.max((s.cloud.positions[i][k] - want[k]).abs());
        }
        let it = s.cloud.intensity.as_ref().unwrap()[i];
        assert!((it - src.intensity.as_ref().unwrap()[j]).abs() < 1e-6);
        assert_eq!(s.cloud.rgb.as_ref().unwrap()[i], src.rgb.as_ref().unwrap()[j]);
    }
    assert!(worst < 1e-9, "worst pose error {worst}");
}

/// A file made directly with the e57 crate: spherical coordinates, invalid points, an integer
/// intensity with limits 0..4095, and no pose on the second scan.
#[test]
fn spherical_invalid_points_and_intensity_limits() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("sph.e57");
    let mut w = E57Writer::from_file(&p, "{0c2a1f44-0000-4000-8000-000000000001}").unwrap();
    {
        let proto = vec![
            Record::SPHERICAL_RANGE_F64,
            Record::SPHERICAL_AZIMUTH_F64,
            Record::SPHERICAL_ELEVATION_F64,
            Record::SPHERICAL_INVALID_STATE,
            Record {
                name: RecordName::Intensity,
                data_type: RecordDataType::Integer { min: 0, max: 4095 },
            },
        ];
        let mut pc = w
            .add_pointcloud("{0c2a1f44-0000-4000-8000-000000000002}", proto)
            .unwrap();
        pc.set_name(Some("station A".into()));
        pc.set_transform(Some(e57::Transform {
            rotation: e57::Quaternion::default(),
            translation: e57::Translation {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
        }));
        for i in 0..100 {
            let az = i as f64 * 0.05;
            let invalid = if i % 10 == 9 { 2 } else { 0 };
            pc.add_point(vec![
                RecordValue::Double(2.0),
                RecordValue::Double(az),
                RecordValue::Double(0.0),
                RecordValue::Integer(invalid),
                RecordValue::Integer((i * 40) as i64),
            ])
            .unwrap();
        }
        pc.finalize().unwrap();
    }
    {
        let proto = vec![
            Record::CARTESIAN_X_F32,
            Record::CARTESIAN_Y_F32,
            Record::CARTESIAN_Z_F32,
        ];
        let mut pc = w
            .add_pointcloud("{0c2a1f44-0000-4000-8000-000000000003}", proto)
            .unwrap();
        for i in 0..10 {
            pc.add_point(vec![
                RecordValue::Single(i as f32),
                RecordValue::Single(0.5),
                RecordValue::Single(-1.0),
            ])
            .unwrap();
        }
        pc.finalize().unwrap();
    }
    w.finalize().unwrap();
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.meta.scans.len(), 2);
    assert_eq!(s.meta.scans[0].name, "station A");
    assert_eq!(s.meta.scans[0].points, 90, "invalid points dropped");
    assert_eq!(s.meta.scans[1].points, 10);
    assert!(s.meta.scans[1].pose.is_none());
    assert_eq!(s.cloud.len(), 100);
    assert_eq!(s.meta.header["invalid_points_dropped"], 10);
    // First valid point: range 2 at azimuth 0 → (2, 0, 0) + (1, 2, 3).
    let p0 = s.cloud.positions[0];
    assert!((p0[0] - 3.0).abs() < 1e-12 && (p0[1] - 2.0).abs() < 1e-12 && (p0[2] - 3.0).abs() < 1e-12);
    let p1 = s.cloud.positions[1];
    assert!((p1[0] - (1.0 + 2.0 * 0.05f64.cos())).abs() < 1e-9);
    assert!((p1[1] - (2.0 + 2.0 * 0.05f64.sin())).abs() < 1e-9);
    let it = s.cloud.intensity.as_ref().unwrap();
    assert!((it[1] - 40.0 / 4095.0).abs() < 1e-6, "{}", it[1]);
    // Scan 1 has no intensity: filled with 0.
    assert_eq!(it[95], 0.0);
    assert_eq!(s.cloud.scan_id.as_ref().unwrap()[95], 1);
    assert_eq!(s.cloud.positions[99], [9.0, 0.5, -1.0]);
    assert!(s.cloud.rgb.is_none());
}

#[test]
fn no_scans_truncated_and_wrong_magic() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("none.e57");
    let mut w = E57Writer::from_file(&p, "{0c2a1f44-0000-4000-8000-0000000000ff}").unwrap();
    w.finalize().unwrap();
    drop(w);
    let e = read(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Format { .. }), "{e:?}");
    assert!(
        e.to_string().contains("no scans") && e.to_string().contains("none.e57"),
        "{e}"
    );

    let good = d.path().join("g.e57");
    write_e57(&good, &[(scan(5000, 0.0), None)]).unwrap();
    let b = std::fs::read(&good).unwrap();
    let t = d.path().join("trunc.e57");
    std::fs::write(&t, &b[..b.len() / 2]).unwrap();
    let e = read(&t, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Format { .. }), "{e:?}");
    assert!(e.to_string().contains("trunc.e57"), "{e}");

    let m = d.path().join("magic.e57");
    std::fs::write(&m, b"not an e57 file at all, just some text").unwrap();
    let e = read(&m, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("magic"), "{e}");

    let m = d.path().join("empty.e57");
    std::fs::write(&m, b"").unwrap();
    let e = read(&m, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
}

#[test]
fn non_finite_coordinates_are_rejected() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("nan.e57");
    let mut w = E57Writer::from_file(&p, "{0c2a1f44-0000-4000-8000-000000000010}").unwrap();
    let proto = vec![
        Record::CARTESIAN_X_F64,
        Record::CARTESIAN_Y_F64,
        Record::CARTESIAN_Z_F64,
    ];
    let mut pc = w
        .add_pointcloud("{0c2a1f44-0000-4000-8000-000000000011}", proto)
        .unwrap();
    for v in [0.0, 1.0, f64::NAN] {
        pc.add_point(vec![
            RecordValue::Double(v),
            RecordValue::Double(0.0),
            RecordValue::Double(0.0),
        ])
        .unwrap();
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
    drop(w);
    let e = read(&p, &ReadOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("point 2") && e.to_string().contains("non-finite"),
        "{e}"
    );
}
