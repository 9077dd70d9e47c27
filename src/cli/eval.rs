//! `wellbim eval DIR`: reconstruct every scan with ground truth and print the accuracy table.

use super::Output;
use std::path::PathBuf;
use wellbim::eval::dir::evaluate_dir;
use wellbim::eval::{
    cable_table, markdown_table, missed_cable_targets, missed_targets, CableTargets, Targets,
};
use wellbim::io::atomic::write_atomic;
use wellbim::pipeline::ReconstructOptions;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Every NAME.truth.json in DIR (as written by `wellbim sample`, or your own surveyed \
    outline in the same format) is paired with the scan NAME.ply/.las/.laz/.e57/.pts/.xyz next to it.\n\n\
    The chamber table checks the issue-3 targets; the cable table (true cables from the truth file) \
    the issue-4 ones: every true cable ≥ 95 % covered, the count exact, median centreline and \
    radius errors ≤ 5 mm, ghosts ≤ 5 %. `observed` is the share of the true cables' length the \
    scan has points on (from the sample's labels): no method covers more.\n\n\
    Examples:\n  \
    wellbim sample --kind tee --seed 1 -o wells && wellbim eval wells\n  \
    wellbim eval samples --markdown docs/accuracy-table.md\n  \
    wellbim sample --all --points 1000000 -o dense && wellbim eval dense\n  \
    wellbim eval samples --no-cables --check\n  \
    wellbim --json eval samples > metrics.json"
)]
pub struct Args {
    /// Directory with scans and their NAME.truth.json.
    pub dir: PathBuf,
    /// Also write the markdown table to this file.
    #[arg(long, value_name = "OUT.md")]
    pub markdown: Option<PathBuf>,
    /// Exit with code 1 when a scan misses an issue-3 (chamber) target.
    #[arg(long)]
    pub check: bool,
    /// Exit with code 1 when a scan misses an issue-4 (cable) target too.
    #[arg(long, conflicts_with = "no_cables")]
    pub check_cables: bool,
    /// Chamber only: skip the cable stage and its table.
    #[arg(long)]
    pub no_cables: bool,
}

pub fn run(args: Args, out: &Output) -> anyhow::Result<()> {
    let opts = ReconstructOptions {
        run_cables: !args.no_cables,
        // the sample's per-point labels give the cables' observed share
        keep_extras: !args.no_cables,
        ..Default::default()
    };
    let rows = evaluate_dir(&args.dir, &opts, &out.progress())?;
    let mut table = markdown_table(&rows);
    let cables = cable_table(&rows);
    if !cables.is_empty() {
        table.push_str("\nCables:\n\n");
        table.push_str(&cables);
    }
    if let Some(path) = &args.markdown {
        write_atomic(path, |w| {
            w.write_all(table.as_bytes())
                .map_err(|e| wellbim::Error::io(path, e))
        })?;
        out.note(&format!("wrote {}", path.display()));
    }
    let failures = missed_targets(&rows, &Targets::default());
    let cable_failures = missed_cable_targets(&rows, &CableTargets::default());
    out.emit(&rows, || {
        let mut s = table.clone();
        let mut report = |what: &str, f: &[String]| {
            if f.is_empty() {
                s.push_str(&format!("\nall {} scans meet the {what} targets\n", rows.len()));
            } else {
                s.push_str(&format!(
                    "\n{} of {} scans miss a {what} target:\n",
                    f.len(),
                    rows.len()
                ));
                for f in f {
                    s.push_str(&format!("  {f}\n"));
                }
            }
        };
        report("chamber", &failures);
        if !cables.is_empty() {
            report("cable", &cable_failures);
        }
        s
    })?;
    if args.check && !failures.is_empty() {
        anyhow::bail!("{} of {} scans miss a chamber target", failures.len(), rows.len());
    }
    if args.check_cables && !cable_failures.is_empty() {
        anyhow::bail!(
            "{} of {} scans miss a cable target",
            cable_failures.len(),
            rows.len()
        );
    }
    Ok(())
}
