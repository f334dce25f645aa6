#pragma once
// The durable store: sweeps, the job queue (states, leases, attempts), workers, results, curves, transfers and
// saved actors in one SQLite file (schema/README.md). Every operation that changes state is one transaction:
// after it returns, the change survives a crash of any process (WAL, synchronous=NORMAL; a power loss may lose
// the last transactions). A Store is not thread-safe: use one per thread (several processes may open the file).
#include <cstdint>
#include <memory>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sprout/protocol/job_spec.hpp"
#include "sprout/protocol/result.hpp"
#include "sprout/store/database.hpp"

namespace sprout::store {

using UnixSeconds = double;  // wall-clock time as Unix seconds; the caller supplies it (tests use fake clocks)

enum class JobState { pending, leased, done, failed, diverged, cancelled };
const char* job_state_name(JobState s);
// Throws StoreError for an unknown name.
JobState parse_job_state(std::string_view name);

// One job of a sweep, as the expander produced it.
struct NewJob {
  std::string id;             // job id (protocol::job_id of the spec)
  std::string configuration;  // configuration id: what the job is without its seed
  std::string spec;           // canonical spec text (protocol::canonical_text)
  std::string env;            // env name
  std::string algorithm;      // algorithm name
  std::string method;         // transfer method name
  std::uint64_t seed = 0;
  std::string block;          // the grid block of the sweep file
  std::string label;          // the assignment label within the sweep
  int rung = 0;               // a search's rung (later rungs are leased first)
  bool keep_state = false;    // the worker keeps its final checkpoint (a search's job below the last rung)
};

struct AddSweepReport {
  bool new_sweep = false;        // the sweep name was not known
  std::int64_t new_jobs = 0;     // jobs not stored before
  std::int64_t new_memberships = 0;
  std::int64_t requeued = 0;     // cancelled jobs made pending again because this sweep wants them
};

// A job's state saved by a worker between learning episodes (PROTOCOL.md 3.7).
struct Checkpoint {
  std::int64_t episode = 0;  // learning episodes done
  std::string path;          // on the reporting worker's node, or on a shared filesystem
  std::int64_t bytes = 0;
  std::string worker_id;     // who reported it

