// Store: the queue (leases, expiry, hand-backs, failures).
#include "sprout/store/store.hpp"
#include "store_internal.hpp"

namespace sprout::store {
namespace {
void bind_lease(Statement& s, const LeaseKey& lease) {
  s.bind(1, lease.job_id);
  s.bind(2, lease.worker_id);
  s.bind(3, lease.lease_id);
}
}  // namespace

std::optional<Lease> Store::lease_next(const std::string& worker_id, const std::string& lease_id, UnixSeconds now,
                                      double lease_seconds) {
  require_writable("lease a job");
  Transaction tx(*db_);
  Lease lease;
  lease.lease_id = lease_id;
  lease.expiry = now + lease_seconds;
  {
    // The subquery walks the partial index jobs_queue (priority DESC, rung DESC, key) WHERE state = 'pending'.
    Query q = db_->query(
        "UPDATE jobs SET state = 'leased', lease_owner = ?1, lease_expiry = ?2, updated = ?3, lease_id = ?4 "
        "WHERE key = (SELECT key FROM jobs WHERE state = 'pending' ORDER BY priority DESC, rung DESC, key LIMIT 1) "
        "RETURNING id, spec, attempts, keep_state");
    q->bind(1, worker_id);
    q->bind(2, lease.expiry);
    q->bind(3, now);
    q->bind(4, lease_id);
    if (!q->step()) return std::nullopt;
    lease.job_id = q->column_text(0);
    lease.spec = q->column_text(1);
    lease.attempts = static_cast<int>(q->column_int(2));
    lease.keep_state = q->column_int(3) != 0;
    while (q->step()) {
    }
  }
  lease.checkpoint = checkpoint_of(lease.job_id);
  tx.commit();
  return lease;
}

void Store::record_checkpoint(const std::string& job_id, const Checkpoint& c, UnixSeconds now) {
  require_writable("record a checkpoint");
  Query q = db_->query(
      "INSERT INTO checkpoints (job, episode, path, bytes, worker, reported) SELECT key, ?2, ?3, ?4, ?5, ?6 FROM jobs "
      "WHERE id = ?1 ON CONFLICT (job) DO UPDATE SET episode = excluded.episode, path = excluded.path, "
      "bytes = excluded.bytes, worker = excluded.worker, reported = excluded.reported");
  q->bind(1, job_id);
  q->bind(2, c.episode);
  q->bind(3, c.path);
  q->bind(4, c.bytes);
  q->bind(5, c.worker_id);
  q->bind(6, now);
  q->run();
}

std::optional<Checkpoint> Store::checkpoint_of(const std::string& job_id) {
  Query q = db_->query(
      "SELECT c.episode, c.path, c.bytes, c.worker FROM checkpoints c JOIN jobs j ON j.key = c.job WHERE j.id = ?1");
  q->bind(1, job_id);
  if (!q->step()) return std::nullopt;
  return Checkpoint{q->column_int(0), q->column_text(1), q->column_int(2), q->column_text(3)};
}

void Store::forget_checkpoints(const std::vector<std::string>& job_ids) {
  require_writable("forget checkpoints");
  Transaction tx(*db_);
  for (const auto& id : job_ids) {
    Query q = db_->query("DELETE FROM checkpoints WHERE job = (SELECT key FROM jobs WHERE id = ?1)");
    q->bind(1, id);
    q->run();
  }
  tx.commit();
}

bool Store::renew_lease(const LeaseKey& lease, UnixSeconds expiry) {
  require_writable("renew a lease");
  Query q = db_->query(
      "UPDATE jobs SET lease_expiry = ?4 WHERE id = ?1 AND state = 'leased' AND lease_owner = ?2 AND lease_id = ?3");
  bind_lease(*q, lease);
  q->bind(4, expiry);
  q->run();
  return db_->changes() == 1;
}

bool Store::reclaim_lease(const LeaseKey& lease, UnixSeconds expiry) {
  require_writable("reclaim a lease");
  // A pending job keeps the owner and id of its last lease (expire_leases) until it is leased again.
  Query q = db_->query(
      "UPDATE jobs SET state = 'leased', lease_expiry = ?4 WHERE id = ?1 "
      "AND state IN ('pending', 'leased') AND lease_owner = ?2 AND lease_id = ?3");
  bind_lease(*q, lease);
  q->bind(4, expiry);
  q->run();
  return db_->changes() == 1;
}

std::vector<LeaseKey> Store::leases_of(const std::string& worker_id) const {
  Query q = db_->query("SELECT id, lease_id FROM jobs WHERE state = 'leased' AND lease_owner = ?1 ORDER BY key");
  q->bind(1, worker_id);
  std::vector<LeaseKey> out;
  while (q->step()) out.push_back({q->column_text(0), worker_id, q->column_text(1)});
  return out;
}

ExpiryReport Store::expire_leases(UnixSeconds now, int max_attempts) {
  require_writable("expire leases");
  ExpiryReport report;
  Transaction tx(*db_);
  {
    // SET expressions read the row's old values.
    Query q = db_->query(
        "UPDATE jobs SET attempts = attempts + 1, "
        "state = CASE WHEN attempts + 1 >= ?2 THEN 'failed' ELSE 'pending' END, "
        "last_error_class = 'lease_expired', "
        "last_error = 'the lease of worker ' || COALESCE(lease_owner, '?') || ' expired (attempt ' || "
        "             (attempts + 1) || ' of ' || ?2 || ')', "
        "lease_expiry = NULL, updated = ?1 "  // owner and lease id stay: the worker may reclaim it (READY held)
        "WHERE state = 'leased' AND lease_expiry < ?1 RETURNING id, state");
    q->bind(1, now);
    q->bind(2, max_attempts);
    while (q->step()) (q->column_text(1) == "failed" ? report.failed : report.requeued).push_back(q->column_text(0));
  }
  tx.commit();
  return report;
}

bool Store::hand_back(const std::string& job_id, const std::string& worker_id, UnixSeconds now) {
  require_writable("hand a job back");
  Query q = db_->query(
      "UPDATE jobs SET state = 'pending', lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, updated = ?3 "
      "WHERE id = ?1 AND state = 'leased' AND lease_owner = ?2");
  q->bind(1, job_id);
  q->bind(2, worker_id);
  q->bind(3, now);
  q->run();
  return db_->changes() == 1;
}

std::int64_t Store::hand_back_all(const std::string& worker_id, UnixSeconds now) {
  require_writable("hand jobs back");
  Query q = db_->query(
      "UPDATE jobs SET state = 'pending', lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, updated = ?2 "
      "WHERE state = 'leased' AND lease_owner = ?1");
  q->bind(1, worker_id);
  q->bind(2, now);
  q->run();
  return db_->changes();
}

std::int64_t Store::grace_all_leases(UnixSeconds until) {
  require_writable("extend leases");
  Query q = db_->query("UPDATE jobs SET lease_expiry = ?1 WHERE state = 'leased' AND lease_expiry < ?1");
  q->bind(1, until);
  q->run();
  return db_->changes();
}

FailureOutcome Store::record_failure(const LeaseKey& lease, const std::string& error_class,
                                     const std::string& message, int max_attempts, UnixSeconds now) {
  require_writable("record a failure");
  Transaction tx(*db_);
  {
    Query q = db_->query("SELECT state = 'leased' AND lease_owner IS ?2 AND lease_id IS ?3 FROM jobs WHERE id = ?1");
    bind_lease(*q, lease);
    if (!q->step()) return FailureOutcome::unknown_job;
    if (q->column_int(0) == 0) return FailureOutcome::ignored;  // not that worker's current lease
  }
  FailureOutcome outcome = FailureOutcome::requeued;
  {
    Query q = db_->query(
        "UPDATE jobs SET attempts = attempts + 1, "
        "state = CASE WHEN attempts + 1 >= ?2 THEN 'failed' ELSE 'pending' END, "
        "last_error_class = ?3, last_error = ?4, lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, "
        "updated = ?5 WHERE id = ?1 RETURNING state");
    q->bind(1, lease.job_id);
    q->bind(2, max_attempts);
    q->bind(3, error_class);
    q->bind(4, message);
    q->bind(5, now);
    if (q->step() && q->column_text(0) == "failed") outcome = FailureOutcome::failed;
    while (q->step()) {
    }
  }
  tx.commit();
  return outcome;
}

}  // namespace sprout::store
