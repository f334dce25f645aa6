#include "sprout/store/schema.hpp"

#include <sqlite3.h>

#include <cstdio>
#include <string>

#include "sprout/store/database.hpp"
#include "store_internal.hpp"

namespace sprout::store {
namespace {

std::string hex32(std::int64_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(static_cast<std::uint32_t>(v)));
  return buf;
}

struct Stamp {
  std::int64_t application_id;
  std::int64_t version;
};

Stamp read_stamp(Database& db, const std::string& schema = "main") {
  return {db.pragma_int("PRAGMA " + schema + ".application_id"), db.pragma_int("PRAGMA " + schema + ".user_version")};
}

// Throws unless `s` is a Sprout stamp of a known version, or the stamp of an empty file.
void check_stamp(Database& db, const Stamp& s, const std::string& file, const std::string& schema) {
  if (s.application_id == kApplicationId) {
    if (s.version > schema_version())
      throw SchemaError("the database was written by a newer Sprout: schema version too new",
                        {file, "user_version", std::to_string(s.version),
                         "a version <= " + std::to_string(schema_version())});
    return;
  }
  if (s.application_id == 0 && s.version == 0) {
    const auto objects = db.pragma_int("SELECT COUNT(*) FROM " + schema + ".sqlite_master");
    if (objects == 0) return;  // an empty file: version 0
  }
  throw SchemaError("not a Sprout database",
                    {file, "application_id", hex32(s.application_id), hex32(kApplicationId) + " (\"SPRT\")"});
}

}  // namespace

int schema_version() { return migrations().back().version; }

std::int64_t file_schema_version(const std::string& path) {
  Database db(detail::file_uri(path, true), SQLITE_OPEN_READONLY, 10000, path);
  const Stamp s = read_stamp(db);
  check_stamp(db, s, path, "main");
  return s.version;
}

void migrate(Database& db, int up_to) {
  const int target = up_to < 0 ? schema_version() : up_to;
  check_stamp(db, read_stamp(db), db.path(), "main");
  for (const Migration& m : migrations()) {
    if (m.version > target) break;
    Transaction tx(db, Transaction::Mode::immediate);
    // Read again under the write lock: another process may have migrated meanwhile.
    const Stamp now = read_stamp(db);
    check_stamp(db, now, db.path(), "main");
    if (now.version >= m.version) continue;  // the destructor ends the empty transaction
    if (now.version != m.version - 1)
      throw SchemaError("schema migrations out of order", {db.path(), "user_version", std::to_string(now.version),
                                                           std::to_string(m.version - 1)});
    try {
      db.exec(m.sql);
    } catch (const StoreError& e) {
      throw StoreError(std::string("schema migration ") + m.name + " failed: " + e.message(), e.context());
    }
    db.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
    db.exec("PRAGMA user_version = " + std::to_string(m.version));
    tx.commit();
  }
}

void check_version(Database& db, const std::string& schema, const std::string& file) {
  const std::string name = file.empty() ? db.path() : file;
  const Stamp s = read_stamp(db, schema);
  if (s.application_id != kApplicationId) check_stamp(db, s, name, schema);  // throws unless empty
  if (s.version != schema_version())
    throw SchemaError(s.version == 0                 ? "not a Sprout database (empty file)"
                      : s.version > schema_version() ? "the database was written by a newer Sprout"
                                                     : "the database needs a migration: run `sprout db --db FILE migrate` (or open it read-write once)",
                      {name, "user_version", std::to_string(s.version), std::to_string(schema_version())});
}

}  // namespace sprout::store
