// `sprout db snapshot|merge|migrate|prune-checkpoints|info`: database files. snapshot writes a consistent copy (the online backup API, from a
// read-only connection: it works while a coordinator writes); merge copies what one database lacks from another by
// job id and sweep name; info prints the schema stamp and row counts.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "sprout/store/schema.hpp"
#include "sprout/store/store.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

// The existing database file named by `argument`; throws InputError (exit 2) when it is missing.
void require_file(const std::string& path, const char* argument) {
  std::error_code ec;
  if (path.empty()) throw util::InputError(std::string(argument) + " is required");
  if (!fs::exists(path, ec))
    throw util::InputError(std::string("no such database file (") + argument + ")",
                           {path, "", "", "an existing Sprout database"});
  if (!fs::is_regular_file(path, ec))
    throw util::InputError(std::string("not a regular file (") + argument + ")", {path, "", "", "a database file"});
}

// Foreign or newer files are bad input, not a failure of the program.
template <class F>
auto schema_as_input(F&& f) {
  try {
    return f();
  } catch (const store::SchemaError& e) {
    throw util::InputError(e.message(), e.context());
  }
}

std::uintmax_t size_or_zero(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

void remove_sidecars(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"-wal", "-shm", "-journal"}) fs::remove(path + suffix, ec);
}

// A file removed with its sidecars when the scope ends, however it ends (nothing when path is empty).
struct RemovedAtExit {
  std::string path;
  ~RemovedAtExit() {
    if (path.empty()) return;
    std::error_code ec;
    fs::remove(path, ec);
    remove_sidecars(path);
  }
};

int db_snapshot(const std::string& db, const std::string& out, bool force) {
  require_file(db, "--db");
  std::error_code ec;
  const bool exists = fs::exists(out, ec);
  if (exists && fs::equivalent(out, db, ec))
    throw util::InputError("cannot snapshot a database onto itself (OUT)", {out, "", "", "another file"});
  if (exists && !force)
    throw util::InputError("the output file exists (OUT): use --force to overwrite it", {out, "", "", "a new file"});
  if (exists && fs::is_directory(out, ec)) throw util::InputError("the output is a directory (OUT)", {out, "", "", "a file"});
  const fs::path target = fs::absolute(out, ec);
  if (!fs::is_directory(target.parent_path(), ec))
    throw util::InputError("no such directory for the output file (OUT)", {out, "", "", "an existing directory"});
  auto store = schema_as_input([&] { return store::Store::open_read_only(db); });
  // Written next to OUT under a temporary name, then renamed: OUT is either the old file or the whole copy, and
  // a stale OUT-wal of the old file can never be replayed onto the new one.
  const std::string tmp = (target.parent_path() / ("." + target.filename().string() + ".tmp-" +
                                                   std::to_string(::getpid()))).string();
  try {
    store.snapshot(tmp);
    remove_sidecars(tmp);
    if (exists) remove_sidecars(out);
    fs::rename(tmp, out);
  } catch (...) {
    fs::remove(tmp, ec);
    remove_sidecars(tmp);
    throw;
  }
  std::printf("snapshot of %s written to %s (%ju bytes)\n", db.c_str(), out.c_str(),
              static_cast<std::uintmax_t>(size_or_zero(out)));
  return kExitOk;
}

