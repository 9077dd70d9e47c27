//! The asset database: a GeoPackage (SQLite) with georeferenced wells and cables and their topology.
//!
//! [`Database::open`] creates or opens a GeoPackage and applies the versioned migrations in
//! `schema/`; [`Database::import`] stores one well per transaction (a re-import of the same input
//! is a no-op, a changed one replaces the well and keeps the history in `imports`);
//! [`Database::load_assets`] gives the exporters an [`assets::AssetSet`]. The file is in WAL mode
//! with a busy timeout, so several processes can import into one database at once.

pub mod assets;
mod build;
mod bundle;
pub mod geom;
mod network;
pub mod topology;

pub(crate) use build::from_end;
pub use build::{
    boundary_distance, centroid, georeference, point_in_polygon, polygon_distance, port_name, scan_ports,
    Georef, ScanPort, WellInput, WellRecord, PORT_MAX_EXTRAPOLATION, PORT_MAX_WALL_DISTANCE,
};
pub use network::{LinkRow, Neighbour, PathStep, Trace};
pub use topology::{chain_runs, find_links, link_id, FoundLink, LinkOptions};

use crate::error::{Error, Result};
use crate::types::WellKind;
use assets::{AssetSet, CableAsset, CableRun, CrsInfo, LinkAsset, NeckAsset, PortAsset, WellAsset};
use geom::Geometry;
use rusqlite::{params, Connection, OptionalExtension, TransactionBehavior};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The GeoPackage `application_id` ("GPKG") and the version we write (1.4.0).
pub const GPKG_APPLICATION_ID: i32 = 0x4750_4B47;
pub const GPKG_USER_VERSION: i32 = 10400;

/// The migrations in `schema/`, applied in order; the schema version is the last one applied.
const MIGRATIONS: &[(u32, &str, &str)] = &[
    (
        1,
        "geopackage core",
        include_str!("../../schema/0001_geopackage.sql"),
    ),
    (2, "asset tables", include_str!("../../schema/0002_assets.sql")),
    (
        3,
        "link indexes",
        include_str!("../../schema/0003_link_indexes.sql"),
    ),
    (
        4,
        "port unseen length",
        include_str!("../../schema/0004_port_unseen.sql"),
    ),
    (
        5,
        "port height range",
        include_str!("../../schema/0005_port_level.sql"),
    ),
];

/// The schema version this build writes and understands.
pub const SCHEMA_VERSION: u32 = 5;

/// How long a writer waits for another process's transaction.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(60);

/// Which wells [`Database::load_assets`] returns: `ids` (empty = any) and/or a bbox
/// `[E1, N1, E2, N2]` that the footprint must intersect. `Default` selects everything.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    pub ids: Vec<String>,
    pub bbox: Option<[f64; 4]>,
}

/// A spatial/attribute query ([`Database::query`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Query {
    /// (E, N, radius): wells whose footprint is within `radius` of the point.
    pub near: Option<[f64; 3]>,
    /// [E1, N1, E2, N2]: wells whose footprint intersects the box.
    pub bbox: Option<[f64; 4]>,
    pub kind: Option<WellKind>,
    pub id: Option<String>,
}

/// One row of a query result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WellSummary {
    pub id: String,
    pub kind: WellKind,
    /// Footprint centroid (E, N).
    pub center: [f64; 2],
    pub floor_elevation: f64,
    pub ceiling_elevation: f64,
    pub height: f64,
    pub area: f64,
    pub cables: usize,
    pub ports: usize,
    pub surveyed: String,
    /// Distance from the `--near` point to the footprint (0 inside), when asked.
    pub distance: Option<f64>,
}

/// What [`Database::import`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImportAction {
    Inserted,
    Replaced,
    Unchanged,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImportReport {
    pub id: String,
    pub action: ImportAction,
    pub cables: usize,
    pub ports: usize,
    /// Auto links in the whole database after the import.
    pub links: usize,
    pub runs: usize,
}

/// One row of the import history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImportRecord {
    pub well_id: String,
    pub action: String,
    pub source_file: String,
    pub source_sha256: String,
    pub user: String,
    pub host: String,
    pub tool_version: String,
    pub imported: String,
    pub stage_timings: serde_json::Value,
    pub georef: serde_json::Value,
    /// The replaced well (its assets as JSON), for "replaced" rows.
    pub previous: Option<serde_json::Value>,
}

/// Counts for [`Database::relink`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RelinkReport {
    pub auto_links: usize,
    pub user_links: usize,
    pub runs: usize,
}

pub struct Database {
    conn: Connection,
    path: PathBuf,
    link_options: LinkOptions,
}

impl std::fmt::Debug for Database {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Database({})", self.path.display())
    }
}

fn now_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    date_from_unix(secs)
}

/// `YYYY-MM-DD` (UTC) of a Unix time in seconds.
pub fn date_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    // civil-from-days (Howard Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    format!("{:04}-{:02}-{:02}", if m <= 2 { y + 1 } else { y }, m, d)
}

/// Today's date (UTC) as `YYYY-MM-DD`, the default survey date.
pub fn today() -> String {
    now_date()
}

impl Database {
    fn err(&self, msg: impl Into<String>) -> Error {
        Error::Database {
            path: self.path.clone(),
            msg: msg.into(),
        }
    }

