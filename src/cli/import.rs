//! `wellbim import`: reconstruct scans (in parallel), georeference them and store them in the
//! asset database (one writer, one transaction per well).

use super::output::UsageError;
use super::Output;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wellbim::db::{Database, Georef, ImportAction, ImportReport, LinkOptions, WellInput};
use wellbim::georef::{fit_control_points, read_control_points, Crs, FitOptions, Transform};
use wellbim::pipeline::types::Reconstruction;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim import W-001.e57 --db city.gpkg --crs EPSG:4547 --control-points W-001.control.csv\n  \
    wellbim import scans/*.ply --db city.gpkg --crs EPSG:4547 --control-points scans/\n  \
    wellbim import W-007.las --db city.gpkg --crs EPSG:32650 --origin 500123.4,3400456.7,21.3 --yaw 37.5 --id W-007 --attr owner=telecom\n  \
    wellbim import W-001.reconstruction.json --db city.gpkg --crs EPSG:4547 --control-points W-001.control.csv\n\n\
    A SCAN ending in .json is a stored reconstruction (`wellbim reconstruct --json` output); any other file\n\
    is reconstructed first. --control-points takes one CSV per scan (id,x,y,z,E,N,H; in the order of the\n\
    scans) or a directory holding <scan stem>.control.csv. Re-importing an unchanged scan does nothing;\n\
    a changed scan for the same id replaces the well (the old one stays in the import history).")]
pub struct ImportArgs {
    /// Scans (E57/LAS/LAZ/PLY/PTS/XYZ) or reconstruction JSON files.
    #[arg(required = true)]
    pub scans: Vec<PathBuf>,
    /// The asset database (GeoPackage); created when missing.
    #[arg(long)]
    pub db: PathBuf,
    /// Projected CRS of the database, e.g. EPSG:4547.
    #[arg(long)]
    pub crs: String,
    /// Control-point CSV per scan (or one directory with <stem>.control.csv files).
    #[arg(long = "control-points", value_name = "FILE|DIR")]
    pub control_points: Vec<PathBuf>,
    /// Scanner position E,N,H (with --yaw), one per scan.
    #[arg(long, value_name = "E,N,H", allow_hyphen_values = true)]
    pub origin: Vec<String>,
    /// Scanner heading: degrees counter-clockwise from grid east to the scan's x axis, one per scan.
    #[arg(long, allow_hyphen_values = true)]
    pub yaw: Vec<f64>,
    /// Fit a 7-parameter Helmert transform (with scale) instead of a rigid one.
    #[arg(long)]
    pub with_scale: bool,
    /// Refuse a control-point fit whose RMS exceeds this (metres).
    #[arg(long, default_value_t = 0.05)]
    pub max_rms: f64,
    /// Well id (only with a single scan; default: the scan's file stem).
    #[arg(long)]
    pub id: Option<String>,
    /// User attribute key=value (repeatable).
    #[arg(long = "attr", value_name = "KEY=VALUE")]
    pub attrs: Vec<String>,
    /// Survey date YYYY-MM-DD (default: the scan file's modification date).
    #[arg(long)]
    pub surveyed: Option<String>,
    #[arg(long, value_name = "N", help = super::output::MAX_POINTS_HELP)]
    pub max_points: Option<u64>,
    #[arg(long, value_name = "SECS", allow_hyphen_values = true, help = super::output::TIME_LIMIT_HELP)]
    pub time_limit: Option<f64>,
    /// The chamber's wall thickness in metres, from drawings or a survey (a scan from inside cannot
    /// measure it), for every well of this import; also replaces the one in a reconstruction JSON.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub wall_thickness: Option<f64>,
    /// Longest duct between two linked ports (m).
    #[arg(long, default_value_t = LinkOptions::default().max_distance)]
    pub max_link_distance: f64,
}

#[derive(Debug, serde::Serialize)]
struct Failure {
    scan: String,
    error: String,
}

#[derive(Debug, serde::Serialize)]
struct Summary {
    db: String,
    crs: u32,
    wells: Vec<ImportReport>,
    georef_rms: BTreeMap<String, Option<f64>>,
    failed: Vec<Failure>,
}

struct Job {
    scan: PathBuf,
    id: String,
    georef: Georef,
    surveyed: String,
    sha256: String,
}

fn parse_triplet(s: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| UsageError(format!("--origin `{s}`: expected three numbers E,N,H")))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(UsageError(format!("--origin `{s}`: expected three numbers E,N,H")).into());
    }
    Ok([v[0], v[1], v[2]])
}

fn stem_id(p: &Path) -> String {
    let name = p
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let mut stem = match name.rsplit_once('.') {
        Some((a, _)) => a.to_string(),
        None => name,
    };
    for suffix in [".reconstruction", ".recon"] {
        if let Some(s) = stem.strip_suffix(suffix) {
            stem = s.to_string();
        }
    }
    stem
}

fn file_date(p: &Path) -> Option<String> {
    let m = std::fs::metadata(p).ok()?.modified().ok()?;
    let secs = m.duration_since(std::time::UNIX_EPOCH).ok()?.as_secs();
    Some(wellbim::db::date_from_unix(secs))
}

fn is_json(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// sha256 of the scan's content (for a reconstruction JSON: the source hash it records).
fn scan_sha256(p: &Path) -> wellbim::Result<String> {
    if is_json(p) {
        return Ok(read_reconstruction(p)?.source.sha256);
    }
    use sha2::{Digest, Sha256};
    use std::io::Read;
    let mut f = std::fs::File::open(p).map_err(|e| wellbim::Error::io(p, e))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| wellbim::Error::io(p, e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

fn read_reconstruction(p: &Path) -> wellbim::Result<Reconstruction> {
    wellbim::io::read_reconstruction(p)
}

/// The reconstruction of one scan: read a stored one (its wall thickness replaced by the one
/// given), or run the pipeline on the scan.
fn reconstruct(
    p: &Path,
    sha256: &str,
    opts: &wellbim::pipeline::ReconstructOptions,
    progress: &wellbim::Progress,
) -> wellbim::Result<Reconstruction> {
    if is_json(p) {
        let mut r = read_reconstruction(p)?;
        if opts.wall_thickness.is_some() {
            r.chamber.wall_thickness = opts.wall_thickness;
        }
        return Ok(r);
    }
    wellbim::pipeline::reconstruct_file_hashed(p, sha256, opts, progress)
}

pub fn run(args: ImportArgs, out: &Output) -> Result<()> {
    // 1. Everything that can be checked without the database, so bad input leaves it untouched.
    let crs = Crs::parse(&args.crs)?;
    let time_limit = super::output::time_limit(args.time_limit)?;
    if let Some(t) = args.wall_thickness {
        wellbim::pipeline::check_wall_thickness(t)?;
    }
    let n = args.scans.len();
    if args.id.is_some() && n != 1 {
        return Err(UsageError(format!("--id works with a single scan, {n} scans given")).into());
    }
    let mut attrs = BTreeMap::new();
    for a in &args.attrs {
        let (k, v) = a
            .split_once('=')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or_else(|| UsageError(format!("--attr `{a}`: expected KEY=VALUE")))?;
        attrs.insert(k.trim().to_string(), v.to_string());
    }
    if let Some(d) = &args.surveyed {
        let ok = d.len() == 10
            && d.as_bytes()[4] == b'-'
            && d.as_bytes()[7] == b'-'
            && d.chars().filter(|c| c.is_ascii_digit()).count() == 8;
        if !ok {
            return Err(UsageError(format!("--surveyed `{d}`: expected a date YYYY-MM-DD")).into());
        }
    }
    let have_cp = !args.control_points.is_empty();
    let have_pose = !args.origin.is_empty() || !args.yaw.is_empty();
    if have_cp == have_pose {
        return Err(UsageError(
            "georeference with either --control-points FILE.csv or --origin E,N,H --yaw DEG (exactly one of them)".into(),
        )
        .into());
    }
    let fit_opts = FitOptions {
        with_scale: args.with_scale,
        max_rms: args.max_rms,
        ..Default::default()
    };
    let mut jobs = Vec::with_capacity(n);
    for (i, scan) in args.scans.iter().enumerate() {
        if !scan.is_file() {
            return Err(wellbim::Error::io(
                scan,
                std::io::Error::new(std::io::ErrorKind::NotFound, "scan file not found"),
            )
            .into());
        }
        let id = args.id.clone().unwrap_or_else(|| stem_id(scan));
        let georef = if have_cp {
            let given = if args.control_points.len() == n {
                args.control_points[i].clone()
            } else if args.control_points.len() == 1 && args.control_points[0].is_dir() {
                args.control_points[0].clone()
            } else {
                return Err(UsageError(format!(
                    "{} --control-points given for {n} scans: give one CSV per scan or one directory",
                    args.control_points.len()
                ))
                .into());
            };
            let cp_path = if given.is_dir() {
                let stem = stem_id(scan);
                let cands = [
                    given.join(format!("{stem}.control.csv")),
                    given.join(format!("{stem}.csv")),
                ];
                cands.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
                    UsageError(format!(
                        "no control points for {} in {} (looked for {stem}.control.csv)",
                        scan.display(),
                        given.display()
                    ))
                })?
            } else {
                given
            };
            let cps = read_control_points(&cp_path)?;
            let fit = fit_control_points(&cps, &fit_opts).map_err(|e| match e {
                wellbim::Error::Invalid(m) => wellbim::Error::Invalid(format!("{}: {m}", cp_path.display())),
                other => other,
            })?;
            Georef {
                method: "control-points".into(),
                transform: fit.transform,
                rms: Some(fit.rms),
                residuals: fit.residuals,
            }
        } else {
            if args.origin.len() != n || args.yaw.len() != n {
                return Err(UsageError(format!(
                    "--origin and --yaw must be given once per scan ({n} scans, {} origins, {} yaws)",
                    args.origin.len(),
                    args.yaw.len()
                ))
                .into());
            }
            let o = parse_triplet(&args.origin[i])?;
            if !args.yaw[i].is_finite() {
                return Err(UsageError("--yaw must be a finite number of degrees".into()).into());
            }
            Georef {
                method: "origin-yaw".into(),
                transform: Transform::from_origin_yaw(o, args.yaw[i]),
                rms: None,
                residuals: Vec::new(),
            }
        };
        let surveyed = args
            .surveyed
            .clone()
            .or_else(|| file_date(scan))
            .unwrap_or_else(wellbim::db::today);
        jobs.push(Job {
            scan: scan.clone(),
            id,
            georef,
            surveyed,
            sha256: String::new(),
        });
    }
    {
        let mut seen = std::collections::HashSet::new();
        for j in &jobs {
            if !seen.insert(j.id.clone()) {
                return Err(UsageError(format!("two scans map to the same well id `{}`", j.id)).into());
            }
        }
    }
    // Fingerprints of all scans, in parallel (reconstruction below reuses them).
    let hashes: Vec<wellbim::Result<String>> = jobs.par_iter().map(|j| scan_sha256(&j.scan)).collect();
    for (j, h) in jobs.iter_mut().zip(hashes) {
        j.sha256 = h?;
    }
    // 2. The database (refuses non-GeoPackages and newer schemas without touching them).
    let mut db = Database::open(&args.db)?;
    if let Some(c) = db.crs()? {
        if c.epsg != crs.epsg {
            return Err(wellbim::Error::Database {
                path: args.db.clone(),
                msg: format!(
                    "the database's project CRS is EPSG:{}, but --crs is EPSG:{}",
                    c.epsg, crs.epsg
                ),
            }
            .into());
        }
    }
    db.set_link_options(LinkOptions {
        max_distance: args.max_link_distance,
        ..Default::default()
    });
    // 3. Skip unchanged inputs before the expensive reconstruction.
    let mut summary = Summary {
        db: args.db.display().to_string(),
        crs: crs.epsg,
        wells: Vec::new(),
        georef_rms: BTreeMap::new(),
        failed: Vec::new(),
    };
    let mut todo = Vec::new();
    for j in jobs {
        let content = Database::source_content(&j.sha256, args.wall_thickness);
        let fp = Database::input_fingerprint(&content, &j.georef, &attrs, crs.epsg);
        if db.fingerprint(&j.id)?.as_deref() == Some(fp.as_str()) {
            out.note(&format!("{}: unchanged ({}), skipped", j.id, j.scan.display()));
            summary.georef_rms.insert(j.id.clone(), j.georef.rms);
            summary.wells.push(ImportReport {
                id: j.id,
                action: ImportAction::Unchanged,
                cables: 0,
                ports: 0,
                links: 0,
                runs: 0,
            });
        } else {
            todo.push(j);
        }
    }
    // 4. Reconstruct in parallel; this thread is the only writer.
    let progress = out.progress();
    let opts = wellbim::pipeline::ReconstructOptions {
        max_points: super::output::max_points(args.max_points, wellbim::io::PIPELINE_BYTES_PER_POINT),
        time_limit,
        wall_thickness: args.wall_thickness,
        ..Default::default()
    };
    let opts = &opts;
    let (tx, rx) = std::sync::mpsc::channel::<(usize, wellbim::Result<Reconstruction>)>();
    std::thread::scope(|s| -> Result<()> {
        let todo_ref = &todo;
        let progress_ref = &progress;
        s.spawn(move || {
            todo_ref.par_iter().enumerate().for_each_with(tx, |tx, (k, j)| {
                let r = reconstruct(&j.scan, &j.sha256, opts, progress_ref);
                let _ = tx.send((k, r));
            });
        });
        for (k, r) in rx {
            let j = &todo[k];
            let result = r.and_then(|rec| {
                let mut rec = rec;
                if rec.source.sha256.is_empty() {
                    rec.source.sha256 = j.sha256.clone();
                }
                let input = WellInput {
                    id: j.id.clone(),
                    reconstruction: rec,
                    crs: crs.clone(),
                    georef: j.georef.clone(),
                    surveyed: j.surveyed.clone(),
                    source_file: j.scan.display().to_string(),
                    attrs: attrs.clone(),
                    params: serde_json::json!({ "pipeline": "default", "max_link_distance": args.max_link_distance }),
                };
                db.import(&input)
            });
            match result {
                Ok(rep) => {
                    out.note(&format!(
                        "{}: {:?} ({} cables, {} ports; network: {} links, {} runs)",
                        rep.id, rep.action, rep.cables, rep.ports, rep.links, rep.runs
                    ));
                    summary.georef_rms.insert(j.id.clone(), j.georef.rms);
                    summary.wells.push(rep);
                }
                Err(e) => {
                    out.note(&format!("{}: FAILED: {e}", j.scan.display()));
                    summary.failed.push(Failure {
                        scan: j.scan.display().to_string(),
                        error: e.to_string(),
                    });
                }
            }
        }
        Ok(())
    })?;
    summary.wells.sort_by(|a, b| a.id.cmp(&b.id));
    let failed = summary.failed.len();
    out.emit(&summary, || {
        let mut s = format!("{} in EPSG:{}\n", summary.db, summary.crs);
        for w in &summary.wells {
            let rms = summary
                .georef_rms
                .get(&w.id)
                .copied()
                .flatten()
                .map(|r| format!(", georef RMS {:.1} mm", r * 1000.0))
                .unwrap_or_default();
            s.push_str(&format!(
                "  {:<12} {:<9} {} cables, {} ports{rms}\n",
                w.id,
                format!("{:?}", w.action).to_lowercase(),
                w.cables,
                w.ports
            ));
        }
        if let Some(last) = summary
            .wells
            .iter()
            .rfind(|w| w.action != ImportAction::Unchanged)
        {
            s.push_str(&format!(
                "network: {} links, {} cable runs\n",
                last.links, last.runs
            ));
        }
        for f in &summary.failed {
            s.push_str(&format!("  FAILED {}: {}\n", f.scan, f.error));
        }
        s
    })?;
    if failed > 0 {
        return Err(wellbim::Error::Invalid(format!(
            "{failed} of {n} scan(s) could not be imported (see above)"
        )))
        .context("import");
    }
    Ok(())
}
