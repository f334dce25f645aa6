-- Version 4: the id of each lease (issue 11). A FAILED, a heartbeat or a READY's `held` changes a lease only when
-- it names the worker and the lease id of the current grant. After an expiry the job is pending again but keeps
-- the owner and id of its last lease, so that the worker that held it may reclaim it (PROTOCOL.md 3.6) until the
-- job is leased again. Lease ids are unique across coordinator processes (a random prefix per process).
ALTER TABLE jobs ADD COLUMN lease_id TEXT;
-- A READY hands back the worker's leases it does not hold any more: found by owner, not by a scan.
CREATE INDEX jobs_lease_owner ON jobs (lease_owner) WHERE state = 'leased';
