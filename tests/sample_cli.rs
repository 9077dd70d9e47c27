//! `wellbim sample` through the binary.

use std::process::Command;
use wellbim::io::{read, ReadOptions};
use wellbim::sample::Truth;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wellbim"))
}

#[test]
fn sample_writes_scan_and_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args([
            "sample", "--kind", "tee", "--seed", "3", "--points", "20000", "-o",
        ])
        .arg(dir.path())
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["samples"][0];
    assert_eq!(s["name"], "tee-s3");
    let files: Vec<String> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    assert_eq!(files.len(), 2);
    assert!(files[0].ends_with("tee-s3.ply") && files[1].ends_with("tee-s3.truth.json"));
    let truth: Truth = serde_json::from_slice(&std::fs::read(&files[1]).unwrap()).unwrap();
    let scan = read(
        std::path::Path::new(&files[0]),
        &ReadOptions {
            keep_extras: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(scan.cloud.len(), truth.points);
    assert_eq!(s["points"].as_u64().unwrap() as usize, truth.points);
    let labels = scan.cloud.extra("label").expect("label kept");
    let floor = labels.iter().filter(|&&l| l == 0.0).count();
    assert_eq!(floor, truth.label_counts[0]);
    assert!(scan.cloud.extra("instance").is_some());
    // The same command again gives the same bytes.
    let first = std::fs::read(&files[0]).unwrap();
    let again = bin()
        .args([
            "sample", "--kind", "tee", "--seed", "3", "--points", "20000", "-q", "-o",
        ])
        .arg(dir.path())
        .status()
        .unwrap();
    assert!(again.success());
    assert_eq!(std::fs::read(&files[0]).unwrap(), first);
}

#[test]
fn sample_all_and_human_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["sample", "--all", "--points", "3000", "--clean", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for k in ["straight-s1", "corner-s1", "tee-s1", "cross-s1"] {
        assert!(text.contains(k), "{text}");
        assert!(dir.path().join(format!("{k}.ply")).is_file());
        assert!(dir.path().join(format!("{k}.truth.json")).is_file());
    }
}

#[test]
fn sample_bad_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["--kind".into(), "irregular".into()],
        vec!["--kind".into(), "tee".into(), "--stations".into(), "3".into()],
        vec!["--kind".into(), "tee".into(), "--noise".into(), "-1".into()],
        vec!["--kind".into(), "tee".into(), "--without".into(), "fog".into()],
        vec!["--kind".into(), "tee".into(), "--format".into(), "doc".into()],
        vec![],
    ];
    for extra in cases {
        let out = bin()
            .arg("sample")
            .args(&extra)
            .arg("-o")
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stderr.is_empty());
    }
    let out = bin()
        .args(["sample", "--kind", "tee", "--points", "1000", "-o"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not-a-dir"), "{err}");
}

#[test]
fn sample_las_and_e57_read_back_in_the_same_frame() {
    let dir = tempfile::tempdir().unwrap();
    for fmt in ["las", "e57"] {
        let st = bin()
            .args(["sample", "--kind", "corner", "--seed", "2", "--points", "8000"])
            .args(["--stations", "2", "-q", "--format", fmt, "-o"])
            .arg(dir.path())
            .status()
            .unwrap();
        assert!(st.success(), "{fmt}");
    }
    let truth: Truth =
        serde_json::from_slice(&std::fs::read(dir.path().join("corner-s2.truth.json")).unwrap()).unwrap();
    let ply_dir = tempfile::tempdir().unwrap();
    assert!(bin()
        .args(["sample", "--kind", "corner", "--seed", "2", "--points", "8000"])
        .args(["--stations", "2", "-q", "-o"])
        .arg(ply_dir.path())
        .status()
        .unwrap()
        .success());
    let ply = read(&ply_dir.path().join("corner-s2.ply"), &ReadOptions::default()).unwrap();
    for fmt in ["las", "e57"] {
        let scan = read(
            &dir.path().join(format!("corner-s2.{fmt}")),
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(scan.cloud.len(), truth.points, "{fmt}");
        // Same points in the same frame (E57 scans are stored per station with a pose).
        let mut worst: f64 = 0.0;
        for (a, b) in scan.cloud.positions.iter().zip(&ply.cloud.positions) {
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).abs());
            }
        }
        assert!(worst < 2e-4, "{fmt}: {worst}");
    }
}

/// `wellbim eval` scores the chamber and the cables against the sample's truth. At the density
/// of a low-resolution terrestrial scan (1M points; a station of a tripod scanner at its usual
/// settings gives several million) the straight well of seed 1 meets every issue-4 cable target, so `--check-cables` passes; `--no-cables`
/// leaves the cable table out.
#[test]
fn eval_scores_chamber_and_cables() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args([
            "sample", "--kind", "straight", "--seed", "1", "--points", "1000000", "-q", "-o",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = bin()
        .args(["--json", "eval", "--check", "--check-cables"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let row = &v[0];
    assert_eq!(row["name"], "straight-s1.ply");
    assert!(row["iou"].as_f64().unwrap() >= 0.99, "{row}");
    let c = &row["cables"];
    let f = |k: &str| c[k].as_f64().unwrap_or(f64::NAN);
    assert_eq!(c["true_count"], 5, "{c}");
    assert_eq!(c["found_count"], 5, "{c}");
    assert_eq!(c["covered"], 5, "{c}");
    assert!(f("min_coverage") >= 0.95, "{c}");
    assert!(f("median_error") <= 0.005, "{c}");
    assert!(f("max_radius_error") <= 0.005, "{c}");
    assert!(f("ghost_fraction") <= 0.05, "{c}");
    // the sample's labels give the observed share (here, two stations see ~all of every cable)
    assert!(f("mean_observed") >= 0.9, "{c}");
    assert_eq!(c["per_cable"].as_array().unwrap().len(), 5);
    // the human table has both parts; chamber only without the cables
    let out = bin().args(["eval"]).arg(dir.path()).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Cables:") && text.contains("all 1 scans meet the cable targets"),
        "{text}"
    );
    let out = bin()
        .args(["--json", "eval", "--no-cables"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v[0]["cables"].is_null(), "{}", v[0]);
}