  bool operator==(const Checkpoint&) const = default;
};

// A job handed to a worker.
struct Lease {
  std::string job_id;
  std::string lease_id;     // the id of this grant (the broker's, unique across its processes)
  std::string spec;         // canonical spec text
  UnixSeconds expiry = 0;
  int attempts = 0;         // attempts charged before this lease
  std::optional<Checkpoint> checkpoint;  // the last one reported for the job, to continue from
  bool keep_state = false;               // checkpoint after the last episode and keep it (NewJob::keep_state)
};

// A lease as a worker names it: only the worker that holds the job's current lease, under that lease's id,
// may renew it, reclaim it or report its failure.
struct LeaseKey {
  std::string job_id, worker_id, lease_id;
};

struct ExpiryReport {
  std::vector<std::string> requeued;  // back to pending, attempts + 1
  std::vector<std::string> failed;    // attempts reached the maximum: failed
};

enum class RecordOutcome {
  recorded,     // stored; the job is now done or diverged
  duplicate,    // the job already has a result: nothing changed (acknowledge and ignore)
  unknown_job,  // no such job: nothing stored
};

enum class FailureOutcome {
  requeued,     // attempts + 1 < max: pending again
  failed,       // attempts reached the maximum: failed
  ignored,      // not that worker's current lease (done, cancelled, pending, re-leased or another lease id): nothing changed
  unknown_job,
};

// Job counts of a sweep per state.
struct Progress {
  std::int64_t pending = 0, leased = 0, done = 0, failed = 0, diverged = 0, cancelled = 0;
  std::int64_t total() const { return pending + leased + done + failed + diverged + cancelled; }
  bool operator==(const Progress&) const = default;
};

// What merge() copied from the other database.
struct MergeReport {
  std::int64_t sweeps = 0;       // sweeps this database lacked (by name)
  std::int64_t jobs = 0;         // jobs this database lacked (by id)
  std::int64_t memberships = 0;
  std::int64_t results = 0;      // results for jobs that had none here
  std::int64_t curve_rows = 0;
  std::int64_t kept_ours = 0;    // jobs with a result in both: ours kept
};

// One job's stored row, for the coordinator and tests.
struct JobRow {
  std::string id;
  std::string configuration;
  JobState state = JobState::pending;
  int attempts = 0;
  std::int64_t priority = 0;
  std::optional<std::string> lease_owner;
  std::optional<UnixSeconds> lease_expiry;
  std::optional<std::string> last_error_class;
  std::optional<std::string> last_error;
};

class Store {
 public:
  // Opens (creating if absent) a read-write store: checks application_id and version, migrates an older file,
  // sets WAL, synchronous=NORMAL, foreign keys and a busy timeout. ":memory:" gives an in-memory store (no WAL).
  // Throws SchemaError for a foreign or newer file, StoreError for any SQLite failure.
  static Store open(const std::string& path);
  // Opens an existing store read-only (file URI mode=ro): never writes, never blocks the writer (WAL). Every
  // write operation then throws StoreError. Throws SchemaError unless the file is at this binary's version.
  static Store open_read_only(const std::string& path);

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  // --- sweeps and the queue -----------------------------------------------------------------------------------
  // Stores the sweep (name unique; a known name keeps its description, priority and source) and its jobs, each
  // job once whatever the number of sweeps it belongs to. Idempotent. `spec_version`: the job spec version its
  // jobs were expanded in (kept from the first time; sweep::settle_spec_version). Throws StoreError.
  AddSweepReport add_sweep(const std::string& name, const std::string& description, std::int64_t priority,
                           const std::string& source, const std::vector<NewJob>& jobs, UnixSeconds now,
                           int spec_version = protocol::kJobSpecVersion);
  // add_sweep in steps, for a sweep too large for one transaction (the coordinator inserts a big SUBMIT in chunks
  // between its other messages): open_sweep, then add_sweep_jobs for each chunk, then finish_sweep, each its own
  // transaction. A crash in between leaves some of the jobs stored: adding the sweep again completes it.
  AddSweepReport open_sweep(const std::string& name, const std::string& description, std::int64_t priority,
                            const std::string& source, UnixSeconds now, int spec_version = protocol::kJobSpecVersion);
  // The job spec version the sweep was first stored with; nullopt for an unknown sweep.
  std::optional<int> sweep_spec_version(const std::string& name);
  // Every stored sweep's job spec version, by name.
  std::map<std::string, int> sweep_spec_versions();
  void add_sweep_jobs(const std::string& name, const NewJob* jobs, std::size_t count, UnixSeconds now,
                      AddSweepReport& report);
  void finish_sweep(const std::string& name, UnixSeconds now, AddSweepReport& report);
  // Leases the next pending job (highest priority of its active sweeps first, then creation order) to
  // `worker_id` under `lease_id` until now + lease_seconds. nullopt when nothing is pending.
  [[nodiscard]] std::optional<Lease> lease_next(const std::string& worker_id, const std::string& lease_id,
                                                UnixSeconds now, double lease_seconds);
  // Moves the expiry of the lease. False (nothing changed) unless the job is leased to that worker under that id.
  [[nodiscard]] bool renew_lease(const LeaseKey& lease, UnixSeconds expiry);
  // The job's last checkpoint, replacing the one before (the caller checked that its reporter holds the lease).
  void record_checkpoint(const std::string& job_id, const Checkpoint& checkpoint, UnixSeconds now);
  std::optional<Checkpoint> checkpoint_of(const std::string& job_id);
  // Deletes the checkpoint rows of these jobs (their files are the caller's), in one transaction.
  void forget_checkpoints(const std::vector<std::string>& job_ids);
  // Like renew_lease, and also takes back a pending job whose last lease it was (a worker that re-registers still
  // running a job whose lease expired meanwhile keeps it; the expiry's attempt stays charged). False otherwise.
  [[nodiscard]] bool reclaim_lease(const LeaseKey& lease, UnixSeconds expiry);
  // The jobs leased to `worker_id`, in creation order.
  std::vector<LeaseKey> leases_of(const std::string& worker_id) const;
  // Every lease that expired before `now`: attempts + 1, then pending again (keeping the owner and id of that
  // lease for reclaim_lease), or failed (last error "lease expired") once attempts reach max_attempts.
  ExpiryReport expire_leases(UnixSeconds now, int max_attempts);
  // The worker gives a leased job back (SIGTERM, drain, cancel): pending again, no attempt charged. False when
  // the job is not leased to that worker.
  [[nodiscard]] bool hand_back(const std::string& job_id, const std::string& worker_id, UnixSeconds now);
  // Hands back every job leased to `worker_id` (a worker that left for good); returns how many.
  std::int64_t hand_back_all(const std::string& worker_id, UnixSeconds now);
  // Every lease expires no earlier than `until` (coordinator restart: one liveness window to re-register).
  // Returns how many leases it extended.
  std::int64_t grace_all_leases(UnixSeconds until);

