// `sprout query --db FILE SUBCOMMAND [--csv|--json] [--strict]`: the common questions about a database, read-only
// (Store::open_read_only: in WAL mode a reader never blocks the coordinator). Subcommands: progress, configs,
// seeds, failures, curve, and sql for the rest. Output: an aligned text table, CSV (header row, RFC 4180 quoting)
// or JSON (an array of objects). Configurations whose results mix builds (the mixed_builds view) are warned about
// on stderr, or refused with --strict (exit 1). Bad input (missing file, unknown sweep, bad SQL) exits 2.
#include <sqlite3.h>

#include <charconv>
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
#include "sprout/store/store.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

// --- result tables --------------------------------------------------------------------------------------------

struct Cell {
  enum class Kind { null, integer, real, text, blob } kind = Kind::null;
  std::int64_t integer = 0;
  double real = 0;
  std::string text;  // text, or the raw bytes of a blob
};

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
};

// Steps `stmt` to the end and collects every row. `step` returns true while a row is available (and throws on
// an error).
template <class Step>
Table collect(sqlite3_stmt* stmt, Step&& step) {
  Table t;
  const int n = sqlite3_column_count(stmt);
  for (int c = 0; c < n; ++c) {
    const char* name = sqlite3_column_name(stmt, c);
    t.columns.emplace_back(name ? name : "");
  }
  while (step()) {
    std::vector<Cell> row(static_cast<std::size_t>(n));
    for (int c = 0; c < n; ++c) {
      Cell& cell = row[static_cast<std::size_t>(c)];
      switch (sqlite3_column_type(stmt, c)) {
        case SQLITE_INTEGER: cell.kind = Cell::Kind::integer; cell.integer = sqlite3_column_int64(stmt, c); break;
        case SQLITE_FLOAT: cell.kind = Cell::Kind::real; cell.real = sqlite3_column_double(stmt, c); break;
        case SQLITE_TEXT: {
          cell.kind = Cell::Kind::text;
          const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt, c));
          cell.text.assign(p ? p : "", static_cast<std::size_t>(sqlite3_column_bytes(stmt, c)));
          break;
        }
        case SQLITE_BLOB: {
          cell.kind = Cell::Kind::blob;
          const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt, c));
          cell.text.assign(p ? p : "", static_cast<std::size_t>(sqlite3_column_bytes(stmt, c)));
          break;
        }
        default: break;
      }
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

// Runs one of this file's statements (cached) with text parameters ?1, ?2, ... (nullopt binds NULL).
Table run(store::Store& store, const std::string& sql, const std::vector<std::optional<std::string>>& params = {}) {
  store::Query q = store.database().query(sql);
  for (std::size_t i = 0; i < params.size(); ++i) q->bind(static_cast<int>(i + 1), params[i]);
  return collect(q->handle(), [&] { return q->step(); });
}

std::string format_double(double v, bool shortest) {
  char buf[64];
  const auto r = shortest ? std::to_chars(buf, buf + sizeof buf, v)
                          : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  return std::string(buf, r.ptr);
}

std::string hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

// A cell as text: `human` for the aligned table (6 significant digits, NULL as "-", blobs by size, control
// characters made visible), otherwise exact (shortest round-trip doubles, NULL empty, blobs in hex).
std::string cell_text(const Cell& c, bool human) {
  switch (c.kind) {
    case Cell::Kind::null: return human ? "-" : "";
    case Cell::Kind::integer: return std::to_string(c.integer);
    case Cell::Kind::real: return format_double(c.real, !human);
    case Cell::Kind::blob: return human ? "<blob " + std::to_string(c.text.size()) + " B>" : hex(c.text);
    case Cell::Kind::text:
      if (!human) return c.text;
      {
        std::string out;
        for (char ch : c.text) {
          if (ch == '\n') out += "\\n";
          else if (ch == '\r') out += "\\r";
          else if (static_cast<unsigned char>(ch) < 0x20) out += ' ';
          else out += ch;
        }
        return out;
      }
  }
  return "";
}

// Display width in code points (UTF-8 continuation bytes do not count).
std::size_t width_of(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
  return n;
}

