#pragma once
// The schema embedded from schema/*.sql at build time, and the checks and migrations done on open.
#include <cstdint>
#include <string>
#include <vector>

namespace sprout::store {

class Database;

// "SPRT": stamped in every Sprout database header (PRAGMA application_id).
inline constexpr std::int32_t kApplicationId = 0x53505254;

// One schema file: applying it moves the database from version - 1 to version.
struct Migration {
  int version;       // the file's number: 001_initial.sql is version 1
  const char* name;  // the file name, e.g. "001_initial.sql"
  const char* sql;   // its text
};

// Every migration, in version order (generated from schema/*.sql). Thread-safe.
const std::vector<Migration>& migrations();

// The version this binary writes: the last migration's.
int schema_version();

// Checks application_id and user_version of an open read-write database, then applies the missing migrations,
// each in its own transaction that also stamps application_id and user_version. An empty file is version 0.
// `up_to` stops at that version (tests build older files with it); -1 means schema_version().
// Throws SchemaError (expected and actual in the context) for another application_id, a non-empty file without
// one, or a newer version than this binary knows; StoreError when a migration fails (that migration is rolled
// back, the ones before it stay).
void migrate(Database& db, int up_to = -1);

// The schema version of the Sprout database file at `path`, older ones included, read without changing it.
// Throws SchemaError for a file that is not a Sprout database or is newer than this binary; StoreError when it
// cannot be opened.
std::int64_t file_schema_version(const std::string& path);

// Checks a database opened read-only (or attached as `schema`, named `file` in errors): the Sprout
// application_id and exactly schema_version() (an older file must be opened read-write once to migrate).
// Throws SchemaError.
void check_version(Database& db, const std::string& schema = "main", const std::string& file = "");

}  // namespace sprout::store