  // --- outcomes -----------------------------------------------------------------------------------------------
  // Stores the first result of a job that has none (whatever its state or lease): results, curves, transfers
  // and both actors, and sets the job done (completed) or diverged, in one transaction. A second result is a
  // duplicate and changes nothing. Throws StoreError on a SQLite failure only (then nothing is stored).
  RecordOutcome record_result(const protocol::JobResult& result, UnixSeconds now);
  // A run failed (FAILED message, runner crash): attempts + 1, last error set; pending again, or failed when
  // attempts reach max_attempts. Only for the current lease (else `ignored`: nothing changes).
  FailureOutcome record_failure(const LeaseKey& lease, const std::string& error_class, const std::string& message,
                                int max_attempts, UnixSeconds now);

  // --- sweep control ------------------------------------------------------------------------------------------
  // Marks the sweep cancelled; its pending and leased jobs that belong to no other active sweep become
  // cancelled, their leases cleared (the coordinator sends CANCEL to the workers that held them: look the owners
  // up before, or keep them in memory). Returns the ids of the jobs cancelled, in creation order, or nullopt for
  // an unknown sweep.
  std::optional<std::vector<std::string>> cancel_sweep(const std::string& name, UnixSeconds now);
  // Re-activates the sweep and makes its failed and cancelled jobs (and diverged ones when include_diverged,
  // whose results are deleted) pending with attempts 0. Returns how many, or nullopt for an unknown sweep.
  std::optional<std::int64_t> retry_sweep(const std::string& name, bool include_diverged, UnixSeconds now);
  // Changes the sweep's priority (and so the queue order of its pending jobs). False for an unknown sweep.
  bool set_sweep_priority(const std::string& name, std::int64_t priority);
  // Job counts of the sweep per state; nullopt for an unknown sweep.
  std::optional<Progress> progress(const std::string& sweep) const;
  // The job's row; nullopt for an unknown job.
  std::optional<JobRow> job(const std::string& job_id) const;

  // --- workers ------------------------------------------------------------------------------------------------
  // Inserts or updates a worker (READY): info JSON, slots, state "active", last_seen = now (first_seen kept).
  void upsert_worker(const std::string& worker_id, const std::string& info_json, int slots, UnixSeconds now);
  // last_seen = now; false for an unknown worker.
  [[nodiscard]] bool heartbeat_worker(const std::string& worker_id, UnixSeconds now);
  // The workers neither lost nor gone (active or draining): those a restarted coordinator may hear from again.
  std::int64_t count_active_workers() const;
  // Sets the worker's state (free text: active | draining | gone | lost ...); false for an unknown worker.
  bool set_worker_state(const std::string& worker_id, const std::string& state);

  // --- files --------------------------------------------------------------------------------------------------
  // Writes a consistent copy of the database to `path` (online backup API; replaces the file). Works on a
  // read-only store too. Throws StoreError.
  void snapshot(const std::string& path) const;
  // The same of the Sprout database at `from` whatever its schema version (`db merge` of an older file migrates
  // such a copy, never the file itself). Throws SchemaError for a file that is not a Sprout database, StoreError.
  static void copy_file(const std::string& from, const std::string& to);
  // Copies from the Sprout database at `from_path` (same version) what this one lacks, by job id and sweep name:
  // sweeps, jobs (leased there: pending here), memberships, and results with their curves, transfers and actors
  // for jobs without a result here. A job with results in both keeps ours. One transaction. Throws SchemaError or
  // StoreError.
  MergeReport merge(const std::string& from_path, UnixSeconds now);

  // The connection, for ad-hoc queries (report, tests). Not thread-safe.
  Database& database() { return *db_; }
  bool read_only() const noexcept { return read_only_; }

 private:
  Store(std::unique_ptr<Database> db, bool read_only);
  void require_writable(const char* operation) const;
  void refresh_priorities(std::string_view where_jobs_sql, const std::string& sweep_name);

  std::unique_ptr<Database> db_;
  bool read_only_ = false;
};

}  // namespace sprout::store
