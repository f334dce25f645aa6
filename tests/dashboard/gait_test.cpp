// A stored job's gait: `sprout env render --db DB --job ID` and GET /api/job/gait.svg draw the stored result's
// actor exactly as `sprout-worker env render --result` draws the result the worker wrote.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

// Eigen (through the runner) before httplib: <resolv.h> defines _res, a name in Eigen's headers.
#include "sprout/runner/runner.hpp"

#include <httplib.h>
#include <sqlite3.h>

#include "fixtures/cli_fixture.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/server.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

int occurrences(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

// A database with one real Half-Cheetah job (20-step episodes, 2 learning episodes) and its result, one job of
// another sweep never run, and the result the worker wrote, as result.json beside it.
struct GaitDb {
  Cluster dir;
  std::string db = dir.file("gait.db"), result_file = dir.file("result.json");
  std::string job, pending;
  GaitDb() {
    json doc = json::parse(slurp(std::string(SPROUT_SOURCE_DIR) + "/examples/jobs/quick-nfac.json"));
    doc["env"] = {{"name", "half_cheetah"}, {"params", {{"max_steps", 20}}}};
    doc["budget"]["learning_episodes"] = 2;
    protocol::JobSpec spec = protocol::parse_job_spec(doc, "gait");
    protocol::JobSpec other = spec;
    other.seed = 7;
    auto store = store::Store::open(db);
    const auto job_of = [](const protocol::JobSpec& s, const char* label) {
      return std::vector<store::NewJob>{ingest::to_new_job(sweep::expanded_job(s, {"nfac", label}))};
    };
    (void)store.add_sweep("gait", "", 0, "", job_of(spec, "steps=20"), 1000.0);
    (void)store.add_sweep("later", "", 0, "", job_of(other, "seed=7"), 1000.0);
    protocol::JobResult result = runner::run_job(spec);
    result.spec = spec;
    job = result.job_id;
    pending = protocol::job_id(other);
    REQUIRE(store.record_result(result, 1001.0) == store::RecordOutcome::recorded);
    std::ofstream(result_file) << protocol::to_json(result).dump();
  }
};

GaitDb& gait_db() {
  static GaitDb d;
  return d;
}

// The temporary directories the gait path makes (in TMPDIR, here the test's own).
int gait_dirs(const std::string& tmp) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(tmp)) n += e.path().filename().string().rfind("sprout-gait-", 0) == 0;
  return n;
}

}  // namespace

