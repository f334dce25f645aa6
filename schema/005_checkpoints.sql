-- Version 5: checkpoints (issue 12). A running job's last checkpoint, as its lease holder's HEARTBEAT reported it:
-- a job leased again is offered it (PROTOCOL.md 3.7); a RESULT removes the row. And the learning episodes a
-- result's run continued from.
CREATE TABLE checkpoints (
  job      INTEGER PRIMARY KEY REFERENCES jobs (key) ON DELETE CASCADE,
  episode  INTEGER NOT NULL,   -- learning episodes done when it was saved
  path     TEXT    NOT NULL,   -- on the reporting worker's node, or on a shared filesystem
  bytes    INTEGER NOT NULL,
  worker   TEXT    NOT NULL,   -- the worker that reported it
  reported REAL    NOT NULL    -- when (Unix seconds)
);
ALTER TABLE results ADD COLUMN resumed_from TEXT;  -- JSON array of episodes; NULL: the run was never interrupted