    fn sql(&self) -> impl Fn(rusqlite::Error) -> Error + '_ {
        move |e| self.err(format!("SQLite: {e}"))
    }

    /// Creates or opens the GeoPackage at `path` and brings its schema up to date.
    ///
    /// Refuses — without writing anything — a file that is not SQLite, an SQLite file that is not a
    /// GeoPackage, a GeoPackage that is not a wellbim database, and a database whose schema is newer
    /// than this build.
    pub fn open(path: impl AsRef<Path>) -> Result<Database> {
        let path = path.as_ref().to_path_buf();
        let dberr = |msg: String| Error::Database {
            path: path.clone(),
            msg,
        };
        if path.is_dir() {
            return Err(dberr("is a directory, expected a GeoPackage file (.gpkg)".into()));
        }
        if let Ok(meta) = std::fs::metadata(&path) {
            let len = meta.len();
            if len > 0 {
                let mut head = [0u8; 16];
                use std::io::Read;
                let n = std::fs::File::open(&path)
                    .and_then(|mut f| f.read(&mut head))
                    .map_err(|e| Error::io(&path, e))?;
                if n < 16 || &head != b"SQLite format 3\0" {
                    return Err(dberr(
                        "not a GeoPackage: the file is not an SQLite database (refusing to touch it)".into(),
                    ));
                }
            }
        }
        let conn = Connection::open(&path).map_err(|e| dberr(format!("cannot open: {e}")))?;
        conn.busy_timeout(BUSY_TIMEOUT)
            .map_err(|e| dberr(format!("SQLite: {e}")))?;
        geom::register_functions(&conn).map_err(|e| dberr(format!("SQLite: {e}")))?;
        let mut db = Database {
            conn,
            path: path.clone(),
            link_options: LinkOptions::default(),
        };
        // Read-only checks first: nothing is written to a file we refuse.
        db.check_identity()?;
        // Switching a database into WAL takes an exclusive lock without SQLite's busy handler, so
        // a second process opening a new database at the same moment gets "database is locked" at
        // once (tests/db_cli.rs, two imports into a new file at once: 15 of 70 runs failed). Wait
        // for it as for a writer.
        let started = std::time::Instant::now();
        let mode: String = loop {
            match db.conn.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0)) {
                Err(rusqlite::Error::SqliteFailure(f, _))
                    if f.code == rusqlite::ErrorCode::DatabaseBusy && started.elapsed() < BUSY_TIMEOUT =>
                {
                    std::thread::sleep(Duration::from_millis(10));
                }
                r => break r.map_err(db.sql())?,
            }
        };
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(db.err(format!("cannot switch to WAL journal mode (got {mode})")));
        }
        db.conn
            .execute_batch("PRAGMA foreign_keys=OFF; PRAGMA synchronous=NORMAL;")
            .map_err(db.sql())?;
        db.migrate()?;
        Ok(db)
    }

    /// None when the file is new (empty, no tables); Some(version) for a wellbim database.
    fn check_identity(&self) -> Result<Option<u32>> {
        let c = &self.conn;
        let tables: i64 = c
            .query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))
            .map_err(|e| self.err(format!("not a GeoPackage: cannot read the SQLite schema ({e})")))?;
        let app: i32 = c
            .query_row("PRAGMA application_id", [], |r| r.get(0))
            .map_err(self.sql())?;
        if tables == 0 && app == 0 {
            return Ok(None);
        }
        if app != GPKG_APPLICATION_ID {
            return Err(self.err(format!(
                "not a GeoPackage: SQLite application_id is 0x{app:08X}, expected 0x{GPKG_APPLICATION_ID:08X} ('GPKG'); refusing to modify it"
            )));
        }
        let has_meta: bool = c
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='wellbim_meta'",
                [],
                |r| r.get::<_, i64>(0),
            )
            .map_err(self.sql())?
            > 0;
        if !has_meta {
            return Err(self.err(
                "is a GeoPackage but not a wellbim asset database (no wellbim_meta table); use a new file",
            ));
        }
        let v: Option<String> = c
            .query_row(
                "SELECT value FROM wellbim_meta WHERE key='schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(self.sql())?;
        let v: u32 = v
            .as_deref()
            .unwrap_or("0")
            .parse()
            .map_err(|_| self.err("wellbim_meta.schema_version is not a number"))?;
        if v > SCHEMA_VERSION {
            return Err(self.err(format!(
                "was written by a newer wellbim (database schema {v}, this build knows up to {SCHEMA_VERSION}); \
                 upgrade wellbim to open it (the file was not modified)"
            )));
        }
        Ok(Some(v))
    }

    fn migrate(&mut self) -> Result<()> {
        let path = self.path.clone();
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| Error::Database {
                path: path.clone(),
                msg: format!("SQLite: {e}"),
            })?;
        // Re-check under the write lock: another process may have created the schema meanwhile.
        let current = {
            let tmp = Database::check_identity_conn(&tx, &path)?;
            tmp.unwrap_or(0)
        };
        let e = |e: rusqlite::Error| Error::Database {
            path: path.clone(),
            msg: format!("migration: {e}"),
        };
        if current == 0 {
            tx.execute_batch(&format!(
                "PRAGMA application_id = {GPKG_APPLICATION_ID}; PRAGMA user_version = {GPKG_USER_VERSION};"
            ))
            .map_err(e)?;
        }
        for (v, name, sql) in MIGRATIONS {
            if *v <= current {
                continue;
            }
            tx.execute_batch(sql).map_err(|x| Error::Database {
                path: path.clone(),
                msg: format!("migration {v} ({name}): {x}"),
            })?;
            tx.execute(
                "INSERT INTO wellbim_meta(key, value) VALUES ('schema_version', ?1)
                 ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                params![v.to_string()],
            )
            .map_err(e)?;
        }
        tx.commit().map_err(e)?;
        if current < SCHEMA_VERSION {
            // The header (application_id, user_version) and the new schema are in the WAL until a
            // checkpoint; GDAL reads the application_id from the file's first bytes, so a process
            // killed before the first automatic checkpoint left a file GDAL warned about
            // ("bad application_id=0x00000000"). A passive checkpoint (it never waits for
            // readers) writes them into the main file now.
            self.conn
                .query_row("PRAGMA wal_checkpoint(PASSIVE)", [], |_| Ok(()))
                .map_err(|x| Error::Database {
                    path: path.clone(),
                    msg: format!("checkpoint after migration: {x}"),
                })?;
        }
        Ok(())
    }

    fn check_identity_conn(c: &Connection, path: &Path) -> Result<Option<u32>> {
        // same checks as check_identity, on a transaction's connection
        let tmp = Database {
            conn: Connection::open_in_memory().map_err(|e| Error::Internal(e.to_string()))?,
            path: path.to_path_buf(),
            link_options: LinkOptions::default(),
        };
        let tables: i64 = c
            .query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))
            .map_err(tmp.sql())?;
        let app: i32 = c
            .query_row("PRAGMA application_id", [], |r| r.get(0))
            .map_err(tmp.sql())?;
        if tables == 0 && app == 0 {
            return Ok(None);
        }
        if app != GPKG_APPLICATION_ID {
            return Err(tmp.err("not a GeoPackage (application_id changed while opening)"));
        }
        let v: Option<String> = c
            .query_row(
                "SELECT value FROM wellbim_meta WHERE key='schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(tmp.sql())?;
        let v: u32 = v.as_deref().unwrap_or("0").parse().unwrap_or(0);
        if v > SCHEMA_VERSION {
            return Err(tmp.err(format!(
                "database schema {v} is newer than this build ({SCHEMA_VERSION})"
            )));
        }
        Ok(Some(v))
    }

    /// Opens an existing database (for read and network commands): a missing file is an error
    /// instead of a new empty database.
    pub fn open_existing(path: impl AsRef<Path>) -> Result<Database> {
        let p = path.as_ref();
        if !p.exists() {
            return Err(Error::Database {
                path: p.to_path_buf(),
                msg: "no such database (create one with `wellbim import ... --db FILE`)".into(),
            });
        }
        Database::open(p)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version recorded in the file.
    pub fn schema_version(&self) -> Result<u32> {
        let v: String = self
            .conn
            .query_row(
                "SELECT value FROM wellbim_meta WHERE key='schema_version'",
                [],
                |r| r.get(0),
            )
            .map_err(self.sql())?;
        v.parse().map_err(|_| self.err("bad schema_version"))
    }

    /// The tolerances used to link ports when wells are imported.
    pub fn set_link_options(&mut self, o: LinkOptions) {
        self.link_options = o;
    }

    /// The project CRS, once the first well has been imported.
    pub fn crs(&self) -> Result<Option<CrsInfo>> {
        let epsg: Option<String> = self
            .conn
            .query_row("SELECT value FROM wellbim_meta WHERE key='crs_epsg'", [], |r| {
                r.get(0)
            })
            .optional()
            .map_err(self.sql())?;
        let Some(epsg) = epsg else { return Ok(None) };
        let code: u32 = epsg
            .parse()
            .map_err(|_| self.err("wellbim_meta.crs_epsg is not a number"))?;
        let row: Option<(String, String)> = self
            .conn
            .query_row(
                "SELECT srs_name, definition FROM gpkg_spatial_ref_sys WHERE srs_id = ?1",
                params![code],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()
            .map_err(self.sql())?;
        let (name, wkt) = row.ok_or_else(|| {
            self.err(format!(
                "project CRS EPSG:{code} missing from gpkg_spatial_ref_sys"
            ))
        })?;
        let proj4 = crate::georef::Crs::from_epsg(code)
            .map(|c| c.proj4)
            .unwrap_or_default();
        Ok(Some(CrsInfo {
            epsg: code,
            name,
            wkt,
            proj4,
        }))
    }

    /// The input fingerprint stored for a well (to skip re-imports before reconstructing).
    pub fn fingerprint(&self, well_id: &str) -> Result<Option<String>> {
        self.conn
            .query_row(
                "SELECT input_fingerprint FROM wells WHERE well_id = ?1",
                params![well_id],
                |r| r.get(0),
            )
            .optional()
            .map_err(self.sql())
    }

    /// What the fingerprint takes as the source's content: its SHA-256, and a wall thickness given
    /// at import (not in the scan, but an input all the same: another one is a change).
    pub fn source_content(source_sha256: &str, wall_thickness: Option<f64>) -> String {
        match wall_thickness {
            Some(t) => format!("{source_sha256}+wall_thickness={t}"),
            None => source_sha256.to_string(),
        }
    }

    /// The fingerprint of an import input: source content ([`Self::source_content`]),
    /// georeference, attributes, CRS. The survey date is not part of it: re-importing the same
    /// file another day is a no-op.
    pub fn input_fingerprint(
        source_sha256: &str,
        georef: &Georef,
        attrs: &BTreeMap<String, String>,
        epsg: u32,
    ) -> String {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        h.update(source_sha256.as_bytes());
        h.update(
            serde_json::to_string(&georef.transform)
                .unwrap_or_default()
                .as_bytes(),
        );
        h.update(serde_json::to_string(attrs).unwrap_or_default().as_bytes());
        h.update(epsg.to_string().as_bytes());
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Imports one well in one transaction: georeferences the reconstruction, writes the well, its
    /// shell, cables and ports, relinks the network and rebuilds the runs. Importing the same input
    /// again changes nothing; a changed input for the same id replaces the well and keeps the old
    /// one in the history.
    pub fn import(&mut self, input: &WellInput) -> Result<ImportReport> {
        let path = self.path.clone();
        let opts = self.link_options;
        let e = sql_err(&path);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(e)?;
        let (action, cables, ports) = write_well(&tx, &path, input)?;
        if action == ImportAction::Unchanged {
            let (links, runs) = counts(&tx).map_err(e)?;
            return Ok(ImportReport {
                id: input.id.clone(),
                action,
                cables,
                ports,
                links,
                runs,
            });
        }
        let changed: HashSet<String> = [input.id.clone()].into();
        let rel = finish_network(&tx, &path, &opts, &changed)?;
        tx.commit().map_err(e)?;
        Ok(ImportReport {
            id: input.id.clone(),
            action,
            cables,
            ports,
            links: rel.auto_links + rel.user_links,
            runs: rel.runs,
        })
    }

    /// Imports many wells in a single transaction and relinks once at the end (bulk loading, e.g.
    /// for benchmarks or migrations from another system). Each well is written exactly as
    /// [`Database::import`] writes it (unchanged inputs skipped, replaced wells kept in the history).
    pub fn import_batch(&mut self, inputs: &[WellInput]) -> Result<Vec<ImportReport>> {
        let path = self.path.clone();
        let opts = self.link_options;
        let e = sql_err(&path);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(e)?;
        let mut out = Vec::with_capacity(inputs.len());
        for input in inputs {
            let (action, cables, ports) = write_well(&tx, &path, input)?;
            out.push(ImportReport {
                id: input.id.clone(),
                action,
                cables,
                ports,
                links: 0,
                runs: 0,
            });
        }
        let changed: HashSet<String> = out
            .iter()
            .filter(|r| r.action != ImportAction::Unchanged)
            .map(|r| r.id.clone())
            .collect();
        let rel = finish_network(&tx, &path, &opts, &changed)?;
        tx.commit().map_err(e)?;
        for r in &mut out {
            r.links = rel.auto_links + rel.user_links;
            r.runs = rel.runs;
        }
        Ok(out)
    }

    /// The assets of the selected wells with their cables, ports, the links between selected ports
    /// and the runs that pass through any selected cable (with all their members).
    pub fn load_assets(&self, sel: &Selection) -> Result<AssetSet> {
        load_assets_conn(&self.conn, &self.path, sel)
    }

    /// Spatial (R-tree) and attribute query over the wells, ordered by distance (with `near`) or id.
    pub fn query(&self, q: &Query) -> Result<Vec<WellSummary>> {
        let mut boxes: Option<[f64; 4]> = q
            .bbox
            .map(|b| [b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3])]);
        if let Some([e, n, r]) = q.near {
            if r.is_nan() || r < 0.0 {
                return Err(Error::Invalid(format!("--radius must be ≥ 0, got {r}")));
            }
            let nb = [e - r, n - r, e + r, n + r];
            boxes = Some(match boxes {
                Some(b) => [b[0].max(nb[0]), b[1].max(nb[1]), b[2].min(nb[2]), b[3].min(nb[3])],
                None => nb,
            });
        }
        let mut sql = String::from(
            "SELECT w.well_id, w.kind, w.geom, w.floor_elevation, w.ceiling_elevation, w.height, w.area, w.surveyed,
                    (SELECT count(*) FROM cables c WHERE c.well_id = w.well_id),
                    (SELECT count(*) FROM ports p WHERE p.well_id = w.well_id)
             FROM wells w",
        );
        let mut conds: Vec<String> = Vec::new();
        let mut args: Vec<rusqlite::types::Value> = Vec::new();
        if let Some(b) = boxes {
            sql.push_str(" JOIN rtree_wells_geom r ON r.id = w.fid");
            conds.push("r.maxx >= ? AND r.minx <= ? AND r.maxy >= ? AND r.miny <= ?".into());
            args.extend([b[0], b[2], b[1], b[3]].map(rusqlite::types::Value::Real));
        }
        if let Some(k) = q.kind {
            conds.push("w.kind = ?".into());
            args.push(rusqlite::types::Value::Text(k.as_str().into()));
        }
        if let Some(id) = &q.id {
            conds.push("w.well_id = ?".into());
            args.push(rusqlite::types::Value::Text(id.clone()));
        }
        if !conds.is_empty() {
            sql.push_str(" WHERE ");
            sql.push_str(&conds.join(" AND "));
        }
        let mut st = self.conn.prepare_cached(&sql).map_err(self.sql())?;
        let rows = st
            .query_map(rusqlite::params_from_iter(args), |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, Option<Vec<u8>>>(2)?,
                    r.get::<_, f64>(3)?,
                    r.get::<_, f64>(4)?,
                    r.get::<_, f64>(5)?,
                    r.get::<_, f64>(6)?,
                    r.get::<_, String>(7)?,
                    r.get::<_, i64>(8)?,
                    r.get::<_, i64>(9)?,
                ))
            })
            .map_err(self.sql())?;
        let mut out = Vec::new();
        for row in rows {
            let (id, kind, blob, fe, ce, h, area, surveyed, nc, np) = row.map_err(self.sql())?;
            let footprint = blob.as_deref().map(footprint_of).transpose()?.unwrap_or_default();
            let distance = q.near.map(|[e, n, _]| polygon_distance(&footprint, [e, n]));
            if let (Some(d), Some([_, _, r])) = (distance, q.near) {
                if d > r {
                    continue;
                }
            }
            if let Some(b) = q.bbox {
                let bb = [b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3])];
                if !polygon_intersects_box(&footprint, bb) {
                    continue;
                }
            }
            out.push(WellSummary {
                id,
                kind: kind.parse().map_err(|m: String| self.err(m))?,
                center: if footprint.is_empty() {
                    [f64::NAN; 2]
                } else {
                    centroid(&footprint)
                },
                floor_elevation: fe,
                ceiling_elevation: ce,
                height: h,
                area,
                cables: nc as usize,
                ports: np as usize,
                surveyed,
                distance,
            });
        }
        if q.near.is_some() {
            out.sort_by(|a, b| {
                a.distance
                    .unwrap_or(0.0)
                    .total_cmp(&b.distance.unwrap_or(0.0))
                    .then(a.id.cmp(&b.id))
            });
        } else {
            out.sort_by(|a, b| a.id.cmp(&b.id));
        }
        Ok(out)
    }

    /// All well ids, sorted.
    pub fn well_ids(&self) -> Result<Vec<String>> {
        let mut st = self
            .conn
            .prepare("SELECT well_id FROM wells ORDER BY well_id")
            .map_err(self.sql())?;
        let ids = st
            .query_map([], |r| r.get(0))
            .map_err(self.sql())?
            .collect::<rusqlite::Result<Vec<String>>>()
            .map_err(self.sql())?;
        Ok(ids)
    }

    /// The import history of a well, oldest first.
    pub fn history(&self, well_id: &str) -> Result<Vec<ImportRecord>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT well_id, action, source_file, source_sha256, user_name, host, tool_version, imported, stage_timings, georef, previous
                 FROM imports WHERE well_id = ?1 ORDER BY fid",
            )
            .map_err(self.sql())?;
        let rows = st
            .query_map(params![well_id], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, String>(4)?,
                    r.get::<_, String>(5)?,
                    r.get::<_, String>(6)?,
                    r.get::<_, String>(7)?,
                    r.get::<_, String>(8)?,
                    r.get::<_, String>(9)?,
                    r.get::<_, Option<String>>(10)?,
                ))
            })
            .map_err(self.sql())?;
        let mut out = Vec::new();
        for row in rows {
            let (
                well_id,
                action,
                source_file,
                source_sha256,
                user,
                host,
                tool_version,
                imported,
                st,
                gr,
                prev,
            ) = row.map_err(self.sql())?;
            out.push(ImportRecord {
                well_id,
                action,
                source_file,
                source_sha256,
                user,
                host,
                tool_version,
                imported,
                stage_timings: serde_json::from_str(&st).unwrap_or(serde_json::Value::Null),
                georef: serde_json::from_str(&gr).unwrap_or(serde_json::Value::Null),
                previous: prev.and_then(|p| serde_json::from_str(&p).ok()),
            });
        }
        Ok(out)
    }

    /// Recomputes the automatic links (user links and rejections are kept) and the runs.
    pub fn relink(&mut self, opts: &LinkOptions) -> Result<RelinkReport> {
        let path = self.path.clone();
        let e = sql_err(&path);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(e)?;
        let r = relink_conn(&tx, &path, opts, None)?;
        tx.commit().map_err(e)?;
        Ok(r)
    }

    /// The user confirms a duct between two ports (of different wells): the link gets confidence 1
    /// and origin "user"; automatic links on either port are replaced.
    pub fn link(&mut self, port_a: &str, port_b: &str) -> Result<LinkAsset> {
        let path = self.path.clone();
        let opts = self.link_options;
        let e = sql_err(&path);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(e)?;
        let mut geo = Vec::new();
        for p in [port_a, port_b] {
            let row: Option<(String, Vec<u8>)> = tx
                .query_row(
                    "SELECT well_id, geom FROM ports WHERE port_id = ?1",
                    params![p],
                    |r| Ok((r.get(0)?, r.get(1)?)),
                )
                .optional()
                .map_err(e)?;
            let (w, g) = row.ok_or_else(|| Error::Invalid(format!("no port `{p}` in {}", path.display())))?;
            let pos = match Geometry::from_gpkg(&g)? {
                Geometry::Point(p) => p,
                _ => [f64::NAN; 3],
            };
            geo.push((w, pos));
        }
        if geo[0].0 == geo[1].0 {
            return Err(Error::Invalid(format!(
                "ports `{port_a}` and `{port_b}` are in the same well {}; links join different wells",
                geo[0].0
            )));
        }
        let id = link_id(port_a, port_b);
        let (pa, pb) = if port_a <= port_b {
            (port_a, port_b)
        } else {
            (port_b, port_a)
        };
        let (wa, wb) = if port_a <= port_b {
            (&geo[0].0, &geo[1].0)
        } else {
            (&geo[1].0, &geo[0].0)
        };
        let dist = ((geo[0].1[0] - geo[1].1[0]).powi(2) + (geo[0].1[1] - geo[1].1[1]).powi(2)).sqrt();
        tx.execute(
            "DELETE FROM links WHERE state = 'active' AND (port_a IN (?1, ?2) OR port_b IN (?1, ?2))",
            params![pa, pb],
        )
        .map_err(e)?;
        tx.execute("DELETE FROM links WHERE link_id = ?1", params![id])
            .map_err(e)?;
        tx.execute(
            "INSERT INTO links (link_id, port_a, port_b, well_a, well_b, state, origin, confidence, distance, angle_deg, lateral_offset, created)
             VALUES (?1, ?2, ?3, ?4, ?5, 'active', 'user', 1.0, ?6, 0.0, 0.0, strftime('%Y-%m-%dT%H:%M:%fZ','now'))",
            params![id, pa, pb, wa, wb, dist],
        )
        .map_err(e)?;
        let scope: HashSet<String> = [wa.clone(), wb.clone()].into();
        relink_conn(&tx, &path, &opts, Some(&scope))?;
        tx.commit().map_err(e)?;
        Ok(LinkAsset {
            id,
            port_a: pa.into(),
            port_b: pb.into(),
            confidence: 1.0,
            origin: "user".into(),
        })
    }

    /// Removes a link, given its id or one of its ports; an automatic link is remembered as
    /// rejected so that relinking does not bring it back. Returns the removed link ids.
    pub fn unlink(&mut self, what: &str) -> Result<Vec<String>> {
        let path = self.path.clone();
        let opts = self.link_options;
        let e = sql_err(&path);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(e)?;
        let ids: Vec<String> = {
            let mut st = tx
                .prepare("SELECT link_id FROM links WHERE state = 'active' AND (link_id = ?1 OR port_a = ?1 OR port_b = ?1)")
                .map_err(e)?;
            let v = st
                .query_map(params![what], |r| r.get(0))
                .map_err(e)?
                .collect::<rusqlite::Result<Vec<String>>>()
                .map_err(e)?;
            v
        };
        if ids.is_empty() {
            return Err(Error::Invalid(format!(
                "no active link `{what}` (give a link id or a port id) in {}",
                path.display()
            )));
        }
        let mut scope: HashSet<String> = HashSet::new();
        for id in &ids {
            let (wa, wb): (String, String) = tx
                .query_row(
                    "SELECT well_a, well_b FROM links WHERE link_id = ?1",
                    params![id],
                    |r| Ok((r.get(0)?, r.get(1)?)),
                )
                .map_err(e)?;
            scope.insert(wa);
            scope.insert(wb);
            tx.execute(
                "UPDATE links SET state = 'rejected', origin = 'user', confidence = 0.0 WHERE link_id = ?1",
                params![id],
            )
            .map_err(e)?;
        }
        relink_conn(&tx, &path, &opts, Some(&scope))?;
        tx.commit().map_err(e)?;
        Ok(ids)
    }

    pub(crate) fn conn(&self) -> &Connection {
        &self.conn
    }
}