TEST_CASE("sprout env render --db draws a stored job's actor as the worker draws its result file", "[cli][gait]") {
  auto& d = gait_db();
  const std::string tmp = d.dir.file("tmp");
  fs::create_directories(tmp);
  ::setenv("TMPDIR", tmp.c_str(), 1);  // inherited by the sprout processes below
  const Output reference = cli(d.dir, {"env", "render", "--result", d.result_file, "--policy", "best", "--every", "5",
                                       "--out", d.dir.file("reference.svg")});
  REQUIRE(reference.code == 0);
  const Output stored = cli(d.dir, {"env", "render", "--db", d.db, "--job", d.job.substr(0, 8), "--every", "5",
                                    "--out", d.dir.file("stored.svg")});
  INFO(stored.err);
  REQUIRE(stored.code == 0);
  const std::string svg = slurp(d.dir.file("stored.svg"));
  CHECK(occurrences(svg, "<g class=\"frame\"") == 5);  // steps 0, 5, 10, 15, 20 of the 20-step rollout
  CHECK_THAT(svg, Catch::Contains("half_cheetah: 20 steps") && Catch::Contains("best actor"));
  CHECK(svg == slurp(d.dir.file("reference.svg")));  // the stored result is the one the worker wrote
  CHECK_THAT(stored.out, Catch::Contains("5 frames"));

  // `last` is final's other name.
  const Output last = cli(d.dir, {"env", "render", "--db", d.db, "--job", d.job, "--policy", "last", "--out",
                                  d.dir.file("last.svg")});
  REQUIRE(last.code == 0);
  CHECK_THAT(slurp(d.dir.file("last.svg")), Catch::Contains("final actor"));
  CHECK(cli(d.dir, {"env", "render", "--result", d.result_file, "--policy", "last", "--out", d.dir.file("w.svg")})
            .code == 0);

  // Errors name the flag.
  const Output unknown = cli(d.dir, {"env", "render", "--db", d.db, "--job", "abcdef12", "--out", d.dir.file("x.svg")});
  CHECK(unknown.code == 2);
  CHECK_THAT(unknown.err, Catch::Contains("--job") && Catch::Contains("no such job"));
  const Output none = cli(d.dir, {"env", "render", "--db", d.db, "--job", d.pending, "--out", d.dir.file("x.svg")});
  CHECK(none.code == 2);
  CHECK_THAT(none.err, Catch::Contains("--job") && Catch::Contains("no result yet (it is pending)"));
  const Output policy =
      cli(d.dir, {"env", "render", "--db", d.db, "--job", d.job, "--policy", "worst", "--out", d.dir.file("x.svg")});
  CHECK(policy.code == 2);
  CHECK_THAT(policy.err, Catch::Contains("--policy"));
  const Output both =
      cli(d.dir, {"env", "render", "--db", d.db, "--job", d.job, "--env", "dummy", "--out", d.dir.file("x.svg")});
  CHECK(both.code == 2);
  CHECK_THAT(both.err, Catch::Contains("--env"));
  // The worker's own failure (a bad --steps) is its exit code; the temp result is gone whatever happened.
  CHECK(cli(d.dir, {"env", "render", "--db", d.db, "--job", d.job, "--steps", "0", "--out", d.dir.file("x.svg")})
            .code == 2);
  CHECK_FALSE(fs::exists(d.dir.file("x.svg")));
  CHECK(gait_dirs(tmp) == 0);

  // A result whose actor the database lacks.
  const std::string copy = d.dir.file("no-actor.db");
  fs::copy_file(d.db, copy);
  sqlite3* raw = nullptr;
  REQUIRE(sqlite3_open(copy.c_str(), &raw) == SQLITE_OK);
  REQUIRE(sqlite3_exec(raw, "DELETE FROM actors WHERE which = 'best'", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(raw);
  const Output no_actor = cli(d.dir, {"env", "render", "--db", copy, "--job", d.job, "--out", d.dir.file("x.svg")});
  CHECK(no_actor.code == 2);
  CHECK_THAT(no_actor.err, Catch::Contains("--policy") && Catch::Contains("no best actor"));
  CHECK(cli(d.dir, {"env", "render", "--db", copy, "--job", d.job, "--policy", "final", "--out", d.dir.file("f.svg")})
            .code == 0);
  ::unsetenv("TMPDIR");
}

TEST_CASE("GET /api/job/gait.svg serves the stored actor's strip as SVG with 400 and 404 naming the parameter",
          "[dashboard][gait]") {
  auto& d = gait_db();
  const Output reference = cli(d.dir, {"env", "render", "--result", d.result_file, "--policy", "final",
                                       "--out", d.dir.file("reference-final.svg")});
  REQUIRE(reference.code == 0);
  auto api = std::make_shared<dashboard::Api>(d.db, nullptr);
  dashboard::ServerOptions options;
  options.address = "127.0.0.1:0";
  dashboard::Server server(api, options);
  httplib::Client c("127.0.0.1", server.port());
  c.set_read_timeout(120, 0);
  auto res = c.Get(("/api/job/gait.svg?id=" + d.job + "&policy=last").c_str());
  REQUIRE(res);
  INFO(res->body.substr(0, 300));
  REQUIRE(res->status == 200);
  CHECK(res->get_header_value("Content-Type") == "image/svg+xml");
  CHECK(res->body == slurp(d.dir.file("reference-final.svg")));
  CHECK(occurrences(res->body, "<g class=\"frame\"") >= 2);
  auto best = c.Get(("/api/job/gait.svg?id=" + d.job.substr(0, 6)).c_str());  // policy best by default
  REQUIRE(best);
  CHECK(best->status == 200);
  CHECK_THAT(best->body, Catch::Contains("best actor"));

  const auto error = [&](const std::string& query, int status, const std::string& says) {
    auto r = c.Get(("/api/job/gait.svg?" + query).c_str());
    REQUIRE(r);
    INFO(query << ": " << r->body);
    CHECK(r->status == status);
    CHECK(r->get_header_value("Content-Type") == "application/json");
    CHECK_THAT(json::parse(r->body)["error"].get<std::string>(), Catch::Contains(says));
  };
  error("", 400, "missing parameter id");
  error("id=xyz", 400, "parameter id");
  error("id=" + d.job + "&policy=worst", 400, "parameter policy");
  error("id=abcdef12", 404, "parameter id");
  error("id=" + d.pending, 404, "no result yet");
}
