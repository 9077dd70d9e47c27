//! With the `proj` feature: the PROJ library and the pure-Rust proj4rs path agree within 1 mm on
//! the same points, for CGCS2000 Gauss-Kruger and UTM zones, in both directions.
//!
//! `cargo test --release --features proj --test db_georef_proj`
#![cfg(feature = "proj")]

use wellbim::georef::Crs;

/// Ground distance (m) between two lon/lat points in degrees (local sphere, enough at mm level).
fn ground_m(a: [f64; 2], b: [f64; 2]) -> f64 {
    let r = 6_371_000.0;
    let lat = 0.5 * (a[1] + b[1]).to_radians();
    let dx = (a[0] - b[0]).to_radians() * r * lat.cos();
    let dy = (a[1] - b[1]).to_radians() * r;
    (dx * dx + dy * dy).sqrt()
}

/// A grid of projected points over a CRS's area: eastings around its false easting, northings
/// over the latitudes it is used at.
fn grid(e0: f64, n_range: [f64; 2]) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for i in 0..7 {
        for j in 0..7 {
            let e = e0 - 150_000.0 + 50_000.0 * i as f64 + 0.123;
            let n = n_range[0] + (n_range[1] - n_range[0]) * j as f64 / 6.0 + 0.456;
            v.push([e, n]);
        }
    }
    v
}

#[test]
fn proj_and_proj4rs_agree_within_a_millimetre() {
    // (EPSG, false easting, northing range)
    let cases: [(u32, f64, [f64; 2]); 5] = [
        (4547, 500_000.0, [2_000_000.0, 5_000_000.0]), // CGCS2000 GK CM 114E
        (4548, 500_000.0, [2_000_000.0, 5_000_000.0]), // CGCS2000 GK CM 117E
        (4527, 39_500_000.0, [2_500_000.0, 5_000_000.0]), // CGCS2000 GK zone 39 (zone-prefixed easting)
        (32650, 500_000.0, [200_000.0, 6_000_000.0]),  // WGS 84 / UTM 50N
        (32633, 500_000.0, [4_000_000.0, 7_500_000.0]), // WGS 84 / UTM 33N
    ];
    for (epsg, e0, nr) in cases {
        let crs = Crs::from_epsg(epsg).unwrap();
        let pts = grid(e0, nr);
        let a = crs.to_lonlat_proj4rs(&pts).unwrap();
        let b = crs.to_lonlat(&pts).unwrap();
        let worst_inv = a
            .iter()
            .zip(&b)
            .map(|(x, y)| ground_m(*x, *y))
            .fold(0.0, f64::max);
        let fa = crs.from_lonlat_proj4rs(&a).unwrap();
        let fb = crs.from_lonlat(&a).unwrap();
        let worst_fwd = fa
            .iter()
            .zip(&fb)
            .map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        // and each path round-trips onto the input
        let round = fb
            .iter()
            .zip(&pts)
            .map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        println!(
            "EPSG:{epsg} ({}): {} points, projected→lon/lat worst {:.2e} m, lon/lat→projected worst {:.2e} m, PROJ round trip {:.2e} m",
            crs.name,
            pts.len(),
            worst_inv,
            worst_fwd,
            round
        );
        assert!(
            worst_inv < 1e-3,
            "EPSG:{epsg}: inverse paths differ by {worst_inv} m"
        );
        assert!(
            worst_fwd < 1e-3,
            "EPSG:{epsg}: forward paths differ by {worst_fwd} m"
        );
        assert!(round < 1e-3, "EPSG:{epsg}: PROJ round trip {round} m");
    }
}

#[test]
fn proj_path_refuses_what_the_default_path_refuses() {
    assert!(Crs::from_epsg(4326).is_err());
    assert!(Crs::from_epsg(999_999).is_err());
    // the PROJ path is the one `to_lonlat` takes with the feature on
    let c = Crs::from_epsg(4547).unwrap();
    let ll = c.to_lonlat(&[[500_000.0, 3_400_000.0]]).unwrap();
    assert!((ll[0][0] - 114.0).abs() < 1e-9, "{ll:?}");
}