fn hostname() -> String {
    std::fs::read_to_string("/etc/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn counts(c: &Connection) -> rusqlite::Result<(usize, usize)> {
    let l: i64 = c.query_row("SELECT count(*) FROM links WHERE state = 'active'", [], |r| {
        r.get(0)
    })?;
    let r: i64 = c.query_row("SELECT count(*) FROM cable_runs", [], |r| r.get(0))?;
    Ok((l as usize, r as usize))
}

/// Sets the project CRS on the first import; refuses a different CRS later. Returns the srs_id.
fn ensure_crs(c: &Connection, path: &Path, crs: &crate::georef::Crs) -> Result<i32> {
    let e = sql_err(path);
    let cur: Option<String> = c
        .query_row("SELECT value FROM wellbim_meta WHERE key='crs_epsg'", [], |r| {
            r.get(0)
        })
        .optional()
        .map_err(e)?;
    match cur {
        Some(v) if v == crs.epsg.to_string() => Ok(crs.epsg as i32),
        Some(v) => Err(Error::Database {
            path: path.to_path_buf(),
            msg: format!(
                "the database's project CRS is EPSG:{v}, but this import uses EPSG:{}; georeference in EPSG:{v} or use another database",
                crs.epsg
            ),
        }),
        None => {
            let srs = crs.epsg as i32;
            c.execute(
                "INSERT OR IGNORE INTO gpkg_spatial_ref_sys (srs_name, srs_id, organization, organization_coordsys_id, definition, description)
                 VALUES (?1, ?2, 'EPSG', ?2, ?3, ?4)",
                params![crs.name, srs, crs.wkt, format!("wellbim project CRS; proj4: {}", crs.proj4)],
            )
            .map_err(e)?;
            c.execute("UPDATE gpkg_contents SET srs_id = ?1 WHERE data_type = 'features'", params![srs]).map_err(e)?;
            c.execute("UPDATE gpkg_geometry_columns SET srs_id = ?1", params![srs]).map_err(e)?;
            c.execute("INSERT INTO wellbim_meta(key, value) VALUES ('crs_epsg', ?1)", params![crs.epsg.to_string()])
                .map_err(e)?;
            Ok(srs)
        }
    }
}

fn delete_well(c: &Connection, id: &str) -> rusqlite::Result<()> {
    c.execute(
        "DELETE FROM links WHERE origin = 'auto' AND (well_a = ?1 OR well_b = ?1)",
        params![id],
    )?;
    c.execute("DELETE FROM ports WHERE well_id = ?1", params![id])?;
    c.execute("DELETE FROM cables WHERE well_id = ?1", params![id])?;
    c.execute("DELETE FROM well_shells WHERE well_id = ?1", params![id])?;
    c.execute("DELETE FROM wells WHERE well_id = ?1", params![id])?;
    Ok(())
}

fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

fn write_record(
    c: &Connection,
    rec: &WellRecord,
    input: &WellInput,
    srs: i32,
    fp: &str,
) -> rusqlite::Result<()> {
    let w = &rec.well;
    let ring: Vec<[f64; 3]> = w
        .footprint
        .iter()
        .map(|p| [p[0], p[1], w.floor_elevation])
        .collect();
    let fgeom = Geometry::Polygon(vec![geom::closed(&ring)]).to_gpkg(srs);
    let rsum = serde_json::json!({
        "schema": input.reconstruction.schema,
        "source": input.reconstruction.source,
        "segments": input.reconstruction.chamber.segments.len(),
        "alpha": input.reconstruction.chamber.alpha,
        "stages": input.reconstruction.stages,
    });
    c.execute(
        "INSERT INTO wells (geom, well_id, kind, floor_elevation, ceiling_elevation, height, area, perimeter,
            neck_e, neck_n, neck_radius, neck_top, wall_thickness, crs_epsg, surveyed, source_file, source_sha256,
            input_fingerprint, alpha, georef_method, georef_rms, georef, params, quality, attrs, reconstruction, imported)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26,
                 strftime('%Y-%m-%dT%H:%M:%fZ','now'))",
        params![
            fgeom,
            w.id,
            w.kind.as_str(),
            w.floor_elevation,
            w.ceiling_elevation,
            w.height,
            w.area,
            rec.perimeter,
            w.neck.map(|n| n.center[0]),
            w.neck.map(|n| n.center[1]),
            w.neck.map(|n| n.radius),
            w.neck.map(|n| n.top_elevation),
            w.wall_thickness,
            input.crs.epsg,
            w.surveyed,
            w.source_file,
            w.source_sha256,
            fp,
            w.alpha,
            input.georef.method,
            input.georef.rms,
            json(&input.georef),
            json(&input.params),
            json(&w.quality),
            json(&w.attrs),
            json(&rsum),
        ],
    )?;
    c.execute(
        "INSERT INTO well_shells (geom, well_id, faces, volume) VALUES (?1, ?2, ?3, ?4)",
        params![
            Geometry::MultiPolygon(rec.shell.clone()).to_gpkg(srs),
            w.id,
            rec.shell.len() as i64,
            rec.volume
        ],
    )?;
    let mut cst = c.prepare_cached(
        "INSERT INTO cables (geom, cable_id, well_id, local_id, radius, length) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
    )?;
    for (cb, rc) in rec.cables.iter().zip(&input.reconstruction.cables) {
        cst.execute(params![
            Geometry::LineString(cb.centerline.clone()).to_gpkg(srs),
            cb.id,
            cb.well_id,
            rc.id,
            cb.radius,
            cb.length
        ])?;
    }
    let mut pst = c.prepare_cached(
        "INSERT INTO ports (geom, port_id, well_id, cable_id, end_index, wall, dir_e, dir_n, dir_h, radius, unseen, level)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
    )?;
    for (p, (k, wall)) in rec.ports.iter().zip(&rec.port_ends) {
        pst.execute(params![
            Geometry::Point(p.position).to_gpkg(srs),
            p.id,
            p.well_id,
            p.cable_id,
            *k as i64,
            wall.map(|x| x as i64),
            p.direction[0],
            p.direction[1],
            p.direction[2],
            p.radius,
            p.unseen,
            p.level
        ])?;
    }
    Ok(())
}

