//! Every input the fuzzers (fuzz/, see fuzz/README.md) found to crash, hang or exhaust memory in a
//! reader, kept as a file in tests/fuzz_crashers/ and read again here: each must give a clean
//! `wellbim::Error` (or a valid cloud), never a panic, quickly and without a huge allocation.
//!
//! The files are real inputs (the fuzz targets' prefixes applied), named by what they exercise:
//! `*.ply`, `*.pts`, `*.csv`/`*.xyz`, `*.las`, `*.laz`, `*.e57` go through `wellbim::io::read` (format
//! forced by the extension, and detected); `*.control.csv` through the control-point reader and
//! fit; `*.reconstruction.json` through the reconstruction reader.

use std::path::{Path, PathBuf};
use std::time::Duration;
use wellbim::georef::{fit_control_points, read_control_points, FitOptions};
use wellbim::io::{read, read_reconstruction, Format, ReadOptions};

fn crashers() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_crashers");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e != "md"))
        .collect();
    v.sort();
    v
}

/// Reads one crasher the way its fuzz target did. `Ok(true)` when the input was accepted.
fn replay(p: &Path) -> wellbim::Result<bool> {
    let name = p.file_name().unwrap().to_string_lossy().to_string();
    if name.ends_with(".control.csv") {
        let cps = read_control_points(p)?;
        for with_scale in [false, true] {
            let opts = FitOptions {
                with_scale,
                max_rms: f64::INFINITY,
                ..Default::default()
            };
            if let Ok(fit) = fit_control_points(&cps, &opts) {
                assert!(fit.rms.is_finite() || fit.rms.is_nan(), "{name}");
            }
        }
        return Ok(true);
    }
    if name.ends_with(".reconstruction.json") {
        read_reconstruction(p)?;
        return Ok(true);
    }
    let format = Format::from_extension(p).unwrap_or_else(|| panic!("{name}: unknown extension"));
    let forced = ReadOptions {
        format: Some(format),
        keep_extras: true,
        max_points: None,
    };
    let detected = read(p, &ReadOptions::default());
    let scan = read(p, &forced)?;
    let _ = detected;
    let c = &scan.cloud;
    assert!(c.positions.iter().flatten().all(|v| v.is_finite()), "{name}");
    assert!(c.intensity.as_ref().is_none_or(|v| v.len() == c.len()), "{name}");
    assert!(c.rgb.as_ref().is_none_or(|v| v.len() == c.len()), "{name}");
    assert!(c.extras.iter().all(|a| a.values.len() == c.len()), "{name}");
    Ok(true)
}

#[test]
fn every_fuzz_crasher_gives_a_clean_error() {
    let files = crashers();
    assert!(!files.is_empty(), "no crashers in tests/fuzz_crashers");
    let mut failures = Vec::new();
    for p in &files {
        let q = p.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let r = std::panic::catch_unwind(|| replay(&q).map_err(|e| e.to_string()));
            let _ = tx.send(r);
        });
        // A generous bound: these are small files that once hung a reader.
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(Ok(Ok(_))) => println!("{name}: accepted"),
            Ok(Ok(Err(msg))) => {
                println!("{name}: {msg}");
                if !msg.contains(&name) && !msg.contains("stage") {
                    failures.push(format!("{name}: the error does not name the file: {msg}"));
                }
            }
            Ok(Err(_)) => failures.push(format!("{name}: panicked")),
            Err(_) => failures.push(format!("{name}: still running after 60 s (hang)")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
