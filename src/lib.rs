//! # wellbim
//!
//! Turns terrestrial laser scans of underground cable wells into georeferenced BIM/GIS assets.
//!
//! The modules follow the data's way through the tool: [`io`] reads scans, [`cloud`] holds them,
//! [`filter`] cleans them, [`segment`] splits the chamber shell from what is inside it, [`skeleton`]
//! turns cable points into centrelines, [`contour`] finds the floor outline, [`model`] builds meshes
//! and solids, [`georef`] places the well on the map, [`db`] stores assets in a GeoPackage, and
//! [`export`] writes IFC, CityGML and glTF. [`pipeline`] runs the reconstruction stages in order;
//! [`sample`] makes synthetic scans with exact ground truth.

pub mod cloud;
pub mod contour;
pub mod db;
pub mod deadline;
pub mod demo;
pub mod error;
pub mod eval;
pub mod filter;
pub mod georef;
pub mod io;
pub mod pipeline;
pub mod progress;
pub mod rng;
pub mod sample;
pub mod segment;
pub mod skeleton;
pub mod types;

pub use cloud::{Bounds, PointCloud};
pub use error::{Error, Position, Result};
pub use progress::Progress;
pub use types::{Neck, WellKind};
pub mod export;
pub mod model;
