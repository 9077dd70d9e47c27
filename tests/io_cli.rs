//! `wellbim info` through the binary: summaries, JSON, and one clear stderr line with exit code 2
//! for every kind of bad input.

use std::path::Path;
use std::process::Command;
use wellbim::io::{write_e57, write_ply, Pose};
use wellbim::PointCloud;

fn wellbim(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_wellbim"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn grid() -> PointCloud {
    let mut pts = Vec::new();
    for i in 0..100 {
        for j in 0..100 {
            pts.push([i as f64 * 0.005, j as f64 * 0.005, 0.0]);
        }
    }
    let mut c = PointCloud::from_positions(pts);
    c.intensity = Some(vec![0.5; c.len()]);
    c
}

#[test]
fn info_human_and_json() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("g.ply");
    write_ply(&p, &grid()).unwrap();
    let (code, out, err) = wellbim(&["info".as_ref(), p.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("points      10000"), "{out}");
    assert!(out.contains("attributes  x y z intensity"), "{out}");
    assert!(out.contains("median spacing 5.00 mm"), "{out}");
    let (code, out, _) = wellbim(&["info".as_ref(), p.as_os_str(), "--json".as_ref()]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "ply");
    assert_eq!(v["points"], 10000);
    assert_eq!(v["bounds"]["max"][0], 0.495);
    let d5 = v["density"]["median_spacing"].as_f64().unwrap();
    assert!((d5 - 0.005).abs() < 1e-9);
    let ppm = v["density"]["points_per_m2"].as_f64().unwrap();
    assert!((ppm - 40_000.0).abs() < 4_000.0, "{ppm}");

    let e = d.path().join("s.e57");
    write_e57(
        &e,
        &[(grid(), Some(Pose::yaw(0.3, [1.0, 2.0, 0.0]))), (grid(), None)],
    )
    .unwrap();
    let (code, out, err) = wellbim(&["info".as_ref(), e.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("scans       2"), "{out}");
    assert!(out.contains("points      20000"), "{out}");
}

fn bad(path: &Path, extra: &[&str], expect: &str) {
    let mut args: Vec<&std::ffi::OsStr> = vec!["info".as_ref(), path.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let (code, out, err) = wellbim(&args);
    assert_eq!(code, 2, "{path:?}: stdout {out} stderr {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one line on stderr: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(
        lines[0].contains(&*path.file_name().unwrap().to_string_lossy()),
        "{err}"
    );
    assert!(lines[0].contains(expect), "expected `{expect}` in {err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn info_bad_input_exits_2_with_one_line() {
    let d = tempfile::tempdir().unwrap();
    let w = |name: &str, bytes: &[u8]| {
        let p = d.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    bad(&w("empty.ply", b""), &[], "empty file");
    bad(&w("magic.las", b"NOTLAS at all, but long enough"), &[], "magic");
    bad(&w("trunc.ply", b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n"), &[], "at line 8");
    bad(
        &w(
            "noxyz.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n",
        ),
        &[],
        "no x/y/z",
    );
    bad(&w("nan.xyz", b"1 2 3\n1 2 nan\n"), &[], "point 1");
    bad(&w("lie.pts", b"99\n1 2 3\n"), &[], "99");
    bad(&d.path().join("missing.ply"), &[], "No such file");
    let sub = d.path().join("adir.ply");
    std::fs::create_dir(&sub).unwrap();
    bad(&sub, &[], "directory");
    bad(&w("forced.dat", b"1 2 3\n"), &["--format", "ply"], "magic");
    let mut e57 = e57::E57Writer::from_file(
        d.path().join("none.e57"),
        "{00000000-0000-4000-8000-000000000001}",
    )
    .unwrap();
    e57.finalize().unwrap();
    drop(e57);
    bad(&d.path().join("none.e57"), &[], "no scans");
    // An unknown --format is a usage error (exit 2 too).
    let (code, _, err) = wellbim(&[
        "info".as_ref(),
        "x.ply".as_ref(),
        "--format".as_ref(),
        "obj".as_ref(),
    ]);
    assert_eq!(code, 2, "{err}");
}
