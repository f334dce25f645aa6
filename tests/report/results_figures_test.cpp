// Every committed figure of docs/results/ is rebuilt byte for byte from the committed databases by
// docs/results/rebuild-figures (CSV, JSON and SVG; the PNGs depend on the installed rsvg-convert).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixtures/store_fixture.hpp"

namespace fs = std::filesystem;

namespace {
std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
bool compared(const fs::path& p) { return p.extension() == ".csv" || p.extension() == ".json" || p.extension() == ".svg"; }
}  // namespace

TEST_CASE("docs/results: every committed figure is rebuilt byte for byte from the committed databases", "[report]") {
  sprout::testing::TempDir dir;
  const fs::path results = fs::path(SPROUT_SOURCE_DIR) / "docs" / "results";
  const std::string out = dir.file("results");
  const std::string command = "SPROUT='" + std::string(SPROUT_CLI_EXE) + "' '" + (results / "rebuild-figures").string() +
                              "' '" + out + "' > '" + dir.file("log") + "' 2>&1";
  INFO(read_all(dir.file("log")));
  REQUIRE(std::system(command.c_str()) == 0);
  int rebuilt = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file() || !compared(e.path())) continue;
    const fs::path committed = results / fs::relative(e.path(), out);
    INFO(committed.string());
    REQUIRE(fs::exists(committed));
    CHECK(read_all(e.path()) == read_all(committed));
    ++rebuilt;
  }
  CHECK(rebuilt >= 30);  // 4 panels and 6 other figures, 3 files each
  // And nothing committed beside them is left unexplained: each figure folder's files all come from the script.
  for (const auto& e : fs::directory_iterator(out))
    for (const auto& f : fs::directory_iterator(results / e.path().filename()))
      if (compared(f.path())) CHECK(fs::exists(out / e.path().filename() / f.path().filename()));
}
