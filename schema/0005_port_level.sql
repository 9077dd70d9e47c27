-- wellbim schema 5: the height range of a port whose cable was lost out of sight while it climbed
-- or descended. `level` is the height (m, CRS) the cable came from; its duct lies between `level`
-- and the port's own height, and the network matching measures the port's height against that
-- range. NULL: the port's height says (the cable was seen level, or up to its wall).
ALTER TABLE ports ADD COLUMN level DOUBLE;
