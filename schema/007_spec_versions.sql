-- Version 7: the job spec version a sweep's jobs are read in (PROTOCOL.md 1.1). A sweep file submitted again
-- expands under the version its sweep was first stored with, so that a default changed by a newer version
-- (version 2: DDPG's inverting_grad) never adds other jobs to a sweep. Sweeps stored before were read in 1.
ALTER TABLE sweeps ADD COLUMN spec_version INTEGER NOT NULL DEFAULT 1;
