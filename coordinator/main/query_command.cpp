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
#include "sprout/status/status.hpp"
#include "sprout/store/store.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/store/store_read_jobs.hpp"
#include "sprout/store/store_read_tables.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

// --- the subcommands ------------------------------------------------------------------------------------------

int query_progress(const QueryOptions& o, const std::string& sweep) {
  auto store = open_for_query(o.db);
  if (!sweep.empty()) require_sweep(store, o.db, sweep, "SWEEP");
  // "running" as `sprout status` says it (the store's state is "leased"), and the state as users read it.
  Table t{{"sweep", "state", "priority", "total", "pending", "running", "done", "failed", "diverged", "cancelled",
           "created_utc"}, {},
          {"sweep", "state", "total", "pending", "running", "done", "failed", "diverged", "cancelled"}};
  for (const auto& r : store::sweep_progress_rows(store, sweep.empty() ? std::nullopt : std::optional(sweep))) {
    const std::string state = status::shown_sweep_state(r.state, r.total, r.jobs.pending + r.jobs.leased);
    t.rows.push_back({cell(r.sweep), cell(state), cell(r.priority),
                      cell(r.total), cell(r.jobs.pending),
                      cell(r.jobs.leased), cell(r.jobs.done), cell(r.jobs.failed), cell(r.jobs.diverged),
                      cell(r.jobs.cancelled), cell(r.created_utc)});
  }
  return emit(store, o, t);
}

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

int query_configs(const QueryOptions& o, std::string sweep) {
  auto store = open_for_query(o.db);
  sweep = sweep_or_only(store, o.db, sweep);
  Table t{{"block", "label", "seeds", "done", "diverged", "remaining", "failed", "cancelled", "results",
           "mean_final_test_return", "min_final_test_return", "max_final_test_return", "mean_best_test_return",
           "min_best_test_return", "max_best_test_return", "builds", "configuration"}, {},
          {"block", "label", "seeds", "done", "diverged", "median_final_policy", "mean_best_test_return"}};
  for (const auto& c : store::configuration_summaries(store, sweep))
    t.rows.push_back({cell(c.block), cell(c.label), cell(c.seeds), cell(c.done), cell(c.diverged), cell(c.remaining),
                      cell(c.failed), cell(c.cancelled), cell(c.results), cell(c.mean_final), cell(c.min_final),
                      cell(c.max_final), cell(c.mean_best), cell(c.min_best), cell(c.max_best), cell(c.builds),
                      cell(c.configuration)});
  return emit(store, o, with_final_policies(store, sweep, std::move(t)));
}

int query_seeds(const QueryOptions& o, std::string sweep, const std::string& configuration) {
  auto store = open_for_query(o.db);
  sweep = sweep_or_only(store, o.db, sweep);
  std::optional<std::string> config;
  if (!configuration.empty())
    config = resolve_prefix(o.db, store::sweep_configurations_with_prefix(store, sweep, configuration), configuration,
                            "configuration of the sweep", "--configuration");
  Table t{{"block", "label", "seed", "status", "final_episode", "final_test_return", "best_test_return",
           "best_episode", "final_test_discounted_return", "best_test_discounted_return", "episodes", "transfers",
           "wall_time_s", "resumed_from", "build_id", "job_id", "configuration"}, {},
          {"block", "label", "seed", "status", "final_test_return", "best_test_return", "job_id"}};
  for (const auto& r : store::seed_returns(store, sweep, config))
    t.rows.push_back({cell(r.block), cell(r.label), cell(r.seed), cell(r.status), cell(r.final_episode),
                      cell(r.final_test_return), cell(r.best_test_return), cell(r.best_episode),
                      cell(r.final_test_discounted_return), cell(r.best_test_discounted_return), cell(r.episodes),
                      cell(r.transfers), cell(r.wall_time_s), cell(r.resumed_from), cell(r.build_id), cell(r.job_id),
                      cell(r.configuration)});
  return emit(store, o, t);
}

// A failure's columns from "seed" on.
std::vector<Cell> failure_cells(const store::Failure& f) {
  return {cell(f.seed), cell(f.state), cell(f.attempts), cell(f.error_class), cell(f.diverged_episode),
          cell(f.message), cell(f.job_id), cell(f.configuration)};
}

int query_failures(const QueryOptions& o, const std::string& sweep) {
  auto store = open_for_query(o.db);
  const std::vector<std::string> columns = {"seed", "state", "attempts", "error_class", "diverged_episode",
                                            "message", "job_id", "configuration"};
  Table t;
  if (!sweep.empty()) {
    require_sweep(store, o.db, sweep, "--sweep");
    t.columns = {"block", "label"};
    t.defaults = {"block", "label", "seed", "state", "error_class", "message", "job_id"};
    for (const auto& f : store::sweep_failures(store, sweep)) {
      t.rows.push_back({cell(f.block), cell(f.label)});
      for (Cell& c : failure_cells(f)) t.rows.back().push_back(std::move(c));
    }
  } else {
    t.columns = {"sweeps"};
    t.defaults = {"sweeps", "seed", "state", "error_class", "message", "job_id"};
    for (const auto& f : store::all_failures(store)) {
      t.rows.push_back({cell(f.sweeps)});
      for (Cell& c : failure_cells(f)) t.rows.back().push_back(std::move(c));
    }
  }
  t.columns.insert(t.columns.end(), columns.begin(), columns.end());
  return emit(store, o, t);
}

int query_curve(const QueryOptions& o, const std::string& job) {
  auto store = open_for_query(o.db);
  const std::string id = resolve_prefix(o.db, store::job_ids_with_prefix(store, job), job, "job", "--job");
  const store::JobRow who = store.job(id).value();
  Table t{{"episode", "stage", "steps", "train_return", "train_discounted_return", "test_return",
           "test_discounted_return", "test_steps", "test_distance_m", "tests"}, {},
          {"episode", "stage", "steps", "train_return", "test_return", "test_discounted_return", "test_steps",
           "test_distance_m", "tests"}};
  for (const auto& e : store::curve_of(store, id))
    t.rows.push_back({cell(e.episode), cell(e.stage), cell(e.steps), cell(e.train_return),
                      cell(e.train_discounted_return), cell(e.test_return), cell(e.test_discounted_return),
                      cell(e.test_steps), cell(e.test_distance), cell(e.tests)});
  if (t.rows.empty())
    std::fprintf(stderr, "sprout: job %s has no result yet (state %s)\n", id.c_str(), store::job_state_name(who.state));
  return emit(store, o, t, {who.configuration});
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
  query->add_option("--columns", o->columns,
                    "only these columns of the table, in this order, comma-separated, or `all` (default: the text "
                    "table's columns that fit 120 characters, CSV and JSON all; not for `sql`: select there)")
      ->delimiter(',');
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
  configs->add_option("--sweep", *sweep, "the sweep (default: the database's only one)");
  configs->callback([&action, o, sweep] { action = [o, sweep] { return query_configs(*o, *sweep); }; });

  auto* seeds = query->add_subcommand("seeds", "per seed with a result: final and best test returns (seed_returns)");
  seeds->add_option("--sweep", *sweep, "the sweep (default: the database's only one)");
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
