//! The reconstruction result: the contract of `wellbim reconstruct --json` (documented in
//! `schema/reconstruction.schema.json`). Coordinates are in the input file's frame, metres.

use crate::types::{Neck, WellKind};
use serde::{Deserialize, Serialize};

pub const RECONSTRUCTION_SCHEMA: &str = "wellbim.reconstruction/1";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reconstruction {
    pub schema: String,
    pub source: Source,
    pub chamber: Chamber,
    pub cables: Vec<Cable>,
    pub stages: Vec<StageTiming>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Source {
    pub path: String,
    pub points: usize,
    pub sha256: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chamber {
    pub kind: WellKind,
    pub floor_z: f64,
    pub ceiling_z: f64,
    pub height: f64,
    /// Floor outline, counter-clockwise, not repeated at the end.
    pub contour: Vec<[f64; 2]>,
    /// The outline vectorised into lines and arcs, in order, end of one = start of the next.
    pub segments: Vec<Segment>,
    pub area: f64,
    pub perimeter: f64,
    pub alpha: AlphaInfo,
    pub neck: Option<Neck>,
    pub wall_thickness: Option<f64>,
}

/// One piece of the vectorised outline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Segment {
    Line {
        start: [f64; 2],
        end: [f64; 2],
    },
    /// A circular arc from `start` to `end` around `center`; `ccw` tells the sweep direction.
    Arc {
        start: [f64; 2],
        end: [f64; 2],
        center: [f64; 2],
        radius: f64,
        ccw: bool,
    },
}

/// How the alpha of the floor's alpha shape was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlphaInfo {
    /// The alpha used for the contour (metres: the circumradius limit of kept triangles).
    pub chosen: f64,
    /// The smallest alpha passing boundary condition checking (one component, all points inside).
    pub boundary_check: f64,
    /// The curvature complexity curve: (alpha, complexity) pairs from `boundary_check` upwards.
    pub curve: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cable {
    pub id: String,
    pub radius: f64,
    pub length: f64,
    pub centerline: Vec<[f64; 3]>,
    pub ends: Vec<CableEnd>,
}

/// Where a cable meets the chamber wall (its duct entry).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CableEnd {
    pub point: [f64; 3],
    /// Index into `chamber.segments` of the wall piece the cable enters through, when it reaches one.
    pub wall: Option<usize>,
    /// Unit direction pointing out of the chamber along the cable.
    pub direction: [f64; 3],
    /// Length (m) of the centreline's last stretch up to `point` that no scan point supports: the
    /// straight continuation of the cable to its wall. 0 when the cable was seen up to its end.
    /// The further a duct entry was continued, the less its place on the wall and its direction
    /// are known (the network matching allows for it).
    #[serde(default)]
    pub unseen: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    pub name: String,
    pub ms: f64,
    pub points_in: usize,
    pub points_out: usize,
}
