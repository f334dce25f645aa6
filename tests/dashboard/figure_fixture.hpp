#pragma once
// A database for the figure page's tests, made as a user makes one (`sprout run` on the dummy env): two algorithms
// (DDPG, the dummy agent), so two figures; in the DDPG one no DL and two DL + EWC blocks that differ only in their
// transfer episode (T1 at 4 and 7); in the dummy one two configurations that differ only in an axis
// (env.params.steps 10 and 30) and one whose only job fails (n = 0). Made once per test run.
#include <fstream>
#include <map>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "fixtures/cli_fixture.hpp"
#include "sprout/store/store.hpp"

namespace sprout::figure_test {

inline const nlohmann::json kSweep = nlohmann::json::parse(R"({
  "name": "multi",
  "base": {"env": {"name": "dummy", "params": {"steps": 10}}, "budget": {"learning_episodes": 12, "test_episodes": 1}},
  "seeds": 3,
  "grid": [
    {"name": "no-dl", "set": {"algorithm.name": "ddpg"}},
    {"name": "dl-early", "set": {"algorithm.name": "ddpg", "transfer.method": "ewc",
                                  "development.trigger": {"kind": "fixed_episodes", "episodes": [4]}},
     "plans": {"explicit": [[[], ["all"]]]}},
    {"name": "dl-late", "set": {"algorithm.name": "ddpg", "transfer.method": "ewc",
                                 "development.trigger": {"kind": "fixed_episodes", "episodes": [7]}},
     "plans": {"explicit": [[[], ["all"]]]}},
    {"name": "steps", "set": {"algorithm.name": "dummy"}, "axes": {"env.params.steps": [10, 30]}},
    {"name": "broken", "set": {"algorithm": {"name": "dummy", "params": {"fail_at": 3}}}, "seeds": [0]}
  ]
})");

struct FigureDb {
  cluster_test::Cluster dir;
  std::string db = dir.file("multi.db");
  cluster_test::Output run;
  std::map<std::string, std::string> block_of;      // configuration id -> its block
  std::map<std::string, std::string> algorithm_of;  // configuration id -> algorithm.name
  std::map<std::string, int> steps_of;              // configuration id -> env.params.steps
  FigureDb() {
    const std::string sweep = dir.file("multi.json");
    std::ofstream(sweep) << kSweep.dump(1);
    run = cluster_test::cli(dir, {"run", sweep, "--db", db, "--workers", "2"});
    auto store = store::Store::open_read_only(db);
    auto q = store.database().query(
        "SELECT DISTINCT j.configuration, sj.block, j.spec FROM jobs j JOIN sweep_jobs sj ON sj.job = j.key");
    while (q->step()) {
      const auto spec = nlohmann::json::parse(q->column_text(2));
      block_of[q->column_text(0)] = q->column_text(1);
      algorithm_of[q->column_text(0)] = spec["algorithm"]["name"];
      steps_of[q->column_text(0)] = spec["env"]["params"]["steps"];
    }
  }
  // The configuration of `block` (the first one, for a block with axes: the one with `steps`).
  std::string config(const std::string& block, int steps = 10) const {
    for (const auto& [id, b] : block_of)
      if (b == block && steps_of.at(id) == steps) return id;
    FAIL("no configuration of block " << block);
    return "";
  }
};

inline FigureDb& figure_db() {
  static FigureDb d;
  INFO("sprout run: " << d.run.err);
  REQUIRE(d.block_of.size() == 6);
  return d;
}

}  // namespace sprout::figure_test
