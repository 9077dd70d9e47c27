//! `wellbim export`: wells and cables from the asset database to IFC, CityGML and glTF.

use super::output::UsageError;
use super::Output;
use anyhow::Result;
use std::path::{Path, PathBuf};
use wellbim::db::{Database, Selection};
use wellbim::export::citygml::{self, CityGmlOptions, CityGmlVersion};
use wellbim::export::gltf::{self, GltfOptions};
use wellbim::export::ifc::{self, ChamberBody, IfcOptions, IfcSchema};
use wellbim::export::ExportStats;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// IFC (IFC4X3_ADD2 by default, see --ifc-schema).
    Ifc,
    /// CityGML 2.0 + Utility Network ADE (or 3.0, see --citygml).
    Citygml,
    /// glTF 2.0: .glb, or .gltf + .bin when the output ends in .gltf.
    Gltf,
}

impl Format {
    fn extension(&self) -> &'static str {
        match self {
            Format::Ifc => "ifc",
            Format::Citygml => "gml",
            Format::Gltf => "glb",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Body {
    /// IfcExtrudedAreaSolid of the floor outline plus the neck.
    Extrusion,
    /// A closed IfcTriangulatedFaceSet (the same triangles as glTF/CityGML).
    Tessellated,
}

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    wellbim export --db city.gpkg --format ifc -o network.ifc\n  \
    wellbim export --db city.gpkg --format ifc --ifc-schema IFC4 --id W-001 --id W-002 -o two.ifc\n  \
    wellbim export --db city.gpkg --format citygml --citygml 3.0 --bbox 499990,3399990,500100,3400010 -o area.gml\n  \
    wellbim export --db city.gpkg --format gltf -o network.gltf      (writes network.gltf + network.bin)\n  \
    wellbim export --db city.gpkg --format ifc,citygml,gltf -o out/network   (out/network.ifc, .gml, .glb)\n\n\
    With one format, -o is the file (or a directory: FILE is then wellbim.<ext> in it). With several,\n\
    -o is a base path whose extension is replaced per format, or an existing directory.\n\
    Files are written to a temporary name and renamed: an error never leaves a partial file.\n\
    Check the outputs with ../shared/validators/validate FILE.")]
pub struct ExportArgs {
    /// The asset database (GeoPackage).
    #[arg(long, default_value = "city.gpkg")]
    pub db: PathBuf,
    /// Output format(s): repeat or separate with commas.
    #[arg(long, value_enum, required = true, value_delimiter = ',')]
    pub format: Vec<Format>,
    /// Export only these well ids (repeatable); their cables, ports, links and runs come along.
    #[arg(long = "id")]
    pub ids: Vec<String>,
    /// Export only wells whose footprint meets this box: minE,minN,maxE,maxN (CRS units).
    #[arg(long)]
    pub bbox: Option<String>,
    /// Output file (or base path / directory, see below).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// IFC schema: IFC4X3_ADD2 (default) or IFC4 for older BIM tools.
    #[arg(long, default_value = "IFC4X3_ADD2")]
    pub ifc_schema: String,
    /// IFC chamber body representation.
    #[arg(long, value_enum, default_value = "extrusion")]
    pub ifc_body: Body,
    /// CityGML version: 2.0 (with the Utility Network ADE, default) or 3.0.
    #[arg(long, default_value = "2.0")]
    pub citygml: String,
}

fn parse_bbox(s: &str) -> Result<[f64; 4]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| UsageError(format!("--bbox `{s}`: expected minE,minN,maxE,maxN")))?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err(UsageError(format!("--bbox `{s}`: expected minE,minN,maxE,maxN")).into());
    }
    Ok([v[0], v[1], v[2], v[3]])
}

/// Output path for one format.
fn target(output: &Path, f: Format, several: bool) -> PathBuf {
    if output.is_dir() {
        return output.join(format!("wellbim.{}", f.extension()));
    }
    if several {
        output.with_extension(f.extension())
    } else {
        output.to_path_buf()
    }
}

pub fn run(args: ExportArgs, out: &Output) -> Result<()> {
    let schema: IfcSchema = args.ifc_schema.parse().map_err(UsageError)?;
    let version: CityGmlVersion = args.citygml.parse().map_err(UsageError)?;
    let bbox = args.bbox.as_deref().map(parse_bbox).transpose()?;
    let mut formats = args.format.clone();
    formats.dedup();
    let several = formats.len() > 1;
    // refuse before any work when two formats would write the same file
    let targets: Vec<PathBuf> = formats
        .iter()
        .map(|&f| target(&args.output, f, several))
        .collect();
    for (i, t) in targets.iter().enumerate() {
        if targets[..i].contains(t) {
            return Err(UsageError(format!("two formats would both write {}", t.display())).into());
        }
    }

    let db = Database::open_existing(&args.db)?;
    let assets = db.load_assets(&Selection {
        ids: args.ids.clone(),
        bbox,
    })?;
    let missing: Vec<&String> = args
        .ids
        .iter()
        .filter(|id| !assets.wells.iter().any(|w| &w.id == *id))
        .collect();
    if !missing.is_empty() {
        return Err(wellbim::Error::Invalid(format!(
            "{}: unknown well id(s) {} (see `wellbim query --db {}`)",
            args.db.display(),
            missing
                .iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", "),
            args.db.display()
        ))
        .into());
    }
    if assets.wells.is_empty() {
        let what = match (&bbox, args.ids.is_empty()) {
            (Some(b), _) => format!("no well meets --bbox {},{},{},{}", b[0], b[1], b[2], b[3]),
            (None, false) => "no well matches the --id selection".to_string(),
            (None, true) => "the database holds no wells (import scans first)".to_string(),
        };
        return Err(
            wellbim::Error::Invalid(format!("{}: nothing to export: {what}", args.db.display())).into(),
        );
    }

    let mut results: Vec<(PathBuf, ExportStats)> = Vec::new();
    for (&f, path) in formats.iter().zip(&targets) {
        let st = match f {
            Format::Ifc => ifc::write(
                path,
                &assets,
                &IfcOptions {
                    schema,
                    body: match args.ifc_body {
                        Body::Extrusion => ChamberBody::Extrusion,
                        Body::Tessellated => ChamberBody::Tessellated,
                    },
                    ..Default::default()
                },
            )?,
            Format::Citygml => citygml::write(
                path,
                &assets,
                &CityGmlOptions {
                    version,
                    ..Default::default()
                },
            )?,
            Format::Gltf => gltf::write(path, &assets, &GltfOptions::default())?,
        };
        results.push((path.clone(), st));
    }
    let value: Vec<serde_json::Value> = results
        .iter()
        .map(|(p, s)| serde_json::json!({"file": p, "stats": s}))
        .collect();
    out.emit(&value, || {
        let mut s = String::new();
        for (p, st) in &results {
            s.push_str(&format!(
                "{}: {} ({} wells, {} cables, {} ports, {} links, {} runs, {:.1} kB)\n",
                p.display(),
                st.format,
                st.wells,
                st.cables,
                st.ports,
                st.links,
                st.runs,
                st.bytes as f64 / 1024.0
            ));
            for k in &st.skipped {
                s.push_str(&format!("  left out: {k}\n"));
            }
        }
        s
    })
}
