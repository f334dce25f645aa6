// The sprout CLI on hostile files: sweep files nested 100000 levels deep, numbers out of range, keys given twice,
// directories given as files, and a file that is not a database. Each is exit 2 with the file named, never a
// crash, and nothing queued.
#include <catch2/catch.hpp>

#include "fixtures/cli_fixture.hpp"

using namespace sprout::cluster_test;

namespace {

std::string nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

std::string write(const Cluster& c, const std::string& name, const std::string& text) {
  const std::string path = c.file(name);
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("a sweep file nested 100000 levels deep is an input error for expand and submit, not a crash",
          "[sweep][input]") {
  Cluster c;
  const std::string deep = write(c, "deep.json", "{\"name\": " + nested(100000) + ", \"grid\": [{}]}");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"sweep", "expand", deep}, std::vector<std::string>{"submit", deep, "--db", c.db()}}) {
    const Output o = cli(c, args);
    INFO(args[0] << ": " << o.err);
    CHECK(o.code == 2);
    CHECK_THAT(o.err, Catch::Contains("deep.json") && Catch::Contains("nested deeper than 100 levels"));
    CHECK(o.err.size() < 1000);
  }
  CHECK_FALSE(fs::exists(c.db()));  // nothing queued
}

TEST_CASE("1e999 in a sweep file is an input error naming the file and the line", "[sweep][input]") {
  Cluster c;
  const std::string huge = write(c, "huge.json", "{\"name\": \"huge\",\n \"base\": {\"seed\": 1e999},\n \"grid\": [{}]}");
  const Output o = cli(c, {"sweep", "expand", huge});
  INFO(o.err);
  CHECK(o.code == 2);
  CHECK_THAT(o.err, Catch::Contains("huge.json: number out of range at line 2") && Catch::Contains("1e999"));
}

TEST_CASE("a key given twice in a sweep file is an error naming the key and its path", "[sweep][input]") {
  Cluster c;
  const std::string twice = write(c, "twice.json", R"({"name": "twice", "grid": [{"name": "a", "name": "b"}]})");
  const Output o = cli(c, {"sweep", "expand", twice});
  INFO(o.err);
  CHECK(o.code == 2);
  CHECK_THAT(o.err, Catch::Contains("twice.json: /grid/0/name: duplicate key \"name\""));
}

TEST_CASE("a directory given as a sweep file says it is a directory", "[sweep][input]") {
  Cluster c;
  fs::create_directories(c.file("sweeps"));
  const Output o = cli(c, {"sweep", "expand", c.file("sweeps")});
  INFO(o.err);
  CHECK(o.code == 2);
  CHECK_THAT(o.err, Catch::Contains("sweeps") && Catch::Contains("it is a directory"));
  CHECK_THAT(o.err, !Catch::Contains("JSON"));
}

TEST_CASE("status --db exits 2 like query for a missing file or one that is not a database", "[query][input]") {
  Cluster c;
  const std::string junk = write(c, "junk.db", "not a database at all, just text that is long enough to be a header....");
  for (const std::string& db : {junk, c.file("missing.db")}) {
    const Output status = cli(c, {"status", "--db", db});
    const Output query = cli(c, {"query", "--db", db, "progress"});
    INFO(status.err);
    CHECK(status.code == 2);
    CHECK(status.code == query.code);
    CHECK_THAT(status.err, Catch::Contains(fs::path(db).filename().string()));
  }
}
