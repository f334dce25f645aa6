#pragma once
// What the `sprout query` subcommands share (query_common.cpp): result tables printed as an aligned table, CSV or
// JSON; opening a database read-only with errors that name it; the sweep check; and the mixed-builds check.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "sprout/store/store.hpp"

struct sqlite3_stmt;

namespace sprout::cli {

struct Cell {
  enum class Kind { null, integer, real, text, blob } kind = Kind::null;
  std::int64_t integer = 0;
  double real = 0;
  std::string text;  // text, or the raw bytes of a blob
};

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
  // The aligned text table's columns without --columns, chosen to fit kTextWidth on the committed databases
  // (docs/results); empty: all. CSV and JSON always give every column.
  std::vector<std::string> defaults = {};
};

// The width the default text tables fit in: a long label (then other text) is shortened to fit, with an ellipsis.
inline constexpr std::size_t kTextWidth = 120;

// A typed value as a cell (nullopt: NULL), for the tables built from the store's typed rows.
Cell cell(std::int64_t v);
Cell cell(double v);
Cell cell(const std::string& v);
Cell cell(const std::optional<std::int64_t>& v);
Cell cell(const std::optional<double>& v);
Cell cell(const std::optional<std::string>& v);
std::vector<std::string> column_names(sqlite3_stmt* stmt);
std::vector<Cell> read_row(sqlite3_stmt* stmt);  // the row `stmt` is on

struct QueryOptions {
  std::string db;
  bool csv = false, json = false, strict = false;
  std::vector<std::string> columns;  // --columns: these of a table, in this order (empty: its defaults; "all")
};

// Prints a table row by row as chosen (aligned text, CSV or JSON), so that a large result is never held whole:
// CSV and JSON rows go out at once; the aligned table takes its widths and alignment from its first kAlignRows
// rows (a wider cell later shifts only its own line).
class RowPrinter {
 public:
  static constexpr std::size_t kAlignRows = 1000;
  // With `fit`, the text table is made to fit kTextWidth: labels show their axes' last names, and the widest text
  // columns (label first; never an id) are cut with an ellipsis.
  RowPrinter(const QueryOptions& o, std::vector<std::string> columns, bool fit = false);
  void add(std::vector<Cell> row);
  void finish();  // the buffered rows, then "(no rows)" or the closing bracket

 private:
  enum class Format { text, csv, json };
  void write_csv(const std::vector<std::string>& fields);
  void write_json(const std::vector<Cell>& row);
  void align();
  void write_text_line(std::vector<Cell> row);
  void fit_labels(std::vector<Cell>& row) const;
  void write_text_cells(const std::vector<std::string>& cells, const std::vector<bool>& right);

  Format format_;
  std::vector<std::string> columns_, keys_;
  std::vector<std::vector<Cell>> buffered_;
  std::vector<std::size_t> width_;
  std::vector<bool> numeric_;
  bool aligned_ = false, fit_ = false;
  std::size_t rows_ = 0;
};

// Opens the database read-only; InputError naming the file when it is missing or not a Sprout database.
store::Store open_for_query(const std::string& path);
// InputError unless the database has the sweep; `argument` names the option in the message.
void require_sweep(store::Store& store, const std::string& db, const std::string& sweep, const char* argument);
// The sweep --sweep names (InputError if the database has none of that name), or the database's only sweep when
// --sweep was left out (InputError listing them when it has several).
std::string sweep_or_only(store::Store& store, const std::string& db, const std::string& sweep);
// Warns on stderr about printed configurations that mix builds; with --strict that is an error (exit 1).
void check_builds(store::Store& store, const QueryOptions& o, const std::set<std::string>& configurations);
// Checks builds (the table's "configuration" column and `configurations`), then prints the table as chosen.
int emit(store::Store& store, const QueryOptions& o, const Table& t, std::set<std::string> configurations = {});
// Resolves a full id or a unique prefix of one: `matches` are the ids with that prefix (at least two when
// ambiguous); `given` is what the user typed, `what` names the thing and `argument` the option in errors.
std::string resolve_prefix(const std::string& db, const std::vector<std::string>& matches, const std::string& given,
                           const char* what, const char* argument);

// `sprout query best` (query_best.cpp): rankings of a sweep's configurations, and --emit-spec.
void add_query_best(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options);
// `query shocks` (query_shocks.cpp).
void add_query_shocks(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options);
// `query compare` (query_compare.cpp): the claims table.
void add_query_compare(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options);
// `query search` (query_search.cpp).
void add_query_search(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options);

}  // namespace sprout::cli
