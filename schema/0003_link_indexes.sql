-- wellbim schema 3: indexes for loading a selection's links and runs without scanning the tables.
CREATE INDEX idx_links_well_a ON links(well_a, state);
CREATE INDEX idx_links_well_b ON links(well_b, state);
