#include "sprout/store/database.hpp"

#include <sqlite3.h>

#include <cassert>

namespace sprout::store {
namespace {

std::string message_of(sqlite3* db, std::string_view what) {
  std::string m(what);
  m += ": ";
  m += db ? sqlite3_errmsg(db) : "out of memory";
  if (db) m += " (" + std::to_string(sqlite3_extended_errcode(db)) + ")";
  return m;
}

std::string file_of(sqlite3* db) {
  const char* f = db ? sqlite3_db_filename(db, "main") : nullptr;
  return f && *f ? f : ":memory:";
}

}  // namespace

// --- Statement ------------------------------------------------------------------------------------------------

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  const char* tail = nullptr;
  if (sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &stmt_,
                         &tail) != SQLITE_OK) {
    throw StoreError(message_of(db, "cannot prepare \"" + std::string(sql) + "\""), {file_of(db), "", "", ""});
  }
  assert(stmt_ != nullptr && "empty SQL statement");
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::fail(const char* what) const {
  if ((sqlite3_extended_errcode(db_) & 0xff) == SQLITE_CONSTRAINT)
    throw ConstraintError(message_of(db_, std::string(what) + " \"" + sqlite3_sql(stmt_) + "\""),
                          {file_of(db_), "", "", ""});
  throw StoreError(message_of(db_, std::string(what) + " \"" + sqlite3_sql(stmt_) + "\""), {file_of(db_), "", "", ""});
}

void Statement::bind(int index, std::int64_t value) {
  if (sqlite3_bind_int64(stmt_, index, value) != SQLITE_OK) fail("cannot bind");
}
void Statement::bind(int index, double value) {
  if (sqlite3_bind_double(stmt_, index, value) != SQLITE_OK) fail("cannot bind");
}
void Statement::bind(int index, std::string_view text) {
  if (sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8) != SQLITE_OK)
    fail("cannot bind");
}
void Statement::bind(int index, std::nullopt_t) {
  if (sqlite3_bind_null(stmt_, index) != SQLITE_OK) fail("cannot bind");
}
void Statement::bind_blob(int index, const void* data, std::size_t bytes) {
  // A zero-length blob, not NULL, for an empty vector.
  const int rc = bytes == 0 ? sqlite3_bind_zeroblob(stmt_, index, 0)
                            : sqlite3_bind_blob64(stmt_, index, data, bytes, SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) fail("cannot bind");
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail("cannot run");
}

void Statement::run() {
  if (step()) fail("unexpected row from");
}

void Statement::reset() noexcept {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

void Statement::rewind() noexcept { sqlite3_reset(stmt_); }

bool Statement::is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
std::int64_t Statement::column_int(int column) const { return sqlite3_column_int64(stmt_, column); }
double Statement::column_double(int column) const { return sqlite3_column_double(stmt_, column); }
std::string Statement::column_text(int column) const {
  const auto* p = sqlite3_column_text(stmt_, column);
  return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, column)) : std::string();
}
std::optional<std::string> Statement::column_optional_text(int column) const {
  if (is_null(column)) return std::nullopt;
  return column_text(column);
}
std::vector<unsigned char> Statement::column_blob(int column) const {
  const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(stmt_, column));
  const int n = sqlite3_column_bytes(stmt_, column);
  return p ? std::vector<unsigned char>(p, p + n) : std::vector<unsigned char>();
}

// --- Database -------------------------------------------------------------------------------------------------

Database::Database(const std::string& path, int flags, int busy_timeout_ms, const std::string& name)
    : path_(name.empty() ? path : name) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = message_of(db_, "cannot open the database");
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw StoreError(m, {path_, "", "", ""});
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, busy_timeout_ms);
}

Database::~Database() {
  cache_.clear();  // finalize every statement before closing
  sqlite3_close_v2(db_);
}

Query Database::query(std::string_view sql) {
  auto it = cache_.find(std::string(sql));
  if (it == cache_.end()) {
    auto stmt = std::make_unique<Statement>(db_, sql);
    it = cache_.emplace(std::string(sql), std::move(stmt)).first;
  }
  return Query(*it->second);
}

void Database::exec(std::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  if (sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    std::string m = "cannot run SQL: ";
    m += error ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    throw StoreError(m, {path_, "", "", ""});
  }
}

std::int64_t Database::pragma_int(std::string_view sql) {
  Statement s(db_, sql);
  if (!s.step()) fail("no value from " + std::string(sql));
  return s.column_int(0);
}

std::int64_t Database::changes() const noexcept { return sqlite3_changes64(db_); }
bool Database::in_transaction() const noexcept { return sqlite3_get_autocommit(db_) == 0; }

void Database::fail(std::string_view what) const { throw StoreError(message_of(db_, what), {path_, "", "", ""}); }

// --- Transaction ----------------------------------------------------------------------------------------------

Transaction::Transaction(Database& db, Mode mode) : db_(db), nested_(db.in_transaction()) {
  if (nested_) db_.query("SAVEPOINT sprout_nested")->run();
  else db_.query(mode == Mode::immediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED")->run();
}

Transaction::~Transaction() {
  if (done_) return;
  // Rolls back when still open (a failed COMMIT or a statement error may already have ended it).
  if (!db_.in_transaction()) return;
  if (nested_) sqlite3_exec(db_.handle(), "ROLLBACK TO sprout_nested; RELEASE sprout_nested", nullptr, nullptr, nullptr);
  else sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  db_.query(nested_ ? "RELEASE sprout_nested" : "COMMIT")->run();
  done_ = true;
}

}  // namespace sprout::store
