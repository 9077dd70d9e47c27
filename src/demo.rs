//! `wellbim demo`: the main job on built-in sample scans, end to end, with a report against the
//! ground truth. Everything goes into one output directory (default `demo-out/`).

use crate::db::ImportReport;
use crate::error::{Error, Result};
use crate::eval::{self, cables::CableMetrics, Metrics};
use crate::export::ExportStats;
use crate::io::{self, Format, ReadOptions};
use crate::pipeline::{self, types::Reconstruction, ReconstructOptions};
use crate::progress::Progress;
use crate::sample::truth::Truth;
use crate::sample::{self, SampleOptions};
use crate::types::WellKind;
use serde::Serialize;
use std::collections::BTreeMap;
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
    /// Wells in the demo street network (0 to skip the network part).
    pub network_wells: usize,
    /// Points per network well scan.
    pub network_points: usize,
}

/// Points per network well scan in the demo: a low-resolution terrestrial scan (a station of a
/// tripod scanner at its usual settings gives several million). At the 60k points of the single
/// sample scans most cables are seen on a few points per 25 cm near their walls, too few to find
/// their duct entries (docs/algorithms/cables.md).
pub const NETWORK_POINTS: usize = 1_000_000;

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions {
            out: PathBuf::from("demo-out"),
            seed: 1,
            points: 60_000,
            network_wells: 4,
            network_points: NETWORK_POINTS,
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

/// The street-network part: scans imported into a GeoPackage, then exported.
#[derive(Debug, Serialize)]
pub struct DemoNetwork {
    pub db: PathBuf,
    pub wells: usize,
    pub imported: Vec<ImportReport>,
    /// Wells whose scan could not be imported, with the reason.
    pub failed: Vec<(String, String)>,
    /// Points per well scan.
    pub points: usize,
    /// The links and runs found, against the truth.
    pub score: crate::eval::network::NetworkScore,
    /// Each export with its statistics, or why it could not be written.
    pub exports: Vec<(PathBuf, std::result::Result<ExportStats, String>)>,
}

#[derive(Debug, Serialize)]
pub struct DemoReport {
    pub out: PathBuf,
    pub scans: Vec<DemoScan>,
    pub network: Option<DemoNetwork>,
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
    drop(stage);
    let network = if opts.network_wells >= 2 {
        Some(network(opts, progress)?)
    } else {
        None
    };
    Ok(DemoReport {
        out: opts.out.clone(),
        scans,
        network,
    })
}

/// Generates a street network, imports every well (reconstructed from its scan, georeferenced by
/// its control points) into `out/city.gpkg`, and exports the database to IFC, CityGML and glTF.
fn network(opts: &DemoOptions, progress: &Progress) -> Result<DemoNetwork> {
    use crate::db::{Database, Georef, Selection, WellInput};
    use crate::export::{citygml, gltf, ifc};
    use crate::georef::{fit_control_points, Crs, FitOptions};
    use crate::sample::network::{generate_network, write_network, NetworkOptions};
    use rayon::prelude::*;

    let dir = opts.out.join("network");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let no = NetworkOptions {
        wells: opts.network_wells,
        seed: opts.seed,
        sample: SampleOptions {
            points: opts.network_points,
            ..NetworkOptions::default().sample
        },
        ..Default::default()
    };
    let net = generate_network(&no)?;
    write_network(&dir, &net, Format::Ply)?;
    let crs = Crs::from_epsg(no.epsg)?;
    let stage = progress.stage("network", net.wells.len() as u64);
    // per well: its import input and its pipeline port → true port map
    type Prepared = Result<(WellInput, BTreeMap<String, String>)>;
    let prepared: Vec<(String, Prepared)> = net
        .wells
        .par_iter()
        .map(|w| {
            let scan = dir.join(format!("{}.ply", w.id));
            let r = (|| {
                let rec =
                    pipeline::reconstruct_file(&scan, &ReconstructOptions::default(), &Progress::hidden())?;
                let fit = fit_control_points(&w.control_points, &FitOptions::default())?;
                let ports = crate::eval::network::match_ports(&w.id, &rec, &w.sample.truth);
                let input = WellInput {
                    id: w.id.clone(),
                    reconstruction: rec,
                    crs: crs.clone(),
                    georef: Georef {
                        method: "control-points".into(),
                        transform: fit.transform,
                        rms: Some(fit.rms),
                        residuals: fit.residuals,
                    },
                    surveyed: crate::db::today(),
                    source_file: scan.display().to_string(),
                    attrs: Default::default(),
                    params: serde_json::json!({"pipeline": "default", "demo": true}),
                };
                Ok((input, ports))
            })();
            stage.inc(1);
            (w.id.clone(), r)
        })
        .collect();
    drop(stage);
    let db_path = opts.out.join("city.gpkg");
    // A fresh database each run, so the demo's numbers are its own.
    for ext in ["", "-wal", "-shm"] {
        let p = PathBuf::from(format!("{}{ext}", db_path.display()));
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    let mut db = Database::open(&db_path)?;
    let mut inputs = Vec::new();
    let mut failed = Vec::new();
    let mut ports = BTreeMap::new();
    for (id, r) in prepared {
        match r {
            Ok((i, p)) => {
                inputs.push(i);
                ports.extend(p);
            }
            Err(e) => failed.push((id, e.to_string())),
        }
    }
    let imported = db.import_batch(&inputs)?;
    let assets = db.load_assets(&Selection::default())?;
    let mut exports = Vec::new();
    if !assets.wells.is_empty() {
        let p = opts.out.join("city.ifc");
        let r = ifc::write(&p, &assets, &ifc::IfcOptions::default());
        exports.push((p, r.map_err(|e| e.to_string())));
        let p = opts.out.join("city.gml");
        let r = citygml::write(&p, &assets, &citygml::CityGmlOptions::default());
        exports.push((p, r.map_err(|e| e.to_string())));
        let p = opts.out.join("city.glb");
        let r = gltf::write(&p, &assets, &gltf::GltfOptions::default());
        exports.push((p, r.map_err(|e| e.to_string())));
    }
    Ok(DemoNetwork {
        db: db_path,
        wells: net.wells.len(),
        imported,
        failed,
        points: opts.network_points,
        score: crate::eval::network::score_network(&net.truth, &assets, &ports),
        exports,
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
        s.push_str(&format!(
            "  {} of {} scans miss a target:\n",
            missing.len(),
            r.scans.len()
        ));
        for d in missing {
            s.push_str(&format!("    {}: {}\n", d.name, d.misses.join("; ")));
        }
    }
    if let Some(n) = &r.network {
        s.push_str(&format!(
            "\nStreet network of {} wells ({} points per scan) → {}:\n  imported {} wells ({} cables, {} ports); {} failed\n",
            n.wells,
            n.points,
            rel(&n.db, &r.out),
            n.imported.len(),
            n.imported.iter().map(|i| i.cables).sum::<usize>(),
            n.imported.iter().map(|i| i.ports).sum::<usize>(),
            n.failed.len()
        ));
        for (id, e) in &n.failed {
            s.push_str(&format!("    {id}: {e}\n"));
        }
        let sc = &n.score;
        s.push_str(&format!(
            "  links found {}: {} true, {} false; {} of {} true links found\n",
            sc.found_links,
            sc.correct_links,
            sc.false_links.len(),
            sc.correct_links,
            sc.true_links
        ));
        s.push_str(&format!(
            "  cable runs found {}: {} as in the truth, {} a part of a true run ({} true runs)\n",
            sc.found_runs,
            sc.correct_runs,
            sc.partial_runs - sc.correct_runs,
            sc.true_runs
        ));
        for (p, st) in &n.exports {
            match st {
                Ok(st) => s.push_str(&format!(
                    "  exported {:<8} {} ({} wells, {} cables, {} ports)\n",
                    st.format,
                    rel(p, &r.out),
                    st.wells,
                    st.cables,
                    st.ports
                )),
                Err(e) => s.push_str(&format!("  export {} failed: {e}\n", rel(p, &r.out))),
            }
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
