//! Synthetic terrestrial-laser scans of cable wells with exact ground truth.

pub mod truth;
