//! The reconstruction pipeline.

pub mod types;
