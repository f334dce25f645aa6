// util/files: an atomic write replaces only a regular file (the rename would replace a device node or a pipe with a
// regular file), and a directory is never read as a file.
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "../temp_dir.hpp"

namespace fs = std::filesystem;
using namespace sprout;

namespace {
using Dir = sprout::testing::TempDir;
}  // namespace

TEST_CASE("write_file_atomically replaces a regular file and refuses a pipe, a directory or a missing directory",
          "[util]") {
  Dir d;
  util::write_file_atomically(d.file("a.txt"), "one");
  util::write_file_atomically(d.file("a.txt"), "two");
  CHECK(util::read_text_file(d.file("a.txt"), "the file") == "two");
  REQUIRE(::mkfifo(d.file("pipe").c_str(), 0644) == 0);
  CHECK_THROWS_AS(util::write_file_atomically(d.file("pipe"), "x"), util::InputError);
  CHECK(fs::is_fifo(d.file("pipe")));
  fs::create_directory(d.file("dir"));
  CHECK_THROWS_AS(util::write_file_atomically(d.file("dir"), "x"), util::InputError);
  CHECK_THROWS_AS(util::write_file_atomically(d.file("missing/a.txt"), "x"), util::InputError);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d.path())) ++entries;
  CHECK(entries == 3);  // a.txt, pipe, dir: no temporary file left behind
}

TEST_CASE("read_text_file says a directory is a directory", "[util]") {
  Dir d;
  try {
    (void)util::read_text_file(d.path().string(), "the sweep file");
    FAIL("a directory was read");
  } catch (const util::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("cannot read the sweep file: it is a directory"));
  }
}
