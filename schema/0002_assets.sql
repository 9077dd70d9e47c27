-- wellbim schema 2: the asset tables. Feature tables are registered with srs_id -1 (undefined)
-- until the first import sets the project CRS (wellbim updates gpkg_contents and
-- gpkg_geometry_columns then, while the tables are still empty).
-- Every geometry column has the GeoPackage 1.4 R-tree spatial index with the spec's triggers;
-- the ST_* functions they call are registered by wellbim on every connection.

CREATE TABLE wells (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  geom POLYGON,
  well_id TEXT NOT NULL UNIQUE,
  kind TEXT NOT NULL,
  floor_elevation DOUBLE NOT NULL,
  ceiling_elevation DOUBLE NOT NULL,
  height DOUBLE NOT NULL,
  area DOUBLE NOT NULL,
  perimeter DOUBLE,
  neck_e DOUBLE,
  neck_n DOUBLE,
  neck_radius DOUBLE,
  neck_top DOUBLE,
  wall_thickness DOUBLE,
  crs_epsg INTEGER NOT NULL,
  surveyed DATE NOT NULL,
  source_file TEXT NOT NULL,
  source_sha256 TEXT NOT NULL,
  input_fingerprint TEXT NOT NULL,
  alpha DOUBLE,
  georef_method TEXT NOT NULL,
  georef_rms DOUBLE,
  georef TEXT NOT NULL,
  params TEXT NOT NULL,
  quality TEXT NOT NULL,
  attrs TEXT NOT NULL,
  reconstruction TEXT NOT NULL,
  imported DATETIME NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description, srs_id) VALUES ('wells', 'features', 'wells', 'the chamber footprint at floor elevation, one row per well', -1);
INSERT INTO gpkg_geometry_columns VALUES ('wells', 'geom', 'POLYGON', -1, 1, 0);
INSERT INTO gpkg_extensions VALUES ('wells', 'geom', 'gpkg_rtree_index', 'http://www.geopackage.org/spec/#extension_rtree', 'write-only');
CREATE VIRTUAL TABLE rtree_wells_geom USING rtree(id, minx, maxx, miny, maxy);
CREATE TRIGGER rtree_wells_geom_insert AFTER INSERT ON wells
  WHEN (new.geom NOT NULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  INSERT OR REPLACE INTO rtree_wells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_wells_geom_update2 AFTER UPDATE OF geom ON wells
  WHEN OLD.fid = NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_wells_geom WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_wells_geom_update4 AFTER UPDATE ON wells
  WHEN OLD.fid != NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_wells_geom WHERE id IN (OLD.fid, NEW.fid);
END;
CREATE TRIGGER rtree_wells_geom_update5 AFTER UPDATE ON wells
  WHEN OLD.fid != NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_wells_geom WHERE id = OLD.fid;
  INSERT OR REPLACE INTO rtree_wells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_wells_geom_update6 AFTER UPDATE OF geom ON wells
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom NOTNULL AND NOT ST_IsEmpty(OLD.geom))
BEGIN
  UPDATE rtree_wells_geom SET minx = ST_MinX(NEW.geom), maxx = ST_MaxX(NEW.geom),
                 miny = ST_MinY(NEW.geom), maxy = ST_MaxY(NEW.geom)
  WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_wells_geom_update7 AFTER UPDATE OF geom ON wells
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom ISNULL OR ST_IsEmpty(OLD.geom))
BEGIN
  INSERT INTO rtree_wells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_wells_geom_delete AFTER DELETE ON wells
  WHEN old.geom NOT NULL
BEGIN
  DELETE FROM rtree_wells_geom WHERE id = OLD.fid;
END;

CREATE TABLE well_shells (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  geom MULTIPOLYGON,
  well_id TEXT NOT NULL UNIQUE,
  faces INTEGER NOT NULL,
  volume DOUBLE NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description, srs_id) VALUES ('well_shells', 'features', 'well_shells', 'the closed chamber solid (floor, ceiling with neck opening, walls, neck shaft) as outward faces', -1);
