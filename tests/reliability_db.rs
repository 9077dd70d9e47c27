//! The asset database as a system of record, through the binary:
//! - `wellbim import` killed with SIGKILL at many seeded random moments leaves a GeoPackage that
//!   passes SQLite's integrity check and GDAL's validator (when `WELLBIM_VALIDATORS` is set; the
//!   test says when it skips it), in which every well stored before the kill is still there and
//!   byte-for-byte the well a clean import writes; resuming finishes the job.
//! - a killed `wellbim export` never leaves a partial file in place of a good one;
//! - 4 processes importing different wells into one database at once all succeed, while a reader
//!   querying in between always sees a consistent snapshot (no well without its cables and ports).
//!
//! (`db_cli.rs` has the single-kill and two-process cases; these extend them.)

mod db_support;
mod export_support;

use export_support::validate;

use db_support::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};
use wellbim::rng::Rng;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wellbim"))
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Reconstruction JSON + control CSV of every well of `copies` street copies moved 600 m apart.
fn write_inputs(dir: &Path, copies: usize, seed: u64) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for c in 0..copies {
        let mut st = street(seed + c as u64);
        let shift = 600.0 * c as f64;
        for w in &mut st.wells {
            for p in &mut w.outline {
                p[1] += shift;
            }
            w.neck.center[1] += shift;
            for (_, _, l) in &mut w.cables {
                for p in l.iter_mut() {
                    p[1] += shift;
                }
            }
            w.pose = wellbim::georef::Transform::from_origin_yaw(
                [
                    w.pose.translation[0],
                    w.pose.translation[1] + shift,
                    w.pose.translation[2],
                ],
                w.pose.yaw_deg(),
            );
            w.id = format!("{}-c{c}", w.id);
        }
        for (i, w) in st.wells.iter().enumerate() {
            let s = seed * 1000 + (c * 10 + i) as u64;
            let p = dir.join(format!("{}.reconstruction.json", w.id));
            std::fs::write(&p, serde_json::to_string(&reconstruction(w, s)).unwrap()).unwrap();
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

fn import_cmd(files: &[PathBuf], db: &Path, cp: &Path) -> Command {
    let mut c = bin();
    c.arg("import")
        .args(files)
        .arg("--db")
        .arg(db)
        .args(["--crs", "EPSG:4547", "--control-points"])
        .arg(cp)
        .arg("-q");
    c
}

/// What must not change once a well is stored: its row (geometry included) and its cables' and
/// ports' rows, per well id.
type Snapshot = BTreeMap<String, String>;

fn open_ro(db: &Path) -> rusqlite::Connection {
    let c = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    c.busy_timeout(Duration::from_secs(20)).unwrap();
    c
}

/// Every column of the rows of `table` for one well, as text (BLOBs as hex), in a stable order.
fn rows(c: &rusqlite::Connection, table: &str, well: &str, skip: &[&str]) -> String {
    let mut st = c
        .prepare(&format!("SELECT * FROM {table} WHERE well_id = ?1 ORDER BY 1"))
        .unwrap();
    let names: Vec<String> = st.column_names().iter().map(|s| s.to_string()).collect();
    let mut out = String::new();
    let mut q = st.query([well]).unwrap();
    while let Some(r) = q.next().unwrap() {
        for (k, n) in names.iter().enumerate() {
            // ids assigned by SQLite and bookkeeping times differ between two clean imports
            if skip.contains(&n.as_str()) {
                continue;
            }
            let v: rusqlite::types::Value = r.get(k).unwrap();
            let s = match v {
                rusqlite::types::Value::Blob(b) => b.iter().map(|x| format!("{x:02x}")).collect(),
                other => format!("{other:?}"),
            };
            out.push_str(&format!("{n}={s};"));
        }
        out.push('\n');
    }
    out
}

// row ids, the import time, and the cable-run membership (runs are rebuilt as wells join the
// network) legitimately differ from the clean import.
const VOLATILE: [&str; 3] = ["fid", "imported", "run_id"];

fn snapshot(db: &Path) -> Snapshot {
    let c = open_ro(db);
    let ids: Vec<String> = c
        .prepare("SELECT well_id FROM wells ORDER BY well_id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<rusqlite::Result<_>>()
        .unwrap();
    ids.into_iter()
        .map(|id| {
            let s = format!(
                "{}|{}|{}",
                rows(&c, "wells", &id, &VOLATILE),
                rows(&c, "cables", &id, &VOLATILE),
                rows(&c, "ports", &id, &VOLATILE)
            );
            (id, s)
        })
        .collect()
}

fn snapshot_count(db: &Path) -> usize {
    let c = open_ro(db);
    c.query_row("SELECT count(*) FROM wells", [], |r| r.get::<_, i64>(0))
        .unwrap() as usize
}

fn integrity_ok(db: &Path) {
    let c = open_ro(db);
    let r: String = c.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert_eq!(r, "ok", "integrity check of {}", db.display());
    let fk: i64 = c
        .query_row("SELECT count(*) FROM pragma_foreign_key_check", [], |r| r.get(0))
        .unwrap();
    assert_eq!(fk, 0, "foreign key violations in {}", db.display());
}

fn kill(child: &mut Child) {
    let _ = child.kill(); // SIGKILL on Unix
    let _ = child.wait();
}

#[test]
fn sigkill_at_random_moments_never_loses_or_corrupts_a_well() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 3, 61);
    // The reference: one clean, uninterrupted import.
    let reference_db = d.path().join("reference.gpkg");
    let t0 = Instant::now();
    let o = import_cmd(&files, &reference_db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let full = t0.elapsed();
    let reference = snapshot(&reference_db);
    assert_eq!(reference.len(), files.len());

    // The base every round starts from: the first 6 wells, imported and closed.
    let base_db = d.path().join("base.gpkg");
    let o = import_cmd(&files[..6], &base_db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let base = snapshot(&base_db);
    assert_eq!(base.len(), 6);
    let t0 = Instant::now();
    let o = import_cmd(&files[6..], &reference_db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let rest = t0.elapsed(); // all 12 already unchanged: start-up and checks only
    let db = d.path().join("city.gpkg");
    let mut rng = Rng::new(0x5161_c111);
    let kills = 16;
    let mut mid_import = 0;
    for k in 0..kills {
        for ext in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{ext}", db.display()));
        }
        std::fs::copy(&base_db, &db).unwrap();
        let mut child = import_cmd(&files, &db, d.path()).spawn().unwrap();
        let t = Instant::now();
        if k % 4 == 0 {
            // during start-up, checks and the first transaction
            std::thread::sleep(Duration::from_secs_f64(rng.range(0.0, 0.3) * full.as_secs_f64()));
        } else {
            // once a seeded number of wells is stored (whatever the machine's speed), plus a
            // seeded fraction of a well's write time
            let target = 7 + rng.below(files.len() - 7);
            while matches!(child.try_wait(), Ok(None))
                && std::panic::catch_unwind(|| snapshot_count(&db)).unwrap_or(0) < target
            {
                std::thread::sleep(Duration::from_micros(500));
            }
            std::thread::sleep(Duration::from_secs_f64(rng.range(0.0, 0.05) * full.as_secs_f64()));
        }
        let delay = t.elapsed();
        let finished = matches!(child.try_wait(), Ok(Some(_)));
        kill(&mut child);
        integrity_ok(&db);
        validate(&db);
        let now = snapshot(&db);
        for (id, s) in &base {
            assert_eq!(
                now.get(id),
                Some(s),
                "kill {k}: previously imported well {id} changed or vanished"
            );
        }
        for (id, s) in &now {
            assert_eq!(
                reference.get(id),
                Some(s),
                "kill {k}: well {id} is not what a clean import stores"
            );
        }
        if !finished && now.len() > base.len() && now.len() < files.len() {
            mid_import += 1;
        }
        println!(
            "kill {k} after {:.0} ms: {} of {} wells stored",
            delay.as_secs_f64() * 1e3,
            now.len(),
            files.len()
        );
    }
    println!(
        "{mid_import} of {kills} kills landed while wells were being written (whole import {:.0} ms, start-up {:.0} ms)",
        full.as_secs_f64() * 1e3,
        rest.as_secs_f64() * 1e3
    );
    assert!(
        mid_import >= 3,
        "only {mid_import} kills landed during the import: nothing was tested"
    );
    // resuming the last interrupted import finishes the job, and gives what the clean import gave
    let o = import_cmd(&files, &db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(snapshot(&db), reference);
    integrity_ok(&db);
    validate(&db);
}

#[test]
fn four_importers_at_once_and_a_reader_that_always_sees_whole_wells() {
    let d = tempfile::tempdir().unwrap();
    let files = write_inputs(d.path(), 4, 71);
    let db = d.path().join("city.gpkg");
    // Create the database first so that the reader has something to open; the importers then
    // all write into the existing file.
    let o = import_cmd(&files[..1], &db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let reference_db = d.path().join("reference.gpkg");
    let o = import_cmd(&files, &reference_db, d.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let expect: BTreeMap<String, (i64, i64)> = {
        let c = open_ro(&reference_db);
        let mut st = c
            .prepare("SELECT w.well_id, (SELECT count(*) FROM cables c WHERE c.well_id = w.well_id), (SELECT count(*) FROM ports p WHERE p.well_id = w.well_id) FROM wells w")
            .unwrap();
        let v = st
            .query_map([], |r| Ok((r.get(0)?, (r.get(1)?, r.get(2)?))))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        v
    };
    let rest = &files[1..];
    let parts: Vec<Vec<PathBuf>> = (0..4)
        .map(|k| rest.iter().skip(k).step_by(4).cloned().collect())
        .collect();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (snapshots, statuses) = std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let mut seen = 0usize;
            // at least one snapshot, then until the importers are done
            loop {
                let done = stop.load(std::sync::atomic::Ordering::Relaxed);
                let mut c = open_ro(&db);
                // one read transaction = one snapshot
                let tx = c.transaction().unwrap();
                let per: Vec<(String, i64, i64)> = tx
                    .prepare("SELECT w.well_id, (SELECT count(*) FROM cables c WHERE c.well_id = w.well_id), (SELECT count(*) FROM ports p WHERE p.well_id = w.well_id) FROM wells w")
                    .unwrap()
                    .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
                    .unwrap()
                    .collect::<rusqlite::Result<_>>()
                    .unwrap();
                let cables: i64 = tx.query_row("SELECT count(*) FROM cables", [], |r| r.get(0)).unwrap();
                let ports: i64 = tx.query_row("SELECT count(*) FROM ports", [], |r| r.get(0)).unwrap();
                let wells: i64 = tx.query_row("SELECT count(*) FROM wells", [], |r| r.get(0)).unwrap();
                tx.finish().unwrap();
                assert_eq!(wells as usize, per.len());
                for (id, nc, np) in &per {
                    assert_eq!(expect.get(id), Some(&(*nc, *np)), "snapshot {seen}: well {id} is partial");
                }
                assert_eq!(cables, per.iter().map(|w| w.1).sum::<i64>(), "snapshot {seen}: cables without a well");
                assert_eq!(ports, per.iter().map(|w| w.2).sum::<i64>(), "snapshot {seen}: ports without a well");
                seen += 1;
                if done {
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            seen
        });
        let children: Vec<Child> = parts
            .iter()
            .map(|p| import_cmd(p, &db, d.path()).spawn().unwrap())
            .collect();
        let statuses: Vec<_> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        (reader.join().unwrap(), statuses)
    });
    for o in &statuses {
        assert!(o.status.success(), "{}", text(o));
    }
    println!("{snapshots} consistent snapshots read during the imports");
    assert!(snapshots > 0);
    let c = open_ro(&db);
    let n: i64 = c
        .query_row("SELECT count(*) FROM wells", [], |r| r.get(0))
        .unwrap();
    assert_eq!(n as usize, files.len());
    integrity_ok(&db);
    validate(&db);
}

#[test]
fn a_killed_export_never_replaces_a_good_file_with_a_partial_one() {
    let d = tempfile::tempdir().unwrap();
    let db = d.path().join("city.gpkg");
    {
        let st = street(81);
        let inputs: Vec<_> = st
            .wells
            .iter()
            .enumerate()
            .map(|(i, w)| well_input(w, 200 + i as u64))
            .collect();
        let mut h = wellbim::db::Database::open(&db).unwrap();
        h.import_batch(&inputs).unwrap();
    }
    let out_dir = d.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let export = |fmt: &str, out: &Path| {
        let mut c = bin();
        c.args(["export", "--db"])
            .arg(&db)
            .args(["--format", fmt, "-o"])
            .arg(out)
            .arg("-q");
        c
    };
    let mut rng = Rng::new(0x00e8_b027);
    for (fmt, name) in [("ifc", "n.ifc"), ("citygml", "n.gml"), ("gltf", "n.glb")] {
        let out = out_dir.join(name);
        let t0 = Instant::now();
        let o = export(fmt, &out).output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let full = t0.elapsed();
        let good = std::fs::read(&out).unwrap();
        assert!(!good.is_empty());
        for _ in 0..6 {
            let mut child = export(fmt, &out).spawn().unwrap();
            std::thread::sleep(Duration::from_secs_f64(rng.range(0.0, 1.2) * full.as_secs_f64()));
            kill(&mut child);
            // exports are deterministic: the file is the good one, whole, whatever the moment
            assert!(
                std::fs::read(&out).unwrap() == good,
                "{name}: a killed export changed the file"
            );
        }
        // an export that fails (unknown well id) leaves the file alone too
        let mut c = export(fmt, &out);
        let o = c.args(["--id", "NO-SUCH-WELL"]).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(std::fs::read(&out).unwrap() == good);
    }
    // killed writers can leave only their own temporary files behind, never a file under a real
    // name
    for e in std::fs::read_dir(&out_dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(
            ["n.ifc", "n.gml", "n.glb"].contains(&n.as_str())
                || (n.starts_with(".wellbim-") && n.ends_with(".tmp")),
            "unexpected file {n}"
        );
    }
}

/// A new database carries the GeoPackage header in the main file as soon as it is opened, not
/// only in the WAL: GDAL reads the application_id from the file's first bytes, so a process killed
/// before SQLite's first automatic checkpoint used to leave a file GDAL flagged as not a
/// GeoPackage ("bad application_id=0x00000000").
#[test]
fn new_database_header_is_in_the_main_file_before_any_import() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("fresh.gpkg");
    let db = wellbim::db::Database::open(&path).unwrap();
    // Read the raw header while the connection (and its WAL) is still open.
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        bytes.len() >= 100,
        "main file has no header page yet ({} bytes)",
        bytes.len()
    );
    assert_eq!(&bytes[68..72], b"GPKG", "application_id in the file header");
    assert_eq!(
        u32::from_be_bytes(bytes[60..64].try_into().unwrap()),
        10400,
        "user_version"
    );
    drop(db);
}
