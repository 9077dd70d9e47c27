//! Evaluation of every scan with ground truth in a directory (`wellbim eval DIR`).

use super::{evaluate, observed_shares, CableSummary, Metrics};
use crate::error::{Error, Result};
use crate::pipeline::{reconstruct_file_detailed, ReconstructOptions};
use crate::progress::Progress;
use crate::sample::truth::Truth;
use std::path::{Path, PathBuf};

const SCAN_EXTENSIONS: [&str; 8] = ["ply", "las", "laz", "e57", "pts", "xyz", "txt", "csv"];

/// Pairs of (scan, truth file) in `dir`: every `NAME.truth.json` with a scan `NAME.<ext>` next to it,
/// sorted by name.
pub fn find_pairs(dir: &Path) -> Result<Vec<(PathBuf, PathBuf)>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut pairs = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().to_string();
        let Some(stem) = name.strip_suffix(".truth.json") else {
            continue;
        };
        if let Some(scan) = SCAN_EXTENSIONS
            .iter()
            .map(|ext| dir.join(format!("{stem}.{ext}")))
            .find(|p| p.is_file())
        {
            pairs.push((scan, entry.path()));
        }
    }
    pairs.sort();
    Ok(pairs)
}

/// Reads a truth file.
pub fn read_truth(path: &Path) -> Result<Truth> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| {
        Error::format(
            Some(path.to_path_buf()),
            crate::error::Position::Line(e.line() as u64),
            format!("not a wellbim truth file: {e}"),
        )
    })
}

/// Reconstructs and evaluates every scan with truth in `dir`; with `opts.run_cables`, the cables
/// too ([`Metrics::cables`], with the observed ceiling when the scan has sample labels).
pub fn evaluate_dir(dir: &Path, opts: &ReconstructOptions, progress: &Progress) -> Result<Vec<Metrics>> {
    let pairs = find_pairs(dir)?;
    if pairs.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: no NAME.truth.json with a scan NAME.ply/.las/.laz/.e57/.pts/.xyz next to it",
            dir.display()
        )));
    }
    let bar = progress.stage("eval", pairs.len() as u64);
    let mut rows = Vec::with_capacity(pairs.len());
    for (scan, truth_path) in pairs {
        let truth = read_truth(&truth_path)?;
        let d = reconstruct_file_detailed(&scan, opts, &Progress::hidden())?;
        let name = scan
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let mut m = evaluate(&name, &d.reconstruction, &truth);
        if opts.run_cables {
            let observed = observed_shares(&d.cleaned, d.origin, &truth.cables);
            m.cables = Some(CableSummary::new(
                &d.reconstruction.cables,
                &truth.cables,
                observed,
            ));
        }
        rows.push(m);
        bar.inc(1);
    }
    Ok(rows)
}
