-- Version 6: successive-halving searches (issue 12). A search's jobs carry their rung; a later rung is leased
-- first (a promoted configuration continues before new ones start, as in ASHA). A job below the last rung keeps
-- its final state: its worker checkpoints after the last episode and keeps the file, so that the next rung's jobs
-- of its configuration continue from it.
ALTER TABLE jobs ADD COLUMN rung INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN keep_state INTEGER NOT NULL DEFAULT 0;
DROP INDEX jobs_queue;
CREATE INDEX jobs_queue ON jobs (priority DESC, rung DESC, key) WHERE state = 'pending';