fn update_extents(c: &Connection) -> rusqlite::Result<()> {
    for t in ["wells", "well_shells", "cables", "ports"] {
        c.execute(
            &format!(
                "UPDATE gpkg_contents SET
                   min_x = (SELECT min(minx) FROM rtree_{t}_geom), max_x = (SELECT max(maxx) FROM rtree_{t}_geom),
                   min_y = (SELECT min(miny) FROM rtree_{t}_geom), max_y = (SELECT max(maxy) FROM rtree_{t}_geom),
                   last_change = strftime('%Y-%m-%dT%H:%M:%fZ','now')
                 WHERE table_name = '{t}'"
            ),
            [],
        )?;
    }
    for t in ["links", "cable_runs", "cable_run_members", "imports"] {
        c.execute(
            "UPDATE gpkg_contents SET last_change = strftime('%Y-%m-%dT%H:%M:%fZ','now') WHERE table_name = ?1",
            params![t],
        )?;
    }
    Ok(())
}

fn footprint_of(blob: &[u8]) -> Result<Vec<[f64; 2]>> {
    match Geometry::from_gpkg(blob)? {
        Geometry::Polygon(rings) => {
            let mut r: Vec<[f64; 2]> = rings
                .first()
                .map(|r| r.iter().map(|p| [p[0], p[1]]).collect())
                .unwrap_or_default();
            if r.len() > 1 && r.first() == r.last() {
                r.pop();
            }
            Ok(r)
        }
        _ => Err(Error::Internal("wells.geom is not a polygon".into())),
    }
}

