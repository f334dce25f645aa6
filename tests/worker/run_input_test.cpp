// `sprout-worker run` on hostile input: deep JSON, numbers out of range, keys given twice, directories, networks
// too large for memory, and outputs it must not write (a directory, a pipe, a missing directory). Each is exit 2
// with a message naming the file, before any work and without touching the output.
#include <sys/stat.h>

#include <catch2/catch.hpp>

#include "worker_exe.hpp"

using namespace sprout::worker_test;

namespace {

// A quick job: the dummy env and agent, five episodes.
const char* kQuickJob = R"({"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
                            "budget": {"learning_episodes": 5, "test_episodes": 1}})";

std::string nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

Run run_spec(const TempDir& dir, const std::string& spec, const std::string& out = "result.json") {
  write_file(dir.file("job.json"), spec);
  return run_worker(dir, {"run", "job.json", "--out", out, "--quiet"});
}

}  // namespace

TEST_CASE("sprout-worker run: a job spec nested 100000 levels deep is an input error, not a crash", "[worker][input]") {
  TempDir dir;
  const Run r = run_spec(dir, "{\"seed\": " + nested(100000) + "}");
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("job.json") && Catch::Contains("nested deeper than 100 levels"));
  CHECK(r.err.size() < 1000);  // the bad value is not quoted whole
}

TEST_CASE("sprout-worker run: 1e999 in a job spec is an input error naming the file and the line", "[worker][input]") {
  TempDir dir;
  const Run r = run_spec(dir, "{\n  \"seed\": 1e999\n}\n");
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("job.json: number out of range at line 2") && Catch::Contains("1e999"));
}

TEST_CASE("sprout-worker run: a key given twice is an error naming the key and its path", "[worker][input]") {
  TempDir dir;
  const Run r = run_spec(dir, R"({"env": {"name": "dummy", "name": "point_mass"}})");
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("job.json: /env/name: duplicate key \"name\""));
}

TEST_CASE("sprout-worker run: a directory given as the job says it is a directory", "[worker][input]") {
  TempDir dir;
  std::filesystem::create_directory(dir.file("jobs"));
  const Run r = run_worker(dir, {"run", "jobs", "--out", "result.json"});
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("jobs") && Catch::Contains("directory"));
  CHECK_THAT(r.err, !Catch::Contains("JSON"));
}

TEST_CASE("sprout-worker run: a network too large for memory is an input error, not a crash", "[worker][input]") {
  TempDir dir;
  const Run r = run_spec(dir, R"({"network": {"actor_hidden": [100000, 100000, 100000]}})");
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("/network/actor_hidden: network too large") && Catch::Contains("at most 10000000"));
}

TEST_CASE("sprout-worker run checks --out before the job and never replaces what is not a regular file",
          "[worker][input]") {
  TempDir dir;
  SECTION("a directory") {
    std::filesystem::create_directory(dir.file("out"));
    const Run r = run_spec(dir, kQuickJob, "out");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("out: the output is a directory"));
    CHECK_THAT(r.out, !Catch::Contains("completed"));  // the job did not run
    CHECK(std::filesystem::is_empty(dir.file("out")));
  }
  SECTION("a named pipe, as a device node would be") {
    REQUIRE(::mkfifo(dir.file("pipe").c_str(), 0644) == 0);
    const Run r = run_spec(dir, kQuickJob, "pipe");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("pipe: the output is not a regular file"));
    CHECK(std::filesystem::is_fifo(dir.file("pipe")));
  }
  SECTION("a missing directory") {
    const Run r = run_spec(dir, kQuickJob, "nowhere/result.json");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("no such directory for the output"));
  }
  // Nothing half-written beside the output.
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
}
