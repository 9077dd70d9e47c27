//! `wellbim import/query/show/network` as a user runs them: bad input leaves the database untouched
//! (exit 2), a SIGKILL mid-import leaves it valid with earlier wells intact, two processes can import
//! into one database at once.

mod db_support;
mod export_support;

use export_support::validate;

use db_support::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use wellbim::georef::Transform;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wellbim"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run wellbim")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Writes reconstruction JSON + control CSV for every well of `copies` shifted street copies.
fn write_inputs(dir: &Path, copies: usize, seed: u64) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for c in 0..copies {
        let mut st = street(seed + c as u64);
        for w in &mut st.wells {
            let shift = 600.0 * c as f64;
            for p in &mut w.outline {
                p[1] += shift;
            }
            w.neck.center[1] += shift;
            for (_, _, l) in &mut w.cables {
                for p in l.iter_mut() {
                    p[1] += shift;
                }
            }
            w.pose = Transform::from_origin_yaw(
                [
                    w.pose.translation[0],
                    w.pose.translation[1] + shift,
                    w.pose.translation[2],
                ],
                w.pose.yaw_deg(),
            );
            if c > 0 {
                w.id = format!("{}-{c}", w.id);
            }
        }
        for (i, w) in st.wells.iter().enumerate() {
            let s = seed * 1000 + (c * 10 + i) as u64;
            let rec = reconstruction(w, s);
            let p = dir.join(format!("{}.reconstruction.json", w.id));
            std::fs::write(&p, serde_json::to_string(&rec).unwrap()).unwrap();
            let mut csv = String::from("id,x,y,z,E,N,H\n");
            for cp in control_points(w, 0.003, s) {
                csv.push_str(&format!(
                    "{},{},{},{},{},{},{}\n",
                    cp.id, cp.scan[0], cp.scan[1], cp.scan[2], cp.world[0], cp.world[1], cp.world[2]
                ));
            }
            std::fs::write(dir.join(format!("{}.control.csv", w.id)), csv).unwrap();
            files.push(p);
        }
    }
    files
}

fn import_args<'a>(files: &'a [PathBuf], db: &'a Path, cp: &'a Path) -> Vec<String> {
    let mut a = vec!["import".to_string()];
    a.extend(files.iter().map(|f| f.display().to_string()));
    a.extend([
        "--db".into(),
        db.display().to_string(),
        "--crs".into(),
        "EPSG:4547".into(),
        "--control-points".into(),
        cp.display().to_string(),
        "-q".into(),
    ]);
    a
}

