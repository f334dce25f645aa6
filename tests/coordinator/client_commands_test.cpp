// The user's commands through a running coordinator: status, submit, cancel, drain.
#include <catch2/catch.hpp>

#include "cluster_fixture.hpp"

using namespace sprout::cluster_test;

namespace {
// Runs `sprout ARGS...` to completion; returns its exit code, output in *out.
int sprout_cli(Cluster& c, const std::vector<std::string>& args, std::string* out) {
  std::vector<std::string> all = {SPROUT_CLI_EXE};
  all.insert(all.end(), args.begin(), args.end());
  const std::string log = c.file("cli-" + std::to_string(std::rand()) + ".log");
  Process p(all, log);
  const int code = p.wait_exit(30s);
  *out = p.log();
  return code;
}
}  // namespace

TEST_CASE("status, submit and cancel through the coordinator, and drain stops a worker after its job", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("first", 1, 0));  // creates the database
  c.start_coordinator();
  std::string out;
  // Submit a second sweep through the coordinator: one slow job.
  const std::string slow = c.file("slow.json");
  std::ofstream(slow) << dummy_sweep("slow", 3, 300).dump();
  REQUIRE(sprout_cli(c, {"submit", slow, "-c", c.endpoint()}, &out) == 0);
  CHECK(out.find("3 new") != std::string::npos);
  Process& worker = c.start_worker("drained");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1; }, 10s));
  REQUIRE(sprout_cli(c, {"status", "-c", c.endpoint(), "--json"}, &out) == 0);
  const auto status = nlohmann::json::parse(out.substr(out.find('{')));
  REQUIRE(status["workers"].size() == 1);
  CHECK(status["workers"][0]["worker_id"] == "drained");
  CHECK(status["workers"][0]["info"].contains("host"));
  int total = 0;
  for (const auto& s : status["sweeps"]) total += s["total"].get<int>();
  CHECK(total == 4);
  // Drain: the worker finishes the job it has, takes no new one, and exits.
  REQUIRE(sprout_cli(c, {"drain", "drained", "-c", c.endpoint()}, &out) == 0);
  CHECK(worker.wait_exit(20s) == 0);
  CHECK(c.count("SELECT COUNT(*) FROM results") >= 1);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") >= 1);  // left for others
  // Cancel what is left of "slow".
  REQUIRE(sprout_cli(c, {"cancel", "slow", "-c", c.endpoint()}, &out) == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") <= 1);  // the job of "first" may remain
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'cancelled'") >= 1);
}
