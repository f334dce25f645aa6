// The shared parts of `sprout query` (query_common.hpp).
#include "query_common.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "sprout/report/figure.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace fs = std::filesystem;
// --- result tables --------------------------------------------------------------------------------------------

std::vector<std::string> column_names(sqlite3_stmt* stmt) {
  std::vector<std::string> names;
  for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
    const char* name = sqlite3_column_name(stmt, c);
    names.emplace_back(name ? name : "");
  }
  return names;
}

std::vector<Cell> read_row(sqlite3_stmt* stmt) {
  std::vector<Cell> row(static_cast<std::size_t>(sqlite3_column_count(stmt)));
  for (int c = 0; c < static_cast<int>(row.size()); ++c) {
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
  return row;
}

Cell cell(std::int64_t v) { return {Cell::Kind::integer, v, 0, ""}; }
Cell cell(double v) { return {Cell::Kind::real, 0, v, ""}; }
Cell cell(const std::string& v) { return {Cell::Kind::text, 0, 0, v}; }
Cell cell(const std::optional<std::int64_t>& v) { return v ? cell(*v) : Cell{}; }
Cell cell(const std::optional<double>& v) { return v ? cell(*v) : Cell{}; }
Cell cell(const std::optional<std::string>& v) { return v ? cell(*v) : Cell{}; }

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

void write_out(const std::string& text) { std::fwrite(text.data(), 1, text.size(), stdout); }

// A label with each axis named by its last part: "algorithm.params.noise_sigma=0.2 plan=[]" becomes
// "noise_sigma=0.2 plan=[]".
std::string short_label(const std::string& label) {
  std::string out;
  for (const auto& [key, value] : report::axis_values(label))
    out += (out.empty() ? "" : " ") + (key.empty() ? value : report::short_key(key) + "=" + value);
  return out;
}

// `text` cut to `width` code points, its end an ellipsis.
std::string cut(const std::string& text, std::size_t width) {
  if (width_of(text) <= width) return text;
  std::string out;
  std::size_t n = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    if ((ch & 0xC0) != 0x80 && ++n > width - 1) break;
    out += text[i];
  }
  return out + "\u2026";
}

// Columns a fitted table never cuts: ids are there to be copied.
bool is_id_column(const std::string& name) {
  return name == "configuration" || name == "job_id" || name == "build_id";
}

}  // namespace

RowPrinter::RowPrinter(const QueryOptions& o, std::vector<std::string> columns, bool fit)
    : format_(o.json ? Format::json : o.csv ? Format::csv : Format::text), columns_(std::move(columns)), fit_(fit) {
  if (format_ == Format::csv) write_csv(columns_);
  if (format_ == Format::json) {
    std::map<std::string, int> seen;  // a repeated column name gets a suffix _2, _3, ...
    for (const auto& c : columns_) {
      const int n = ++seen[c];
      keys_.push_back(n == 1 ? c : c + "_" + std::to_string(n));
    }
    write_out("[");
  }
}

void RowPrinter::add(std::vector<Cell> row) {
  ++rows_;
  if (format_ == Format::csv) {
    std::vector<std::string> fields;
    for (const auto& c : row) fields.push_back(cell_text(c, false));
    write_csv(fields);
  } else if (format_ == Format::json) {
    write_json(row);
  } else if (aligned_) {
    write_text_line(row);
  } else {
    buffered_.push_back(std::move(row));
    if (buffered_.size() == kAlignRows) align();
  }
}

void RowPrinter::finish() {
  if (format_ == Format::json) write_out(rows_ == 0 ? "]\n" : "\n]\n");
  if (format_ == Format::text) {
    if (!aligned_) align();
    if (rows_ == 0) write_out("(no rows)\n");
  }
  std::fflush(stdout);
}

void RowPrinter::write_csv(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out += ',';
    out += csv_field(fields[i]);
  }
  write_out(out + '\n');
}

