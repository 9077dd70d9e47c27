//! `wellbim reconstruct SCAN`: the chamber (and its cables) from a scan.

use super::Output;
use std::fmt::Write as _;
use std::path::PathBuf;
use wellbim::io::atomic::write_atomic;
use wellbim::pipeline::svg::{plan_svg, SvgOptions};
use wellbim::pipeline::{reconstruct_file_detailed, ReconstructOptions, Reconstruction};

#[derive(Debug, clap::Args)]
#[command(after_help = "Output:\n  \
    A summary on stdout; with the global --json the reconstruction JSON goes to stdout instead.\n  \
    -o/--out writes the same JSON to a file (schema/reconstruction.schema.json), --svg a plan view.\n\n\
    Examples:\n  \
    wellbim reconstruct samples/tee-s1.ply\n  \
    wellbim reconstruct scan.e57 -o scan.reconstruction.json --svg scan.plan.svg\n  \
    wellbim --json reconstruct scan.las > scan.json\n  \
    wellbim reconstruct scan.ply --no-cables\n  \
    wellbim reconstruct huge.laz --max-points 50000000 --time-limit 900\n  \
    wellbim reconstruct scan.e57 --wall-thickness 0.25 -o scan.json")]
pub struct Args {
    /// The scan (PLY, E57, LAS, LAZ, PTS, XYZ/TXT/CSV), z up, metres.
    pub scan: PathBuf,
    /// Write the reconstruction JSON to this file.
    #[arg(long, short = 'o', value_name = "OUT.json")]
    pub out: Option<PathBuf>,
    /// Draw the plan view (points, contour, neck, cables, scale bar) to this SVG file.
    #[arg(long, value_name = "PLAN.svg")]
    pub svg: Option<PathBuf>,
    /// Chamber only: skip the cable stage.
    #[arg(long)]
    pub no_cables: bool,
    #[arg(long, value_name = "N", help = super::output::MAX_POINTS_HELP)]
    pub max_points: Option<u64>,
    #[arg(long, value_name = "SECS", allow_hyphen_values = true, help = super::output::TIME_LIMIT_HELP)]
    pub time_limit: Option<f64>,
    #[arg(long, value_name = "M", allow_hyphen_values = true, help = super::output::WALL_THICKNESS_HELP)]
    pub wall_thickness: Option<f64>,
}

pub fn run(args: Args, out: &Output) -> anyhow::Result<()> {
    let opts = ReconstructOptions {
        run_cables: !args.no_cables,
        max_points: super::output::max_points(args.max_points, wellbim::io::PIPELINE_BYTES_PER_POINT),
        time_limit: super::output::time_limit(args.time_limit)?,
        wall_thickness: args.wall_thickness,
        ..Default::default()
    };
    let d = reconstruct_file_detailed(&args.scan, &opts, &out.progress())?;
    let rec = &d.reconstruction;
    if let Some(path) = &args.out {
        write_atomic(path, |w| {
            serde_json::to_writer_pretty(&mut *w, rec)
                .map_err(|e| wellbim::Error::Internal(format!("JSON: {e}")))?;
            w.write_all(b"\n").map_err(|e| wellbim::Error::io(path, e))
        })?;
        out.note(&format!("wrote {}", path.display()));
    }
    if let Some(path) = &args.svg {
        let pts: Vec<([f64; 2], wellbim::segment::SurfaceClass)> = d
            .down
            .cloud
            .positions
            .iter()
            .zip(&d.segmentation.down_labels)
            .map(|(p, &c)| ([p[0] + d.origin[0], p[1] + d.origin[1]], c))
            .collect();
        let svg = plan_svg(rec, &pts, &SvgOptions::default());
        write_atomic(path, |w| {
            w.write_all(svg.as_bytes())
                .map_err(|e| wellbim::Error::io(path, e))
        })?;
        out.note(&format!("wrote {}", path.display()));
    }
    out.emit(rec, || human(rec))
}

/// The readable summary: kind, dimensions, height, area, alpha, time.
pub fn human(r: &Reconstruction) -> String {
    let c = &r.chamber;
    let mut s = String::new();
    let _ = writeln!(s, "{} ({} points)", r.source.path, r.source.points);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &c.contour {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let _ = writeln!(s, "  kind        {}", c.kind);
    let _ = writeln!(
        s,
        "  plan        {:.2} × {:.2} m (x × y extent), {} contour vertices, {} segments",
        hi[0] - lo[0],
        hi[1] - lo[1],
        c.contour.len(),
        c.segments.len()
    );
    let _ = writeln!(
        s,
        "  height      {:.3} m (floor z {:.3}, ceiling z {:.3})",
        c.height, c.floor_z, c.ceiling_z
    );
    let _ = writeln!(
        s,
        "  area        {:.2} m², perimeter {:.2} m",
        c.area, c.perimeter
    );
    let _ = writeln!(
        s,
        "  alpha       {:.3} m (boundary check {:.3} m, {} curve points)",
        c.alpha.chosen,
        c.alpha.boundary_check,
        c.alpha.curve.len()
    );
    match &c.neck {
        Some(n) => {
            let _ = writeln!(
                s,
                "  neck        r {:.3} m at ({:.3}, {:.3}), top z {:.3}",
                n.radius, n.center[0], n.center[1], n.top_z
            );
        }
        None => {
            let _ = writeln!(s, "  neck        none found");
        }
    }
    if let Some(t) = c.wall_thickness {
        let _ = writeln!(s, "  walls       {t:.3} m thick (given)");
    }
    let _ = writeln!(s, "  cables      {}", r.cables.len());
    let total: f64 = r.stages.iter().map(|st| st.ms).sum();
    let stages: Vec<String> = r
        .stages
        .iter()
        .map(|st| format!("{} {:.0}", st.name, st.ms))
        .collect();
    let _ = writeln!(s, "  time        {:.0} ms ({})", total, stages.join(", "));
    s
}
