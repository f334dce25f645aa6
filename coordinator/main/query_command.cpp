// `sprout query --db FILE SUBCOMMAND [--csv|--json] [--strict]`: the common questions about a database, read-only
// (Store::open_read_only: in WAL mode a reader never blocks the coordinator). Subcommands: progress, configs,
// seeds, failures, curve, and sql for the rest. Output: an aligned text table, CSV (header row, RFC 4180 quoting)
// or JSON (an array of objects). Configurations whose results mix builds (the mixed_builds view) are warned about
// on stderr, or refused with --strict (exit 1). Bad input (missing file, unknown sweep, bad SQL) exits 2.
#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "query_common.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/load.hpp"
#include "sprout/store/store.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

// --- the subcommands ------------------------------------------------------------------------------------------

int query_progress(const QueryOptions& o, const std::string& sweep) {
  auto store = open_for_query(o.db);
  if (!sweep.empty()) require_sweep(store, o.db, sweep, "SWEEP");
  const Table t = run(store,
      "SELECT sweep, sweep_state AS state, priority, total, pending, leased, done, failed, diverged, cancelled, "
      "strftime('%Y-%m-%d %H:%M:%S', created, 'unixepoch') AS created_utc FROM sweep_progress "
      "WHERE ?1 IS NULL OR sweep = ?1 ORDER BY created_utc, sweep",
      {sweep.empty() ? std::nullopt : std::optional<std::string>(sweep)});
  return emit(store, o, t);
}

// The sweep's jobs (key, id, configuration, state, block, label) as a CTE.
constexpr const char* kMembers =
    "WITH members AS (SELECT j.key, j.id, j.configuration, j.seed, j.state, m.block, m.label FROM sweeps s "
    "JOIN sweep_jobs m ON m.sweep = s.id JOIN jobs j ON j.key = m.job WHERE s.name = ?1) ";

// The final policy (report/claims.hpp: each run's mean test return over its last 10 % of episodes), its median over
// a configuration's finished runs, discounted and undiscounted, as two more columns before "configuration".
Table with_final_policies(store::Store& store, const std::string& sweep, Table t) {
  report::Selection sel;
  sel.sweeps = {sweep};
  sel.gaits = true;  // the undiscounted test returns too
  std::map<std::string, std::pair<double, double>> of;
  for (const report::Configuration& c : report::load_configurations(store, sel)) {
    std::vector<double> discounted, undiscounted;
    for (const report::Run& r : c.runs) {
      if (r.state != report::RunState::completed && r.state != report::RunState::diverged) continue;
      discounted.push_back(report::final_policy(r, c.episodes));
      undiscounted.push_back(report::window_mean(r.test_undiscounted, c.episodes, report::final_window(c.episodes)));
    }
    of[c.id] = {report::quartiles(discounted).median, report::quartiles(undiscounted).median};
  }
  const auto at = std::find(t.columns.begin(), t.columns.end(), "configuration") - t.columns.begin();
  t.columns.insert(t.columns.begin() + at, {"median_final_policy", "median_final_policy_undiscounted"});
  auto real = [](double v) { return std::isnan(v) ? Cell{} : Cell{Cell::Kind::real, 0, v, ""}; };
  for (auto& row : t.rows) {
    const auto it = of.find(row[static_cast<std::size_t>(at)].text);
    const auto [d, u] = it == of.end() ? std::pair<double, double>{NAN, NAN} : it->second;
    row.insert(row.begin() + at, real(u));
    row.insert(row.begin() + at, real(d));
  }
  return t;
}

int query_configs(const QueryOptions& o, const std::string& sweep) {
  auto store = open_for_query(o.db);
  require_sweep(store, o.db, sweep, "--sweep");
  const Table t = run(store, std::string(kMembers) +
      ", returns AS (SELECT sr.configuration, COUNT(*) AS results, "
      "AVG(sr.final_test_return) AS mean_final, MIN(sr.final_test_return) AS min_final, "
      "MAX(sr.final_test_return) AS max_final, AVG(sr.best_test_return) AS mean_best, "
      "MIN(sr.best_test_return) AS min_best, MAX(sr.best_test_return) AS max_best, "
      "COUNT(DISTINCT sr.build_id) AS builds "
      "FROM seed_returns sr WHERE sr.job_id IN (SELECT id FROM members) GROUP BY sr.configuration) "
      "SELECT MIN(m.block) AS block, MIN(m.label) AS label, COUNT(*) AS seeds, SUM(m.state = 'done') AS done, "
      "SUM(m.state = 'diverged') AS diverged, SUM(m.state IN ('pending', 'leased')) AS remaining, "
      "SUM(m.state = 'failed') AS failed, SUM(m.state = 'cancelled') AS cancelled, "
      "COALESCE(MAX(r.results), 0) AS results, "
      "MAX(r.mean_final) AS mean_final_test_return, MAX(r.min_final) AS min_final_test_return, "
      "MAX(r.max_final) AS max_final_test_return, MAX(r.mean_best) AS mean_best_test_return, "
      "MAX(r.min_best) AS min_best_test_return, MAX(r.max_best) AS max_best_test_return, "
      "COALESCE(MAX(r.builds), 0) AS builds, m.configuration "
      "FROM members m LEFT JOIN returns r ON r.configuration = m.configuration "
      "GROUP BY m.configuration ORDER BY block, label, m.configuration",
      {sweep});
  return emit(store, o, with_final_policies(store, sweep, std::move(t)));
}

