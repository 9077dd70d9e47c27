//! Command-line interface: argument parsing and output only; the work is done by the library.
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal error.

mod demo;
mod eval;
mod export;
mod import;
mod info;
mod network;
mod output;
mod query;
mod reconstruct;
mod sample;
mod show;

use clap::{Parser, Subcommand};
pub use output::Output;

/// Global options shared by every subcommand.
#[derive(Debug, Clone, clap::Args)]
pub struct Global {
    /// No progress bars and no human summary (errors still go to stderr).
    #[arg(long, short = 'q', global = true)]
    pub quiet: bool,
    /// Print the result as JSON on stdout (machine-readable).
    #[arg(long, global = true)]
    pub json: bool,
}

#[derive(Debug, Parser)]
#[command(
    name = "wellbim",
    version,
    about = "Turn laser scans of underground cable wells into georeferenced BIM/GIS assets",
    long_about = None,
    after_help = "Start with `wellbim demo`: it generates sample scans and runs the whole job on them.\n\
                  Docs: docs/README.md in the source tree."
)]
struct Cli {
    #[command(flatten)]
    global: Global,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the whole job on built-in sample scans (start here).
    Demo(demo::Args),
    /// Show what a point-cloud file holds: format, points, bounds, attributes, scans, density.
    Info(info::Args),
    /// Generate realistic synthetic scans of cable wells with exact ground truth.
    Sample(sample::SampleArgs),
    /// Reconstruct, georeference and store scans in the asset database (GeoPackage).
    Import(import::ImportArgs),
    /// Find wells by location (R-tree), kind or id.
    Query(query::QueryArgs),
    /// Show one well with its cables, ports, links, runs and history.
    Show(show::ShowArgs),
    /// Links between wells and cable runs: link, unlink, trace, path, neighbours, runs, relink.
    Network(network::NetworkArgs),
    /// Reconstruct the chamber (floor contour, height, neck, kind) and cables from a scan.
    Reconstruct(reconstruct::Args),
    /// Reconstruct every scan with ground truth in a directory and print the accuracy table.
    Eval(eval::Args),
    /// Write wells and cables from the database as IFC, CityGML and/or glTF.
    Export(export::ExportArgs),
}

/// Parses the command line, runs the command and returns the process exit code.
pub fn run() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let out = Output::new(&cli.global);
    let result: anyhow::Result<()> = match cli.command {
        Command::Demo(a) => demo::run(a, &out),
        Command::Info(a) => info::run(a, &out),
        Command::Sample(a) => sample::run(a, &out),
        Command::Import(a) => import::run(a, &out),
        Command::Query(a) => query::run(a, &out),
        Command::Show(a) => show::run(a, &out),
        Command::Network(a) => network::run(a, &out),
        Command::Reconstruct(a) => reconstruct::run(a, &out),
        Command::Eval(a) => eval::run(a, &out),
        Command::Export(a) => export::run(a, &out),
    };
    match result {
        Ok(()) => 0,
        Err(e) => out.fail(&e),
    }
}
