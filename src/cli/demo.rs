//! `wellbim demo`: the whole job on built-in sample scans.

use super::Output;
use std::path::PathBuf;
use wellbim::demo::{self, DemoOptions};

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim demo                      # everything into demo-out/\n  \
    wellbim demo -o /tmp/demo --seed 7\n  \
    wellbim demo --json > demo.json   # the report for machines\n\n\
    Generates one synthetic scan per well kind (with exact ground truth), reads each back and runs\n\
    the whole job on them; the summary compares what was found with the truth. Then a small street\n\
    network of wells is scanned, imported into demo-out/city.gpkg (georeferenced by control points,\n\
    EPSG:4547) and exported to city.ifc, city.gml and city.glb.")]
pub struct Args {
    /// Output directory.
    #[arg(short = 'o', long = "out", default_value = "demo-out")]
    out: PathBuf,
    /// Seed of the sample scans.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Points per sample scan.
    #[arg(long, default_value_t = 60_000)]
    points: usize,
    /// Wells in the demo street network (0 skips the network, database and export part).
    #[arg(long, default_value_t = 4)]
    network: usize,
    /// Points per network well scan.
    #[arg(long, default_value_t = demo::NETWORK_POINTS)]
    network_points: usize,
}

pub fn run(a: Args, out: &Output) -> anyhow::Result<()> {
    let opts = DemoOptions {
        out: a.out,
        seed: a.seed,
        points: a.points,
        network_wells: a.network,
        network_points: a.network_points,
    };
    let report = demo::run(&opts, &out.progress())?;
    out.emit(&report, || demo::summary(&report))
}
