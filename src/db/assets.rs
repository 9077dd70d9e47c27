//! Georeferenced assets as the database stores them and the exporters read them.
//! All coordinates are in the project CRS (projected, metres): E, N, H.

use crate::types::WellKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The coordinate reference system of an asset set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrsInfo {
    /// EPSG code, e.g. 4547.
    pub epsg: u32,
    /// Human name, e.g. "CGCS2000 / 3-degree Gauss-Kruger CM 114E".
    pub name: String,
    /// OGC WKT (1) definition.
    pub wkt: String,
    /// proj4 definition string.
    pub proj4: String,
}

/// The manhole neck in the CRS.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NeckAsset {
    /// Centre (E, N).
    pub center: [f64; 2],
    pub radius: f64,
    /// Elevation of the top of the shaft.
    pub top_elevation: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WellAsset {
    pub id: String,
    pub kind: WellKind,
    /// Floor outline (E, N) counter-clockwise, not repeated at the end, at `floor_elevation`.
    pub footprint: Vec<[f64; 2]>,
    pub floor_elevation: f64,
    pub ceiling_elevation: f64,
    pub height: f64,
    pub area: f64,
    pub neck: Option<NeckAsset>,
    pub wall_thickness: Option<f64>,
    /// ISO 8601 date of the survey.
    pub surveyed: String,
    pub source_file: String,
    pub source_sha256: String,
    /// The alpha chosen for the floor contour.
    pub alpha: f64,
    /// Reconstruction quality metrics (point counts, georeferencing RMS, ...).
    pub quality: BTreeMap<String, f64>,
    /// User attributes (`--attr key=value`).
    pub attrs: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CableAsset {
    pub id: String,
    pub well_id: String,
    pub radius: f64,
    pub length: f64,
    /// Centreline (E, N, H).
    pub centerline: Vec<[f64; 3]>,
    /// The cable run this cable belongs to, if any.
    pub run_id: Option<String>,
}

/// Where a cable passes through a well's wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PortAsset {
    pub id: String,
    pub well_id: String,
    pub cable_id: String,
    pub position: [f64; 3],
    /// Unit direction pointing out of the well.
    pub direction: [f64; 3],
    pub radius: f64,
    /// Length (m) of the cable's continuation to this port that the scan did not see (0: seen up
    /// to the wall). Widens the port's tolerances in the network matching.
    #[serde(default)]
    pub unseen: f64,
    /// For a port continued far over an unseen stretch while its cable climbed or descended: the
    /// height (m, CRS) the cable came from. Its duct lies between this and `position`'s height
    /// (a rise over other cables comes back down; a ramp to another rack does not), and the
    /// network matching measures the port's height against that range. None: `position` says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<f64>,
}

/// A duct joining a port of one well to a port of another.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkAsset {
    pub id: String,
    pub port_a: String,
    pub port_b: String,
    /// 0..=1; 1 for links the user confirmed.
    pub confidence: f64,
    /// "auto" (found by matching) or "user" (set with `wellbim network link`).
    pub origin: String,
}

/// One logical cable through several wells, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CableRun {
    pub id: String,
    /// Cable ids in order along the run.
    pub cables: Vec<String>,
    /// Well ids in the same order.
    pub wells: Vec<String>,
}

/// Everything an exporter needs, selected from the database.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AssetSet {
    pub crs: CrsInfo,
    pub wells: Vec<WellAsset>,
    pub cables: Vec<CableAsset>,
    pub ports: Vec<PortAsset>,
    pub links: Vec<LinkAsset>,
    pub runs: Vec<CableRun>,
}
