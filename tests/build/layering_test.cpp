// The include layering of DESIGN.md: no module includes a header of a module above it (or beside it, unless it
// links it). A module is known by its folder; a header by its "sprout/<module>/" prefix.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

namespace fs = std::filesystem;

namespace {
// Folder -> module name, and what each module may include (itself, and what it links).
const std::map<std::string, std::string> kModuleOfFolder = {
    {"core/util", "util"},     {"core/nn", "nn"},         {"core/protocol", "protocol"}, {"envs", "envs"},
    {"core/agents", "agents"}, {"worker/runner", "runner"}, {"worker/main", "worker"},
    {"core/channel", "channel"}, {"worker/client", "client"}, {"coordinator/sweep", "sweep"}, {"coordinator/store", "store"}, {"coordinator/report", "report"},
    {"coordinator/ingest", "ingest"}, {"coordinator/status", "status"}, {"coordinator/search", "search"}, {"coordinator/broker", "broker"},
    {"coordinator/dashboard", "dashboard"}, {"coordinator/main", "sprout"}};
const std::map<std::string, std::set<std::string>> kAllowed = {
    {"util", {"util"}},
    {"nn", {"util", "nn"}},
    {"protocol", {"util", "protocol"}},
    {"envs", {"util", "protocol", "envs"}},
    {"agents", {"util", "nn", "protocol", "agents"}},
    {"runner", {"util", "nn", "protocol", "envs", "agents", "runner"}},
    {"worker", {"util", "nn", "protocol", "envs", "agents", "runner", "channel", "client"}},
    {"channel", {"util", "protocol", "channel"}},
    {"client", {"util", "nn", "protocol", "envs", "agents", "runner", "channel", "client"}},
    {"sweep", {"util", "protocol", "sweep"}},
    {"store", {"util", "protocol", "store"}},
    {"report", {"util", "protocol", "sweep", "store", "report"}},
    {"ingest", {"util", "protocol", "sweep", "store", "ingest"}},
    {"status", {"util", "protocol", "store", "status"}},
    {"search", {"util", "protocol", "sweep", "store", "report", "ingest", "search"}},
    {"broker", {"util", "protocol", "channel", "sweep", "store", "ingest", "status", "search", "broker"}},
    // The dashboard reads beside the broker: the live board and the standings, never the loop.
    {"dashboard", {"util", "protocol", "sweep", "store", "report", "status", "search", "dashboard"}},
    // The user's CLI links no Eigen, ODE, nn, agents or envs.
    {"sprout", {"util", "protocol", "sweep", "store", "channel", "report", "ingest", "status", "search", "broker", "dashboard"}}};
}  // namespace

// Calls `line(module, path, line_no, text)` for each line of every .hpp and .cpp of the modules' folders.
template <class Line>
int for_each_source_line(const Line& line) {
  const fs::path root = SPROUT_SOURCE_DIR;
  int files = 0;
  for (const auto& [folder, module] : kModuleOfFolder) {
    const fs::path dir = root / folder;
    REQUIRE(fs::exists(dir));
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      const auto ext = entry.path().extension();
      if (ext != ".hpp" && ext != ".cpp") continue;
      ++files;
      std::ifstream in(entry.path());
      std::string text;
      for (int line_no = 1; std::getline(in, text); ++line_no) line(module, entry.path(), line_no, text);
    }
  }
  return files;
}

TEST_CASE("every project include obeys the layer table of DESIGN.md", "[build]") {
  const std::regex include_re(R"(^\s*#\s*include\s*[<"]sprout/([a-z_]+)/)");
  const int files = for_each_source_line([&](const std::string& module, const fs::path& path, int line_no,
                                             const std::string& text) {
    std::smatch m;
    if (!std::regex_search(text, m, include_re)) return;
    INFO(path.string() << ":" << line_no << ": " << text);
    CHECK(kAllowed.at(module).count(m[1].str()) == 1);
  });
  CHECK(files > 20);
}

// SQL belongs to the store (store_read*.hpp and the Store's methods): a schema change then touches one module.
// The one exception is `sprout query sql`, whose statement is the user's own (it prepares it raw, read-only).
TEST_CASE("no SQL statement outside the store, but `sprout query sql`", "[build]") {
  const fs::path query_sql = fs::path(SPROUT_SOURCE_DIR) / "coordinator/main/query_command.cpp";
  const std::regex sql_re(R"re("\s*(SELECT|INSERT|UPDATE|DELETE|WITH|REPLACE|CREATE|DROP|ALTER) )re");
  int checked = 0;
  for_each_source_line([&](const std::string& module, const fs::path& path, int line_no, const std::string& text) {
    if (module == "store" || path == query_sql) return;
    ++checked;
    INFO(path.string() << ":" << line_no << ": " << text);
    CHECK_FALSE(std::regex_search(text, sql_re));
  });
  CHECK(checked > 1000);
}
