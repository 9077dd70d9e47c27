//! Georeferencing: from a scan's own frame to a projected CRS.
//!
//! A scan is georeferenced either by surveyed control points ([`fit_control_points`], rigid or
//! 7-parameter Helmert, with residuals and RMS) or by the scanner's origin and heading
//! ([`Transform::from_origin_yaw`]). The CRS is an EPSG code validated by [`Crs::from_epsg`].

mod crs;
mod transform;

pub use crs::{Crs, WGS84_PROJ4};
pub use transform::{
    fit_control_points, parse_control_points, read_control_points, ControlPoint, Fit, FitOptions, Residual,
    Transform,
};
