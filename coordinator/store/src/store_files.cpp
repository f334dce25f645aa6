// Store: snapshot (online backup) and merge (by job id and sweep name).
#include <sqlite3.h>

#include <cstdio>
#include <filesystem>

#include "sprout/store/schema.hpp"
#include "sprout/store/store.hpp"
#include "store_internal.hpp"

namespace sprout::store {

namespace detail {

std::string file_uri(const std::string& path, bool read_only) {
  if (path == ":memory:") return path;
  std::string uri = "file:";
  for (char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(c));
      uri += buf;
    } else {
      uri += c;
    }
  }
  if (read_only) uri += "?mode=ro";
  return uri;
}

}  // namespace detail

namespace {
// A consistent copy of `source` into the new file `path`: one backup step copies every page under one read
// transaction of the source (with WAL it never blocks a writer).
void backup(Database& source, const std::string& path) {
  Database target(detail::file_uri(path, false), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, 10000, path);
  sqlite3_backup* b = sqlite3_backup_init(target.handle(), "main", source.handle(), "main");
  if (!b) target.fail("cannot start the backup");
  const int rc = sqlite3_backup_step(b, -1);
  sqlite3_backup_finish(b);
  if (rc != SQLITE_DONE) target.fail("cannot copy the database");
}
}  // namespace

void Store::snapshot(const std::string& path) const {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && std::filesystem::equivalent(path, db_->path(), ec))
    throw StoreError("cannot snapshot a database onto itself", {path, "", "", ""});
  backup(*db_, path);
}

void Store::copy_file(const std::string& from, const std::string& to) {
  (void)file_schema_version(from);  // a Sprout database, of a version this binary can migrate
  Database source(detail::file_uri(from, true), SQLITE_OPEN_READONLY, 10000, from);
  backup(source, to);
}

namespace {

// Runs `sql` (bound with ?1 = now where used) and returns the rows it changed.
std::int64_t run_counted(Database& db, std::string_view sql, std::optional<double> now = std::nullopt) {
  Query q = db.query(sql);
  if (now) q->bind(1, *now);
  q->run();
  return db.changes();
}

// Detaches `other` on every path out of merge().
struct Attached {
  Database& db;
  ~Attached() {
    try {
      db.exec("DETACH DATABASE other");
    } catch (...) {
    }
  }
};

}  // namespace

MergeReport Store::merge(const std::string& from_path, UnixSeconds now) {
  require_writable("merge");
  if (!std::filesystem::exists(from_path))
    throw StoreError("cannot merge: no such file", {from_path, "", "", "an existing Sprout database"});
  {
    Query q = db_->query("ATTACH DATABASE ?1 AS other");
    q->bind(1, detail::file_uri(from_path, true));
    q->run();
  }
  Attached attached{*db_};
  check_version(*db_, "other", from_path);

  MergeReport report;
  Transaction tx(*db_);
  report.sweeps = run_counted(*db_,
      "INSERT INTO main.sweeps (name, description, priority, state, created, source, spec_version) "
      "SELECT name, description, priority, state, created, source, spec_version FROM other.sweeps o "
      "WHERE NOT EXISTS (SELECT 1 FROM main.sweeps m WHERE m.name = o.name) ORDER BY o.id");
  // Leases belong to the other coordinator: a job leased there is pending here.
  report.jobs = run_counted(*db_,
      "INSERT INTO main.jobs (id, configuration, spec, env, algorithm, method, seed, state, priority, attempts, "
      "last_error_class, last_error, created, updated) "
      "SELECT id, configuration, spec, env, algorithm, method, seed, "
      "CASE state WHEN 'leased' THEN 'pending' ELSE state END, priority, attempts, last_error_class, last_error, "
      "created, ?1 FROM other.jobs o WHERE NOT EXISTS (SELECT 1 FROM main.jobs m WHERE m.id = o.id) ORDER BY o.key",
      now);
  report.memberships = run_counted(*db_,
      "INSERT OR IGNORE INTO main.sweep_jobs (sweep, job, block, label) "
      "SELECT ms.id, mj.key, om.block, om.label FROM other.sweep_jobs om "
      "JOIN other.sweeps os ON os.id = om.sweep JOIN other.jobs oj ON oj.key = om.job "
      "JOIN main.sweeps ms ON ms.name = os.name JOIN main.jobs mj ON mj.id = oj.id");

  // Results: map the other's job keys to ours for the jobs that have a result there and none here.
  db_->exec("DROP TABLE IF EXISTS temp.merge_map; "
            "CREATE TEMP TABLE merge_map (other_key INTEGER PRIMARY KEY, main_key INTEGER NOT NULL)");
  report.results = run_counted(*db_,
      "INSERT INTO temp.merge_map (other_key, main_key) SELECT oj.key, mj.key FROM other.results o "
      "JOIN other.jobs oj ON oj.key = o.job JOIN main.jobs mj ON mj.id = oj.id "
      "WHERE NOT EXISTS (SELECT 1 FROM main.results r WHERE r.job = mj.key)");
  {
    Query q = db_->query(
        "SELECT COUNT(*) FROM other.results o JOIN other.jobs oj ON oj.key = o.job JOIN main.jobs mj ON "
        "mj.id = oj.id WHERE o.job NOT IN (SELECT other_key FROM temp.merge_map)");
    if (q->step()) report.kept_ours = q->column_int(0);
  }
  run_counted(*db_,
      "INSERT INTO main.results (job, build_id, status, diverged_episode, diverged_reason, wall_time_s, received, "
      "resumed_from) SELECT m.main_key, o.build_id, o.status, o.diverged_episode, o.diverged_reason, o.wall_time_s, "
      "o.received, o.resumed_from "
      "FROM other.results o JOIN temp.merge_map m ON m.other_key = o.job");
  report.curve_rows = run_counted(*db_,
      "INSERT INTO main.curves (job, episode, test_index, steps, train_return, train_discounted_return, stage, "
      "test_steps, test_return, test_discounted_return, test_distance) "
      "SELECT m.main_key, c.episode, c.test_index, c.steps, c.train_return, c.train_discounted_return, c.stage, "
      "c.test_steps, c.test_return, c.test_discounted_return, c.test_distance "
      "FROM temp.merge_map m JOIN other.curves c ON c.job = m.other_key ORDER BY m.main_key, c.episode, "
      "c.test_index");
  run_counted(*db_,
      "INSERT INTO main.transfers (job, stage, episode) SELECT m.main_key, t.stage, t.episode "
      "FROM temp.merge_map m JOIN other.transfers t ON t.job = m.other_key");
  run_counted(*db_,
      "INSERT INTO main.actors (job, which, episode, parameters, bn_running, state_mask, action_mask) "
      "SELECT m.main_key, a.which, a.episode, a.parameters, a.bn_running, a.state_mask, a.action_mask "
      "FROM temp.merge_map m JOIN other.actors a ON a.job = m.other_key");
  run_counted(*db_,
      "UPDATE main.jobs SET state = (SELECT CASE r.status WHEN 'diverged' THEN 'diverged' ELSE 'done' END "
      "FROM main.results r WHERE r.job = jobs.key), lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, updated = ?1 "
      "WHERE key IN (SELECT main_key FROM temp.merge_map)",
      now);
  db_->exec("DROP TABLE temp.merge_map");
  refresh_priorities("", "");
  tx.commit();
  return report;
}

}  // namespace sprout::store