void print_text(const Table& t) {
  std::vector<std::vector<std::string>> cells;
  std::vector<std::size_t> width;
  for (const auto& c : t.columns) width.push_back(width_of(c));
  for (const auto& row : t.rows) {
    std::vector<std::string> line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      line.push_back(cell_text(row[c], true));
      width[c] = std::max(width[c], width_of(line.back()));
    }
    cells.push_back(std::move(line));
  }
  // Numeric columns (every non-NULL value a number) are right-aligned.
  std::vector<bool> numeric(t.columns.size(), true);
  for (const auto& row : t.rows)
    for (std::size_t c = 0; c < row.size(); ++c)
      if (row[c].kind == Cell::Kind::text || row[c].kind == Cell::Kind::blob) numeric[c] = false;
  std::string out;
  auto put = [&](const std::string& s, std::size_t c, bool right) {
    const std::size_t pad = width[c] - width_of(s);
    const bool last = c + 1 == width.size();
    if (right) out.append(pad, ' ');
    out += s;
    if (!right && !last) out.append(pad, ' ');
    out += last ? "\n" : "  ";
  };
  for (std::size_t c = 0; c < t.columns.size(); ++c) put(t.columns[c], c, numeric[c] && !t.rows.empty());
  for (std::size_t c = 0; c < t.columns.size(); ++c) put(std::string(width[c], '-'), c, false);
  for (const auto& line : cells)
    for (std::size_t c = 0; c < line.size(); ++c) put(line[c], c, numeric[c]);
  if (t.rows.empty()) out += "(no rows)\n";
  std::fwrite(out.data(), 1, out.size(), stdout);
}

// RFC 4180: a field with a comma, a double quote, CR or LF is quoted, its quotes doubled. Lines end with LF.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  out += '"';
  return out;
}

void print_csv(const Table& t) {
  std::string out;
  auto line = [&](const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i) out += ',';
      out += csv_field(fields[i]);
    }
    out += '\n';
  };
  line(t.columns);
  for (const auto& row : t.rows) {
    std::vector<std::string> fields;
    for (const auto& c : row) fields.push_back(cell_text(c, false));
    line(fields);
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
}

// An array of objects, one per line, keys in column order (a repeated column name gets a suffix _2, _3, ...).
void print_json(const Table& t) {
  std::vector<std::string> keys;
  std::map<std::string, int> seen;
  for (const auto& c : t.columns) {
    const int n = ++seen[c];
    keys.push_back(n == 1 ? c : c + "_" + std::to_string(n));
  }
  std::string out = "[";
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (std::size_t c = 0; c < keys.size(); ++c) {
      const Cell& cell = t.rows[r][c];
      switch (cell.kind) {
        case Cell::Kind::null: o[keys[c]] = nullptr; break;
        case Cell::Kind::integer: o[keys[c]] = cell.integer; break;
        case Cell::Kind::real: o[keys[c]] = cell.real; break;  // NaN and infinities become null
        case Cell::Kind::text: o[keys[c]] = cell.text; break;
        case Cell::Kind::blob: o[keys[c]] = hex(cell.text); break;
      }
    }
    out += r ? ",\n" : "\n";
    out += o.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  }
  out += t.rows.empty() ? "]\n" : "\n]\n";
  std::fwrite(out.data(), 1, out.size(), stdout);
}

// --- options, opening, checks ---------------------------------------------------------------------------------

struct QueryOptions {
  std::string db;
  bool csv = false, json = false, strict = false;
};

store::Store open_for_query(const std::string& path) {
  std::error_code ec;
  if (path.empty()) throw util::InputError("--db FILE is required");
  if (!fs::exists(path, ec))
    throw util::InputError("no such database file (--db)", {path, "", "", "an existing Sprout database"});
  if (!fs::is_regular_file(path, ec))
    throw util::InputError("not a regular file (--db)", {path, "", "", "a Sprout database file"});
  try {
    return store::Store::open_read_only(path);
  } catch (const store::SchemaError& e) {
    throw util::InputError(e.message(), e.context());
  } catch (const store::StoreError& e) {
    throw util::InputError("cannot open the database read-only: " + e.message(), {path, "", "", ""});
  }
}