fn polygon_intersects_box(poly: &[[f64; 2]], b: [f64; 4]) -> bool {
    if poly
        .iter()
        .any(|p| p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3])
    {
        return true;
    }
    let corners = [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]];
    if corners.iter().any(|c| point_in_polygon(poly, *c)) {
        return true;
    }
    // edge crossings
    let n = poly.len();
    (0..n).any(|i| {
        let a = poly[i];
        let bb = poly[(i + 1) % n];
        (0..4).any(|k| {
            let c = corners[k];
            let d = corners[(k + 1) % 4];
            let o = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
                (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
            };
            (o(a, bb, c) > 0.0) != (o(a, bb, d) > 0.0) && (o(c, d, a) > 0.0) != (o(c, d, bb) > 0.0)
        })
    })
}

/// The columns [`port_from_row`] reads, in its order.
const PORT_COLUMNS: &str = "port_id, well_id, cable_id, geom, dir_e, dir_n, dir_h, radius, unseen, level";

/// A port from a row of [`PORT_COLUMNS`]; `None` when its geometry is not a point.
fn port_from_row(r: &rusqlite::Row) -> rusqlite::Result<Option<PortAsset>> {
    let g: Vec<u8> = r.get(3)?;
    let Ok(Geometry::Point(position)) = Geometry::from_gpkg(&g) else {
        return Ok(None);
    };
    Ok(Some(PortAsset {
        id: r.get(0)?,
        well_id: r.get(1)?,
        cable_id: r.get(2)?,
        position,
        direction: [r.get(4)?, r.get(5)?, r.get(6)?],
        radius: r.get(7)?,
        unseen: r.get(8)?,
        level: r.get(9)?,
    }))
}

fn load_ports(c: &Connection, well_filter: Option<&HashSet<String>>) -> rusqlite::Result<Vec<PortAsset>> {
    let mut out: Vec<PortAsset> = Vec::new();
    match well_filter {
        None => {
            let mut st = c.prepare_cached(&format!("SELECT {PORT_COLUMNS} FROM ports ORDER BY port_id"))?;
            for p in st.query_map([], port_from_row)? {
                out.extend(p?);
            }
        }
        Some(ids) => {
            // one indexed lookup per well (idx_ports_well)
            let mut st = c.prepare_cached(&format!("SELECT {PORT_COLUMNS} FROM ports WHERE well_id = ?1"))?;
            for id in ids {
                for p in st.query_map(params![id], port_from_row)? {
                    out.extend(p?);
                }
            }
            out.sort_by(|a, b| a.id.cmp(&b.id));
        }
    }
    Ok(out)
}

fn load_links(c: &Connection, state: &str) -> rusqlite::Result<Vec<(LinkAsset, String, String)>> {
    let mut st = c.prepare_cached(
        "SELECT link_id, port_a, port_b, confidence, origin, well_a, well_b FROM links WHERE state = ?1 ORDER BY link_id",
    )?;
    let v = st
        .query_map(params![state], |r| {
            Ok((
                LinkAsset {
                    id: r.get(0)?,
                    port_a: r.get(1)?,
                    port_b: r.get(2)?,
                    confidence: r.get(3)?,
                    origin: r.get(4)?,
                },
                r.get(5)?,
                r.get(6)?,
            ))
        })?
        .collect::<rusqlite::Result<Vec<_>>>()?;
    Ok(v)
}