#[test]
fn import_query_show_network() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 1, 21);
    let db = d.path().join("city.gpkg");
    let a = import_args(&files, &db, d.path());
    let o = bin().args(&a).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    // again: everything unchanged
    let o = bin().args(&a[..a.len() - 1]).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["wells"]
            .as_array()
            .unwrap()
            .iter()
            .all(|w| w["action"] == "unchanged"),
        "{v}"
    );
    let dbs = db.display().to_string();
    let o = run(&[
        "query",
        "--db",
        &dbs,
        "--near",
        &format!("{},{}", E0 + 80.0, N0),
        "--radius",
        "10",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 1);
    assert_eq!(v[0]["id"], "W-003");
    let o = run(&["query", "--db", &dbs, "--kind", "tee", "--geojson"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let lon = v["features"][0]["geometry"]["coordinates"][0][0][0]
        .as_f64()
        .unwrap();
    assert!((lon - 114.0).abs() < 0.1, "{v}");
    let o = run(&["show", "W-002", "--db", &dbs]);
    assert!(
        o.status.success() && text(&o).contains("W-002 (straight)"),
        "{}",
        text(&o)
    );
    let o = run(&["network", "trace", "W-001/c0", "--db", &dbs, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["run"]["wells"].as_array().unwrap().len(), 6, "{v}");
    let o = run(&["network", "path", "W-001", "W-006", "--db", &dbs]);
    assert!(
        o.status.success() && text(&o).contains("5 hop(s)"),
        "{}",
        text(&o)
    );
    let o = run(&["network", "neighbours", "T-005", "--db", &dbs]);
    assert!(
        text(&o).contains("W-004") && text(&o).contains("W-006"),
        "{}",
        text(&o)
    );
    // the links for review: least confident first, filtered by confidence and well
    let o = run(&["network", "links", "--db", &dbs, "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let conf: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["confidence"].as_f64().unwrap())
        .collect();
    assert!(!conf.is_empty() && conf.windows(2).all(|w| w[0] <= w[1]), "{v}");
    let o = run(&["network", "links", "--below", "0", "--db", &dbs, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 0, "{v}");
    let o = run(&["network", "links", "--well", "T-005", "--db", &dbs, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let at = v.as_array().unwrap();
    assert!(
        !at.is_empty()
            && at
                .iter()
                .all(|l| l["well_a"] == "T-005" || l["well_b"] == "T-005"),
        "{v}"
    );
    let o = run(&["network", "links", "--db", &dbs]);
    assert!(text(&o).contains("least confident first"), "{}", text(&o));
    let o = run(&["network", "links", "--well", "NOPE", "--db", &dbs]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&["show", "NOPE", "--db", &dbs]);
    assert_eq!(o.status.code(), Some(2));
    validate(&db);
}

fn digest(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_default()
}

#[test]
fn bad_input_exit_2_and_db_untouched() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 1, 31);
    let db = d.path().join("city.gpkg");
    let first = [files[0].clone()];
    let o = bin().args(import_args(&first, &db, d.path())).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let one = [files[1].clone()];
    let base = digest(&db);
    let cases: Vec<(Vec<String>, &str)> = {
        let mut v = Vec::new();
        let mut a = import_args(&one, &db, d.path());
        let crs_pos = a.iter().position(|x| x == "EPSG:4547").unwrap();
        a[crs_pos] = "EPSG:999999".into();
        v.push((a.clone(), "unknown CRS"));
        a[crs_pos] = "EPSG:4326".into();
        v.push((a.clone(), "geographic"));
        a[crs_pos] = "EPSG:32650".into();
        v.push((a.clone(), "project CRS is EPSG:4547"));
        // collinear and too few control points
        let col = d.path().join("collinear.csv");
        std::fs::write(&col, "id,x,y,z,E,N,H\nA,0,0,0,500000,3400000,20\nB,1,1,1,500001,3400001,21\nC,2,2,2,500002,3400002,22\nD,3,3,3,500003,3400003,23\n").unwrap();
        let few = d.path().join("few.csv");
        std::fs::write(
            &few,
            "id,x,y,z,E,N,H\nA,0,0,0,500000,3400000,20\nB,1,0,0,500001,3400000,20\n",
        )
        .unwrap();
        let far = d.path().join("far.csv");
        std::fs::write(&far, "id,x,y,z,E,N,H\nA,0,0,0,500000,3400000,20\nB,1,0,0,500001,3400000,20\nC,0,1,0,500000,3400001,20\nD,1,1,0,500001.5,3400001,20\n").unwrap();
        for (f, msg) in [
            (col, "collinear"),
            (few, "at least 3"),
            (far, "exceeds --max-rms"),
        ] {
            let mut b = import_args(&one, &db, d.path());
            let cp = b.iter().position(|x| x == "--control-points").unwrap();
            b[cp + 1] = f.display().to_string();
            v.push((b, msg));
        }
        v
    };
    for (args, msg) in cases {
        let o = bin().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{msg}: {}", text(&o));
        assert!(text(&o).contains(msg), "expected `{msg}` in: {}", text(&o));
        assert_eq!(digest(&db), base, "{msg}: database changed");
    }
    // a non-GeoPackage --db
    let notdb = d.path().join("notes.gpkg");
    std::fs::write(&notdb, "these are my notes, not a database\n").unwrap();
    let o = bin().args(import_args(&one, &notdb, d.path())).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a GeoPackage"), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(&notdb).unwrap(),
        "these are my notes, not a database\n"
    );
    // an SQLite file that is not a GeoPackage
    let other = d.path().join("other.sqlite");
    {
        let c = rusqlite::Connection::open(&other).unwrap();
        c.execute_batch("CREATE TABLE t(x); INSERT INTO t VALUES (1);")
            .unwrap();
    }
    let before = digest(&other);
    let o = bin().args(import_args(&one, &other, d.path())).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a GeoPackage"), "{}", text(&o));
    assert_eq!(digest(&other), before);
    // a database from a newer schema
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute(
            "UPDATE wellbim_meta SET value = '99' WHERE key = 'schema_version'",
            [],
        )
        .unwrap();
    }
    let newer = digest(&db);
    let o = bin().args(import_args(&one, &db, d.path())).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("newer wellbim"), "{}", text(&o));
    assert_eq!(digest(&db), newer);
    let o = run(&["query", "--db", &db.display().to_string()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

fn wells_in(db: &Path) -> Vec<(String, i64, i64)> {
    let c = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    c.busy_timeout(std::time::Duration::from_secs(10)).unwrap();
    let mut st = c
        .prepare(
            "SELECT w.well_id, (SELECT count(*) FROM cables c WHERE c.well_id = w.well_id), (SELECT count(*) FROM ports p WHERE p.well_id = w.well_id) FROM wells w",
        )
        .unwrap();
    let v = st
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
        .unwrap()
        .collect::<rusqlite::Result<Vec<_>>>()
        .unwrap();
    v
}

#[test]
fn sigkill_mid_import_leaves_valid_db_with_earlier_wells() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 25, 41);
    let db = d.path().join("city.gpkg");
    let mut child = bin().args(import_args(&files, &db, d.path())).spawn().unwrap();
    let t0 = std::time::Instant::now();
    loop {
        std::thread::sleep(std::time::Duration::from_millis(20));
        if db.exists() {
            let n = std::panic::catch_unwind(|| wells_in(&db).len()).unwrap_or(0);
            if n >= 8 {
                break;
            }
        }
        if let Ok(Some(st)) = child.try_wait() {
            panic!("import finished before it could be killed: {st:?}");
        }
        assert!(t0.elapsed().as_secs() < 120, "import too slow to observe");
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let wells = wells_in(&db);
    println!(
        "{} of {} wells committed when the import was killed",
        wells.len(),
        files.len()
    );
    assert!(wells.len() >= 8 && wells.len() < files.len(), "{}", wells.len());
    for (id, cables, ports) in &wells {
        let expect = if id.starts_with("W-006") { (1, 2) } else { (3, 6) };
        assert_eq!((*cables, *ports), expect, "well {id} is not intact");
    }
    validate(&db);
    // the interrupted import resumes: already stored wells are skipped
    let o = bin().args(import_args(&files, &db, d.path())).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(wells_in(&db).len(), files.len());
}

#[test]
fn two_processes_import_at_once() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 4, 51);
    let db = d.path().join("city.gpkg");
    let a: Vec<PathBuf> = files.iter().step_by(2).cloned().collect();
    let b: Vec<PathBuf> = files.iter().skip(1).step_by(2).cloned().collect();
    let mut pa = bin().args(import_args(&a, &db, d.path())).spawn().unwrap();
    let mut pb = bin().args(import_args(&b, &db, d.path())).spawn().unwrap();
    assert!(pa.wait().unwrap().success());
    assert!(pb.wait().unwrap().success());
    assert_eq!(wells_in(&db).len(), files.len());
    validate(&db);
}