void require_sweep(store::Store& store, const std::string& db, const std::string& sweep, const char* argument) {
  const Table t = run(store, "SELECT 1 FROM sweeps WHERE name = ?1", {sweep});
  if (t.rows.empty())
    throw util::InputError(std::string("unknown sweep (") + argument + ")",
                           {db, "", "\"" + sweep + "\"", "a sweep of the database: see `sprout query progress`"});
}

// The distinct values of the column named "configuration", if the table has one.
std::set<std::string> configurations_of(const Table& t) {
  std::set<std::string> out;
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    if (t.columns[c] == "configuration")
      for (const auto& row : t.rows)
        if (row[c].kind == Cell::Kind::text) out.insert(row[c].text);
  return out;
}

// Warns on stderr about every printed configuration whose results come from more than one build; with --strict
// that is an error (exit 1) and nothing is printed.
void check_builds(store::Store& store, const QueryOptions& o, const std::set<std::string>& configurations) {
  if (configurations.empty()) return;
  const Table mixed = run(store, "SELECT configuration, builds, build_ids FROM mixed_builds ORDER BY configuration");
  std::vector<std::string> hits;
  for (const auto& row : mixed.rows) {
    if (!configurations.count(row[0].text)) continue;
    hits.push_back(row[0].text);
    std::fprintf(stderr, "sprout: %s: configuration %s mixes results of %lld builds (%s)\n",
                 o.strict ? "error" : "warning", row[0].text.c_str(), static_cast<long long>(row[1].integer),
                 row[2].text.c_str());
  }
  if (!hits.empty() && o.strict)
    throw util::Error(std::to_string(hits.size()) + " configuration(s) mix results of different builds (--strict)",
                      {o.db, "", "", "one build per configuration: re-run the jobs of the other builds (retry) or "
                                     "drop --strict"});
  if (!hits.empty())
    std::fprintf(stderr, "sprout: warning: averaging over builds mixes results; --strict makes this an error\n");
}

int emit(store::Store& store, const QueryOptions& o, const Table& t, std::set<std::string> configurations = {}) {
  const auto more = configurations_of(t);
  configurations.insert(more.begin(), more.end());
  check_builds(store, o, configurations);
  if (o.json) print_json(t);
  else if (o.csv) print_csv(t);
  else print_text(t);
  std::fflush(stdout);
  return kExitOk;
}

// Resolves a full id or a unique prefix of one: `sql` yields the matching ids (at least two when ambiguous) with
// `params`; `given` is what the user typed, `what` names the thing and `argument` the option in errors.
std::string resolve_prefix(store::Store& store, const std::string& db, const std::string& sql,
                           const std::vector<std::optional<std::string>>& params, const std::string& given,
                           const char* what, const char* argument) {
  if (given.empty()) throw util::InputError(std::string("empty ") + what + " (" + argument + ")");
  const Table t = run(store, sql, params);
  if (t.rows.empty())
    throw util::InputError(std::string("unknown ") + what + " (" + argument + ")",
                           {db, "", "\"" + given + "\"", std::string("the id (or a unique prefix) of a ") + what});
  if (t.rows.size() > 1)
    throw util::InputError(std::string("ambiguous ") + what + " prefix (" + argument + ")",
                           {db, "", "\"" + given + "\"", "a longer prefix"});
  return t.rows[0][0].text;
}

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
  return emit(store, o, t);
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
      "sr.transfers, sr.wall_time_s, sr.build_id, sr.job_id, sr.configuration "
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
      "AVG(c.test_discounted_return) AS test_discounted_return, COUNT(c.test_return) AS tests "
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
  const Table t = collect(stmt.get(), [&] {
    const int rc = sqlite3_step(stmt.get());
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw bad(std::string("the query failed: ") + sqlite3_errmsg(db), "a statement that runs");
  });
  return emit(store, o, t);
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
      "configs", "per configuration of a sweep: block, label, seeds done and diverged, mean/min/max of the final "
                 "and best test returns over its seeds with a result");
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
}

}  // namespace sprout::cli
