//! Ground truth written next to every sample scan (`NAME.truth.json`), in the same frame as the points.

use crate::types::{Neck, WellKind};
use serde::{Deserialize, Serialize};

pub const TRUTH_SCHEMA: &str = "wellbim.truth/1";

/// Per-point class codes, stored in the sample cloud as the extra attribute `label`
/// (and as the PLY property `label`). The extra attribute `instance` holds the cable index
/// (0-based, into [`Truth::cables`]) for cable points and -1 elsewhere.
pub mod label {
    pub const FLOOR: u8 = 0;
    pub const CEILING: u8 = 1;
    pub const WALL: u8 = 2;
    pub const NECK: u8 = 3;
    pub const CABLE: u8 = 4;
    pub const LADDER: u8 = 5;
    pub const BRACKET: u8 = 6;
    pub const CLUTTER: u8 = 7;
    pub const MIST: u8 = 8;
    pub const OUTLIER: u8 = 9;
    pub const NAMES: [&str; 10] = [
        "floor", "ceiling", "wall", "neck", "cable", "ladder", "bracket", "clutter", "mist", "outlier",
    ];
}

/// A true cable: its radius and centreline in the scan frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthCable {
    pub id: String,
    pub radius: f64,
    /// Densely sampled centreline (≤ 2 cm spacing), from one wall to another.
    pub centerline: Vec<[f64; 3]>,
    /// Stretches along the centreline (arc length from its start, metres) where the scan has no
    /// points of this cable on purpose (simulated missing data, often at bends).
    pub gaps: Vec<[f64; 2]>,
    /// Index of the arm the cable enters from and leaves to (into [`Truth::arms`]).
    pub arms: [usize; 2],
    /// How the cable is carried: `floor` (lies on the floor), `rack` (rests on bracket arms) or
    /// `hanging` (free span between its ducts).
    #[serde(default)]
    pub support: String,
    /// Indices of cables this one lies against along its run (tangent bundle partners).
    #[serde(default)]
    pub touching: Vec<usize>,
}

/// An arm of the well: the direction a duct wall faces, at the arm's end wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthArm {
    /// Centre of the arm's end wall in plan.
    pub end_center: [f64; 2],
    /// Unit outward direction of the end wall (plan).
    pub direction: [f64; 2],
    pub width: f64,
}

/// A scanner station in the output frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthStation {
    pub position: [f64; 3],
    pub points: usize,
    /// Direction of the scanner's zero azimuth in the output frame (degrees from +x, CCW).
    #[serde(default)]
    pub heading_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    pub schema: String,
    pub name: String,
    pub kind: WellKind,
    pub seed: u64,
    pub floor_z: f64,
    pub ceiling_z: f64,
    pub height: f64,
    /// The floor outline (inner wall faces), counter-clockwise, not repeated at the end; curved parts
    /// sampled at ≤ 1 cm.
    pub outline: Vec<[f64; 2]>,
    pub area: f64,
    pub neck: Neck,
    pub arms: Vec<TruthArm>,
    pub cables: Vec<TruthCable>,
    pub stations: Vec<TruthStation>,
    /// Rotation about z (degrees) from the well's design frame to the scan frame.
    pub yaw_deg: f64,
    /// Range noise standard deviation used (metres).
    pub noise: f64,
    pub points: usize,
    /// Points per class, indexed by the codes in [`label`].
    pub label_counts: Vec<usize>,
}
