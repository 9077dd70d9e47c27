//! `wellbim sample`: synthetic scans of cable wells with exact ground truth.

use super::output::UsageError;
use super::Output;
use serde::Serialize;
use std::path::PathBuf;
use wellbim::io::Format;
use wellbim::sample::{generate, sample_name, write_sample, Defects, SampleOptions};
use wellbim::WellKind;

const DEFECTS: [&str; 8] = [
    "mist", "dust", "gaps", "clutter", "ladder", "brackets", "edges", "grazing",
];

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim sample --kind tee --seed 3 -o samples/\n  \
    wellbim sample --all --seed 1 -o samples/                  # one scan per kind\n  \
    wellbim sample --kind corner,cross --points 500000 --stations 2 --format laz -o big/\n  \
    wellbim sample --kind straight --seed 5 --noise 0.001 --clean -o clean/ --json\n  \
    wellbim sample --kind cross --without mist,dust,edges -o out/\n\n\
    Writes DIR/NAME.ply (or .las/.laz/.e57) and DIR/NAME.truth.json, NAME = KIND-sSEED.\n\
    The model and the truth format are described in docs/samples.md.")]
pub struct SampleArgs {
    /// Well kind(s): straight, corner, tee, cross (comma-separated or repeated).
    #[arg(long, value_delimiter = ',', value_parser = parse_kind)]
    kind: Vec<WellKind>,
    /// One sample of every kind (straight, corner, tee, cross).
    #[arg(long, conflicts_with = "kind")]
    all: bool,
    /// Random seed: the same seed gives the same well and the same points.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Target number of points (all stations together).
    #[arg(long, default_value_t = 60_000)]
    points: usize,
    /// Range noise standard deviation along the beam, metres.
    #[arg(long, default_value_t = 0.003)]
    noise: f64,
    /// Number of scanner stations (1 or 2); chosen by the seed when omitted.
    #[arg(long)]
    stations: Option<usize>,
    /// Output point-cloud format: ply, las, laz or e57 (e57: one scan per station with its pose;
    /// labels are in ply and las/laz only).
    #[arg(long, default_value = "ply")]
    format: String,
    /// Switch off every defect (mist, dust, gaps, clutter, ladder, brackets, edges, grazing).
    #[arg(long)]
    clean: bool,
    /// Switch off some defects (comma-separated: mist, dust, gaps, clutter, ladder, brackets,
    /// edges, grazing).
    #[arg(long, value_delimiter = ',')]
    without: Vec<String>,
    /// Output directory (created if missing).
    #[arg(short = 'o', long = "out")]
    out: PathBuf,
    /// A street network of N wells of mixed kinds with cable runs through several wells: each
    /// well's scan in its own frame, W-NNN.control.csv (EPSG:4547) and network.json (the truth).
    #[arg(long, value_name = "N", conflicts_with_all = ["kind", "all"])]
    network: Option<usize>,
}

fn parse_kind(s: &str) -> Result<WellKind, String> {
    let k: WellKind = s.parse()?;
    if WellKind::SAMPLE_KINDS.contains(&k) {
        Ok(k)
    } else {
        Err(format!(
            "`{s}` wells cannot be sampled (use straight, corner, tee or cross)"
        ))
    }
}

#[derive(Serialize)]
struct Written {
    name: String,
    kind: WellKind,
    seed: u64,
    points: usize,
    stations: usize,
    cables: usize,
    files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Report {
    samples: Vec<Written>,
}

pub fn run(args: SampleArgs, out: &Output) -> anyhow::Result<()> {
    if let Some(n) = args.network {
        return run_network(&args, n, out);
    }
    let kinds: Vec<WellKind> = if args.all {
        WellKind::SAMPLE_KINDS.to_vec()
    } else if args.kind.is_empty() {
        return Err(UsageError("give --kind KIND[,KIND...] or --all".into()).into());
    } else {
        args.kind.clone()
    };
    let format = Format::from_name(&args.format)?;
    let mut defects = if args.clean {
        Defects::none()
    } else {
        Defects::default()
    };
    for w in &args.without {
        match w.trim().to_ascii_lowercase().as_str() {
            "mist" => defects.mist = false,
            "dust" => defects.dust = false,
            "gaps" => defects.gaps = false,
            "clutter" => defects.clutter = false,
            "ladder" => defects.ladder = false,
            "brackets" => defects.brackets = false,
            "edges" => defects.edges = false,
            "grazing" => defects.grazing = false,
            other => {
                return Err(UsageError(format!(
                    "unknown defect `{other}` in --without (known: {})",
                    DEFECTS.join(", ")
                ))
                .into())
            }
        }
    }
    let mut report = Report { samples: Vec::new() };
    let progress = out.progress();
    let bar = progress.stage("sample", kinds.len() as u64);
    for kind in kinds {
        let opts = SampleOptions {
            kind,
            seed: args.seed,
            points: args.points,
            noise: args.noise,
            stations: args.stations,
            defects: defects.clone(),
            ..Default::default()
        };
        bar.set_message(&sample_name(&opts));
        if !progress.is_visible() {
            out.note(&format!("generating {} ...", sample_name(&opts)));
        }
        let s = generate(&opts)?;
        let files = write_sample(&args.out, &s, format)?;
        report.samples.push(Written {
            name: s.truth.name.clone(),
            kind,
            seed: args.seed,
            points: s.truth.points,
            stations: s.truth.stations.len(),
            cables: s.truth.cables.len(),
            files,
        });
        bar.inc(1);
    }
    drop(bar);
    out.emit(&report, || {
        let mut t = String::new();
        for w in &report.samples {
            t.push_str(&format!(
                "{}: {} points, {} station{}, {} cables\n",
                w.name,
                w.points,
                w.stations,
                if w.stations == 1 { "" } else { "s" },
                w.cables
            ));
            for f in &w.files {
                t.push_str(&format!("  wrote {}\n", f.display()));
            }
        }
        t
    })
}

fn run_network(args: &SampleArgs, n: usize, out: &Output) -> anyhow::Result<()> {
    use wellbim::sample::network::{generate_network, write_network, NetworkOptions};
    let format = Format::from_name(&args.format)?;
    let defects = if args.clean {
        Defects::none()
    } else {
        Defects::default()
    };
    let opts = NetworkOptions {
        wells: n,
        seed: args.seed,
        sample: SampleOptions {
            points: args.points,
            noise: args.noise,
            stations: args.stations,
            defects,
            ..Default::default()
        },
        ..Default::default()
    };
    out.note(&format!("generating a network of {n} wells ..."));
    let net = generate_network(&opts)?;
    let files = write_network(&args.out, &net, format)?;
    out.emit(&net.truth, || {
        let mut s = format!(
            "{} wells, {} runs, {} ducts (EPSG:{}) in {}\n",
            net.truth.wells.len(),
            net.truth.runs.len(),
            net.truth.links.len(),
            net.truth.epsg,
            args.out.display()
        );
        for w in &net.truth.wells {
            s.push_str(&format!(
                "  {} {:<8} floor H {:.2}\n",
                w.id,
                w.kind.as_str(),
                w.floor_elevation
            ));
        }
        s.push_str(&format!("{} files written\n", files.len()));
        s
    })
}