INSERT INTO gpkg_geometry_columns VALUES ('well_shells', 'geom', 'MULTIPOLYGON', -1, 1, 0);
INSERT INTO gpkg_extensions VALUES ('well_shells', 'geom', 'gpkg_rtree_index', 'http://www.geopackage.org/spec/#extension_rtree', 'write-only');
CREATE VIRTUAL TABLE rtree_well_shells_geom USING rtree(id, minx, maxx, miny, maxy);
CREATE TRIGGER rtree_well_shells_geom_insert AFTER INSERT ON well_shells
  WHEN (new.geom NOT NULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  INSERT OR REPLACE INTO rtree_well_shells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_well_shells_geom_update2 AFTER UPDATE OF geom ON well_shells
  WHEN OLD.fid = NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_well_shells_geom WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_well_shells_geom_update4 AFTER UPDATE ON well_shells
  WHEN OLD.fid != NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_well_shells_geom WHERE id IN (OLD.fid, NEW.fid);
END;
CREATE TRIGGER rtree_well_shells_geom_update5 AFTER UPDATE ON well_shells
  WHEN OLD.fid != NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_well_shells_geom WHERE id = OLD.fid;
  INSERT OR REPLACE INTO rtree_well_shells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_well_shells_geom_update6 AFTER UPDATE OF geom ON well_shells
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom NOTNULL AND NOT ST_IsEmpty(OLD.geom))
BEGIN
  UPDATE rtree_well_shells_geom SET minx = ST_MinX(NEW.geom), maxx = ST_MaxX(NEW.geom),
                 miny = ST_MinY(NEW.geom), maxy = ST_MaxY(NEW.geom)
  WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_well_shells_geom_update7 AFTER UPDATE OF geom ON well_shells
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom ISNULL OR ST_IsEmpty(OLD.geom))
BEGIN
  INSERT INTO rtree_well_shells_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_well_shells_geom_delete AFTER DELETE ON well_shells
  WHEN old.geom NOT NULL
BEGIN
  DELETE FROM rtree_well_shells_geom WHERE id = OLD.fid;
END;

CREATE TABLE cables (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  geom LINESTRING,
  cable_id TEXT NOT NULL UNIQUE,
  well_id TEXT NOT NULL,
  local_id TEXT NOT NULL,
  radius DOUBLE NOT NULL,
  length DOUBLE NOT NULL,
  run_id TEXT
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description, srs_id) VALUES ('cables', 'features', 'cables', 'cable centrelines inside wells', -1);
INSERT INTO gpkg_geometry_columns VALUES ('cables', 'geom', 'LINESTRING', -1, 1, 0);
INSERT INTO gpkg_extensions VALUES ('cables', 'geom', 'gpkg_rtree_index', 'http://www.geopackage.org/spec/#extension_rtree', 'write-only');
CREATE VIRTUAL TABLE rtree_cables_geom USING rtree(id, minx, maxx, miny, maxy);
CREATE TRIGGER rtree_cables_geom_insert AFTER INSERT ON cables
  WHEN (new.geom NOT NULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  INSERT OR REPLACE INTO rtree_cables_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_cables_geom_update2 AFTER UPDATE OF geom ON cables
  WHEN OLD.fid = NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_cables_geom WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_cables_geom_update4 AFTER UPDATE ON cables
  WHEN OLD.fid != NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_cables_geom WHERE id IN (OLD.fid, NEW.fid);
END;
CREATE TRIGGER rtree_cables_geom_update5 AFTER UPDATE ON cables
  WHEN OLD.fid != NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_cables_geom WHERE id = OLD.fid;
  INSERT OR REPLACE INTO rtree_cables_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_cables_geom_update6 AFTER UPDATE OF geom ON cables
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom NOTNULL AND NOT ST_IsEmpty(OLD.geom))
BEGIN
  UPDATE rtree_cables_geom SET minx = ST_MinX(NEW.geom), maxx = ST_MaxX(NEW.geom),
                 miny = ST_MinY(NEW.geom), maxy = ST_MaxY(NEW.geom)
  WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_cables_geom_update7 AFTER UPDATE OF geom ON cables
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom ISNULL OR ST_IsEmpty(OLD.geom))
BEGIN
  INSERT INTO rtree_cables_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_cables_geom_delete AFTER DELETE ON cables
  WHEN old.geom NOT NULL
BEGIN
  DELETE FROM rtree_cables_geom WHERE id = OLD.fid;
END;

CREATE TABLE ports (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  geom POINT,
  port_id TEXT NOT NULL UNIQUE,
  well_id TEXT NOT NULL,
  cable_id TEXT NOT NULL,
  end_index INTEGER NOT NULL,
  wall INTEGER,
  dir_e DOUBLE NOT NULL,
  dir_n DOUBLE NOT NULL,
  dir_h DOUBLE NOT NULL,
  radius DOUBLE NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description, srs_id) VALUES ('ports', 'features', 'ports', 'where a cable passes through a well wall, with outward direction', -1);
