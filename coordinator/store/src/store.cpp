// Store: opening, sweeps, sweep control, progress and workers. The queue is in store_queue.cpp, results in
// store_results.cpp, snapshot and merge in store_files.cpp.
#include "sprout/store/store.hpp"

#include <sqlite3.h>

#include "sprout/store/schema.hpp"
#include "store_internal.hpp"

namespace sprout::store {

namespace {
constexpr int kBusyTimeoutMs = 10000;
}  // namespace

const char* job_state_name(JobState s) {
  switch (s) {
    case JobState::pending: return "pending";
    case JobState::leased: return "leased";
    case JobState::done: return "done";
    case JobState::failed: return "failed";
    case JobState::diverged: return "diverged";
    case JobState::cancelled: return "cancelled";
  }
  return "?";
}

JobState parse_job_state(std::string_view name) {
  for (JobState s : {JobState::pending, JobState::leased, JobState::done, JobState::failed, JobState::diverged,
                     JobState::cancelled})
    if (name == job_state_name(s)) return s;
  throw StoreError("unknown job state", {"", "jobs.state", std::string(name),
                                         "pending, leased, done, failed, diverged or cancelled"});
}

// --- opening --------------------------------------------------------------------------------------------------

Store::Store(std::unique_ptr<Database> db, bool read_only) : db_(std::move(db)), read_only_(read_only) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

Store Store::open(const std::string& path) {
  auto db = std::make_unique<Database>(detail::file_uri(path, false), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                                       kBusyTimeoutMs, path);
  db->exec("PRAGMA foreign_keys = ON");
  migrate(*db);  // checks application_id and version before writing anything
  if (path != ":memory:") {
    const auto mode = [&] {
      Query q = db->query("PRAGMA journal_mode = WAL");
      return q->step() ? q->column_text(0) : std::string();
    }();
    if (mode != "wal")
      throw StoreError("cannot switch the database to WAL mode (is it on a network file system?)",
                       {path, "journal_mode", mode, "wal"});
  }
  db->exec("PRAGMA synchronous = NORMAL");
  db->exec("PRAGMA cache_size = -32768");  // 32 MiB of page cache: curve ingest touches many B-tree pages
  return Store(std::move(db), false);
}

Store Store::open_read_only(const std::string& path) {
  auto db = std::make_unique<Database>(detail::file_uri(path, true), SQLITE_OPEN_READONLY, kBusyTimeoutMs, path);
  check_version(*db, "main", path);
  return Store(std::move(db), true);
}

void Store::require_writable(const char* operation) const {
  if (read_only_)
    throw StoreError(std::string("the store was opened read-only: cannot ") + operation, {db_->path(), "", "", ""});
}

// Priority of each job of the sweep: the highest of its active sweeps (0 when none).
constexpr std::string_view kRefreshPriority =
    "UPDATE jobs SET priority = COALESCE((SELECT MAX(s.priority) FROM sweep_jobs m JOIN sweeps s ON s.id = "
    "m.sweep WHERE m.job = jobs.key AND s.state = 'active'), 0) ";

void Store::refresh_priorities(std::string_view where_jobs_sql, const std::string& sweep_name) {
  Query q = db_->query(std::string(kRefreshPriority) + std::string(where_jobs_sql));
  if (!sweep_name.empty()) q->bind(1, sweep_name);
  q->run();
}

// --- sweeps ---------------------------------------------------------------------------------------------------

AddSweepReport Store::add_sweep(const std::string& name, const std::string& description, std::int64_t priority,
                                const std::string& source, const std::vector<NewJob>& jobs, UnixSeconds now,
                                int spec_version) {
  require_writable("add a sweep");
  Transaction tx(*db_);
  AddSweepReport report = open_sweep(name, description, priority, source, now, spec_version);
  add_sweep_jobs(name, jobs.data(), jobs.size(), now, report);
  finish_sweep(name, now, report);
  tx.commit();
  return report;
}

AddSweepReport Store::open_sweep(const std::string& name, const std::string& description, std::int64_t priority,
                                 const std::string& source, UnixSeconds now, int spec_version) {
  require_writable("add a sweep");
  AddSweepReport report;
  Transaction tx(*db_);
  {
    Query q = db_->query(
        "INSERT INTO sweeps (name, description, priority, state, created, source, spec_version) "
        "VALUES (?1, ?2, ?3, 'active', ?4, ?5, ?6) ON CONFLICT (name) DO NOTHING");
    q->bind(1, name);
    q->bind(2, description);
    q->bind(3, priority);
    q->bind(4, now);
    q->bind(5, source);
    q->bind(6, static_cast<std::int64_t>(spec_version));
    q->run();
    report.new_sweep = db_->changes() == 1;
  }
  if (!report.new_sweep) {
    Query q = db_->query("UPDATE sweeps SET state = 'active' WHERE name = ?1");
    q->bind(1, name);
    q->run();
  }
  tx.commit();
  return report;
}

std::optional<int> Store::sweep_spec_version(const std::string& name) {
  Query q = db_->query("SELECT spec_version FROM sweeps WHERE name = ?1");
  q->bind(1, name);
  if (!q->step()) return std::nullopt;
  return static_cast<int>(q->column_int(0));
}

std::map<std::string, int> Store::sweep_spec_versions() {
  std::map<std::string, int> out;
  Query q = db_->query("SELECT name, spec_version FROM sweeps");
  while (q->step()) out[q->column_text(0)] = static_cast<int>(q->column_int(1));
  return out;
}

void Store::add_sweep_jobs(const std::string& name, const NewJob* jobs, std::size_t count, UnixSeconds now,
                           AddSweepReport& report) {
  require_writable("add a sweep's jobs");
  Transaction tx(*db_);
  std::int64_t sweep_id = 0;
  {
    Query q = db_->query("SELECT id FROM sweeps WHERE name = ?1");
    q->bind(1, name);
    if (!q->step()) db_->fail("no such sweep: " + name);
    sweep_id = q->column_int(0);
  }
  for (const NewJob* job = jobs; job != jobs + count; ++job) {
    {
      Query q = db_->query(
          "INSERT INTO jobs (id, configuration, spec, env, algorithm, method, seed, state, created, updated, rung, "
          "keep_state) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'pending', ?8, ?8, ?9, ?10) ON CONFLICT (id) DO NOTHING");
      q->bind(1, job->id);
      q->bind(2, job->configuration);
      q->bind(3, job->spec);
      q->bind(4, job->env);
      q->bind(5, job->algorithm);
      q->bind(6, job->method);
      q->bind(7, static_cast<std::int64_t>(job->seed));
      q->bind(8, now);
      q->bind(9, job->rung);
      q->bind(10, job->keep_state ? 1 : 0);
      q->run();
    }
    const bool inserted = db_->changes() == 1;
    report.new_jobs += inserted ? 1 : 0;
    std::int64_t key = inserted ? sqlite3_last_insert_rowid(db_->handle()) : 0;
    if (!inserted) {  // stored before: by this spec, or a collision to report
      Query q = db_->query("SELECT key, spec FROM jobs WHERE id = ?1");
      q->bind(1, job->id);
      if (!q->step()) db_->fail("job vanished after insert");
      key = q->column_int(0);
      if (q->column_text(1) != job->spec)
        throw StoreError("a job id is already stored with another spec (hash collision or a spec format change)",
                         {db_->path(), "jobs.id", job->id, "the stored spec text"});
    }
    {
      Query q = db_->query("INSERT OR IGNORE INTO sweep_jobs (sweep, job, block, label) VALUES (?1, ?2, ?3, ?4)");
      q->bind(1, sweep_id);
      q->bind(2, key);
      q->bind(3, job->block);
      q->bind(4, job->label);
      q->run();
      report.new_memberships += db_->changes();
    }
    if (!inserted) {
      Query q = db_->query("UPDATE jobs SET state = 'pending', updated = ?2 WHERE key = ?1 AND state = 'cancelled'");
      q->bind(1, key);
      q->bind(2, now);
      q->run();
      report.requeued += db_->changes();  // a cancelled job is wanted again
    }
    Query q = db_->query(std::string(kRefreshPriority) + "WHERE key = ?1");
    q->bind(1, key);
    q->run();
  }
  tx.commit();
}

void Store::finish_sweep(const std::string& name, UnixSeconds now, AddSweepReport& report) {
  require_writable("add a sweep");
  if (report.new_sweep) return;  // every job of a new sweep was refreshed as it was added
  // A known sweep may have been cancelled: its other jobs want their state and priority back too.
  Transaction tx(*db_);
  {
    Query q = db_->query(
        "UPDATE jobs SET state = 'pending', updated = ?2 WHERE state = 'cancelled' "
        "AND key IN (SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1)");
    q->bind(1, name);
    q->bind(2, now);
    q->run();
    report.requeued += db_->changes();
  }
  refresh_priorities(detail::kSweepJobsWhere, name);
  tx.commit();
}

std::optional<std::vector<std::string>> Store::cancel_sweep(const std::string& name, UnixSeconds now) {
  require_writable("cancel a sweep");
  Transaction tx(*db_);
  {
    Query q = db_->query("UPDATE sweeps SET state = 'cancelled' WHERE name = ?1");
    q->bind(1, name);
    q->run();
    if (db_->changes() == 0) return std::nullopt;
  }
  // The jobs of the sweep wanted by no other active sweep (this one is cancelled now).
  constexpr std::string_view kOrphans =
      "WHERE state IN ('pending', 'leased') "
      "AND key IN (SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1) "
      "AND NOT EXISTS (SELECT 1 FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep "
      "                WHERE m.job = jobs.key AND s.state = 'active')";
  std::vector<std::string> cancelled;
  {
    Query q = db_->query(std::string("SELECT id FROM jobs ") + std::string(kOrphans) + " ORDER BY key");
    q->bind(1, name);
    while (q->step()) cancelled.push_back(q->column_text(0));
  }
  {
    Query q = db_->query(
        std::string("UPDATE jobs SET state = 'cancelled', lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, updated = ?2 ") +
        std::string(kOrphans));
    q->bind(1, name);
    q->bind(2, now);
    q->run();
  }
  refresh_priorities(detail::kSweepJobsWhere, name);
  tx.commit();
  return cancelled;
}

std::optional<std::int64_t> Store::retry_sweep(const std::string& name, bool include_diverged, UnixSeconds now) {
  require_writable("retry a sweep");
  Transaction tx(*db_);
  {
    Query q = db_->query("UPDATE sweeps SET state = 'active' WHERE name = ?1");
    q->bind(1, name);
    q->run();
    if (db_->changes() == 0) return std::nullopt;
  }
  if (include_diverged) {
    // Deleting the result cascades to its curves, transfers and actors.
    Query q = db_->query(
        "DELETE FROM results WHERE job IN (SELECT j.key FROM jobs j JOIN sweep_jobs m ON m.job = j.key "
        "JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1 AND j.state = 'diverged')");
    q->bind(1, name);
    q->run();
  }
  std::int64_t requeued = 0;
  {
    Query q = db_->query(
        "UPDATE jobs SET state = 'pending', attempts = 0, lease_owner = NULL, lease_expiry = NULL, "
        "last_error_class = NULL, last_error = NULL, updated = ?2 "
        "WHERE (state IN ('failed', 'cancelled') OR (?3 AND state = 'diverged')) "
        "AND key IN (SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1)");
    q->bind(1, name);
    q->bind(2, now);
    q->bind(3, include_diverged ? 1 : 0);
    q->run();
    requeued = db_->changes();
  }
  refresh_priorities(detail::kSweepJobsWhere, name);
  tx.commit();
  return requeued;
}

bool Store::set_sweep_priority(const std::string& name, std::int64_t priority) {
  require_writable("set a sweep's priority");
  Transaction tx(*db_);
  {
    Query q = db_->query("UPDATE sweeps SET priority = ?2 WHERE name = ?1");
    q->bind(1, name);
    q->bind(2, priority);
    q->run();
    if (db_->changes() == 0) return false;
  }
  refresh_priorities(detail::kSweepJobsWhere, name);
  tx.commit();
  return true;
}

std::optional<Progress> Store::progress(const std::string& sweep) const {
  Query q = db_->query(
      "SELECT pending, leased, done, failed, diverged, cancelled FROM sweep_progress WHERE sweep = ?1");
  q->bind(1, sweep);
  if (!q->step()) return std::nullopt;
  Progress p;
  p.pending = q->column_int(0);
  p.leased = q->column_int(1);
  p.done = q->column_int(2);
  p.failed = q->column_int(3);
  p.diverged = q->column_int(4);
  p.cancelled = q->column_int(5);
  return p;
}

std::optional<JobRow> Store::job(const std::string& job_id) const {
  Query q = db_->query(
      "SELECT id, configuration, state, attempts, priority, lease_owner, lease_expiry, last_error_class, "
      "last_error FROM jobs WHERE id = ?1");
  q->bind(1, job_id);
  if (!q->step()) return std::nullopt;
  JobRow r;
  r.id = q->column_text(0);
  r.configuration = q->column_text(1);
  r.state = parse_job_state(q->column_text(2));
  r.attempts = static_cast<int>(q->column_int(3));
  r.priority = q->column_int(4);
  r.lease_owner = q->column_optional_text(5);
  if (!q->is_null(6)) r.lease_expiry = q->column_double(6);
  r.last_error_class = q->column_optional_text(7);
  r.last_error = q->column_optional_text(8);
  return r;
}

// --- workers --------------------------------------------------------------------------------------------------

void Store::upsert_worker(const std::string& worker_id, const std::string& info_json, int slots, UnixSeconds now) {
  require_writable("register a worker");
  Query q = db_->query(
      "INSERT INTO workers (id, info, slots, state, first_seen, last_seen) VALUES (?1, ?2, ?3, 'active', ?4, ?4) "
      "ON CONFLICT (id) DO UPDATE SET info = excluded.info, slots = excluded.slots, state = 'active', "
      "last_seen = excluded.last_seen");
  q->bind(1, worker_id);
  q->bind(2, info_json);
  q->bind(3, slots);
  q->bind(4, now);
  q->run();
}

bool Store::heartbeat_worker(const std::string& worker_id, UnixSeconds now) {
  require_writable("record a heartbeat");
  Query q = db_->query("UPDATE workers SET last_seen = ?2 WHERE id = ?1");
  q->bind(1, worker_id);
  q->bind(2, now);
  q->run();
  return db_->changes() == 1;
}

std::int64_t Store::count_active_workers() const {
  Query q = db_->query("SELECT count(*) FROM workers WHERE state IN ('active', 'draining')");
  q->step();
  return q->column_int(0);
}

bool Store::set_worker_state(const std::string& worker_id, const std::string& state) {
  require_writable("set a worker's state");
  Query q = db_->query("UPDATE workers SET state = ?2 WHERE id = ?1");
  q->bind(1, worker_id);
  q->bind(2, state);
  q->run();
  return db_->changes() == 1;
}

}  // namespace sprout::store