int query_seeds(const QueryOptions& o, const std::string& sweep, const std::string& configuration) {
  auto store = open_for_query(o.db);
  require_sweep(store, o.db, sweep, "--sweep");
  std::optional<std::string> config;
  if (!configuration.empty())
    config = resolve_prefix(store, o.db, std::string(kMembers) +
        "SELECT DISTINCT configuration FROM members WHERE substr(configuration, 1, length(?2)) = ?2 LIMIT 2",
        {sweep, configuration}, configuration, "configuration of the sweep", "--configuration");
  const Table t = run(store, std::string(kMembers) +
      "SELECT m.block, m.label, sr.seed, sr.status, sr.final_episode, sr.final_test_return, sr.best_test_return, "
      "sr.best_episode, sr.final_test_discounted_return, sr.best_test_discounted_return, sr.episodes, "
      "sr.transfers, sr.wall_time_s, "
      "(SELECT r.resumed_from FROM results r JOIN jobs j ON j.key = r.job WHERE j.id = sr.job_id) AS resumed_from, "
      "sr.build_id, sr.job_id, sr.configuration "
      "FROM members m JOIN seed_returns sr ON sr.job_id = m.id "
      "WHERE ?2 IS NULL OR m.configuration = ?2 ORDER BY m.block, m.label, m.configuration, sr.seed",
      {sweep, config});
  return emit(store, o, t);
}

int query_failures(const QueryOptions& o, const std::string& sweep) {
  auto store = open_for_query(o.db);
  Table t;
  if (!sweep.empty()) {
    require_sweep(store, o.db, sweep, "--sweep");
    t = run(store, std::string(kMembers) +
        "SELECT m.block, m.label, f.seed, f.state, f.attempts, f.error_class, f.diverged_episode, f.message, "
        "f.job_id, f.configuration FROM members m JOIN failures f ON f.job_id = m.id "
        "ORDER BY m.block, m.label, f.configuration, f.seed",
        {sweep});
  } else {
    t = run(store,
        "SELECT (SELECT group_concat(s.name, ',') FROM jobs j JOIN sweep_jobs m ON m.job = j.key "
        "JOIN sweeps s ON s.id = m.sweep WHERE j.id = f.job_id) AS sweeps, f.seed, f.state, f.attempts, "
        "f.error_class, f.diverged_episode, f.message, f.job_id, f.configuration FROM failures f "
        "ORDER BY f.configuration, f.seed");
  }
  return emit(store, o, t);
}

int query_curve(const QueryOptions& o, const std::string& job) {
  auto store = open_for_query(o.db);
  const std::string id = resolve_prefix(store, o.db, "SELECT id FROM jobs WHERE substr(id, 1, length(?1)) = ?1 LIMIT 2",
                                       {job}, job, "job", "--job");
  const Table who = run(store, "SELECT key, configuration, state FROM jobs WHERE id = ?1", {id});
  const std::string key = std::to_string(who.rows.at(0)[0].integer);
  const Table t = run(store,
      "SELECT c.episode, MAX(c.stage) AS stage, MAX(c.steps) AS steps, MAX(c.train_return) AS train_return, "
      "MAX(c.train_discounted_return) AS train_discounted_return, AVG(c.test_return) AS test_return, "
      "AVG(c.test_discounted_return) AS test_discounted_return, AVG(c.test_steps) AS test_steps, "
      "AVG(c.test_distance) AS test_distance_m, COUNT(c.test_return) AS tests "
      "FROM curves c WHERE c.job = CAST(?1 AS INTEGER) GROUP BY c.episode ORDER BY c.episode",
      {key});
  if (t.rows.empty())
    std::fprintf(stderr, "sprout: job %s has no result yet (state %s)\n", id.c_str(), who.rows[0][2].text.c_str());
  return emit(store, o, t, {who.rows[0][1].text});
}