INSERT INTO gpkg_geometry_columns VALUES ('ports', 'geom', 'POINT', -1, 1, 0);
INSERT INTO gpkg_extensions VALUES ('ports', 'geom', 'gpkg_rtree_index', 'http://www.geopackage.org/spec/#extension_rtree', 'write-only');
CREATE VIRTUAL TABLE rtree_ports_geom USING rtree(id, minx, maxx, miny, maxy);
CREATE TRIGGER rtree_ports_geom_insert AFTER INSERT ON ports
  WHEN (new.geom NOT NULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  INSERT OR REPLACE INTO rtree_ports_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_ports_geom_update2 AFTER UPDATE OF geom ON ports
  WHEN OLD.fid = NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_ports_geom WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_ports_geom_update4 AFTER UPDATE ON ports
  WHEN OLD.fid != NEW.fid AND (NEW.geom IS NULL OR ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_ports_geom WHERE id IN (OLD.fid, NEW.fid);
END;
CREATE TRIGGER rtree_ports_geom_update5 AFTER UPDATE ON ports
  WHEN OLD.fid != NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
BEGIN
  DELETE FROM rtree_ports_geom WHERE id = OLD.fid;
  INSERT OR REPLACE INTO rtree_ports_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_ports_geom_update6 AFTER UPDATE OF geom ON ports
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom NOTNULL AND NOT ST_IsEmpty(OLD.geom))
BEGIN
  UPDATE rtree_ports_geom SET minx = ST_MinX(NEW.geom), maxx = ST_MaxX(NEW.geom),
                 miny = ST_MinY(NEW.geom), maxy = ST_MaxY(NEW.geom)
  WHERE id = OLD.fid;
END;
CREATE TRIGGER rtree_ports_geom_update7 AFTER UPDATE OF geom ON ports
  WHEN OLD.fid = NEW.fid AND (NEW.geom NOTNULL AND NOT ST_IsEmpty(NEW.geom))
       AND (OLD.geom ISNULL OR ST_IsEmpty(OLD.geom))
BEGIN
  INSERT INTO rtree_ports_geom VALUES (NEW.fid, ST_MinX(NEW.geom), ST_MaxX(NEW.geom), ST_MinY(NEW.geom), ST_MaxY(NEW.geom));
END;
CREATE TRIGGER rtree_ports_geom_delete AFTER DELETE ON ports
  WHEN old.geom NOT NULL
BEGIN
  DELETE FROM rtree_ports_geom WHERE id = OLD.fid;
END;

CREATE TABLE links (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  link_id TEXT NOT NULL UNIQUE,
  port_a TEXT NOT NULL,
  port_b TEXT NOT NULL,
  well_a TEXT NOT NULL,
  well_b TEXT NOT NULL,
  state TEXT NOT NULL,
  origin TEXT NOT NULL,
  confidence DOUBLE NOT NULL,
  distance DOUBLE NOT NULL,
  angle_deg DOUBLE NOT NULL,
  lateral_offset DOUBLE NOT NULL,
  created DATETIME NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description) VALUES ('links', 'attributes', 'links', 'port-to-port duct connections between wells');
CREATE TABLE cable_runs (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  run_id TEXT NOT NULL UNIQUE,
  cable_count INTEGER NOT NULL,
  well_count INTEGER NOT NULL,
  length DOUBLE NOT NULL,
  first_well TEXT NOT NULL,
  last_well TEXT NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description) VALUES ('cable_runs', 'attributes', 'cable_runs', 'logical cables through several wells');
CREATE TABLE cable_run_members (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  run_id TEXT NOT NULL,
  seq INTEGER NOT NULL,
  cable_id TEXT NOT NULL,
  well_id TEXT NOT NULL
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description) VALUES ('cable_run_members', 'attributes', 'cable_run_members', 'the cables of each run, in order');
CREATE TABLE imports (
  fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  well_id TEXT NOT NULL,
  action TEXT NOT NULL,
  source_file TEXT NOT NULL,
  source_sha256 TEXT NOT NULL,
  user_name TEXT NOT NULL,
  host TEXT NOT NULL,
  tool_version TEXT NOT NULL,
  imported DATETIME NOT NULL,
  stage_timings TEXT NOT NULL,
  georef TEXT NOT NULL,
  previous TEXT
);
INSERT INTO gpkg_contents (table_name, data_type, identifier, description) VALUES ('imports', 'attributes', 'imports', 'import history: who, when, which file, what happened, stage timings');
CREATE INDEX idx_cables_well ON cables(well_id);
CREATE INDEX idx_ports_well ON ports(well_id);
CREATE INDEX idx_ports_cable ON ports(cable_id);
CREATE INDEX idx_links_port_a ON links(port_a);
CREATE INDEX idx_links_port_b ON links(port_b);
CREATE INDEX idx_run_members_run ON cable_run_members(run_id, seq);
CREATE INDEX idx_run_members_cable ON cable_run_members(cable_id);
CREATE INDEX idx_imports_well ON imports(well_id);
