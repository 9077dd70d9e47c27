//! IFC round trip: export, read back with IfcOpenShell (tests/ifc_roundtrip.py, run with the
//! validators' python) and find the same wells, cables, ports, links and runs, with chamber
//! volumes within 1 % of the solids' and chambers back in place on the map.

mod export_support;

use export_support::{out_dir, validators_python};
use serde_json::json;
use std::collections::BTreeMap;
use std::process::Command;
use wellbim::export::ifc::{self, ChamberBody, IfcOptions, IfcSchema};
use wellbim::export::prepare;
use wellbim::export::sample::sample_network;
use wellbim::model::ChamberOptions;

#[test]
fn ifc_reads_back_with_same_assets_and_volumes() {
    let set = sample_network(4);
    let prep = prepare(&set, &ChamberOptions::default()).unwrap();
    let mut wells = BTreeMap::new();
    for w in &prep.wells {
        let (mut lo, mut hi) = w.mesh.bounds().unwrap();
        // the solid's volume is the exact prism volume of the cleaned outline and neck polygon
        assert!((w.volume - w.shape.volume()).abs() < 1e-9);
        // with a wall thickness the IFC body is the concrete structure around that space
        let (st, _) = w
            .structure
            .as_ref()
            .expect("the sample network has wall thicknesses");
        for p in &st.outer {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        lo[2] = w.shape.floor - st.thickness;
        hi[2] = hi[2].max(w.shape.ceiling + st.roof);
        wells.insert(
            w.asset.id.clone(),
            json!({"volume": st.volume(&w.shape), "bbox_min": lo, "bbox_max": hi}),
        );
    }
    let cables: BTreeMap<_, _> = set
        .cables
        .iter()
        .map(|c| (c.id.clone(), json!({"radius": c.radius})))
        .collect();
    let ports: BTreeMap<_, _> = set
        .ports
        .iter()
        .map(|p| (p.id.clone(), p.well_id.clone()))
        .collect();
    let links: Vec<_> = set.links.iter().map(|l| json!([l.port_a, l.port_b])).collect();
    let runs: BTreeMap<_, _> = set
        .runs
        .iter()
        .map(|r| {
            let mut m = r.cables.clone();
            m.extend(r.wells.iter().cloned());
            (r.id.clone(), m)
        })
        .collect();
    let expected = json!({"epsg": set.crs.epsg, "wells": wells, "cables": cables, "ports": ports,
                          "links": links, "runs": runs});
    let dir = out_dir("ifc_roundtrip");
    let exp_path = dir.join("expected.json");
    std::fs::write(&exp_path, serde_json::to_vec_pretty(&expected).unwrap()).unwrap();

    let Some(py) = validators_python() else {
        eprintln!("SKIPPED: IFC round trip (no validators python; run /work/shared/validators/setup.sh or set WELLBIM_VALIDATORS_HOME)");
        return;
    };
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ifc_roundtrip.py");
    for (schema, body, name) in [
        (IfcSchema::Ifc4x3Add2, ChamberBody::Extrusion, "rt_4x3.ifc"),
        (IfcSchema::Ifc4, ChamberBody::Tessellated, "rt_ifc4_tess.ifc"),
    ] {
        let p = dir.join(name);
        ifc::write(
            &p,
            &set,
            &IfcOptions {
                schema,
                body,
                ..Default::default()
            },
        )
        .unwrap();
        let out = Command::new(&py)
            .arg(script)
            .arg(&p)
            .arg(&exp_path)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "round trip of {name} failed:\n{text}");
        let rep: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(rep["wells"], 4);
        assert_eq!(rep["ports"], set.ports.len());
        assert!(rep["worst_volume_error_percent"].as_f64().unwrap() < 1.0);
    }
}
