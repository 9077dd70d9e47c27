//! CityGML export (in progress).
