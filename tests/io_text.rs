//! PTS and XYZ / TXT / CSV parsing, and their bad input.

use std::path::PathBuf;
use wellbim::io::{read, Format, ReadOptions};
use wellbim::{Error, Position};

fn file(d: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = d.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn keep() -> ReadOptions {
    ReadOptions {
        keep_extras: true,
        ..Default::default()
    }
}

fn err(e: Error) -> (String, Position) {
    match &e {
        Error::Format { pos, .. } => (e.to_string(), *pos),
        other => panic!("expected a format error, got {other:?}"),
    }
}

#[test]
fn pts_with_intensity_and_colour() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        &d,
        "a.pts",
        "3\n1.5 2.5 -3.5 -2048 255 0 10\n0 0 0 2047 1 2 3\n\n10 20 30 0 0 0 0\n",
    );
    assert_eq!(Format::detect(&p).unwrap(), Format::Pts);
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(
        s.cloud.positions,
        vec![[1.5, 2.5, -3.5], [0.0, 0.0, 0.0], [10.0, 20.0, 30.0]]
    );
    let i = s.cloud.intensity.unwrap();
    assert_eq!(i[0], 0.0);
    assert_eq!(i[1], 1.0);
    assert!((i[2] - 2048.0 / 4095.0).abs() < 1e-6);
    assert_eq!(s.cloud.rgb.unwrap(), vec![[255, 0, 10], [1, 2, 3], [0, 0, 0]]);
    // xyz only, two blocks (a multi-scan export).
    let p = file(&d, "b.pts", "2\n1 2 3\n4 5 6\n1\n7 8 9\n");
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.len(), 3);
    assert!(s.cloud.intensity.is_none() && s.cloud.rgb.is_none());
    assert_eq!(s.meta.header["blocks"], 2);
}

#[test]
fn pts_count_line_lies() {
    let d = tempfile::tempdir().unwrap();
    let p = file(&d, "more.pts", "1000000000000\n1 2 3 0\n4 5 6 0\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("after 2 of the 1000000000000"), "{msg}");
    assert_eq!(pos, Position::Line(3));
    let p = file(&d, "fewer.pts", "1\n1 2 3 0\n4 5 6 0\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("more points than the count line"), "{msg}");
    assert_eq!(pos, Position::Line(3));
    let p = file(&d, "nocount.pts", "1 2 3 0\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("count line"), "{msg}");
    assert_eq!(pos, Position::Line(1));
    let p = file(&d, "cols.pts", "2\n1 2 3 0\n4 5 6\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("3 values where the earlier lines have 4"), "{msg}");
    assert_eq!(pos, Position::Line(3));
}

#[test]
fn xyz_whitespace_without_header() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        &d,
        "a.xyz",
        "# exported by someone\n1 2 3\n\t4   5 6\n# comment\n7 8 9e-1\n",
    );
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(
        s.cloud.positions,
        vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 0.9]]
    );
    // 4 columns: intensity, normalised by the data range when outside 0..1.
    let p = file(&d, "i.txt", "0 0 0 10\n1 1 1 20\n2 2 2 30\n");
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.intensity.unwrap(), vec![0.0, 0.5, 1.0]);
    // 7 columns: x y z i r g b; 5 columns: the rest are extras.
    let p = file(&d, "c.txt", "0 0 0 0.25 10 20 30\n");
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.intensity.unwrap(), vec![0.25]);
    assert_eq!(s.cloud.rgb.unwrap(), vec![[10, 20, 30]]);
    let p = file(&d, "e.txt", "0 0 0 5 6\n1 1 1 7 8\n");
    let s = read(&p, &keep()).unwrap();
    assert_eq!(s.cloud.extra("column_4").unwrap(), &[5.0, 7.0]);
    assert_eq!(s.cloud.extra("column_5").unwrap(), &[6.0, 8.0]);
    assert!(read(&p, &ReadOptions::default()).unwrap().cloud.extras.is_empty());
}

#[test]
fn csv_with_header_and_extras() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        &d,
        "a.csv",
        "Y,X,Z,label,Intensity,red,green,blue,scan_id\n2,1,3,4,0.5,1,2,3,7\n20, 10 ,30,40,1,4,5,6,8\n",
    );
    assert_eq!(Format::detect(&p).unwrap(), Format::Xyz);
    let s = read(&p, &keep()).unwrap();
    assert_eq!(s.cloud.positions, vec![[1.0, 2.0, 3.0], [10.0, 20.0, 30.0]]);
    assert_eq!(s.cloud.extra("label").unwrap(), &[4.0, 40.0]);
    assert_eq!(s.cloud.intensity.as_ref().unwrap(), &vec![0.5, 1.0]);
    assert_eq!(s.cloud.rgb.as_ref().unwrap(), &vec![[1, 2, 3], [4, 5, 6]]);
    assert_eq!(s.cloud.scan_id.as_ref().unwrap(), &vec![7, 8]);
    assert_eq!(s.meta.header["header_line"], true);
    // CloudCompare style header, semicolons.
    let p = file(&d, "cc.txt", "//X;Y;Z;R;G;B\n1;2;3;9;8;7\n");
    let s = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(s.cloud.positions, vec![[1.0, 2.0, 3.0]]);
    assert_eq!(s.cloud.rgb.unwrap(), vec![[9, 8, 7]]);
}

#[test]
fn text_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let p = file(&d, "nan.xyz", "1 2 3\n4 NaN 6\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("point 1") && msg.contains("non-finite"), "{msg}");
    assert_eq!(pos, Position::Line(2));
    let p = file(&d, "inf.pts", "1\n1 inf 3 0\n");
    let (_, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert_eq!(pos, Position::Line(2));
    let p = file(&d, "short.csv", "x,y,z\n1,2,3\n4,5\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("2 value(s) where 3"), "{msg}");
    assert_eq!(pos, Position::Line(3));
    let p = file(&d, "word.txt", "1 2 3\n1 two 3\n");
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("`two` is not a number"), "{msg}");
    assert_eq!(pos, Position::Line(2));
    let p = file(&d, "noz.csv", "x,y,w\n1,2,3\n");
    let (msg, _) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("no `z` column"), "{msg}");
    let p = file(&d, "empty.txt", "");
    let (msg, _) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("empty"), "{msg}");
    let p = file(&d, "blank.txt", "\n\n  \n");
    let (msg, _) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("no points"), "{msg}");
    let p = d.path().join("bin.xyz");
    std::fs::write(&p, [0xffu8, 0xfe, 0x00, 0x01, b'\n']).unwrap();
    let (msg, pos) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("not a text file"), "{msg}");
    assert_eq!(pos, Position::Line(1));
    let p = file(&d, "weird.obj", "1 2 3\n");
    let (msg, _) = err(read(&p, &ReadOptions::default()).unwrap_err());
    assert!(msg.contains("--format"), "{msg}");
    // ...and forcing the format reads it.
    let o = ReadOptions {
        format: Some(Format::Xyz),
        ..Default::default()
    };
    assert_eq!(read(&p, &o).unwrap().cloud.len(), 1);
}
