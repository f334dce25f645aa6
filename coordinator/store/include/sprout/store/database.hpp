#pragma once
// RAII over the SQLite C API: a connection (Database) with a cache of prepared statements, a statement in use
// (Query: bound, stepped, then reset when it goes out of scope) and a transaction that rolls back unless
// committed. Nothing here is thread-safe: one Database per thread.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sprout/util/error.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace sprout::store {

// A failed SQLite call: the message names the operation, SQLite's message and the database file.
class StoreError : public util::Error {
 public:
  using util::Error::Error;
};

// A statement refused by a constraint (UNIQUE, NOT NULL, a foreign key): the data was wrong, not the database.
class ConstraintError : public StoreError {
 public:
  using StoreError::StoreError;
};

// A file that is not a Sprout database, or one of an unknown version; context().value is the actual
// application_id or version and context().expected the expected one.
class SchemaError : public StoreError {
 public:
  using StoreError::StoreError;
};

// One prepared statement (owned by a Database's cache). Column and bind indexes as in SQLite: bind from 1,
// columns from 0.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);  // throws StoreError when the SQL does not compile
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int index, std::int64_t value);
  void bind(int index, int value) { bind(index, static_cast<std::int64_t>(value)); }
  void bind(int index, double value);
  void bind(int index, std::string_view text);  // copied by SQLite (SQLITE_TRANSIENT)
  void bind(int index, const char* text) { bind(index, std::string_view(text)); }
  void bind(int index, std::nullopt_t);
  void bind_blob(int index, const void* data, std::size_t bytes);  // copied by SQLite
  template <class T>
  void bind(int index, const std::optional<T>& value) {
    if (value) bind(index, *value); else bind(index, std::nullopt);
  }

  // Steps once: true when a row is available, false when done. Throws StoreError on any other result.
  bool step();
  // Steps to the end; throws StoreError when the statement yields a row (use step() for queries).
  void run();
  void reset() noexcept;   // resets and clears the bindings
  void rewind() noexcept;  // resets, keeping the bindings (batched inserts)

  bool is_null(int column) const;
  std::int64_t column_int(int column) const;
  double column_double(int column) const;
  std::string column_text(int column) const;  // "" for NULL
  std::optional<std::string> column_optional_text(int column) const;
  std::vector<unsigned char> column_blob(int column) const;

  sqlite3_stmt* handle() const noexcept { return stmt_; }

 private:
  [[noreturn]] void fail(const char* what) const;
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// A cached statement in use: resets it (and clears its bindings) when destroyed, so that the next user finds it
// clean. Forwarding methods as Statement's.
class Query {
 public:
  explicit Query(Statement& s) : s_(&s) {}
  ~Query() { s_->reset(); }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  Statement* operator->() const { return s_; }
  Statement& operator*() const { return *s_; }

 private:
  Statement* s_;
};

// One SQLite connection with a statement cache. Opens with extended result codes and URI file names, in
// multi-thread mode (no mutex per call: a connection is used by one thread at a time).
class Database {
 public:
  // `flags` are sqlite3_open_v2 flags (SQLITE_OPEN_URI is added); `path` may be a file: URI, and `name` (the
  // path when empty) names the file in errors. Throws StoreError when the file cannot be opened. Sets the busy
  // timeout.
  Database(const std::string& path, int flags, int busy_timeout_ms, const std::string& name = "");
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // The cached prepared statement for `sql` (compiled on first use), wrapped so that it is reset after use.
  // Throws StoreError when the SQL does not compile.
  [[nodiscard]] Query query(std::string_view sql);
  // Runs one or more statements without caching (schema, pragmas). Throws StoreError.
  void exec(std::string_view sql);
  // The single integer a statement such as "PRAGMA user_version" yields. Throws StoreError.
  std::int64_t pragma_int(std::string_view sql);
  // Rows changed by the last statement (sqlite3_changes64).
  std::int64_t changes() const noexcept;
  bool in_transaction() const noexcept;

  const std::string& path() const noexcept { return path_; }  // the name given at open
  sqlite3* handle() const noexcept { return db_; }
  // Throws StoreError naming `what`, SQLite's current message and the file.
  [[noreturn]] void fail(std::string_view what) const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  std::unordered_map<std::string, std::unique_ptr<Statement>> cache_;
};

// A transaction that rolls back unless committed. Immediate mode takes the write lock at BEGIN, so that a writer
// never fails with SQLITE_BUSY halfway through (it waits up to the busy timeout at BEGIN instead).
// Opened while the connection is already in a transaction, it is a savepoint of that transaction instead: its
// commit only releases the savepoint (durable when the outer transaction commits), its rollback undoes only its
// own changes. The coordinator groups the store operations of a burst of messages this way into one commit.
class Transaction {
 public:
  enum class Mode { deferred, immediate };
  explicit Transaction(Database& db, Mode mode = Mode::immediate);  // throws StoreError
  ~Transaction();  // rolls back when not committed; never throws
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();  // throws StoreError (the transaction is then rolled back by the destructor)

 private:
  Database& db_;
  bool nested_ = false;  // a savepoint inside an outer transaction
  bool done_ = false;
};

}  // namespace sprout::store
