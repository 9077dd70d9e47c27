//! `wellbim network`: the links between wells and the cable runs through them.

use super::Output;
use anyhow::Result;
use std::path::PathBuf;
use wellbim::db::{Database, LinkOptions};

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim network neighbours W-002 --db city.gpkg\n  \
    wellbim network path W-001 W-006 --db city.gpkg\n  \
    wellbim network trace W-002/c0 --db city.gpkg\n  \
    wellbim network runs --db city.gpkg\n  \
    wellbim network links --below 0.5 --db city.gpkg\n  \
    wellbim network unlink W-001/c1:b --db city.gpkg\n  \
    wellbim network link W-001/c1:b W-002/c1:a --db city.gpkg\n  \
    wellbim network relink --max-angle 15 --db city.gpkg\n\n\
    Ids: cables are WELL/CABLE (e.g. W-002/c0), ports CABLE:a or CABLE:b (its two ends), runs RUN:CABLE.\n\
    A user link has confidence 1 and survives relinking; an unlinked automatic link is not proposed again.")]
pub struct NetworkArgs {
    #[command(subcommand)]
    pub cmd: NetworkCmd,
    #[arg(long, default_value = "city.gpkg", global = true)]
    pub db: PathBuf,
}

#[derive(Debug, clap::Subcommand)]
pub enum NetworkCmd {
    /// Confirm a duct between two ports of different wells.
    Link { port_a: String, port_b: String },
    /// Remove a link (by link id or one of its ports).
    Unlink { link_or_port: String },
    /// Follow a cable run (by run id or any of its cables) through the wells.
    Trace { run_or_cable: String },
    /// The well-to-well path between two wells.
    Path { well_a: String, well_b: String },
    /// The wells linked to a well.
    #[command(alias = "neighbors")]
    Neighbours { well: String },
    /// List all cable runs.
    Runs,
    /// List the links, least confident first: the ones to confirm (`network link`) or reject
    /// (`network unlink`).
    Links {
        /// Only links with a confidence below this.
        #[arg(long)]
        below: Option<f64>,
        /// Only links of this well.
        #[arg(long)]
        well: Option<String>,
        /// Also the links the user rejected.
        #[arg(long)]
        rejected: bool,
    },
    /// Recompute the automatic links with other tolerances.
    Relink {
        /// Longest duct (m).
        #[arg(long, default_value_t = LinkOptions::default().max_distance)]
        max_distance: f64,
        /// Largest angle between a port direction and the duct line (degrees).
        #[arg(long, default_value_t = LinkOptions::default().max_angle_deg)]
        max_angle: f64,
        /// Largest cross-section mismatch of a duct bank between two wells (m).
        #[arg(long, default_value_t = LinkOptions::default().bundle_tolerance)]
        bundle_tolerance: f64,
    },
}

pub fn run(args: NetworkArgs, out: &Output) -> Result<()> {
    let mut db = Database::open_existing(&args.db)?;
    match args.cmd {
        NetworkCmd::Link { port_a, port_b } => {
            let l = db.link(&port_a, &port_b)?;
            out.emit(&l, || format!("linked {} ↔ {} ({})", l.port_a, l.port_b, l.id))
        }
        NetworkCmd::Unlink { link_or_port } => {
            let ids = db.unlink(&link_or_port)?;
            out.emit(&ids, || format!("removed {}", ids.join(", ")))
        }
        NetworkCmd::Trace { run_or_cable } => {
            let t = db.trace(&run_or_cable)?;
            out.emit(&t, || {
                let mut s = format!(
                    "{}: {} cables through {} wells, {:.1} m\n",
                    t.run.id,
                    t.run.cables.len(),
                    t.run.wells.len(),
                    t.length
                );
                for (k, (c, w)) in t.run.cables.iter().zip(&t.run.wells).enumerate() {
                    s.push_str(&format!("  {k:>2}. {w:<12} {c}\n"));
                    if let Some(l) = t.links.get(k) {
                        s.push_str(&format!(
                            "      └ duct {} (confidence {:.2}, {})\n",
                            l.id, l.confidence, l.origin
                        ));
                    }
                }
                s
            })
        }
        NetworkCmd::Path { well_a, well_b } => {
            let p = db.path_between(&well_a, &well_b)?;
            out.emit(&p, || {
                let total: f64 = p.iter().map(|s| s.distance).sum();
                let mut s = format!(
                    "{well_a} → {well_b}: {} hop(s), {:.1} m of duct\n",
                    p.len(),
                    total
                );
                for st in &p {
                    s.push_str(&format!(
                        "  {} → {} ({:.1} m, {} duct(s))\n",
                        st.from,
                        st.to,
                        st.distance,
                        st.links.len()
                    ));
                }
                s
            })
        }
        NetworkCmd::Neighbours { well } => {
            let n = db.neighbours(&well)?;
            out.emit(&n, || {
                let mut s = format!("{well}: {} neighbour(s)\n", n.len());
                for x in &n {
                    s.push_str(&format!(
                        "  {:<12} {:.1} m, {} link(s)\n",
                        x.well,
                        x.distance,
                        x.links.len()
                    ));
                }
                s
            })
        }
        NetworkCmd::Runs => {
            let runs = db.runs()?;
            out.emit(&runs, || {
                let mut s = format!("{} run(s)\n", runs.len());
                for r in &runs {
                    s.push_str(&format!("  {:<22} {}\n", r.id, r.wells.join(" → ")));
                }
                s
            })
        }
        NetworkCmd::Links {
            below,
            well,
            rejected,
        } => {
            if let Some(b) = below {
                if !b.is_finite() {
                    return Err(wellbim::Error::Invalid(format!("--below {b}: not a confidence")).into());
                }
            }
            let links = db.links(below, well.as_deref(), rejected)?;
            out.emit(&links, || {
                let mut s = format!("{} link(s), least confident first\n", links.len());
                for l in &links {
                    s.push_str(&format!(
                        "  {:.2}  {:<14} ↔ {:<14} {:>6.1} m  {:>4.1}°  {:>4.2} m  {}{}\n",
                        l.confidence,
                        l.port_a,
                        l.port_b,
                        l.distance,
                        l.angle_deg,
                        l.lateral_offset,
                        l.origin,
                        if l.state == "active" { "" } else { " (rejected)" }
                    ));
                }
                s
            })
        }
        NetworkCmd::Relink {
            max_distance,
            max_angle,
            bundle_tolerance,
        } => {
            let o = LinkOptions {
                max_distance,
                max_angle_deg: max_angle,
                bundle_tolerance,
                ..Default::default()
            };
            let r = db.relink(&o)?;
            out.emit(&r, || {
                format!(
                    "{} automatic + {} user links, {} runs",
                    r.auto_links, r.user_links, r.runs
                )
            })
        }
    }
}
