-- Version 8: each test episode's forward distance, the torso's travel in metres from reset to its last step
-- (the gait measure of `sprout query shocks` and `query compare`). Rows stored before it are NULL.
ALTER TABLE curves ADD COLUMN test_distance REAL;