// Read-only SQL: the connection is read-only (mode=ro) and a statement that would write is refused before it
// runs (sqlite3_stmt_readonly); one statement only; ATTACH is disabled.
int query_sql(const QueryOptions& o, const std::string& sql) {
  auto store = open_for_query(o.db);
  sqlite3* db = store.database().handle();
  sqlite3_limit(db, SQLITE_LIMIT_ATTACHED, 0);
  auto bad = [&](const std::string& message, const std::string& expected) {
    return util::InputError(message, {o.db, "sql", "\"" + sql + "\"", expected});
  };
  sqlite3_stmt* raw = nullptr;
  const char* tail = nullptr;
  if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &raw, &tail) != SQLITE_OK)
    throw bad(std::string("bad SQL: ") + sqlite3_errmsg(db), "a read-only statement such as SELECT");
  std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> stmt(raw, sqlite3_finalize);
  if (!stmt) throw bad("no SQL statement", "a read-only statement such as SELECT");
  // Anything after the first statement other than blanks, semicolons and comments is refused.
  if (tail && *tail) {
    sqlite3_stmt* next = nullptr;
    const int rc = sqlite3_prepare_v2(db, tail, -1, &next, nullptr);
    const bool more = rc != SQLITE_OK || next != nullptr;
    sqlite3_finalize(next);
    if (more) throw bad("only one SQL statement is allowed", "a single read-only statement");
  }
  if (!sqlite3_stmt_readonly(stmt.get()))
    throw bad("refused: the statement would write to the database (sprout query is read-only)",
              "a read-only statement such as SELECT");
  const auto step = [&] {
    const int rc = sqlite3_step(stmt.get());
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw bad(std::string("the query failed: ") + sqlite3_errmsg(db), "a statement that runs");
  };
  // Rows are streamed, never held. A "configuration" column is read once first, for the mixed-builds check
  // (which, with --strict, must refuse before anything is printed).
  const std::vector<std::string> columns = column_names(stmt.get());
  const auto configuration = std::find(columns.begin(), columns.end(), "configuration");
  if (configuration != columns.end()) {
    const int c = static_cast<int>(configuration - columns.begin());
    std::set<std::string> configurations;
    while (step())
      if (sqlite3_column_type(stmt.get(), c) == SQLITE_TEXT)
        configurations.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), c)));
    check_builds(store, o, configurations);
    sqlite3_reset(stmt.get());
  }
  RowPrinter printer(o, columns);
  while (step()) printer.add(read_row(stmt.get()));
  printer.finish();
  return kExitOk;
}

}  // namespace

void register_query_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<QueryOptions>();
  CLI::App* query = app.add_subcommand(
      "query", "answer the common questions from a database, read-only (never blocks a running coordinator)");
  query->require_subcommand(1);
  query->fallthrough();  // the options below may also follow the subcommand
  query->add_option("--db", o->db, "the Sprout database (opened read-only)")->required();
  auto* csv = query->add_flag("--csv", o->csv, "CSV: a header row, RFC 4180 quoting");
  auto* json = query->add_flag("--json", o->json, "JSON: an array of objects, one per row");
  csv->excludes(json);
  query->add_flag("--strict", o->strict,
                  "exit 1 when a printed configuration mixes results of different builds (default: a warning)");

  auto sweep = std::make_shared<std::string>(), config = std::make_shared<std::string>(),
       job = std::make_shared<std::string>(), sql = std::make_shared<std::string>();

  auto* progress = query->add_subcommand("progress", "jobs per state of each sweep (sweep_progress)");
  progress->add_option("SWEEP", *sweep, "only this sweep");
  progress->callback([&action, o, sweep] { action = [o, sweep] { return query_progress(*o, *sweep); }; });

  auto* configs = query->add_subcommand(
      "configs", "per configuration of a sweep: block, label, seeds done and diverged, mean/min/max of the last "
                 "episode's and the best undiscounted test returns over its seeds with a result, and the median final "
                 "policy (each run's mean test return over its last 10 % of episodes)");
  configs->add_option("--sweep", *sweep, "the sweep")->required();
  configs->callback([&action, o, sweep] { action = [o, sweep] { return query_configs(*o, *sweep); }; });

  auto* seeds = query->add_subcommand("seeds", "per seed with a result: final and best test returns (seed_returns)");
  seeds->add_option("--sweep", *sweep, "the sweep")->required();
  seeds->add_option("--configuration", *config, "only this configuration (its id or a unique prefix)");
  seeds->callback([&action, o, sweep, config] {
    action = [o, sweep, config] { return query_seeds(*o, *sweep, *config); };
  });

  auto* failures = query->add_subcommand("failures", "failed and diverged jobs with error class and message");
  failures->add_option("--sweep", *sweep, "only this sweep's jobs");
  failures->callback([&action, o, sweep] { action = [o, sweep] { return query_failures(*o, *sweep); }; });

  auto* curve = query->add_subcommand(
      "curve", "one job's learning curve: per episode the train returns and the mean test returns");
  curve->add_option("--job", *job, "the job id (or a unique prefix)")->required();
  curve->callback([&action, o, job] { action = [o, job] { return query_curve(*o, *job); }; });

  auto* raw = query->add_subcommand("sql", "any read-only SQL statement (tables and views: schema/README.md)");
  raw->add_option("SQL", *sql, "one read-only statement, e.g. \"SELECT * FROM mixed_builds\"")->required();
  raw->callback([&action, o, sql] { action = [o, sql] { return query_sql(*o, *sql); }; });

  add_query_best(*query, action, o);
  add_query_shocks(*query, action, o);
  add_query_compare(*query, action, o);
  add_query_search(*query, action, o);
}

}  // namespace sprout::cli
