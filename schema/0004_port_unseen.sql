-- wellbim schema 4: how much of a port's cable the scan did not see before the wall.
-- `unseen` is the length (m) of the straight continuation from the last stretch of the cable that
-- scan points support to the port; 0 when the cable was seen up to its wall. The network matching
-- widens a port's position and direction tolerances with it.
ALTER TABLE ports ADD COLUMN unseen DOUBLE NOT NULL DEFAULT 0;
