//! Shared vocabulary of the stages: well kinds and the manhole neck.

use serde::{Deserialize, Serialize};

/// The kind of a cable well, by its floor plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WellKind {
    /// Two arms in line (a rectangle).
    Straight,
    /// Two arms at an angle (an L).
    Corner,
    /// Three arms (a T).
    Tee,
    /// Four arms (a +).
    Cross,
    /// None of the above.
    Irregular,
}

impl WellKind {
    pub const SAMPLE_KINDS: [WellKind; 4] = [
        WellKind::Straight,
        WellKind::Corner,
        WellKind::Tee,
        WellKind::Cross,
    ];

    pub fn as_str(&self) -> &'static str {
        match self {
            WellKind::Straight => "straight",
            WellKind::Corner => "corner",
            WellKind::Tee => "tee",
            WellKind::Cross => "cross",
            WellKind::Irregular => "irregular",
        }
    }

    /// Number of arms (cable entry directions) of the kind; 0 for irregular.
    pub fn arms(&self) -> usize {
        match self {
            WellKind::Straight | WellKind::Corner => 2,
            WellKind::Tee => 3,
            WellKind::Cross => 4,
            WellKind::Irregular => 0,
        }
    }
}

impl std::fmt::Display for WellKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for WellKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "straight" => Ok(WellKind::Straight),
            "corner" => Ok(WellKind::Corner),
            "tee" => Ok(WellKind::Tee),
            "cross" | "four-way" => Ok(WellKind::Cross),
            "irregular" => Ok(WellKind::Irregular),
            _ => Err(format!(
                "unknown well kind `{s}` (expected straight, corner, tee, cross or irregular)"
            )),
        }
    }
}

/// The manhole neck: a vertical shaft above an opening in the ceiling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Neck {
    /// Centre of the opening in plan (x, y).
    pub center: [f64; 2],
    pub radius: f64,
    /// Elevation of the top of the shaft.
    pub top_z: f64,
}
