//! The asset database end to end on a synthetic street network: import with control-point
//! georeferencing, links and runs against the truth, footprint accuracy, GeoPackage validity,
//! idempotent re-import and replacement with history, queries and network commands.

mod db_support;
mod export_support;

use export_support::validate;

use db_support::*;
use std::collections::BTreeSet;
use wellbim::db::{Database, ImportAction, Query, Selection};
use wellbim::WellKind;

fn imported(dir: &std::path::Path, seed: u64) -> (Database, Street) {
    let street = street(seed);
    let mut db = Database::open(dir.join("city.gpkg")).unwrap();
    for (i, w) in street.wells.iter().enumerate() {
        let r = db.import(&well_input(w, seed * 100 + i as u64)).unwrap();
        assert_eq!(r.action, ImportAction::Inserted);
    }
    (db, street)
}

fn pair(a: &str, b: &str) -> (String, String) {
    if a <= b {
        (a.into(), b.into())
    } else {
        (b.into(), a.into())
    }
}

#[test]
fn links_and_runs_match_truth() {
    for seed in [1u64, 2, 3, 4] {
        let d = tempfile::tempdir().unwrap();
        let (db, street) = imported(d.path(), seed);
        let assets = db.load_assets(&Selection::default()).unwrap();
        let found: BTreeSet<(String, String)> =
            assets.links.iter().map(|l| pair(&l.port_a, &l.port_b)).collect();
        let truth: BTreeSet<(String, String)> = street.links.iter().map(|(a, b)| pair(a, b)).collect();
        let missed: Vec<_> = truth.difference(&found).collect();
        let false_links: Vec<_> = found.difference(&truth).collect();
        println!(
            "seed {seed}: {} true links, {} found, missed {:?}, false {:?}",
            truth.len(),
            found.len(),
            missed,
            false_links
        );
        assert!(missed.is_empty(), "seed {seed}: missed links {missed:?}");
        assert!(false_links.is_empty(), "seed {seed}: false links {false_links:?}");
        for l in &assets.links {
            assert!(l.confidence > 0.3 && l.confidence <= 1.0, "{l:?}");
            assert_eq!(l.origin, "auto");
        }
        let runs: BTreeSet<Vec<String>> = assets.runs.iter().map(|r| r.cables.clone()).collect();
        let truth_runs: BTreeSet<Vec<String>> = street
            .runs
            .iter()
            .map(|r| {
                let mut r = r.clone();
                if r.first() > r.last() {
                    r.reverse();
                }
                r
            })
            .collect();
        assert_eq!(runs, truth_runs, "seed {seed}");
        for c in &assets.cables {
            let in_run = street.runs.iter().any(|r| r.contains(&c.id));
            assert_eq!(c.run_id.is_some(), in_run, "{}", c.id);
        }
    }
}

#[test]
fn footprints_within_2cm_after_control_point_fit() {
    let d = tempfile::tempdir().unwrap();
    let (db, street) = imported(d.path(), 7);
    let assets = db.load_assets(&Selection::default()).unwrap();
    let mut worst: f64 = 0.0;
    for w in &street.wells {
        let a = assets.wells.iter().find(|x| x.id == w.id).unwrap();
        assert_eq!(a.footprint.len(), w.outline.len());
        for (p, q) in a.footprint.iter().zip(&w.outline) {
            worst = worst.max(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
        }
        worst = worst.max((a.floor_elevation - w.floor).abs());
        assert!((a.ceiling_elevation - w.ceiling).abs() < 0.02);
        let nk = a.neck.unwrap();
        assert!(
            ((nk.center[0] - w.neck.center[0]).powi(2) + (nk.center[1] - w.neck.center[1]).powi(2)).sqrt()
                < 0.02
        );
        assert!(a.quality["georef_rms"] < 0.01);
        assert_eq!(a.attrs["owner"], "city");
    }
    println!(
        "worst footprint/floor error after the fit with 3 mm target noise: {:.4} m",
        worst
    );
    assert!(worst < 0.02, "{worst}");
}

#[test]
fn geopackage_is_valid_and_opens_in_ogrinfo() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("city.gpkg");
    {
        let _ = imported(d.path(), 11);
    }
    validate(&path);
    match std::process::Command::new("ogrinfo")
        .args(["-ro", "-so", "-al"])
        .arg(&path)
        .output()
    {
        Ok(out) => {
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success(),
                "{text}{}",
                String::from_utf8_lossy(&out.stderr)
            );
            for (layer, geom) in [
                ("wells", "3D Polygon"),
                ("well_shells", "3D Multi Polygon"),
                ("cables", "3D Line String"),
                ("ports", "3D Point"),
            ] {
                let block = text
                    .split("Layer name: ")
                    .find(|b| b.starts_with(&format!("{layer}\n")))
                    .unwrap_or_else(|| panic!("layer {layer} missing:\n{text}"));
                assert!(block.contains(&format!("Geometry: {geom}")), "{layer}: {block}");
                assert!(
                    block.contains("ID[\"EPSG\",4547]") || block.contains("AUTHORITY[\"EPSG\",\"4547\"]"),
                    "{layer} CRS: {block}"
                );
            }
            for layer in ["links", "cable_runs", "cable_run_members", "imports"] {
                assert!(
                    text.contains(&format!("Layer name: {layer}\n")),
                    "{layer} missing:\n{text}"
                );
            }
        }
        Err(_) => eprintln!("skipped: ogrinfo not installed"),
    }
}

