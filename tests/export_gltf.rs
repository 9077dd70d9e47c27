//! glTF export: GLB and .gltf + .bin through the Khronos glTF-Validator; determinism; local
//! origin and georeference in the root extras.

mod export_support;

use export_support::{out_dir, validate};
use wellbim::export::gltf::{self, GltfOptions};
use wellbim::export::sample::sample_network;

#[test]
fn glb_and_gltf_validate_clean_and_are_deterministic() {
    let dir = out_dir("gltf");
    let set = sample_network(3);
    let glb = dir.join("net.glb");
    let st = gltf::write(&glb, &set, &GltfOptions::default()).unwrap();
    assert_eq!((st.wells, st.cables, st.ports, st.links), (3, 4, 7, 2));
    let (again, _) = gltf::to_glb(&set, &GltfOptions::default()).unwrap();
    assert_eq!(std::fs::read(&glb).unwrap(), again, "GLB must be deterministic");
    assert_eq!(&again[..4], b"glTF");
    let sep = dir.join("net.gltf");
    gltf::write(&sep, &set, &GltfOptions::default()).unwrap();
    assert!(dir.join("net.bin").exists());
    let js: serde_json::Value = serde_json::from_slice(&std::fs::read(&sep).unwrap()).unwrap();
    assert_eq!(js["extras"]["crs"]["epsg"], 4547);
    assert_eq!(js["extras"]["origin"]["easting"], 500020.0);
    let names: Vec<&str> = js["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n["name"].as_str())
        .collect();
    for id in ["W-0001", "W-0002", "W-0003", "C-0002-N", "P-0003-W"] {
        assert!(names.contains(&id), "node {id} missing: {names:?}");
    }
    validate(&glb);
    validate(&sep);
}