int db_merge(const std::string& into, const std::string& from, bool json) {
  require_file(from, "FROM");
  std::error_code ec;
  if (fs::exists(into, ec) && fs::equivalent(into, from, ec))
    throw util::InputError("cannot merge a database into itself (FROM)", {from, "", "", "another database than --db"});
  if (into.empty()) throw util::InputError("--db INTO is required");
  if (!fs::is_directory(fs::absolute(into, ec).parent_path(), ec))
    throw util::InputError("no such directory for the database (--db)", {into, "", "", "an existing directory"});
  auto store = schema_as_input([&] { return store::Store::open(into); });
  // An older FROM is merged from a migrated copy beside INTO, removed however the merge ends: FROM is only read.
  const std::int64_t from_version = schema_as_input([&] { return store::file_schema_version(from); });
  RemovedAtExit copy;
  if (from_version < store::schema_version()) {
    copy.path = (fs::absolute(into, ec).parent_path() /
                 ("." + fs::path(from).filename().string() + ".migrated-" + std::to_string(::getpid())))
                    .string();
    store::Store::copy_file(from, copy.path);
    (void)schema_as_input([&] { return store::Store::open(copy.path); });  // migrates it
    std::fprintf(stderr, "sprout: %s has schema version %lld: merged from a copy migrated to version %d\n",
                 from.c_str(), static_cast<long long>(from_version), store::schema_version());
  }
  const std::string& source = copy.path.empty() ? from : copy.path;
  const auto r = schema_as_input([&] { return store.merge(source, util::unix_now()); });
  if (json) {
    std::printf("%s\n", nlohmann::ordered_json{{"into", into}, {"from", from}, {"sweeps", r.sweeps}, {"jobs", r.jobs},
                                               {"memberships", r.memberships}, {"results", r.results},
                                               {"curve_rows", r.curve_rows}, {"kept_ours", r.kept_ours}}
                            .dump()
                            .c_str());
  } else {
    std::printf("merged %s into %s\n", from.c_str(), into.c_str());
    std::printf("  sweeps       %lld\n  jobs         %lld\n  memberships  %lld\n  results      %lld\n"
                "  curve rows   %lld\n  kept ours    %lld   (jobs with a result in both: this database's kept)\n",
                static_cast<long long>(r.sweeps), static_cast<long long>(r.jobs), static_cast<long long>(r.memberships),
                static_cast<long long>(r.results), static_cast<long long>(r.curve_rows),
                static_cast<long long>(r.kept_ours));
  }
  return kExitOk;
}

// An older database's stamp: what `db info` can say of it without migrating it.
int db_info_older(const std::string& db, std::int64_t version, bool json) {
  const nlohmann::ordered_json info{{"file", db},
                                    {"schema_version", version},
                                    {"current_schema_version", store::schema_version()},
                                    {"needs_migration", true},
                                    {"file_bytes", size_or_zero(db)},
                                    {"wal_bytes", size_or_zero(db + "-wal")}};
  if (json) {
    std::printf("%s\n", info.dump().c_str());
    return kExitOk;
  }
  for (const auto& [key, value] : info.items())
    std::printf("%-23s %s\n", key.c_str(), value.is_string() ? value.get<std::string>().c_str() : value.dump().c_str());
  std::printf("(an older schema: `sprout db --db %s migrate` brings it to version %d; `db merge` merges a migrated copy)\n",
              db.c_str(), store::schema_version());
  return kExitOk;
}

int db_info(const std::string& db, bool json) {
  require_file(db, "--db");
  const std::int64_t version = schema_as_input([&] { return store::file_schema_version(db); });
  if (version < store::schema_version()) return db_info_older(db, version, json);
  auto store = schema_as_input([&] { return store::Store::open_read_only(db); });
  auto& d = store.database();
  const auto count = [&](const char* sql) { return d.pragma_int(sql); };
  const std::int64_t application_id = count("PRAGMA application_id");
  char app_hex[16];
  std::snprintf(app_hex, sizeof app_hex, "0x%08llX", static_cast<unsigned long long>(application_id));
  const store::RowCounts rows = store::row_counts(store);
  nlohmann::ordered_json info{
      {"file", db},
      {"schema_version", version},
      {"application_id", app_hex},
      {"sweeps", rows.sweeps},
      {"jobs", rows.jobs},
      {"results", rows.results},
      {"curve_rows", rows.curve_rows},
      {"workers", rows.workers},
      {"file_bytes", size_or_zero(db)},
      {"wal_bytes", size_or_zero(db + "-wal")},
      {"page_size", count("PRAGMA page_size")},
      {"pages", count("PRAGMA page_count")},
  };
  if (json) {
    std::printf("%s\n", info.dump().c_str());
    return kExitOk;
  }
  for (const auto& [key, value] : info.items())
    std::printf("%-15s %s\n", key.c_str(), value.is_string() ? value.get<std::string>().c_str() : value.dump().c_str());
  return kExitOk;
}