fn load_cables(c: &Connection, well_filter: Option<&HashSet<String>>) -> rusqlite::Result<Vec<CableAsset>> {
    let mut st = c.prepare_cached(
        "SELECT cable_id, well_id, radius, length, geom, run_id FROM cables ORDER BY cable_id",
    )?;
    let rows = st.query_map([], |r| {
        Ok((
            r.get::<_, String>(0)?,
            r.get::<_, String>(1)?,
            r.get::<_, f64>(2)?,
            r.get::<_, f64>(3)?,
            r.get::<_, Vec<u8>>(4)?,
            r.get::<_, Option<String>>(5)?,
        ))
    })?;
    let mut out = Vec::new();
    for row in rows {
        let (id, well_id, radius, length, g, run_id) = row?;
        if well_filter.is_some_and(|f| !f.contains(&well_id)) {
            continue;
        }
        let centerline = match Geometry::from_gpkg(&g) {
            Ok(Geometry::LineString(l)) => l,
            _ => Vec::new(),
        };
        out.push(CableAsset {
            id,
            well_id,
            radius,
            length,
            centerline,
            run_id,
        });
    }
    Ok(out)
}

/// Cables, ports, links (both ends selected) and runs (through any selected cable) of `wells`,
/// by indexed per-well lookups.
#[allow(clippy::type_complexity)]
fn selected_topology(
    c: &Connection,
    wells: &[WellAsset],
) -> rusqlite::Result<(Vec<CableAsset>, Vec<PortAsset>, Vec<LinkAsset>, Vec<CableRun>)> {
    let mut cables = Vec::new();
    let mut ports = Vec::new();
    let mut links: BTreeMap<String, LinkAsset> = BTreeMap::new();
    let ids: HashSet<&str> = wells.iter().map(|w| w.id.as_str()).collect();
    {
        let mut cst = c.prepare_cached(
            "SELECT cable_id, well_id, radius, length, geom, run_id FROM cables WHERE well_id = ?1 ORDER BY cable_id",
        )?;
        let mut pst = c.prepare_cached(&format!(
            "SELECT {PORT_COLUMNS} FROM ports WHERE well_id = ?1 ORDER BY port_id"
        ))?;
        let mut lst = c.prepare_cached(
            "SELECT link_id, port_a, port_b, confidence, origin, well_a, well_b FROM links
             WHERE state = 'active' AND (well_a = ?1 OR well_b = ?1)",
        )?;
        for w in wells {
            let mut rows = cst.query(params![w.id])?;
            while let Some(r) = rows.next()? {
                let g: Vec<u8> = r.get(4)?;
                cables.push(CableAsset {
                    id: r.get(0)?,
                    well_id: r.get(1)?,
                    radius: r.get(2)?,
                    length: r.get(3)?,
                    centerline: match Geometry::from_gpkg(&g) {
                        Ok(Geometry::LineString(l)) => l,
                        _ => Vec::new(),
                    },
                    run_id: r.get(5)?,
                });
            }
            for p in pst.query_map(params![w.id], port_from_row)? {
                ports.extend(p?);
            }
            let mut rows = lst.query(params![w.id])?;
            while let Some(r) = rows.next()? {
                let wa: String = r.get(5)?;
                let wb: String = r.get(6)?;
                if ids.contains(wa.as_str()) && ids.contains(wb.as_str()) {
                    let l = LinkAsset {
                        id: r.get(0)?,
                        port_a: r.get(1)?,
                        port_b: r.get(2)?,
                        confidence: r.get(3)?,
                        origin: r.get(4)?,
                    };
                    links.insert(l.id.clone(), l);
                }
            }
        }
    }
    let run_ids: std::collections::BTreeSet<String> =
        cables.iter().filter_map(|c| c.run_id.clone()).collect();
    let mut runs = Vec::new();
    let mut mst =
        c.prepare_cached("SELECT cable_id, well_id FROM cable_run_members WHERE run_id = ?1 ORDER BY seq")?;
    for id in run_ids {
        let mut run = CableRun {
            id: id.clone(),
            cables: Vec::new(),
            wells: Vec::new(),
        };
        let mut rows = mst.query(params![id])?;
        while let Some(r) = rows.next()? {
            run.cables.push(r.get(0)?);
            run.wells.push(r.get(1)?);
        }
        runs.push(run);
    }
    Ok((cables, ports, links.into_values().collect(), runs))
}

fn load_footprints(
    c: &Connection,
    well_filter: Option<&HashSet<String>>,
) -> rusqlite::Result<BTreeMap<String, Vec<[f64; 2]>>> {
    let mut out = BTreeMap::new();
    let mut add = |id: String, g: Vec<u8>| {
        if let Ok(f) = footprint_of(&g) {
            out.insert(id, f);
        }
    };
    match well_filter {
        None => {
            let mut st = c.prepare_cached("SELECT well_id, geom FROM wells")?;
            let rows = st.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, Vec<u8>>(1)?)))?;
            for row in rows {
                let (id, g) = row?;
                add(id, g);
            }
        }
        Some(ids) => {
            let mut st = c.prepare_cached("SELECT geom FROM wells WHERE well_id = ?1")?;
            for id in ids {
                if let Some(g) = st.query_row(params![id], |r| r.get::<_, Vec<u8>>(0)).optional()? {
                    add(id.clone(), g);
                }
            }
        }
    }
    Ok(out)
}

/// `ids` and every well whose footprint box lies within `reach` of one of theirs (R-tree).
fn wells_within(c: &Connection, ids: &HashSet<String>, reach: f64) -> rusqlite::Result<HashSet<String>> {
    let mut out = ids.clone();
    let mut bst = c.prepare_cached(
        "SELECT r.minx, r.maxx, r.miny, r.maxy FROM wells w JOIN rtree_wells_geom r ON r.id = w.fid WHERE w.well_id = ?1",
    )?;
    let mut near = c.prepare_cached(
        "SELECT w.well_id FROM rtree_wells_geom r JOIN wells w ON w.fid = r.id
         WHERE r.maxx >= ?1 AND r.minx <= ?2 AND r.maxy >= ?3 AND r.miny <= ?4",
    )?;
    for id in ids {
        let b: Option<[f64; 4]> = bst
            .query_row(params![id], |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?]))
            .optional()?;
        if let Some([x0, x1, y0, y1]) = b {
            let rows = near.query_map(params![x0 - reach, x1 + reach, y0 - reach, y1 + reach], |r| {
                r.get::<_, String>(0)
            })?;
            for r in rows {
                out.insert(r?);
            }
        }
    }
    Ok(out)
}

/// Relinks the network. With `scope` (the wells an import changed, and wells that lost a link with
/// them), only links within reach of those wells are recomputed: the *region* is the scope and every
/// well a duct could reach from it; matching runs over the region and the wells a duct could reach
/// from the region, with the links that do not touch the region kept as they are. User links and
/// rejections are always kept. Without `scope` the whole network is relinked.
fn relink_conn(
    c: &Connection,
    path: &Path,
    opts: &LinkOptions,
    scope: Option<&HashSet<String>>,
) -> Result<RelinkReport> {
    let e = sql_err(path);
    let reach = opts.max_distance + 2.0 * build::PORT_MAX_WALL_DISTANCE + 1.0;
    // a change touching a large part of the network (bulk loads) relinks everything
    let total: i64 = c
        .query_row("SELECT count(*) FROM wells", [], |r| r.get(0))
        .map_err(e)?;
    let scope = scope.filter(|s| (s.len() as i64) * 4 < total);
    let (region, pool) = match scope {
        None => (None, None),
        Some(s) => {
            let r = wells_within(c, s, reach).map_err(e)?;
            let q = wells_within(c, &r, reach).map_err(e)?;
            (Some(r), Some(q))
        }
    };
    let in_region = |w: &str| region.as_ref().is_none_or(|r| r.contains(w));
    let ports = load_ports(c, pool.as_ref()).map_err(e)?;
    let footprints = load_footprints(c, pool.as_ref()).map_err(e)?;
    let active = load_links(c, "active").map_err(e)?;
    let rejected: HashSet<String> = load_links(c, "rejected")
        .map_err(e)?
        .into_iter()
        .map(|(l, _, _)| l.id)
        .collect();
    let user_links = active.iter().filter(|(l, _, _)| l.origin == "user").count();
    // ports already taken: user links, and automatic links outside the region
    let fixed: Vec<(String, String)> = active
        .iter()
        .filter(|(l, wa, wb)| l.origin == "user" || !(in_region(wa) || in_region(wb)))
        .map(|(l, _, _)| (l.port_a.clone(), l.port_b.clone()))
        .collect();
    let mut found = find_links(&ports, &footprints, &fixed, &rejected, opts);
    found.retain(|f| in_region(&f.well_a) || in_region(&f.well_b));
    let new_ids: HashSet<String> = found.iter().map(|f| link_id(&f.port_a, &f.port_b)).collect();
    // drop auto links (in the region) no longer found, upsert the found ones (keeping their
    // creation time)
    for (l, wa, wb) in active.iter().filter(|(l, _, _)| l.origin == "auto") {
        if (in_region(wa) || in_region(wb)) && !new_ids.contains(&l.id) {
            c.execute("DELETE FROM links WHERE link_id = ?1", params![l.id])
                .map_err(e)?;
        }
    }
    for f in &found {
        c.execute(
            "INSERT INTO links (link_id, port_a, port_b, well_a, well_b, state, origin, confidence, distance, angle_deg, lateral_offset, created)
             VALUES (?1, ?2, ?3, ?4, ?5, 'active', 'auto', ?6, ?7, ?8, ?9, strftime('%Y-%m-%dT%H:%M:%fZ','now'))
             ON CONFLICT(link_id) DO UPDATE SET confidence = excluded.confidence, distance = excluded.distance,
               angle_deg = excluded.angle_deg, lateral_offset = excluded.lateral_offset",
            params![link_id(&f.port_a, &f.port_b), f.port_a, f.port_b, f.well_a, f.well_b, f.confidence, f.distance, f.angle_deg, f.offset],
        )
        .map_err(e)?;
    }
    let (auto_links, runs) = rebuild_runs(c).map_err(e)?;
    Ok(RelinkReport {
        auto_links,
        user_links,
        runs,
    })
}

