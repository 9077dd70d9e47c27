//! `--wall-thickness` and `--time-limit` as a user runs them: a given wall thickness goes from the
//! reconstruction through the database into the IFC structure body; a reconstruction past its time
//! limit stops with a stage error (exit 2) and writes nothing; the cable stage honours its deadline.

mod export_support;

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;
use wellbim::deadline::Deadline;
use wellbim::pipeline::{reconstruct_file_detailed, ReconstructOptions};
use wellbim::skeleton::{extract_cables, CableContext, CableOptions};
use wellbim::Progress;

const SAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/samples/straight-s1.ply");

fn run(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wellbim"))
        .args(args)
        .output()
        .expect("run wellbim")
}

fn os<S: AsRef<std::ffi::OsStr> + ?Sized>(s: &S) -> &std::ffi::OsStr {
    s.as_ref()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn wall_thickness_in(db: &Path, id: &str) -> Option<f64> {
    let o = run(&[os("--json"), os("show"), os(id), os("--db"), db.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = v.get("well").unwrap_or(&v);
    w["wall_thickness"].as_f64()
}

#[test]
fn a_given_wall_thickness_reaches_the_ifc_structure() {
    let d = tempfile::tempdir().unwrap();
    let json = d.path().join("W-1.json");
    let o = run(&[
        os("reconstruct"),
        os(SAMPLE),
        os("--no-cables"),
        os("--wall-thickness"),
        os("0.25"),
        os("-o"),
        json.as_os_str(),
        os("-q"),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rec["chamber"]["wall_thickness"].as_f64(), Some(0.25));

    // impossible thicknesses: exit 2, the value named, nothing written
    for bad in ["0", "-0.2", "3", "nan"] {
        let out = d.path().join(format!("bad{bad}.json"));
        let o = run(&[
            os("reconstruct"),
            os(SAMPLE),
            os("--no-cables"),
            os("--wall-thickness"),
            os(bad),
            os("-o"),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        assert!(text(&o).contains("wall thickness"), "{bad}: {}", text(&o));
        assert!(!out.exists());
    }

    let db = d.path().join("city.gpkg");
    let import = |extra: &[&str]| {
        let mut args = vec![
            os("import"),
            json.as_os_str(),
            os("--db"),
            db.as_os_str(),
            os("--crs"),
            os("EPSG:4547"),
            os("--origin"),
            os("500100,3400200,20"),
            os("--yaw"),
            os("30"),
            os("--id"),
            os("W-1"),
            os("-q"),
        ];
        args.extend(extra.iter().map(os));
        run(&args)
    };
    let o = import(&[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(wall_thickness_in(&db, "W-1"), Some(0.25));
    // a bad value is refused before the database is touched
    let before = std::fs::read(&db).unwrap();
    let o = import(&["--wall-thickness", "-1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(std::fs::read(&db).unwrap(), before);
    // another thickness for the same scan is a change, not "unchanged"
    let o = import(&["--wall-thickness", "0.3", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("\"unchanged\""),
        "{}",
        text(&o)
    );
    assert_eq!(wall_thickness_in(&db, "W-1"), Some(0.3));

    // the IFC models the structure: one CSG body (outer prism and shaft minus the inner space)
    let ifc = d.path().join("W-1.ifc");
    let o = run(&[
        os("export"),
        os("--db"),
        db.as_os_str(),
        os("--format"),
        os("ifc"),
        os("-o"),
        ifc.as_os_str(),
        os("-q"),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let body = std::fs::read_to_string(&ifc).unwrap();
    assert!(
        body.contains("IFCBOOLEANRESULT(.DIFFERENCE."),
        "no structure body"
    );
    export_support::validate(&ifc);
}

#[test]
fn a_reconstruction_past_its_time_limit_stops_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r.json");
    let o = run(&[
        os("reconstruct"),
        os(SAMPLE),
        os("--time-limit"),
        os("0.000001"),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("straight-s1.ply") && t.contains("time limit of"),
        "{t}"
    );
    assert!(!out.exists());
    for bad in ["-1", "inf", "x"] {
        let o = run(&[os("reconstruct"), os(SAMPLE), os("--time-limit"), os(bad)]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
    }
    // 0: no limit; a generous one: the same result as none
    let o = run(&[
        os("--json"),
        os("reconstruct"),
        os(SAMPLE),
        os("--no-cables"),
        os("--time-limit"),
        os("0"),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o2 = run(&[
        os("--json"),
        os("reconstruct"),
        os(SAMPLE),
        os("--no-cables"),
        os("--time-limit"),
        os("600"),
    ]);
    assert!(o2.status.success(), "{}", text(&o2));
    let a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b: serde_json::Value = serde_json::from_slice(&o2.stdout).unwrap();
    assert_eq!(a["chamber"]["contour"], b["chamber"]["contour"]);
}

#[test]
fn the_cable_stage_stops_at_its_deadline() {
    let d = reconstruct_file_detailed(
        Path::new(SAMPLE),
        &ReconstructOptions::chamber_only(),
        &Progress::hidden(),
    )
    .unwrap();
    let c = &d.reconstruction.chamber;
    let ctx = CableContext {
        floor_z: c.floor_z,
        ceiling_z: c.ceiling_z,
        contour: c.contour.clone(),
        segments: c.segments.clone(),
        neck: c.neck,
        spacing: 0.0,
    };
    let interior = d.interior();
    let found = extract_cables(&interior, &ctx, &CableOptions::default()).unwrap();
    assert!(!found.is_empty());
    let opts = CableOptions {
        deadline: Deadline::after(Duration::ZERO),
        ..Default::default()
    };
    let e = extract_cables(&interior, &ctx, &opts).unwrap_err().to_string();
    assert!(e.contains("stage `cables`") && e.contains("time limit"), "{e}");
    let far = CableOptions {
        deadline: Deadline::after(Duration::from_secs(3600)),
        ..Default::default()
    };
    assert_eq!(extract_cables(&interior, &ctx, &far).unwrap(), found);
}
