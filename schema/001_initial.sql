-- Sprout schema, version 1: the durable queue and the results store.
-- Applied by sprout_store in one transaction; the store stamps application_id and user_version afterwards.
-- Times are Unix seconds (REAL). Job states: pending | leased | done | failed | diverged | cancelled.
-- Child tables refer to a job by its integer `key` (compact curves); the hex job id is jobs.id.

-- A named sweep: what `sprout submit` stored, with its priority (higher runs first).
CREATE TABLE sweeps (
  id          INTEGER PRIMARY KEY,
  name        TEXT    NOT NULL UNIQUE,
  description TEXT    NOT NULL DEFAULT '',
  priority    INTEGER NOT NULL DEFAULT 0,
  state       TEXT    NOT NULL DEFAULT 'active' CHECK (state IN ('active', 'cancelled')),
  created     REAL    NOT NULL,
  source      TEXT    NOT NULL DEFAULT ''            -- the sweep file's text, as submitted
);

-- One run, identified by the hash of its canonical spec (PROTOCOL.md 1.4). Stored once whatever the number of
-- sweeps it belongs to.
CREATE TABLE jobs (
  key              INTEGER PRIMARY KEY,                -- creation order; referenced by child tables
  id               TEXT    NOT NULL UNIQUE,            -- job id: 32 lower-case hex digits
  configuration    TEXT    NOT NULL,                   -- configuration id: the run without its seed
  spec             TEXT    NOT NULL,                   -- canonical spec text (PROTOCOL.md 1.4)
  env              TEXT    NOT NULL,
  algorithm        TEXT    NOT NULL,
  method           TEXT    NOT NULL,                   -- transfer method: none | initialization | ewc
  seed             INTEGER NOT NULL,
  state            TEXT    NOT NULL DEFAULT 'pending'
                   CHECK (state IN ('pending', 'leased', 'done', 'failed', 'diverged', 'cancelled')),
  priority         INTEGER NOT NULL DEFAULT 0,         -- max priority of its active sweeps (kept by the store)
  attempts         INTEGER NOT NULL DEFAULT 0,         -- expired leases and failures charged so far
  lease_owner      TEXT,                               -- worker id while leased
  lease_expiry     REAL,                               -- while leased
  last_error_class TEXT,
  last_error       TEXT,
  created          REAL    NOT NULL,
  updated          REAL    NOT NULL
);
CREATE INDEX jobs_queue ON jobs (priority DESC, key) WHERE state = 'pending';
CREATE INDEX jobs_leases ON jobs (lease_expiry) WHERE state = 'leased';
CREATE INDEX jobs_configuration ON jobs (configuration, seed);

-- Sweep-job membership: a job shared by two sweeps has two rows here.
CREATE TABLE sweep_jobs (
  sweep INTEGER NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
  job   INTEGER NOT NULL REFERENCES jobs (key) ON DELETE CASCADE,
  block TEXT    NOT NULL DEFAULT '',                  -- the grid block of the sweep file that produced it
  label TEXT    NOT NULL DEFAULT '',                  -- the assignment label (axis values) within the sweep
  PRIMARY KEY (sweep, job)
) WITHOUT ROWID;
CREATE INDEX sweep_jobs_job ON sweep_jobs (job, sweep);

-- Workers seen by the coordinator.
CREATE TABLE workers (
  id         TEXT    PRIMARY KEY,
  info       TEXT    NOT NULL DEFAULT '{}',           -- worker_info JSON (host, Slurm job id, build id, ...)
  slots      INTEGER NOT NULL DEFAULT 1,
  state      TEXT    NOT NULL DEFAULT 'active',        -- free text: active | draining | gone | lost
  first_seen REAL    NOT NULL,
  last_seen  REAL    NOT NULL
);

-- One result per job: the first complete RESULT or DIVERGED received.
CREATE TABLE results (
  job              INTEGER PRIMARY KEY REFERENCES jobs (key) ON DELETE CASCADE,
  build_id         TEXT    NOT NULL,
  status           TEXT    NOT NULL CHECK (status IN ('completed', 'diverged')),
  diverged_episode INTEGER,                          -- set exactly when diverged
  diverged_reason  TEXT,
  wall_time_s      REAL    NOT NULL,
  received         REAL    NOT NULL
);

-- Learning curves: one row per (job, learning episode, test index). The train columns are on the test_index 0
-- row only (NULL on the others), so that aggregates over them count each episode once; the test columns are
-- NULL when the job ran no test episode. Clustered by job (WITHOUT ROWID): a configuration's seeds are a few
-- contiguous ranges.
CREATE TABLE curves (
  job                     INTEGER NOT NULL REFERENCES results (job) ON DELETE CASCADE,
  episode                 INTEGER NOT NULL,           -- learning episode from 0
  test_index              INTEGER NOT NULL,           -- which test episode after it (0 when none)
  steps                   INTEGER,                    -- learning episode's control steps
  train_return            REAL,
  train_discounted_return REAL,
  stage                   INTEGER,                    -- transfers done before the learning episode
  test_steps              INTEGER,
  test_return             REAL,
  test_discounted_return  REAL,
  PRIMARY KEY (job, episode, test_index)
) WITHOUT ROWID;

-- Transfers: the learning episode that started with stage `stage` enabled.
CREATE TABLE transfers (
  job     INTEGER NOT NULL REFERENCES results (job) ON DELETE CASCADE,
  stage   INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  PRIMARY KEY (job, stage)
) WITHOUT ROWID;

-- Saved actors (best and final). Blobs are arrays of little-endian IEEE-754 doubles (8 bytes each).
CREATE TABLE actors (
  job         INTEGER NOT NULL REFERENCES results (job) ON DELETE CASCADE,
  which       TEXT    NOT NULL CHECK (which IN ('best', 'final')),
  episode     INTEGER NOT NULL,                       -- learning episode after which it was taken (-1: none)
  parameters  BLOB    NOT NULL,
  bn_running  BLOB    NOT NULL,                       -- count, means, variances
  state_mask  BLOB    NOT NULL,
  action_mask BLOB    NOT NULL,
  PRIMARY KEY (job, which)
) WITHOUT ROWID;
