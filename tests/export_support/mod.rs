//! Shared helpers of the export tests: output directory and the independent validators.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh directory for one test's outputs (kept after the test for inspection).
pub fn out_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join("wellbim-export-tests").join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The validators' directory when `WELLBIM_VALIDATORS` is set.
pub fn validators() -> Option<PathBuf> {
    std::env::var_os("WELLBIM_VALIDATORS")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// Runs `$WELLBIM_VALIDATORS/validate FILE` and asserts zero errors and zero warnings. Prints a
/// clear notice and returns false when the validators are not configured.
pub fn validate(path: &Path) -> bool {
    let Some(dir) = validators() else {
        eprintln!(
            "SKIPPED: independent validation of {} (set WELLBIM_VALIDATORS=/path/to/shared/validators to run it)",
            path.display()
        );
        return false;
    };
    let out = Command::new(dir.join("validate"))
        .arg(path)
        .output()
        .expect("cannot run the validate script");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "validator failed on {}:\n{text}",
        path.display()
    );
    if path.extension().is_some_and(|e| e == "gpkg") {
        // the GeoPackage checker ends with "RESULT: valid" and prints GDAL's warnings as they come.
        // The one warning let through: Debian's GDAL 3.6 ogrinfo says a GeoPackage 1.4 file "may
        // only be partially supported" (it predates 1.4); the 1.4-aware validate_gpkg.py (GDAL
        // 3.13) in the same run checks the file against 1.4, whose rtree triggers it has.
        assert!(
            text.contains("RESULT: valid"),
            "GeoPackage not valid: {}:\n{text}",
            path.display()
        );
        let warnings: Vec<&str> = text
            .lines()
            .filter(|l| l.contains("Warning") || l.contains("WARN") || l.contains("ERROR"))
            .filter(|l| !(l.contains("user_version=0x000028A0") && l.contains("partially supported")))
            .collect();
        assert!(
            warnings.is_empty(),
            "validator warnings on {}:\n{text}",
            path.display()
        );
        return true;
    }
    // every other format's checker ends with "N error(s), M warning(s)"
    let summaries: Vec<&str> = text.lines().filter(|l| l.contains("error(s)")).collect();
    assert!(
        !summaries.is_empty(),
        "no validator summary for {}:\n{text}",
        path.display()
    );
    for s in summaries {
        assert!(
            s.trim_start().starts_with("0 error(s), 0 warning(s)"),
            "validator reported problems on {}:\n{text}",
            path.display()
        );
    }
    if path.extension().is_some_and(|e| e == "gml") {
        assert!(
            text.contains("libxml2: VALID"),
            "libxml2 cross-check failed:\n{text}"
        );
    }
    eprintln!("validated {}: 0 errors, 0 warnings", path.display());
    true
}

/// The validators' python (for the IFC round-trip script), if installed.
pub fn validators_python() -> Option<PathBuf> {
    let home = std::env::var_os("WELLBIM_VALIDATORS_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/wellbim-validators")))?;
    let py = home.join("venv/bin/python");
    py.exists().then_some(py)
}
