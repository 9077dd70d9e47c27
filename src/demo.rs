//! `wellbim demo`: the main job on built-in sample scans, end to end, with a report against the
//! ground truth. Everything goes into one output directory (default `demo-out/`).

use crate::error::{Error, Result};
use crate::io::{self, Format, ReadOptions};
use crate::progress::Progress;
use crate::sample::{self, SampleOptions};
use crate::types::WellKind;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What the demo does.
#[derive(Debug, Clone)]
pub struct DemoOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Seed of the sample scans.
    pub seed: u64,
    /// Points per sample scan.
    pub points: usize,
}

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions {
            out: PathBuf::from("demo-out"),
            seed: 1,
            points: 60_000,
        }
    }
}

/// One generated sample scan and what `info` says of it.
#[derive(Debug, Serialize)]
pub struct DemoScan {
    pub name: String,
    pub kind: WellKind,
    pub scan: PathBuf,
    pub truth: PathBuf,
    pub info: io::Info,
}

#[derive(Debug, Serialize)]
pub struct DemoReport {
    pub out: PathBuf,
    pub scans: Vec<DemoScan>,
}

/// Runs the demo: writes the samples into `out/samples/` and reads each back.
pub fn run(opts: &DemoOptions, progress: &Progress) -> Result<DemoReport> {
    let samples_dir = opts.out.join("samples");
    std::fs::create_dir_all(&samples_dir).map_err(|e| Error::io(&samples_dir, e))?;
    let stage = progress.stage("samples", WellKind::SAMPLE_KINDS.len() as u64);
    let mut scans = Vec::new();
    for kind in WellKind::SAMPLE_KINDS {
        let so = SampleOptions {
            kind,
            seed: opts.seed,
            points: opts.points,
            ..Default::default()
        };
        let s = sample::generate(&so)?;
        let files = sample::write_sample(&samples_dir, &s, Format::Ply)?;
        let scan = pick(&files, "ply")?;
        let truth = pick(&files, "json")?;
        let info = io::info(&scan, &ReadOptions::default())?;
        scans.push(DemoScan {
            name: sample::sample_name(&so),
            kind,
            scan,
            truth,
            info,
        });
        stage.inc(1);
    }
    Ok(DemoReport {
        out: opts.out.clone(),
        scans,
    })
}

fn pick(files: &[PathBuf], ext: &str) -> Result<PathBuf> {
    files
        .iter()
        .find(|p| p.extension().and_then(|e| e.to_str()) == Some(ext))
        .cloned()
        .ok_or_else(|| Error::Internal(format!("sample writer wrote no .{ext} file")))
}

/// The human summary of a demo run.
pub fn summary(r: &DemoReport) -> String {
    let mut s = format!(
        "wellbim demo → {}\n\nSample scans (synthetic, with ground truth):\n",
        r.out.display()
    );
    for d in &r.scans {
        let size = d.info.bounds.map(|b| b.size()).unwrap_or([0.0; 3]);
        s.push_str(&format!(
            "  {:<14} {:>7} points  {:.2} x {:.2} x {:.2} m  {}\n",
            d.name,
            d.info.points,
            size[0],
            size[1],
            size[2],
            rel(&d.scan, &r.out)
        ));
    }
    s
}

fn rel(p: &Path, base: &Path) -> String {
    p.strip_prefix(base.parent().unwrap_or(Path::new("")))
        .unwrap_or(p)
        .display()
        .to_string()
}
