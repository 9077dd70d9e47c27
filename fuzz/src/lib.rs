//! Shared harness of the fuzz targets: the readers take paths, so each input is written to a file
//! in a per-process temporary directory (on tmpfs when /dev/shm exists) and read back through the
//! public API, exactly as `wellbim` reads a scan.

use std::path::PathBuf;
use std::sync::OnceLock;
use wellbim::io::{read, Format, ReadOptions};

fn dir() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let shm = std::path::Path::new("/dev/shm");
        if shm.is_dir() {
            tempfile::tempdir_in(shm).expect("temp dir")
        } else {
            tempfile::tempdir().expect("temp dir")
        }
    })
}

/// Writes `data` to `input.<ext>` in the temporary directory.
pub fn file(data: &[u8], ext: &str) -> PathBuf {
    let p = dir().path().join(format!("input.{ext}"));
    std::fs::write(&p, data).expect("write fuzz input");
    p
}

/// Reads `data` as a file of `format` (forced, and also detected when `detect`), and checks the
/// reader's promises on success: finite positions, every column as long as the cloud.
pub fn read_bytes(data: &[u8], ext: &str, format: Format, detect: bool) {
    let p = file(data, ext);
    let forced = ReadOptions {
        format: Some(format),
        keep_extras: true,
        max_points: None,
    };
    check(read(&p, &forced));
    if detect {
        check(read(&p, &ReadOptions::default()));
    }
}

fn check(r: wellbim::Result<wellbim::io::Scan>) {
    let Ok(scan) = r else { return };
    let c = &scan.cloud;
    let n = c.len();
    assert_eq!(scan.meta.points, n);
    assert!(c.positions.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(c.intensity.as_ref().is_none_or(|v| v.len() == n));
    assert!(c.intensity.as_ref().is_none_or(|v| v.iter().all(|x| (0.0..=1.0).contains(x))));
    assert!(c.rgb.as_ref().is_none_or(|v| v.len() == n));
    assert!(c.scan_id.as_ref().is_none_or(|v| v.len() == n));
    assert!(c.extras.iter().all(|a| a.values.len() == n));
    let _ = c.bounds();
}
