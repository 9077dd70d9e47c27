//! `wellbim demo`: the main job on built-in sample scans, end to end, with a report against the
//! ground truth. Everything goes into one output directory (default `demo-out/`).

use crate::error::{Error, Result};
use crate::eval::{self, cables::CableMetrics, Metrics};
use crate::io::{self, Format, ReadOptions};
use crate::pipeline::{self, types::Reconstruction, ReconstructOptions};
use crate::sample::truth::Truth;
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
    /// The reconstruction JSON written next to the scan.
    pub reconstruction: PathBuf,
    /// Chamber accuracy against the truth.
    pub chamber: Metrics,
    /// Cable accuracy against the truth.
    pub cables: CableMetrics,
    /// Issue targets this scan misses (empty when all are met).
    pub misses: Vec<String>,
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
        let name = sample::sample_name(&so);
        let rec = pipeline::reconstruct_file(&scan, &ReconstructOptions::default(), &Progress::hidden())?;
        let reconstruction = samples_dir.join(format!("{name}.reconstruction.json"));
        write_json(&reconstruction, &rec)?;
        let (chamber, cables, misses) = score(&name, &rec, &s.truth);
        scans.push(DemoScan {
            name,
            kind,
            scan,
            truth,
            info,
            reconstruction,
            chamber,
            cables,
            misses,
        });
        stage.inc(1);
    }
    Ok(DemoReport {
        out: opts.out.clone(),
        scans,
    })
}

/// Chamber and cable metrics of a reconstruction against its truth, and the targets it misses.
fn score(name: &str, rec: &Reconstruction, truth: &Truth) -> (Metrics, CableMetrics, Vec<String>) {
    let m = eval::evaluate(name, rec, truth);
    let c = eval::cables::cable_metrics(&rec.cables, &truth.cables);
    let mut misses = m.failures(&eval::Targets::default());
    if c.found_count != c.true_count {
        misses.push(format!("cables found {} of {}", c.found_count, c.true_count));
    }
    (m, c, misses)
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::io::atomic::write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)
            .map_err(|e| Error::Internal(format!("JSON encoding of {}: {e}", path.display())))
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
    s.push_str("\nReconstruction against the ground truth:\n");
    s.push_str(&format!(
        "  {:<14} {:<22} {:>7} {:>10} {:>9} {:>13}\n",
        "scan", "kind (truth)", "IoU", "Hausdorff", "height", "cables"
    ));
    for d in &r.scans {
        let m = &d.chamber;
        s.push_str(&format!(
            "  {:<14} {:<22} {:>7.4} {:>8.1}cm {:>7.1}mm {:>6} of {:<3}\n",
            d.name,
            format!("{} ({})", m.kind, m.kind_truth),
            m.iou,
            m.hausdorff * 100.0,
            m.height_error * 1000.0,
            d.cables.found_count,
            d.cables.true_count
        ));
    }
    let missing: Vec<&DemoScan> = r.scans.iter().filter(|d| !d.misses.is_empty()).collect();
    if missing.is_empty() {
        s.push_str("  every scan meets the accuracy targets\n");
    } else {
        s.push_str(&format!("  {} of {} scans miss a target:\n", missing.len(), r.scans.len()));
        for d in missing {
            s.push_str(&format!("    {}: {}\n", d.name, d.misses.join("; ")));
        }
    }
    s
}

fn rel(p: &Path, base: &Path) -> String {
    p.strip_prefix(base.parent().unwrap_or(Path::new("")))
        .unwrap_or(p)
        .display()
        .to_string()
}