#[test]
fn reimport_is_noop_and_changed_input_replaces_with_history() {
    let d = tempfile::tempdir().unwrap();
    let (mut db, street) = imported(d.path(), 5);
    let before = db.load_assets(&Selection::default()).unwrap();
    let w = &street.wells[1];
    let same = db.import(&well_input(w, 501)).unwrap();
    assert_eq!(same.action, ImportAction::Unchanged);
    assert_eq!(db.load_assets(&Selection::default()).unwrap(), before);
    assert_eq!(db.history(&w.id).unwrap().len(), 1);
    // a changed scan (other content hash and slightly different reconstruction)
    let mut changed = well_input(w, 501);
    changed.reconstruction.source.sha256 = "ab".repeat(32);
    changed.reconstruction.chamber.ceiling_z += 0.05;
    let r = db.import(&changed).unwrap();
    assert_eq!(r.action, ImportAction::Replaced);
    let h = db.history(&w.id).unwrap();
    assert_eq!(h.len(), 2);
    assert_eq!(h[1].action, "replaced");
    let prev = h[1].previous.as_ref().unwrap();
    assert_eq!(prev["wells"][0]["id"], w.id.as_str());
    let after = db.load_assets(&Selection::default()).unwrap();
    assert_eq!(after.wells.len(), before.wells.len());
    assert_eq!(
        after.links.len(),
        before.links.len(),
        "links are found again for the replaced well"
    );
    assert_eq!(after.runs.len(), before.runs.len());
}

#[test]
fn queries_selection_and_network_commands() {
    let d = tempfile::tempdir().unwrap();
    let (mut db, _street) = imported(d.path(), 9);
    let all = db.query(&Query::default()).unwrap();
    assert_eq!(all.len(), 6);
    let near = db
        .query(&Query {
            near: Some([E0 + 40.0, N0, 5.0]),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(near.iter().map(|w| w.id.as_str()).collect::<Vec<_>>(), ["W-002"]);
    assert!(near[0].distance.unwrap() <= 5.0);
    assert_eq!(near[0].cables, 3);
    assert_eq!(near[0].ports, 6);
    let tees = db
        .query(&Query {
            kind: Some(WellKind::Tee),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(tees.len(), 1);
    let bbox = db
        .query(&Query {
            bbox: Some([E0 - 10.0, N0 - 10.0, E0 + 50.0, N0 + 10.0]),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(
        bbox.iter().map(|w| w.id.as_str()).collect::<Vec<_>>(),
        ["W-001", "W-002"]
    );
    let sel = db
        .load_assets(&Selection {
            ids: vec!["W-001".into(), "W-002".into()],
            bbox: None,
        })
        .unwrap();
    assert_eq!(sel.wells.len(), 2);
    assert_eq!(sel.cables.len(), 6);
    assert_eq!(sel.links.len(), 3, "only links between selected ports");
    assert_eq!(sel.crs.epsg, 4547);
    // network
    let n = db.neighbours("W-004").unwrap();
    assert_eq!(
        n.iter().map(|x| x.well.as_str()).collect::<Vec<_>>(),
        ["T-005", "W-003"]
    );
    let p = db.path_between("W-001", "W-006").unwrap();
    assert_eq!(
        p.iter().map(|s| s.to.as_str()).collect::<Vec<_>>(),
        ["W-002", "W-003", "W-004", "T-005", "W-006"]
    );
    let t = db.trace("W-002/c0").unwrap();
    assert_eq!(t.run.cables.len(), 6);
    assert_eq!(t.links.len(), 5);
    assert!(t.length > 160.0 && t.length < 220.0, "{}", t.length);
    // user override: unlink an automatic link, it stays gone after relinking
    let removed = db.unlink("W-001/c1:b").unwrap();
    assert_eq!(removed.len(), 1);
    db.relink(&Default::default()).unwrap();
    let a = db.load_assets(&Selection::default()).unwrap();
    assert!(!a
        .links
        .iter()
        .any(|l| l.port_a == "W-001/c1:b" || l.port_b == "W-001/c1:b"));
    // and link it again by hand
    let l = db.link("W-001/c1:b", "W-002/c1:a").unwrap();
    assert_eq!(l.origin, "user");
    assert_eq!(l.confidence, 1.0);
    let a = db.load_assets(&Selection::default()).unwrap();
    assert_eq!(a.links.iter().filter(|l| l.origin == "user").count(), 1);
    assert_eq!(a.runs.len(), 3);
    assert!(
        db.link("W-001/c0:a", "W-001/c1:a").is_err(),
        "same-well link refused"
    );
    assert!(db.unlink("nope").is_err());
}