// One object per line, keys in column order.
void RowPrinter::write_json(const std::vector<Cell>& row) {
  nlohmann::ordered_json o = nlohmann::ordered_json::object();
  for (std::size_t c = 0; c < keys_.size(); ++c) {
    const Cell& cell = row[c];
    switch (cell.kind) {
      case Cell::Kind::null: o[keys_[c]] = nullptr; break;
      case Cell::Kind::integer: o[keys_[c]] = cell.integer; break;
      case Cell::Kind::real: o[keys_[c]] = cell.real; break;  // NaN and infinities become null
      case Cell::Kind::text: o[keys_[c]] = cell.text; break;
      case Cell::Kind::blob: o[keys_[c]] = hex(cell.text); break;
    }
  }
  write_out((rows_ > 1 ? ",\n" : "\n") + o.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
}

// Widths and alignment from the buffered rows (numeric columns: every non-NULL value a number, right-aligned),
// then the header and those rows.
void RowPrinter::align() {
  aligned_ = true;
  for (const auto& c : columns_) width_.push_back(width_of(c));
  numeric_.assign(columns_.size(), true);
  if (fit_)
    for (auto& row : buffered_) fit_labels(row);
  for (const auto& row : buffered_)
    for (std::size_t c = 0; c < row.size(); ++c) {
      width_[c] = std::max(width_[c], width_of(cell_text(row[c], true)));
      if (row[c].kind == Cell::Kind::text || row[c].kind == Cell::Kind::blob) numeric_[c] = false;
    }
  if (fit_) {
    // The label gives way first, down to kLabelKept; then the widest text column, a character at a time (ids never,
    // none below its header or 8).
    constexpr std::size_t kLabelKept = 24;
    std::size_t total = 2 * (width_.size() - 1);
    for (const auto w : width_) total += w;
    const auto floor_of = [&](std::size_t c) { return std::max<std::size_t>(width_of(columns_[c]), 8); };
    const auto cuttable = [&](std::size_t c) {
      return !numeric_[c] && !is_id_column(columns_[c]) && width_[c] > floor_of(c);
    };
    for (std::size_t c = 0; c < columns_.size() && total > kTextWidth; ++c)
      if (columns_[c] == "label" && cuttable(c)) {
        const std::size_t to = std::max({floor_of(c), kLabelKept, width_[c] - std::min(width_[c], total - kTextWidth)});
        if (to < width_[c]) total -= width_[c] - to, width_[c] = to;
      }
    while (total > kTextWidth) {
      std::size_t widest = columns_.size();
      for (std::size_t c = 0; c < columns_.size(); ++c)
        if (cuttable(c) && (widest == columns_.size() || width_[c] > width_[widest] ||
                            (width_[c] == width_[widest] && columns_[c] == "label")))
          widest = c;
      if (widest == columns_.size()) break;  // nothing left to cut
      --width_[widest];
      --total;
    }
  }
  std::vector<std::string> dashes;
  for (const auto w : width_) dashes.emplace_back(w, '-');
  std::vector<bool> header_right = numeric_;
  if (buffered_.empty()) header_right.assign(columns_.size(), false);
  write_text_cells(columns_, header_right);
  write_text_cells(dashes, std::vector<bool>(columns_.size(), false));
  for (const auto& row : buffered_) write_text_line(row);
  buffered_.clear();
}

void RowPrinter::fit_labels(std::vector<Cell>& row) const {
  for (std::size_t c = 0; c < row.size(); ++c)
    if (columns_[c] == "label" && row[c].kind == Cell::Kind::text) row[c].text = short_label(row[c].text);
}

void RowPrinter::write_text_line(std::vector<Cell> row) {
  if (fit_ && aligned_ && buffered_.empty()) fit_labels(row);  // a row after the buffered ones
  std::vector<std::string> cells;
  for (std::size_t c = 0; c < row.size(); ++c) {
    cells.push_back(cell_text(row[c], true));
    if (fit_ && !numeric_[c]) cells.back() = cut(cells.back(), width_[c]);
  }
  write_text_cells(cells, numeric_);
}

void RowPrinter::write_text_cells(const std::vector<std::string>& cells, const std::vector<bool>& right) {
  std::string out;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::size_t w = width_of(cells[c]), pad = width_[c] > w ? width_[c] - w : 0;
    const bool last = c + 1 == cells.size();
    if (right[c]) out.append(pad, ' ');
    out += cells[c];
    if (!right[c] && !last) out.append(pad, ' ');
    out += last ? "\n" : "  ";
  }
  write_out(out);
}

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
  if (!store::has_sweep(store, sweep))
    throw util::InputError(std::string("unknown sweep (") + argument + ")",
                           {db, "", "\"" + sweep + "\"", "a sweep of the database: see `sprout query progress`"});
}

