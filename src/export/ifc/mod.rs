//! IFC export with our own STEP writer, in layers: value encoding and the entity arena
//! ([`step`]), deterministic GlobalIds ([`guid`]), then the model ([`build`]): project, units and
//! contexts, georeferencing (IfcMapConversion + IfcProjectedCRS), the spatial tree, chambers,
//! cables, ports and their connections, systems and property sets.

pub mod build;
pub mod guid;
pub mod step;

use super::{prepare, write_bytes, ExportStats};
use crate::db::assets::AssetSet;
use crate::error::Result;
use crate::model::ChamberOptions;
use std::path::Path;

/// The IFC schema to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IfcSchema {
    /// IFC 4.3 ADD2 (ISO 16739-1:2024): the default.
    #[default]
    Ifc4x3Add2,
    /// IFC4 ADD2 TC1, for older BIM tools.
    Ifc4,
}

impl IfcSchema {
    pub fn identifier(&self) -> &'static str {
        match self {
            IfcSchema::Ifc4x3Add2 => "IFC4X3_ADD2",
            IfcSchema::Ifc4 => "IFC4",
        }
    }
}

impl std::str::FromStr for IfcSchema {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_uppercase().replace(['.', ' '], "").as_str() {
            "IFC4X3" | "IFC4X3ADD2" | "IFC4X3_ADD2" | "IFC43" => Ok(IfcSchema::Ifc4x3Add2),
            "IFC4" => Ok(IfcSchema::Ifc4),
            _ => Err(format!("unknown IFC schema `{s}` (expected IFC4X3_ADD2 or IFC4)")),
        }
    }
}

/// How chamber bodies are represented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChamberBody {
    /// IfcExtrudedAreaSolid of the floor outline plus an extruded circle for the neck: editable
    /// parametric geometry (the default).
    #[default]
    Extrusion,
    /// One closed IfcTriangulatedFaceSet of the chamber solid with the neck: the same triangles
    /// as the glTF and CityGML exports.
    Tessellated,
}

#[derive(Debug, Clone, PartialEq)]
pub struct IfcOptions {
    pub schema: IfcSchema,
    pub body: ChamberBody,
    pub project_name: String,
    /// FILE_NAME time stamp; default: the latest survey date of the wells (keeps output
    /// deterministic).
    pub timestamp: Option<String>,
    pub author: String,
    pub organization: String,
    pub chamber: ChamberOptions,
}

impl Default for IfcOptions {
    fn default() -> Self {
        IfcOptions {
            schema: IfcSchema::default(),
            body: ChamberBody::default(),
            project_name: "wellbim cable wells".into(),
            timestamp: None,
            author: "wellbim".into(),
            organization: "wellbim".into(),
            chamber: ChamberOptions::default(),
        }
    }
}

/// The IFC file as a string. `file_name` goes into the header.
pub fn to_string(set: &AssetSet, opts: &IfcOptions, file_name: &str) -> Result<(String, ExportStats)> {
    let prep = prepare(set, &opts.chamber)?;
    let (text, mut stats) = build::build(&prep, opts, file_name);
    stats.bytes = text.len() as u64;
    Ok((text, stats))
}

/// Writes `path` atomically.
pub fn write(path: &Path, set: &AssetSet, opts: &IfcOptions) -> Result<ExportStats> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "wellbim.ifc".into());
    let (text, mut stats) = to_string(set, opts, &name)?;
    stats.bytes = write_bytes(path, text.as_bytes())?;
    Ok(stats)
}
