// The shared parts of `sprout query` (query_common.hpp).
#include "query_common.hpp"

#include <sqlite3.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace fs = std::filesystem;
// --- result tables --------------------------------------------------------------------------------------------

Table collect(sqlite3_stmt* stmt, const std::function<bool()>& step) {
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

Table run(store::Store& store, const std::string& sql, const std::vector<std::optional<std::string>>& params) {
  store::Query q = store.database().query(sql);
  for (std::size_t i = 0; i < params.size(); ++i) q->bind(static_cast<int>(i + 1), params[i]);
  return collect(q->handle(), [&] { return q->step(); });
}

namespace {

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

}  // namespace

// --- options, opening, checks ---------------------------------------------------------------------------------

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

int emit(store::Store& store, const QueryOptions& o, const Table& t, std::set<std::string> configurations) {
  const auto more = configurations_of(t);
  configurations.insert(more.begin(), more.end());
  check_builds(store, o, configurations);
  if (o.json) print_json(t);
  else if (o.csv) print_csv(t);
  else print_text(t);
  std::fflush(stdout);
  return kExitOk;
}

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

}  // namespace sprout::cli
