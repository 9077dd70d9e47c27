//! `wellbim export` end to end: a street of wells imported into a GeoPackage, exported to every
//! format and schema, validated; unknown ids, empty selections and unwritable outputs are clear
//! errors (exit code 2) that leave no file.

#[path = "db_support/mod.rs"]
mod db_support;
mod export_support;

use export_support::{out_dir, validate};
use std::process::Command;
use wellbim::db::Database;

fn wellbim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wellbim"))
}

#[test]
fn export_command_writes_valid_files_and_refuses_bad_requests() {
    let dir = out_dir("export_cli");
    let db_path = dir.join("city.gpkg");
    {
        let street = db_support::street(7);
        let inputs: Vec<_> = street
            .wells
            .iter()
            .enumerate()
            .map(|(i, w)| db_support::well_input(w, 100 + i as u64))
            .collect();
        let mut db = Database::open(&db_path).unwrap();
        db.import_batch(&inputs).unwrap();
    }
    let db = db_path.to_str().unwrap();
    let base = dir.join("net");
    let out = wellbim()
        .args([
            "--json",
            "export",
            "--db",
            db,
            "--format",
            "ifc,citygml,gltf",
            "-o",
        ])
        .arg(&base)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rep: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rep.as_array().unwrap().len(), 3);
    assert!(rep[0]["stats"]["wells"].as_u64().unwrap() >= 2);
    let ifc4 = dir.join("net4.ifc");
    let st = wellbim()
        .args([
            "-q",
            "export",
            "--db",
            db,
            "--format",
            "ifc",
            "--ifc-schema",
            "IFC4",
            "--ifc-body",
            "tessellated",
            "-o",
        ])
        .arg(&ifc4)
        .status()
        .unwrap();
    assert!(st.success());
    let cg3 = dir.join("net3.gml");
    let st = wellbim()
        .args([
            "-q",
            "export",
            "--db",
            db,
            "--format",
            "citygml",
            "--citygml",
            "3.0",
            "-o",
        ])
        .arg(&cg3)
        .status()
        .unwrap();
    assert!(st.success());
    let sep = dir.join("net_sep.gltf");
    let st = wellbim()
        .args(["-q", "export", "--db", db, "--format", "gltf", "-o"])
        .arg(&sep)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(dir.join("net_sep.bin").exists());

    // bad requests: exit 2, a message naming the problem, no file
    let bad = |args: &[&str], out: &std::path::Path, expect: &str| {
        let o = wellbim().args(args).arg("-o").arg(out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: `{err}` lacks `{expect}`");
        assert!(!out.exists());
    };
    bad(
        &["export", "--db", db, "--format", "ifc", "--id", "NO-SUCH"],
        &dir.join("x.ifc"),
        "unknown well id",
    );
    bad(
        &["export", "--db", db, "--format", "ifc", "--bbox", "0,0,1,1"],
        &dir.join("y.ifc"),
        "nothing to export",
    );
    bad(
        &["export", "--db", db, "--format", "ifc"],
        &dir.join("no/dir/z.ifc"),
        "no/dir/z.ifc",
    );
    bad(
        &["export", "--db", db, "--format", "ifc", "--ifc-schema", "IFC9"],
        &dir.join("s.ifc"),
        "unknown IFC schema",
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".wellbim-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    let files = [
        dir.join("net.ifc"),
        ifc4,
        dir.join("net.gml"),
        cg3,
        dir.join("net.glb"),
        sep,
    ];
    std::thread::scope(|s| {
        let hs: Vec<_> = files.iter().map(|p| s.spawn(move || validate(p))).collect();
        for h in hs {
            h.join().unwrap();
        }
    });
}
