//! `wellbim query`: spatial (R-tree) and attribute queries over the wells.

use super::output::UsageError;
use super::Output;
use anyhow::Result;
use std::path::PathBuf;
use wellbim::db::{Database, Query, Selection};
use wellbim::georef::Crs;
use wellbim::WellKind;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim query --db city.gpkg\n  \
    wellbim query --db city.gpkg --near 500040,3400000 --radius 25\n  \
    wellbim query --db city.gpkg --bbox 499990,3399990,500100,3400010 --kind tee --json\n  \
    wellbim query --db city.gpkg --id W-002 --geojson > w2.geojson\n\n\
    --near/--bbox use the GeoPackage R-tree; a well matches when its footprint is within the radius or\n\
    intersects the box. --geojson prints an RFC 7946 FeatureCollection (WGS 84 lon/lat, footprints).")]
pub struct QueryArgs {
    #[arg(long, default_value = "city.gpkg")]
    pub db: PathBuf,
    /// Centre E,N of a radius search (with --radius).
    #[arg(long, value_name = "E,N", allow_hyphen_values = true)]
    pub near: Option<String>,
    /// Search radius in metres (with --near).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Box E1,N1,E2,N2.
    #[arg(long, value_name = "E1,N1,E2,N2", allow_hyphen_values = true)]
    pub bbox: Option<String>,
    /// Well kind: straight, corner, tee, cross, irregular.
    #[arg(long)]
    pub kind: Option<String>,
    #[arg(long)]
    pub id: Option<String>,
    /// Print GeoJSON (WGS 84) instead of a table.
    #[arg(long)]
    pub geojson: bool,
}

fn numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| UsageError(format!("{what} `{s}`: expected {n} comma-separated numbers")))?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(UsageError(format!("{what} `{s}`: expected {n} comma-separated numbers")).into());
    }
    Ok(v)
}

pub fn run(args: QueryArgs, out: &Output) -> Result<()> {
    let near = match (&args.near, args.radius) {
        (Some(s), Some(r)) => {
            let v = numbers(s, 2, "--near")?;
            if r.is_nan() || r < 0.0 {
                return Err(UsageError(format!("--radius must be ≥ 0, got {r}")).into());
            }
            Some([v[0], v[1], r])
        }
        (None, None) => None,
        _ => return Err(UsageError("--near and --radius go together".into()).into()),
    };
    let bbox = args
        .bbox
        .as_deref()
        .map(|s| numbers(s, 4, "--bbox"))
        .transpose()?
        .map(|v| [v[0], v[1], v[2], v[3]]);
    let kind: Option<WellKind> = args
        .kind
        .as_deref()
        .map(|k| k.parse().map_err(UsageError))
        .transpose()?;
    let db = Database::open_existing(&args.db)?;
    let q = Query {
        near,
        bbox,
        kind,
        id: args.id.clone(),
    };
    let rows = db.query(&q)?;
    if args.geojson {
        let ids: Vec<String> = rows.iter().map(|r| r.id.clone()).collect();
        let assets = if ids.is_empty() {
            None
        } else {
            Some(db.load_assets(&Selection { ids, bbox: None })?)
        };
        let mut features = Vec::new();
        if let Some(a) = &assets {
            let crs = Crs::from_epsg(a.crs.epsg)?;
            for w in &a.wells {
                let mut ring = crs.to_lonlat(&w.footprint)?;
                if let Some(f) = ring.first().copied() {
                    ring.push(f);
                }
                let row = rows.iter().find(|r| r.id == w.id);
                features.push(serde_json::json!({
                    "type": "Feature",
                    "id": w.id,
                    "geometry": {"type": "Polygon", "coordinates": [ring.iter().map(|p| [p[0], p[1], w.floor_elevation]).collect::<Vec<_>>()]},
                    "properties": {
                        "kind": w.kind.as_str(), "floor_elevation": w.floor_elevation, "ceiling_elevation": w.ceiling_elevation,
                        "height": w.height, "area": w.area, "surveyed": w.surveyed, "crs_epsg": a.crs.epsg,
                        "cables": row.map(|r| r.cables), "ports": row.map(|r| r.ports), "distance": row.and_then(|r| r.distance),
                        "attrs": w.attrs,
                    }
                }));
            }
        }
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"type": "FeatureCollection", "features": features})
            )?
        );
        return Ok(());
    }
    out.emit(&rows, || {
        let mut s = format!(
            "{:<12} {:<9} {:>13} {:>13} {:>8} {:>6} {:>6} {:>7} {:>7}\n",
            "id", "kind", "E", "N", "floor H", "height", "area", "cables", "dist"
        );
        for r in &rows {
            s.push_str(&format!(
                "{:<12} {:<9} {:>13.3} {:>13.3} {:>8.3} {:>6.2} {:>6.2} {:>7} {:>7}\n",
                r.id,
                r.kind.as_str(),
                r.center[0],
                r.center[1],
                r.floor_elevation,
                r.height,
                r.area,
                r.cables,
                r.distance
                    .map(|d| format!("{d:.2}"))
                    .unwrap_or_else(|| "-".into())
            ));
        }
        s.push_str(&format!("{} well(s)\n", rows.len()));
        s
    })
}
