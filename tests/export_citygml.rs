//! CityGML export: 2.0 + Utility Network ADE and 3.0, through the independent XSD + geometry
//! validator; determinism; closed outward solids.

mod export_support;

use export_support::{out_dir, validate};
use wellbim::export::citygml::{self, CityGmlOptions, CityGmlVersion};
use wellbim::export::sample::sample_network;

#[test]
fn citygml_both_versions_validate_clean_and_are_deterministic() {
    let dir = out_dir("citygml");
    let set = sample_network(3);
    let mut files = Vec::new();
    for (v, name) in [
        (CityGmlVersion::V2Utility, "net_cg2.gml"),
        (CityGmlVersion::V3, "net_cg3.gml"),
    ] {
        let opts = CityGmlOptions {
            version: v,
            ..Default::default()
        };
        let p = dir.join(name);
        let st = citygml::write(&p, &set, &opts).unwrap();
        assert_eq!(st.wells, 3);
        assert_eq!(st.cables, 4);
        assert_eq!(st.ports, 7);
        assert_eq!(st.links, 2);
        let (again, _) = citygml::to_string(&set, &opts).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            again,
            "CityGML must be deterministic"
        );
        assert!(again.contains("urn:ogc:def:crs:EPSG::4547"));
        files.push(p);
    }
    std::thread::scope(|s| {
        let hs: Vec<_> = files.iter().map(|p| s.spawn(move || validate(p))).collect();
        for h in hs {
            h.join().unwrap();
        }
    });
}
