//! IFC export: structure, determinism, both schemas and both chamber bodies through the
//! independent validator (IfcOpenShell schema + EXPRESS rules + geometry), and errors.

mod export_support;

use export_support::{out_dir, validate};
use wellbim::export::ifc::{self, ChamberBody, IfcOptions, IfcSchema};
use wellbim::export::sample::sample_network;

#[test]
fn ifc_contains_every_asset_and_is_deterministic() {
    let set = sample_network(2);
    let (a, stats) = ifc::to_string(&set, &IfcOptions::default(), "t.ifc").unwrap();
    let (b, _) = ifc::to_string(&set, &IfcOptions::default(), "t.ifc").unwrap();
    assert_eq!(a, b, "same input must give byte-identical IFC");
    assert_eq!(stats.wells, 2);
    assert_eq!(stats.cables, 3);
    assert_eq!(stats.ports, 5);
    assert_eq!(stats.links, 1);
    assert_eq!(stats.runs, 1);
    assert!(a.contains("FILE_SCHEMA(('IFC4X3_ADD2'));"));
    assert_eq!(a.matches("=IFCDISTRIBUTIONCHAMBERELEMENT(").count(), 2);
    assert_eq!(a.matches("=IFCCABLESEGMENT(").count(), 3);
    assert_eq!(a.matches("=IFCDISTRIBUTIONPORT(").count(), 5);
    assert_eq!(a.matches("=IFCRELCONNECTSPORTS(").count(), 1);
    assert_eq!(a.matches("=IFCDISTRIBUTIONSYSTEM(").count(), 1);
    assert!(a.contains("IFCPROJECTEDCRS('EPSG:4547'"));
    assert!(a.contains("'Pset_DistributionChamberElementTypeManhole'"));
    assert!(a.contains("'Qto_DistributionChamberElementBaseQuantities'"));
    assert!(a.contains("'Pset_CableSegmentTypeCableSegment'"));
    assert!(a.contains("'WellBIM_Reconstruction'"));
}

#[test]
fn ifc_all_variants_validate_clean() {
    let dir = out_dir("ifc_variants");
    let set = sample_network(2);
    let mut files = Vec::new();
    for (schema, body, name) in [
        (IfcSchema::Ifc4x3Add2, ChamberBody::Extrusion, "net_4x3.ifc"),
        (IfcSchema::Ifc4, ChamberBody::Extrusion, "net_ifc4.ifc"),
        (
            IfcSchema::Ifc4x3Add2,
            ChamberBody::Tessellated,
            "net_4x3_tess.ifc",
        ),
    ] {
        let p = dir.join(name);
        let opts = IfcOptions {
            schema,
            body,
            ..Default::default()
        };
        let st = ifc::write(&p, &set, &opts).unwrap();
        assert_eq!(st.bytes, std::fs::metadata(&p).unwrap().len());
        files.push(p);
    }
    // the rule checks take a while per file: run them side by side
    std::thread::scope(|s| {
        let hs: Vec<_> = files.iter().map(|p| s.spawn(move || validate(p))).collect();
        for h in hs {
            h.join().unwrap();
        }
    });
}

#[test]
fn ifc_errors_leave_no_file() {
    let dir = out_dir("ifc_errors");
    let mut empty = sample_network(1);
    empty.wells.clear();
    empty.cables.clear();
    let p = dir.join("empty.ifc");
    let e = ifc::write(&p, &empty, &IfcOptions::default()).unwrap_err();
    assert!(e.to_string().contains("nothing to export"), "{e}");
    assert!(!p.exists());
    let bad = dir.join("no/such/dir/x.ifc");
    let e = ifc::write(&bad, &sample_network(1), &IfcOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no/such/dir"), "{e}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}