/// Chains the active links into runs over the whole network (light rows: ids, lengths and link
/// distances only) and rewrites only the runs that changed. Returns (automatic links, runs).
fn rebuild_runs(c: &Connection) -> rusqlite::Result<(usize, usize)> {
    let mut st = c.prepare_cached("SELECT cable_id, well_id, length FROM cables")?;
    let cables: Vec<CableAsset> = st
        .query_map([], |r| {
            Ok(CableAsset {
                id: r.get(0)?,
                well_id: r.get(1)?,
                radius: 0.0,
                length: r.get(2)?,
                centerline: Vec::new(),
                run_id: None,
            })
        })?
        .collect::<rusqlite::Result<_>>()?;
    let mut st = c.prepare_cached("SELECT port_id, well_id, cable_id FROM ports")?;
    let ports: Vec<PortAsset> = st
        .query_map([], |r| {
            Ok(PortAsset {
                id: r.get(0)?,
                well_id: r.get(1)?,
                cable_id: r.get(2)?,
                position: [0.0; 3],
                direction: [0.0; 3],
                radius: 0.0,
                unseen: 0.0,
                level: None,
            })
        })?
        .collect::<rusqlite::Result<_>>()?;
    let mut st = c.prepare_cached(
        "SELECT link_id, port_a, port_b, confidence, origin, distance FROM links WHERE state = 'active'",
    )?;
    let rows: Vec<(LinkAsset, f64)> = st
        .query_map([], |r| {
            Ok((
                LinkAsset {
                    id: r.get(0)?,
                    port_a: r.get(1)?,
                    port_b: r.get(2)?,
                    confidence: r.get(3)?,
                    origin: r.get(4)?,
                },
                r.get(5)?,
            ))
        })?
        .collect::<rusqlite::Result<_>>()?;
    let auto_links = rows.iter().filter(|(l, _)| l.origin == "auto").count();
    let port_cable: BTreeMap<&str, &str> = ports
        .iter()
        .map(|p| (p.id.as_str(), p.cable_id.as_str()))
        .collect();
    let links: Vec<LinkAsset> = rows.iter().map(|(l, _)| l.clone()).collect();
    let runs = chain_runs(&cables, &ports, &links);
    let lengths: BTreeMap<&str, f64> = cables.iter().map(|c| (c.id.as_str(), c.length)).collect();
    // the runs as stored: id -> cables in order, length
    let mut old: BTreeMap<String, (Vec<String>, f64)> = BTreeMap::new();
    {
        let mut st = c.prepare_cached("SELECT run_id, length FROM cable_runs")?;
        for r in st.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, f64>(1)?)))? {
            let (id, len) = r?;
            old.insert(id, (Vec::new(), len));
        }
        let mut st =
            c.prepare_cached("SELECT run_id, cable_id FROM cable_run_members ORDER BY run_id, seq")?;
        for r in st.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?)))? {
            let (id, cable) = r?;
            if let Some(o) = old.get_mut(&id) {
                o.0.push(cable);
            }
        }
    }
    let mut new: BTreeMap<&str, f64> = BTreeMap::new();
    for r in &runs {
        let members: HashSet<&str> = r.cables.iter().map(|c| c.as_str()).collect();
        let len: f64 = r
            .cables
            .iter()
            .map(|c| lengths.get(c.as_str()).copied().unwrap_or(0.0))
            .sum::<f64>()
            + rows
                .iter()
                .filter(|(l, _)| {
                    port_cable
                        .get(l.port_a.as_str())
                        .is_some_and(|c| members.contains(c))
                })
                .map(|(_, d)| *d)
                .sum::<f64>();
        new.insert(r.id.as_str(), len);
    }
    let drop_run = |id: &str| -> rusqlite::Result<()> {
        c.execute("DELETE FROM cable_run_members WHERE run_id = ?1", params![id])?;
        c.execute("DELETE FROM cable_runs WHERE run_id = ?1", params![id])?;
        c.execute("UPDATE cables SET run_id = NULL WHERE run_id = ?1", params![id])?;
        Ok(())
    };
    for (id, (members, len)) in &old {
        let same = runs
            .iter()
            .find(|r| &r.id == id)
            .is_some_and(|r| &r.cables == members && (new[r.id.as_str()] - len).abs() < 1e-9);
        if !same {
            drop_run(id)?;
        }
    }
    for r in &runs {
        let len = new[r.id.as_str()];
        let kept = old
            .get(&r.id)
            .is_some_and(|(m, l)| m == &r.cables && (len - l).abs() < 1e-9);
        if kept {
            continue;
        }
        let wells: HashSet<&String> = r.wells.iter().collect();
        c.execute(
            "INSERT INTO cable_runs (run_id, cable_count, well_count, length, first_well, last_well) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![r.id, r.cables.len() as i64, wells.len() as i64, len, r.wells.first(), r.wells.last()],
        )?;
        for (k, (cb, w)) in r.cables.iter().zip(&r.wells).enumerate() {
            c.execute(
                "INSERT INTO cable_run_members (run_id, seq, cable_id, well_id) VALUES (?1, ?2, ?3, ?4)",
                params![r.id, k as i64, cb, w],
            )?;
            c.execute(
                "UPDATE cables SET run_id = ?1 WHERE cable_id = ?2",
                params![r.id, cb],
            )?;
        }
    }
    Ok((auto_links, runs.len()))
}

