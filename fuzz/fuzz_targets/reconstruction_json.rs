#![no_main]
//! The reconstruction JSON that `wellbim import` accepts in place of a scan, and the database's
//! georeferencing of whatever it accepts (footprint, shell, ports).
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use wellbim::db::{georeference, Georef, WellInput};
use wellbim::georef::{Crs, Transform};

fuzz_target!(|data: &[u8]| {
    let p = wellbim_fuzz::file(data, "reconstruction.json");
    let Ok(rec) = wellbim::io::read_reconstruction(&p) else { return };
    static CRS: OnceLock<Crs> = OnceLock::new();
    let crs = CRS.get_or_init(|| Crs::from_epsg(4547).expect("EPSG:4547"));
    let input = WellInput {
        id: "W-FUZZ".into(),
        reconstruction: rec,
        crs: crs.clone(),
        georef: Georef {
            method: "origin-yaw".into(),
            transform: Transform::from_origin_yaw([500000.0, 3400000.0, 20.0], 30.0),
            rms: None,
            residuals: Vec::new(),
        },
        surveyed: "2026-01-01".into(),
        source_file: "fuzz.json".into(),
        attrs: Default::default(),
        params: serde_json::Value::Null,
    };
    let _ = georeference(&input);
});