std::string sweep_or_only(store::Store& store, const std::string& db, const std::string& sweep) {
  if (!sweep.empty()) {
    require_sweep(store, db, sweep, "--sweep");
    return sweep;
  }
  const std::vector<std::string> names = store::sweep_names(store);
  if (names.size() == 1) return names.front();
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw util::InputError("--sweep is needed: the database has " + std::to_string(names.size()) + " sweeps",
                         {db, "--sweep", "", names.empty() ? "a database with a sweep" : "one of " + list});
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
  std::vector<std::string> hits;
  for (const store::MixedBuild& mixed : store::mixed_builds(store)) {
    if (!configurations.count(mixed.configuration)) continue;
    hits.push_back(mixed.configuration);
    std::fprintf(stderr, "sprout: %s: configuration %s mixes results of %lld builds (%s)\n",
                 o.strict ? "error" : "warning", mixed.configuration.c_str(), static_cast<long long>(mixed.builds),
                 mixed.build_ids.c_str());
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
  const bool text = !o.csv && !o.json;
  const bool all = o.columns == std::vector<std::string>{"all"};
  const bool defaults = o.columns.empty() && text && !t.defaults.empty();
  if (all || (o.columns.empty() && !defaults)) {
    RowPrinter printer(o, t.columns);
    for (const auto& row : t.rows) printer.add(row);
    printer.finish();
    return kExitOk;
  }
  const std::vector<std::string>& wanted = defaults ? t.defaults : o.columns;
  std::vector<std::size_t> picked;
  for (const std::string& name : wanted) {
    const auto it = std::find(t.columns.begin(), t.columns.end(), name);
    if (it == t.columns.end()) {
      std::string known;
      for (const auto& c : t.columns) known += (known.empty() ? "" : ", ") + c;
      throw util::InputError("unknown column (--columns)",
                             {o.db, "--columns", "\"" + name + "\"", "all, or one of " + known});
    }
    picked.push_back(static_cast<std::size_t>(it - t.columns.begin()));
  }
  std::vector<std::string> names;
  for (std::size_t c : picked) names.push_back(t.columns[c]);
  RowPrinter printer(o, names, /*fit=*/defaults);
  for (const auto& row : t.rows) {
    std::vector<Cell> cells;
    for (std::size_t c : picked) cells.push_back(row[c]);
    printer.add(std::move(cells));
  }
  printer.finish();
  if (defaults) {  // on stderr: the table stays the only output
    std::string hidden;
    for (const auto& c : t.columns)
      if (std::find(names.begin(), names.end(), c) == names.end()) hidden += (hidden.empty() ? "" : ",") + c;
    if (!hidden.empty())
      std::fprintf(stderr, "sprout: not shown: %s (--columns all for every column, --columns A,B for these)\n",
                   hidden.c_str());
  }
  return kExitOk;
}

std::string resolve_prefix(const std::string& db, const std::vector<std::string>& matches, const std::string& given,
                           const char* what, const char* argument) {
  if (given.empty()) throw util::InputError(std::string("empty ") + what + " (" + argument + ")");
  if (matches.empty())
    throw util::InputError(std::string("unknown ") + what + " (" + argument + ")",
                           {db, "", "\"" + given + "\"", std::string("the id (or a unique prefix) of a ") + what});
  if (matches.size() > 1)
    throw util::InputError(std::string("ambiguous ") + what + " prefix (" + argument + ")",
                           {db, "", "\"" + given + "\"", "a longer prefix"});
  return matches[0];
}

}  // namespace sprout::cli
