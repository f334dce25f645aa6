// `sprout run`: the embedded coordinator and local workers in one command; interrupted and resumed.
#include <catch2/catch.hpp>

#include <set>

#include "fixtures/cluster_fixture.hpp"

using namespace sprout::cluster_test;

TEST_CASE("sprout run completes a sweep, and after Ctrl-C a second run finishes only what is left", "[cluster]") {
  Cluster c;
  const std::string sweep_file = c.file("resume.json");
  std::ofstream(sweep_file) << dummy_sweep("resume", 8, 150).dump();  // 8 jobs of about 0.75 s
  {
    Process first({SPROUT_CLI_EXE, "run", sweep_file, "--db", c.db(), "--workers", "2"}, c.file("run1.log"));
    REQUIRE(eventually([&] { return fs::exists(c.db()) && c.count("SELECT COUNT(*) FROM results") >= 2; }, 30s));
    first.kill(SIGINT);
    CHECK(first.wait_exit(10s) == 130);
  }
  const auto done_before = c.count("SELECT COUNT(*) FROM results");
  CHECK(done_before < 8);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 0);  // every running job was handed back
  Process second({SPROUT_CLI_EXE, "run", sweep_file, "--db", c.db(), "--workers", "2"}, c.file("run2.log"));
  REQUIRE(second.wait_exit(60s) == 0);
  CHECK(c.count("SELECT COUNT(*) FROM results") == 8);
  CHECK(c.count("SELECT COUNT(*) FROM curves") == 8 * 5);
  CHECK(c.count("SELECT SUM(attempts) FROM jobs") == 0);
  CHECK(second.log().find("(0 new)") != std::string::npos);
  CHECK(second.log().find("seeds") != std::string::npos);  // the summary table
}

TEST_CASE("sprout run carries a halving search through its rungs with checkpoints", "[cluster]") {
  Cluster c;
  const std::string sweep_file = c.file("race.json");
  nlohmann::json sweep = dummy_sweep("race", 2, 0, 8);
  sweep["grid"] = nlohmann::json::array({{{"name", "race"},
                                          {"axes", {{"algorithm.params.sleep_ms", {1, 2, 3}}}},
                                          {"halving", {{"rungs", {2, 4, 8}}, {"keep", 0.34}}}}});
  std::ofstream(sweep_file) << sweep.dump();
  Process run({SPROUT_CLI_EXE, "run", sweep_file, "--db", c.db(), "--workers", "2", "--checkpoint-dir",
               c.file("checkpoints")}, c.file("run.log"));
  REQUIRE(run.wait_exit(60s) == 0);
  // 3 configurations x 2 seeds at 2 episodes; the best one's seeds at 4, then at 8, each continuing the last.
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0") == 6);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") == 2);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 2") == 2);
  CHECK(c.count("SELECT COUNT(*) FROM results") == 10);
  CHECK(c.count("SELECT COUNT(*) FROM results r JOIN jobs j ON j.key = r.job WHERE j.rung = 2 "
                "AND r.resumed_from = '[2,4]'") == 2);  // its run continued at episode 2, then at 4
  // `query best` lists each configuration once, at the highest rung it reached (not its 2-, 4- and 8-episode
  // continuations as three configurations).
  Process best({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "best", "--sweep", "race", "--top", "3"},
               c.file("best.log"));
  REQUIRE(best.wait_exit(30s) == 0);
  const auto rows = nlohmann::json::parse(best.log().substr(best.log().find('[')));
  REQUIRE(rows.size() == 3);
  std::set<std::string> labels;
  for (const auto& r : rows) labels.insert(r["label"].get<std::string>());
  CHECK(labels.size() == 3);
  CHECK(rows[0]["rung"] == 2);
}

TEST_CASE("sprout run carries a stage-wise plan search through its races to the end", "[cluster]") {
  Cluster c;
  const std::string sweep_file = c.file("stages.json");
  nlohmann::json sweep = dummy_sweep("stages", 1, 0, 4);
  sweep["base"]["env"] = {{"name", "point_mass"}, {"params", {{"dims", 2}}}};
  sweep["base"]["transfer"] = {{"method", "initialization"}};
  sweep["grid"] = nlohmann::json::array({{{"name", "plans"},
                                          {"plans", {{"stagewise", {{"groups", {"dim0", "dim1"}}, {"split", true}}}}},
                                          {"halving", {{"rungs", {2, 4}}, {"keep", 0.5}}}}});
  std::ofstream(sweep_file) << sweep.dump();
  Process run({SPROUT_CLI_EXE, "run", sweep_file, "--db", c.db(), "--workers", "2"}, c.file("run.log"));
  REQUIRE(run.wait_exit(60s) == 0);
  // The first race's 8 plans, then a race per stage fixed while its best beats the one before: every job once.
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0") >= 8);
  CHECK(c.count("SELECT COUNT(*) FROM results") == c.count("SELECT COUNT(*) FROM jobs"));
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state != 'done'") == 0);
  Process query({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "search", "--sweep", "stages"}, c.file("query.log"));
  REQUIRE(query.wait_exit(30s) == 0);
  const auto standings = nlohmann::json::parse(query.log());
  REQUIRE(standings.size() >= 8);
  for (const auto& s : standings) {
    CHECK((s["state"] == "finished" || s["state"] == "stopped"));
    CHECK(s.contains("race"));
  }
}