fn load_assets_conn(c: &Connection, path: &Path, sel: &Selection) -> Result<AssetSet> {
    let e = sql_err(path);
    let epsg: Option<String> = c
        .query_row("SELECT value FROM wellbim_meta WHERE key='crs_epsg'", [], |r| {
            r.get(0)
        })
        .optional()
        .map_err(e)?;
    let crs = match epsg {
        Some(v) => {
            let code: u32 = v.parse().map_err(|_| Error::Database {
                path: path.to_path_buf(),
                msg: "bad crs_epsg".into(),
            })?;
            let (name, wkt): (String, String) = c
                .query_row(
                    "SELECT srs_name, definition FROM gpkg_spatial_ref_sys WHERE srs_id = ?1",
                    params![code],
                    |r| Ok((r.get(0)?, r.get(1)?)),
                )
                .map_err(e)?;
            let proj4 = crate::georef::Crs::from_epsg(code)
                .map(|c| c.proj4)
                .unwrap_or_default();
            CrsInfo {
                epsg: code,
                name,
                wkt,
                proj4,
            }
        }
        None => CrsInfo {
            epsg: 0,
            name: "undefined (no well imported yet)".into(),
            wkt: String::new(),
            proj4: String::new(),
        },
    };
    let mut sql = String::from(
        "SELECT w.well_id, w.kind, w.geom, w.floor_elevation, w.ceiling_elevation, w.height, w.area, w.neck_e, w.neck_n,
                w.neck_radius, w.neck_top, w.wall_thickness, w.surveyed, w.source_file, w.source_sha256, w.alpha, w.quality, w.attrs
         FROM wells w",
    );
    let mut args: Vec<rusqlite::types::Value> = Vec::new();
    if let Some(b) = sel.bbox {
        sql.push_str(" JOIN rtree_wells_geom r ON r.id = w.fid WHERE r.maxx >= ? AND r.minx <= ? AND r.maxy >= ? AND r.miny <= ?");
        let bb = [b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3])];
        args.extend([bb[0], bb[2], bb[1], bb[3]].map(rusqlite::types::Value::Real));
    }
    sql.push_str(" ORDER BY w.well_id");
    let ids: HashSet<&String> = sel.ids.iter().collect();
    let mut wells = Vec::new();
    {
        let mut st = c.prepare(&sql).map_err(e)?;
        let mut rows = st.query(rusqlite::params_from_iter(args)).map_err(e)?;
        while let Some(r) = rows.next().map_err(e)? {
            let id: String = r.get(0).map_err(e)?;
            if !ids.is_empty() && !ids.contains(&id) {
                continue;
            }
            let kind: String = r.get(1).map_err(e)?;
            let g: Vec<u8> = r.get(2).map_err(e)?;
            let footprint = footprint_of(&g)?;
            if let Some(b) = sel.bbox {
                let bb = [b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3])];
                if !polygon_intersects_box(&footprint, bb) {
                    continue;
                }
            }
            let neck = match (
                r.get::<_, Option<f64>>(7).map_err(e)?,
                r.get::<_, Option<f64>>(8).map_err(e)?,
                r.get::<_, Option<f64>>(9).map_err(e)?,
                r.get::<_, Option<f64>>(10).map_err(e)?,
            ) {
                (Some(ne), Some(nn), Some(radius), Some(top)) => Some(NeckAsset {
                    center: [ne, nn],
                    radius,
                    top_elevation: top,
                }),
                _ => None,
            };
            let q: String = r.get(16).map_err(e)?;
            let a: String = r.get(17).map_err(e)?;
            wells.push(WellAsset {
                id,
                kind: kind.parse().map_err(|m: String| Error::Database {
                    path: path.to_path_buf(),
                    msg: m,
                })?,
                footprint,
                floor_elevation: r.get(3).map_err(e)?,
                ceiling_elevation: r.get(4).map_err(e)?,
                height: r.get(5).map_err(e)?,
                area: r.get(6).map_err(e)?,
                neck,
                wall_thickness: r.get(11).map_err(e)?,
                surveyed: r.get(12).map_err(e)?,
                source_file: r.get(13).map_err(e)?,
                source_sha256: r.get(14).map_err(e)?,
                alpha: r.get::<_, Option<f64>>(15).map_err(e)?.unwrap_or(f64::NAN),
                quality: serde_json::from_str(&q).unwrap_or_default(),
                attrs: serde_json::from_str(&a).unwrap_or_default(),
            });
        }
    }
    let everything = sel.ids.is_empty() && sel.bbox.is_none();
    let (cables, ports, links, runs) = if everything {
        let cables = load_cables(c, None).map_err(e)?;
        let ports = load_ports(c, None).map_err(e)?;
        let links: Vec<LinkAsset> = load_links(c, "active")
            .map_err(e)?
            .into_iter()
            .map(|(l, _, _)| l)
            .collect();
        let runs = network::load_runs(c).map_err(e)?;
        (cables, ports, links, runs)
    } else {
        selected_topology(c, &wells).map_err(e)?
    };
    Ok(AssetSet {
        crs,
        wells,
        cables,
        ports,
        links,
        runs,
    })
}

/// Writes one well inside an open transaction: validates the id, georeferences, skips an unchanged
/// input, keeps a replaced well in the history and records the import. Returns the action and the
/// well's cable and port counts. Relinking is left to the caller ([`finish_network`]).
fn write_well(
    tx: &rusqlite::Transaction,
    path: &Path,
    input: &WellInput,
) -> Result<(ImportAction, usize, usize)> {
    if input.id.trim().is_empty() || input.id.contains(['/', ':', '=']) {
        return Err(Error::Invalid(format!(
            "well id `{}` is empty or contains one of / : = (reserved for cable and port ids)",
            input.id
        )));
    }
    let e = sql_err(path);
    let record = build::georeference(input)?;
    let sizes = (record.cables.len(), record.ports.len());
    let fp = Database::input_fingerprint(
        &Database::source_content(
            &input.reconstruction.source.sha256,
            input.reconstruction.chamber.wall_thickness,
        ),
        &input.georef,
        &input.attrs,
        input.crs.epsg,
    );
    let srs = ensure_crs(tx, path, &input.crs)?;
    let old_fp: Option<String> = tx
        .query_row(
            "SELECT input_fingerprint FROM wells WHERE well_id = ?1",
            params![input.id],
            |r| r.get(0),
        )
        .optional()
        .map_err(e)?;
    if old_fp.as_deref() == Some(fp.as_str()) {
        return Ok((ImportAction::Unchanged, sizes.0, sizes.1));
    }
    let mut previous: Option<String> = None;
    if old_fp.is_some() {
        let prev = load_assets_conn(
            tx,
            path,
            &Selection {
                ids: vec![input.id.clone()],
                bbox: None,
            },
        )?;
        previous = Some(serde_json::to_string(&prev).map_err(|x| Error::Internal(x.to_string()))?);
        delete_well(tx, &input.id).map_err(e)?;
    }
    write_record(tx, &record, input, srs, &fp).map_err(e)?;
    let action = if old_fp.is_some() {
        ImportAction::Replaced
    } else {
        ImportAction::Inserted
    };
    tx.execute(
        "INSERT INTO imports (well_id, action, source_file, source_sha256, user_name, host, tool_version, imported, stage_timings, georef, previous)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, strftime('%Y-%m-%dT%H:%M:%fZ','now'), ?8, ?9, ?10)",
        params![
            input.id,
            if action == ImportAction::Replaced { "replaced" } else { "inserted" },
            input.source_file,
            input.reconstruction.source.sha256,
            std::env::var("USER").or_else(|_| std::env::var("USERNAME")).unwrap_or_else(|_| "unknown".into()),
            hostname(),
            env!("CARGO_PKG_VERSION"),
            json(&input.reconstruction.stages),
            json(&input.georef),
            previous,
        ],
    )
    .map_err(e)?;
    Ok((action, sizes.0, sizes.1))
}

/// After the wells `changed` were written: drops links whose ports went away with a replaced well,
/// relinks the network around the changed wells (and the wells that lost a link), rebuilds the
/// runs and updates the layer extents.
fn finish_network(
    tx: &rusqlite::Transaction,
    path: &Path,
    opts: &LinkOptions,
    changed: &HashSet<String>,
) -> Result<RelinkReport> {
    let e = sql_err(path);
    let orphaned = "FROM links WHERE port_a NOT IN (SELECT port_id FROM ports) OR port_b NOT IN (SELECT port_id FROM ports)";
    let mut scope = changed.clone();
    {
        let mut st = tx
            .prepare(&format!("SELECT well_a, well_b {orphaned}"))
            .map_err(e)?;
        let rows = st
            .query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?)))
            .map_err(e)?;
        for r in rows {
            let (a, b) = r.map_err(e)?;
            scope.insert(a);
            scope.insert(b);
        }
    }
    tx.execute(&format!("DELETE {orphaned}"), []).map_err(e)?;
    let rel = relink_conn(tx, path, opts, Some(&scope))?;
    update_extents(tx).map_err(e)?;
    Ok(rel)
}

/// Maps a SQLite error to our error naming the database file.
pub(crate) fn sql_err(path: &Path) -> impl Fn(rusqlite::Error) -> Error + Copy + '_ {
    move |x| Error::Database {
        path: path.to_path_buf(),
        msg: format!("SQLite: {x}"),
    }
}
