//! `wellbim info FILE`: format, point count, bounds, attributes, scans and density of a scan file.

use super::Output;
use std::fmt::Write as _;
use std::path::PathBuf;
use wellbim::io::{Format, Info, ReadOptions};

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim info samples/straight.ply\n  \
    wellbim info scan.e57 --json\n  \
    wellbim info points.txt --format xyz\n  \
    wellbim info big.laz --max-points 50000000")]
pub struct Args {
    /// The point-cloud file (PLY, E57, LAS, LAZ, PTS, XYZ/TXT/CSV).
    pub file: PathBuf,
    /// Force the format instead of detecting it: ply, e57, las, laz, pts, xyz (txt, csv).
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
    #[arg(long, value_name = "N", help = super::output::MAX_POINTS_HELP)]
    pub max_points: Option<u64>,
}

fn parse_format(s: &str) -> Result<Format, String> {
    Format::from_name(s).map_err(|e| e.to_string())
}

pub fn run(args: Args, out: &Output) -> anyhow::Result<()> {
    let opts = ReadOptions {
        format: args.format,
        keep_extras: true,
        max_points: super::output::max_points(args.max_points, wellbim::io::READ_BYTES_PER_POINT),
    };
    let info = {
        let progress = out.progress();
        let _spinner = progress.stage(&format!("reading {}", args.file.display()), 0);
        wellbim::io::info(&args.file, &opts)?
    };
    if let Some(n) = info.header.get("invalid_points_dropped").and_then(|v| v.as_u64()) {
        if n > 0 {
            out.note(&format!(
                "note: {n} invalid E57 points (no valid Cartesian position) were dropped"
            ));
        }
    }
    out.emit(&info, || human(&info))
}

fn human(i: &Info) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", i.path.display());
    let mut fmt = i.format.name().to_uppercase();
    if let Some(v) = i.header.get("ply_format").and_then(|v| v.as_str()) {
        let _ = write!(fmt, " ({v})");
    }
    if let Some(v) = i.header.get("version").and_then(|v| v.as_str()) {
        if !v.is_empty() {
            let _ = write!(fmt, " version {v}");
        }
    }
    let _ = writeln!(s, "  format      {fmt}, {} bytes", i.file_bytes);
    let _ = writeln!(s, "  points      {}", i.points);
    if let Some(b) = &i.bounds {
        let sz = b.size();
        let _ = writeln!(
            s,
            "  bounds      x {:.3} .. {:.3}, y {:.3} .. {:.3}, z {:.3} .. {:.3}",
            b.min[0], b.max[0], b.min[1], b.max[1], b.min[2], b.max[2]
        );
        let _ = writeln!(s, "  size        {:.3} x {:.3} x {:.3} m", sz[0], sz[1], sz[2]);
    }
    let _ = writeln!(s, "  attributes  {}", i.attributes.join(" "));
    if let (Some(sc), Some(of)) = (i.header.get("scale"), i.header.get("offset")) {
        let _ = writeln!(s, "  scale       {sc}, offset {of}");
    }
    if !i.scans.is_empty() {
        let _ = writeln!(s, "  scans       {}", i.scans.len());
        for (k, sc) in i.scans.iter().enumerate() {
            let pose = match &sc.pose {
                Some(p) => format!(
                    "pose t=({:.3}, {:.3}, {:.3}) q=({:.4}, {:.4}, {:.4}, {:.4})",
                    p.translation[0],
                    p.translation[1],
                    p.translation[2],
                    p.rotation[0],
                    p.rotation[1],
                    p.rotation[2],
                    p.rotation[3]
                ),
                None => "no pose".into(),
            };
            let _ = writeln!(s, "    {k}: {} — {} points, {pose}", sc.name, sc.points);
        }
    }
    match &i.density {
        Some(d) => {
            let _ = writeln!(
                s,
                "  density     median spacing {:.2} mm, {:.0} points/m² (from {} sampled points)",
                d.median_spacing * 1000.0,
                d.points_per_m2,
                d.sample
            );
        }
        None => {
            let _ = writeln!(s, "  density     n/a (fewer than two distinct points)");
        }
    }
    s
}
