// Store: the queue (leases, expiry, hand-backs, failures).
#include "sprout/store/store.hpp"
#include "store_internal.hpp"

namespace sprout::store {

std::optional<Lease> Store::lease_next(const std::string& worker_id, UnixSeconds now, double lease_seconds) {
  require_writable("lease a job");
  Transaction tx(*db_);
  Lease lease;
  lease.expiry = now + lease_seconds;
  {
    // The subquery walks the partial index jobs_queue (priority DESC, key) WHERE state = 'pending'.
    Query q = db_->query(
        "UPDATE jobs SET state = 'leased', lease_owner = ?1, lease_expiry = ?2, updated = ?3 "
        "WHERE key = (SELECT key FROM jobs WHERE state = 'pending' ORDER BY priority DESC, key LIMIT 1) "
        "RETURNING id, spec, attempts");
    q->bind(1, worker_id);
    q->bind(2, lease.expiry);
    q->bind(3, now);
    if (!q->step()) return std::nullopt;
    lease.job_id = q->column_text(0);
    lease.spec = q->column_text(1);
    lease.attempts = static_cast<int>(q->column_int(2));
    while (q->step()) {
    }
  }
  tx.commit();
  return lease;
}

bool Store::renew_lease(const std::string& job_id, const std::string& worker_id, UnixSeconds expiry) {
  require_writable("renew a lease");
  Query q = db_->query(
      "UPDATE jobs SET lease_expiry = ?3 WHERE id = ?1 AND state = 'leased' AND lease_owner = ?2");
  q->bind(1, job_id);
  q->bind(2, worker_id);
  q->bind(3, expiry);
  q->run();
  return db_->changes() == 1;
}

bool Store::reclaim_lease(const std::string& job_id, const std::string& worker_id, UnixSeconds expiry) {
  require_writable("reclaim a lease");
  Query q = db_->query(
      "UPDATE jobs SET state = 'leased', lease_owner = ?2, lease_expiry = ?3 WHERE id = ?1 "
      "AND (state = 'pending' OR (state = 'leased' AND lease_owner = ?2))");
  q->bind(1, job_id);
  q->bind(2, worker_id);
  q->bind(3, expiry);
  q->run();
  return db_->changes() == 1;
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
        "lease_owner = NULL, lease_expiry = NULL, updated = ?1 "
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
      "UPDATE jobs SET state = 'pending', lease_owner = NULL, lease_expiry = NULL, updated = ?3 "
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
      "UPDATE jobs SET state = 'pending', lease_owner = NULL, lease_expiry = NULL, updated = ?2 "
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

FailureOutcome Store::record_failure(const std::string& job_id, const std::string& error_class,
                                     const std::string& message, int max_attempts, UnixSeconds now) {
  require_writable("record a failure");
  Transaction tx(*db_);
  std::string state;
  {
    Query q = db_->query("SELECT state FROM jobs WHERE id = ?1");
    q->bind(1, job_id);
    if (!q->step()) return FailureOutcome::unknown_job;
    state = q->column_text(0);
  }
  if (state != "pending" && state != "leased") return FailureOutcome::ignored;
  FailureOutcome outcome = FailureOutcome::requeued;
  {
    Query q = db_->query(
        "UPDATE jobs SET attempts = attempts + 1, "
        "state = CASE WHEN attempts + 1 >= ?2 THEN 'failed' ELSE 'pending' END, "
        "last_error_class = ?3, last_error = ?4, lease_owner = NULL, lease_expiry = NULL, updated = ?5 "
        "WHERE id = ?1 RETURNING state");
    q->bind(1, job_id);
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
