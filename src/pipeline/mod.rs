//! The reconstruction pipeline: read → clean → segment → contour → cables, with stage timings.

pub mod types;
