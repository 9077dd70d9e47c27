//! `wellbim show ID`: one well with its cables, ports, links, runs and import history.

use super::Output;
use anyhow::Result;
use std::path::PathBuf;
use wellbim::db::{Database, Selection};

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  wellbim show W-001 --db city.gpkg\n  wellbim show W-001 --db city.gpkg --json"
)]
pub struct ShowArgs {
    /// Well id.
    pub id: String,
    #[arg(long, default_value = "city.gpkg")]
    pub db: PathBuf,
}

pub fn run(args: ShowArgs, out: &Output) -> Result<()> {
    let db = Database::open_existing(&args.db)?;
    let a = db.load_assets(&Selection {
        ids: vec![args.id.clone()],
        bbox: None,
    })?;
    let Some(w) = a.wells.first() else {
        return Err(
            wellbim::Error::Invalid(format!("no well `{}` in {}", args.id, args.db.display())).into(),
        );
    };
    let history = db.history(&w.id)?;
    let neighbours = db.neighbours(&w.id)?;
    let value = serde_json::json!({
        "well": w, "crs": {"epsg": a.crs.epsg, "name": a.crs.name}, "cables": a.cables, "ports": a.ports,
        "neighbours": neighbours, "runs": a.runs, "history": history,
    });
    out.emit(&value, || {
        let mut s = format!("{} ({}), EPSG:{} {}\n", w.id, w.kind, a.crs.epsg, a.crs.name);
        let c = wellbim::db::centroid(&w.footprint);
        s.push_str(&format!(
            "  centre E {:.3} N {:.3}; floor H {:.3}, ceiling H {:.3} (height {:.2} m), area {:.2} m²\n",
            c[0], c[1], w.floor_elevation, w.ceiling_elevation, w.height, w.area
        ));
        if let Some(n) = &w.neck {
            s.push_str(&format!(
                "  neck at E {:.3} N {:.3}, radius {:.2} m, top H {:.3}\n",
                n.center[0], n.center[1], n.radius, n.top_elevation
            ));
        }
        s.push_str(&format!(
            "  surveyed {}, source {} (sha256 {}…)\n",
            w.surveyed,
            w.source_file,
            &w.source_sha256[..w.source_sha256.len().min(12)]
        ));
        if let Some(r) = w.quality.get("georef_rms") {
            s.push_str(&format!("  georeference RMS {:.1} mm\n", r * 1000.0));
        }
        for (k, v) in &w.attrs {
            s.push_str(&format!("  {k} = {v}\n"));
        }
        s.push_str(&format!("  {} cable(s):\n", a.cables.len()));
        for cb in &a.cables {
            s.push_str(&format!(
                "    {:<18} r {:.3} m, {:.2} m long{}\n",
                cb.id,
                cb.radius,
                cb.length,
                cb.run_id
                    .as_ref()
                    .map(|r| format!(", run {r}"))
                    .unwrap_or_default()
            ));
        }
        s.push_str(&format!("  {} port(s); neighbours:\n", a.ports.len()));
        for n in &neighbours {
            s.push_str(&format!(
                "    {:<12} {} link(s), {:.1} m\n",
                n.well,
                n.links.len(),
                n.distance
            ));
        }
        s.push_str("  history:\n");
        for h in &history {
            s.push_str(&format!(
                "    {} {:<9} {} by {}@{}\n",
                h.imported, h.action, h.source_file, h.user, h.host
            ));
        }
        s
    })
}
