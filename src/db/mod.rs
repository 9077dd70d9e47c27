//! The asset database: a GeoPackage (SQLite) with georeferenced wells, cables and their topology.

pub mod assets;