// Brings an older database to the current schema (Store::open migrates, one transaction per schema file).
int db_migrate(const std::string& db) {
  require_file(db, "--db");
  auto store = schema_as_input([&] { return store::Store::open(db); });
  std::printf("%s: schema version %lld\n", db.c_str(),
              static_cast<long long>(store.database().pragma_int("PRAGMA user_version")));
  return kExitOk;
}

// Removes the checkpoints that finished jobs kept for a search (their rows, and their files where this machine reaches
// them) once every sweep of the job has nothing left to run: no rung can continue them any more.
int db_prune_checkpoints(const std::string& db, bool dry_run) {
  require_file(db, "--db");
  auto store = schema_as_input([&] { return store::Store::open(db); });
  std::vector<std::string> pruned;
  long long removed = 0, missing = 0;
  double bytes = 0;
  for (const store::PrunableCheckpoint& c : store::prunable_checkpoints(store)) {
    std::error_code ec;
    const bool here = fs::is_regular_file(c.path, ec);
    if (here) bytes += static_cast<double>(c.bytes);
    if (here && !dry_run && !fs::remove(c.path, ec))
      throw util::Error("cannot remove a checkpoint", {c.path, "", ec.message(), "a file this user may remove"});
    here ? ++removed : ++missing;
    pruned.push_back(c.job_id);
  }
  if (!dry_run) store.forget_checkpoints(pruned);
  std::printf("%s %lld checkpoint file(s), %.1f MB; %lld not on this machine (their rows %s)\n",
              dry_run ? "would remove" : "removed", removed, bytes / 1e6, missing, dry_run ? "kept" : "forgotten");
  return kExitOk;
}

}  // namespace

void register_db_command(CLI::App& app, Action& action) {
  CLI::App* db = app.add_subcommand("db", "database files: consistent snapshots, merges by job id, migrations, info");
  db->require_subcommand(1);
  db->fallthrough();  // --db may also follow the subcommand
  auto path = std::make_shared<std::string>();
  db->add_option("--db", *path, "the database")->required();

  auto out = std::make_shared<std::string>();
  auto force = std::make_shared<bool>(false);
  auto* snapshot = db->add_subcommand(
      "snapshot", "write a consistent copy of the database to OUT (safe while a coordinator writes to it)");
  snapshot->add_option("OUT", *out, "the copy (refused when it exists, unless --force)")->required();
  snapshot->add_flag("--force", *force, "replace OUT when it exists");
  snapshot->callback([&action, path, out, force] {
    action = [path, out, force] { return db_snapshot(*path, *out, *force); };
  });

  auto from = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto* merge = db->add_subcommand(
      "merge", "copy into --db (created when missing) what it lacks from FROM, by job id and sweep name: sweeps, "
               "jobs, memberships, results with their curves; a job with a result in both keeps --db's");
  merge->add_option("FROM", *from, "the database to copy from (opened read-only)")->required();
  merge->add_flag("--json", *json, "the counts as one JSON object");
  merge->callback([&action, path, from, json] {
    action = [path, from, json] { return db_merge(*path, *from, *json); };
  });

  auto* migrate = db->add_subcommand("migrate", "bring an older database to this build's schema, in place");
  migrate->callback([&action, path] { action = [path] { return db_migrate(*path); }; });

  auto dry_run = std::make_shared<bool>(false);
  auto* prune = db->add_subcommand(
      "prune-checkpoints", "remove the checkpoints that finished jobs kept for a search, once their sweeps have "
                           "nothing left to run (the files this machine reaches, and the database's rows)");
  prune->add_flag("--dry-run", *dry_run, "only say what would be removed");
  prune->callback([&action, path, dry_run] { action = [path, dry_run] { return db_prune_checkpoints(*path, *dry_run); }; });

  auto* info = db->add_subcommand("info", "schema version, application id, row counts and file size");
  info->add_flag("--json", *json, "one JSON object");
  info->callback([&action, path, json] { action = [path, json] { return db_info(*path, *json); }; });
}

}  // namespace sprout::cli
