//! `wellbim eval DIR`: reconstruct every scan with ground truth and print the accuracy table.

use super::Output;
use std::path::PathBuf;
use wellbim::eval::dir::evaluate_dir;
use wellbim::eval::{markdown_table, missed_targets, Targets};
use wellbim::io::atomic::write_atomic;
use wellbim::pipeline::ReconstructOptions;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Every NAME.truth.json in DIR (as written by `wellbim sample`, or your own surveyed \
    outline in the same format) is paired with the scan NAME.ply/.las/.laz/.e57/.pts/.xyz next to it.\n\n\
    Examples:\n  \
    wellbim sample --kind tee --seed 1 -o wells && wellbim eval wells\n  \
    wellbim eval samples --markdown docs/accuracy-table.md\n  \
    wellbim --json eval samples > metrics.json"
)]
pub struct Args {
    /// Directory with scans and their NAME.truth.json.
    pub dir: PathBuf,
    /// Also write the markdown table to this file.
    #[arg(long, value_name = "OUT.md")]
    pub markdown: Option<PathBuf>,
    /// Exit with code 1 when a scan misses an issue-3 target.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: Args, out: &Output) -> anyhow::Result<()> {
    let rows = evaluate_dir(&args.dir, &ReconstructOptions::chamber_only(), &out.progress())?;
    let table = markdown_table(&rows);
    if let Some(path) = &args.markdown {
        write_atomic(path, |w| {
            w.write_all(table.as_bytes())
                .map_err(|e| wellbim::Error::io(path, e))
        })?;
        out.note(&format!("wrote {}", path.display()));
    }
    let failures = missed_targets(&rows, &Targets::default());
    out.emit(&rows, || {
        let mut s = table.clone();
        if failures.is_empty() {
            s.push_str(&format!("\nall {} scans meet the targets\n", rows.len()));
        } else {
            s.push_str(&format!(
                "\n{} of {} scans miss a target:\n",
                failures.len(),
                rows.len()
            ));
            for f in &failures {
                s.push_str(&format!("  {f}\n"));
            }
        }
        s
    })?;
    if args.check && !failures.is_empty() {
        anyhow::bail!("{} of {} scans miss a target", failures.len(), rows.len());
    }
    Ok(())
}
