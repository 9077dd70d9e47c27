//! The demo end to end (`wellbim demo`, library side): sample scans → reconstruction → street
//! network → GeoPackage → IFC / CityGML / glTF. Every export of the demo network is written, in
//! every schema version and container, and checked by the independent validators (when
//! `WELLBIM_VALIDATORS` is set; the test says so when they are skipped).

mod export_support;

use export_support::{out_dir, validate};
use wellbim::db::{Database, Selection};
use wellbim::demo::{self, DemoOptions};
use wellbim::export::citygml::{self, CityGmlOptions, CityGmlVersion};
use wellbim::export::gltf::{self, GltfOptions};
use wellbim::export::ifc::{self, ChamberBody, IfcOptions, IfcSchema};
use wellbim::progress::Progress;

#[test]
fn demo_network_exports_in_every_format_and_version_validate() {
    let dir = out_dir("demo");
    let opts = DemoOptions {
        out: dir.clone(),
        ..Default::default()
    };
    let report = demo::run(&opts, &Progress::hidden()).expect("demo runs");
    assert_eq!(report.scans.len(), 4);
    let net = report.network.as_ref().expect("the demo builds a street network");
    assert!(
        net.failed.is_empty(),
        "wells that failed to import: {:?}",
        net.failed
    );
    assert_eq!(net.imported.len(), net.wells);
    // the links against the truth (1M-point scans): every true link, no false one, every run as
    // in the truth. Since session 18 the network's truth is physical (every duct a cable leaves
    // through leads to the well it arrives in): 10 true ducts. W-001/c2 is seen over its middle
    // only and lost at the top of its rise over the others: its port, continued 3.4 m, lies 0.7 m
    // above its duct, and pairs only through its height range (the height it rose from, stored as
    // the port's `level`, docs/database.md); session 22 found it, 9 of 10 before.
    let sc = &net.score;
    println!("demo network: {sc:?}");
    assert!(sc.false_links.is_empty(), "false links {:?}", sc.false_links);
    assert_eq!(sc.true_links, 10, "the demo network's true ducts");
    assert_eq!(sc.correct_links, sc.true_links, "true links found");
    assert_eq!(sc.correct_runs, sc.true_runs, "runs as in the truth");
    assert_eq!(sc.found_runs, sc.true_runs, "runs found");
    assert_eq!(net.exports.len(), 3);
    for (path, r) in &net.exports {
        assert!(r.is_ok(), "demo export {} failed: {:?}", path.display(), r);
    }

    let mut files: Vec<std::path::PathBuf> = net.exports.iter().map(|(p, _)| p.clone()).collect();
    files.push(net.db.clone());
    // the other schema versions and containers, from the same database
    let db = Database::open_existing(&net.db).unwrap();
    let assets = db.load_assets(&Selection::default()).unwrap();
    assert_eq!(assets.wells.len(), net.wells);
    // the height range of the port lost on its rise came back from the database: below the port
    let ranged: Vec<_> = assets.ports.iter().filter(|p| p.level.is_some()).collect();
    assert!(
        ranged
            .iter()
            .any(|p| p.unseen > 3.0 && p.position[2] - p.level.unwrap() > 0.5),
        "{ranged:?}"
    );
    for (schema, body, name) in [
        (IfcSchema::Ifc4, ChamberBody::Extrusion, "city_ifc4.ifc"),
        (IfcSchema::Ifc4x3Add2, ChamberBody::Tessellated, "city_tess.ifc"),
    ] {
        let p = dir.join(name);
        ifc::write(
            &p,
            &assets,
            &IfcOptions {
                schema,
                body,
                ..Default::default()
            },
        )
        .unwrap();
        files.push(p);
    }
    let p = dir.join("city3.gml");
    citygml::write(
        &p,
        &assets,
        &CityGmlOptions {
            version: CityGmlVersion::V3,
            ..Default::default()
        },
    )
    .unwrap();
    files.push(p);
    let p = dir.join("city.gltf");
    gltf::write(&p, &assets, &GltfOptions::default()).unwrap();
    files.push(p);

    for f in &files {
        assert!(f.exists(), "{} was not written", f.display());
        validate(f);
    }
}
