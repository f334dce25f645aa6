// Sweep files and their expansion (coordinator/sweep): counts, exclusions, dedup, plan generation, ids, errors,
// and the `sprout sweep expand` command.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/sweep/plan_generator.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"

namespace {

using nlohmann::json;
using namespace sprout;

sweep::SweepFile parse(const std::string& text, const std::string& source = "test.json") {
  return sweep::parse_sweep(json::parse(text, nullptr, true, /*ignore_comments=*/true), source);
}

sweep::Expansion expand_text(const std::string& text) { return sweep::expand(parse(text)); }

std::vector<std::string> ids_of(const sweep::Expansion& e) {
  std::vector<std::string> ids;
  for (const auto& j : e.jobs) ids.push_back(j.id);
  return ids;
}

const sweep::BlockCount& block(const sweep::Expansion& e, const std::string& name) {
  for (const auto& b : e.blocks)
    if (b.name == name) return b;
  FAIL("no block " << name);
  return e.blocks.front();
}

// Parsing and expanding `text` throws an InputError at `path` whose message names the file and whose context
// says what was expected (containing `expected_part` when given).
void require_error(const std::string& text, const std::string& path, const std::string& message_part = "",
                   const std::string& expected_part = "") {
  INFO(text);
  bool thrown = false;
  try {
    const auto result = sweep::expand(parse(text, "bad.json"));
    INFO("expanded to " << result.jobs.size() << " jobs");
  } catch (const util::InputError& e) {
    thrown = true;
    INFO(e.what());
    CHECK(e.context().file == "bad.json");
    CHECK(e.context().path == path);
    CHECK(std::string(e.what()).rfind("bad.json: " + (path.empty() ? "" : path + ": "), 0) == 0);
    CHECK_FALSE(e.context().expected.empty());
    if (!message_part.empty()) CHECK(std::string(e.what()).find(message_part) != std::string::npos);
    if (!expected_part.empty()) CHECK(e.context().expected.find(expected_part) != std::string::npos);
  }
  CHECK(thrown);
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("job counts per block: axes product x plans x seeds", "[sweep]") {
  const auto e = expand_text(R"({
    "name": "counts", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},
    "seeds": 4,
    "grid": [
      {"name": "a", "axes": {"budget.learning_episodes": [5, 6], "env.params.steps": [10, 20, 30]}},
      {"name": "b", "set": {"transfer.method": "initialization"}, "seeds": [7, 8],
       "plans": {"explicit": [[[], ["all"]], [["all.state"], ["all.action"]]]}}
    ]})");
  REQUIRE(e.blocks.size() == 2);
  CHECK(block(e, "a").combinations == 24);
  CHECK(block(e, "a").jobs == 24);
  CHECK(block(e, "b").combinations == 4);
  CHECK(block(e, "b").jobs == 4);
  CHECK(block(e, "b").plans == 2);
  CHECK_FALSE(block(e, "b").plans_generated);
  CHECK(e.plans_generated == 0);
  CHECK(e.jobs.size() == 28);
  CHECK(e.configurations == 6 + 2);
  // Block b's seeds override the file's.
  std::set<std::uint64_t> seeds_b;
  for (const auto& j : e.jobs)
    if (j.labels.front().block == "b") seeds_b.insert(j.spec.seed);
  CHECK(seeds_b == std::set<std::uint64_t>{7, 8});
  // Labels name the axes and the plan, not the seed.
  CHECK(e.jobs.front().labels.front().assignment == "budget.learning_episodes=5 env.params.steps=10");
  CHECK(e.jobs.back().labels.front().assignment == "plan=[all.state][all.action]");
}

TEST_CASE("seeds: count, range and list", "[sweep]") {
  const auto count = parse(R"({"name": "s", "seeds": 3, "grid": [{}]})");
  CHECK(count.seeds->seeds == std::vector<std::uint64_t>{0, 1, 2});
  const auto range = parse(R"({"name": "s", "seeds": {"from": 5, "to": 7}, "grid": [{}]})");
  CHECK(range.seeds->seeds == std::vector<std::uint64_t>{5, 6, 7});
  const auto list = parse(R"({"name": "s", "seeds": [9, 2], "grid": [{}]})");
  CHECK(list.seeds->seeds == std::vector<std::uint64_t>{9, 2});
  // No seeds anywhere: one job with the spec's own seed.
  const auto e = expand_text(R"({"name": "s", "base": {"seed": 11}, "grid": [{}]})");
  REQUIRE(e.jobs.size() == 1);
  CHECK(e.jobs[0].spec.seed == 11);
}

TEST_CASE("exclusions drop matching jobs, file-wide and per block", "[sweep]") {
  const auto e = expand_text(R"({
    "name": "ex", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},
    "seeds": 2,
    "exclude": [{"budget.learning_episodes": 5, "env.params.steps": 10}],
    "grid": [
      {"name": "a", "axes": {"budget.learning_episodes": [5, 6], "env.params.steps": [10, 20]},
       "exclude": [{"env.params.steps": 20, "seed": 1}]},
      // Matched against the canonical form too: test_episodes is 1 by default.
      {"name": "b", "axes": {"budget.learning_episodes": [7, 8]},
       "exclude": [{"budget.test_episodes": 1, "budget.learning_episodes": 8.0}]}
    ]})");
  // a: 8 combinations; (5, 10) x 2 seeds dropped by the file's exclusion, (*, 20) seed 1 by the block's.
  CHECK(block(e, "a").combinations == 8);
  CHECK(block(e, "a").excluded == 4);
  CHECK(block(e, "a").jobs == 4);
  CHECK(block(e, "b").excluded == 2);
  CHECK(block(e, "b").jobs == 2);
  for (const auto& j : e.jobs) {
    CHECK_FALSE((j.spec.budget.learning_episodes == 5 && j.spec.env.params.at("steps") == 10));
    CHECK_FALSE((j.spec.env.params.at("steps") == 20 && j.spec.seed == 1));
    CHECK(j.spec.budget.learning_episodes != 8);
  }
}

TEST_CASE("an exclusion may drop combinations that would be invalid", "[sweep]") {
  const auto e = expand_text(R"({
    "name": "ex", "grid": [{"axes": {"algorithm.name": ["ddpg", "nfac"], "algorithm.params.lambda": [0.5]},
                            "exclude": [{"algorithm.name": "ddpg"}]}]})");
  REQUIRE(e.jobs.size() == 1);
  CHECK(e.jobs[0].spec.algorithm.name == protocol::Algorithm::nfac);
}

TEST_CASE("union of blocks: a job produced by two blocks is stored once with both labels", "[sweep]") {
  const auto e = expand_text(R"({
    "name": "union", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}}, "seeds": 3,
    "grid": [
      {"name": "baseline"},
      {"name": "methods", "axes": {"transfer.method": ["none", "initialization"]},
       "plans": {"explicit": [[[], ["all"]]]}}
    ]})");
  // The method-none jobs of "methods" drop their plan (canonical form) and equal the baseline's.
  CHECK(block(e, "baseline").jobs == 3);
  CHECK(block(e, "methods").jobs == 6);
  CHECK(block(e, "methods").new_jobs == 3);
  CHECK(e.jobs.size() == 6);
  CHECK(e.configurations == 2);
  std::size_t shared = 0;
  for (const auto& j : e.jobs) {
    if (j.labels.size() == 2) {
      ++shared;
      CHECK(j.labels[0] == sweep::JobLabel{"baseline", ""});
      CHECK(j.labels[1] == sweep::JobLabel{"methods", "transfer.method=none plan=[][all]"});
    }
  }
  CHECK(shared == 3);
  const auto ids = ids_of(e);
  const std::set<std::string> unique(ids.begin(), ids.end());
  CHECK(unique.size() == e.jobs.size());
}

TEST_CASE("plan generation: group level counts (2 F(n) - 1, or F(n) with start_empty)", "[sweep]") {
  const auto units = [](int n) {
    std::vector<std::vector<std::string>> u;
    for (int i = 0; i < n; ++i) u.push_back({"g" + std::to_string(i)});
    return u;
  };
  // By hand. n = 1: [[], [g0]] only ([[g0]] has no transfer). n = 2: stage 0 empty: [][g0,g1], [][g0][g1],
  // [][g1][g0]; stage 0 not empty: [g0][g1], [g1][g0]. Ordered Bell numbers F = 1, 3, 13, 75.
  const std::vector<std::size_t> any = {1, 5, 25, 149}, empty_start = {1, 3, 13, 75};
  for (int n = 1; n <= 4; ++n) {
    INFO("n = " << n);
    CHECK(sweep::generate_plans({units(n), false, false}).size() == any[n - 1]);
    CHECK(sweep::generate_plans({units(n), false, true}).size() == empty_start[n - 1]);
  }
  std::set<std::string> labels;
  for (const auto& p : sweep::generate_plans({units(2), false, false})) labels.insert(sweep::plan_label(p));
  CHECK(labels == std::set<std::string>{"[][g0,g1]", "[][g0][g1]", "[][g1][g0]", "[g0][g1]", "[g1][g0]"});
}

TEST_CASE("plan generation: split state and action parts, action never before state", "[sweep]") {
  const sweep::PlanGeneration one{{{"k"}}, true, false};
  std::set<std::string> labels;
  for (const auto& p : sweep::generate_plans(one)) labels.insert(sweep::plan_label(p));
  // By hand: [][k], [][k.state][k.action], [k.state][k.action]. Not [k.action][k.state], not [k] alone.
  CHECK(labels == std::set<std::string>{"[][k]", "[][k.state][k.action]", "[k.state][k.action]"});
  CHECK(sweep::generate_plans({{{"k"}}, true, true}).size() == 2);
  // Two units, by inclusion-exclusion over the stages 1..K that are used, with T(m) = m(m+1)/2 placements
  // of one unit's (state <= action) pair in m stages: stage 0 empty 1 + 7 + 12 + 6 = 26; stage 0 allowed
  // 8 + 19 + 18 + 6 = 51.
  CHECK(sweep::generate_plans({{{"a"}, {"k"}}, true, true}).size() == 26);
  CHECK(sweep::generate_plans({{{"a"}, {"k"}}, true, false}).size() == 51);
  // Every plan is valid for the protocol (Half-Cheetah): no action part before its state part, all distinct.
  std::set<std::string> distinct;
  for (const auto& plan : sweep::generate_plans({{{"ankles"}, {"knees"}}, true, false})) {
    json spec = {{"env", {{"name", "half_cheetah"}}}, {"transfer", {{"method", "initialization"}}},
                 {"development", {{"plan", sweep::plan_to_json(plan)}}}};
    const auto parsed = protocol::parse_job_spec(spec, "generated");
    distinct.insert(protocol::job_id(parsed));
  }
  CHECK(distinct.size() == 51);
}

TEST_CASE("plan generation in a sweep: ties move together - per-leg groups tied = pair groups", "[sweep]") {
  const auto e = expand_text(R"({
    "name": "plans", "base": {"env": {"name": "half_cheetah"}, "transfer": {"method": "initialization"}},
    "grid": [
      {"name": "pairs", "plans": {"generate": {"groups": ["ankles", "knees"]}}},
      {"name": "legs", "plans": {"generate": {
         "groups": ["back_ankle", "front_ankle", "back_knee", "front_knee"],
         "ties": [["back_ankle", "front_ankle"], ["back_knee", "front_knee"]]}}},
      {"name": "split", "plans": {"generate": {"groups": ["ankles", "knees"], "split": true, "start_empty": true}}}
    ]})");
  CHECK(block(e, "pairs").plans == 5);
  CHECK(block(e, "legs").plans == 5);
  CHECK(block(e, "split").plans == 26);
  CHECK(block(e, "pairs").plans_generated);
  CHECK(e.plans_generated == 36);
  // The split block's 26 include the 3 plans of "pairs" with stage 0 empty (same canonical plan, same job).
  CHECK(block(e, "split").new_jobs == 23);
  CHECK(e.jobs.size() == 33);
  // Tied groups always share a stage.
  for (const auto& j : e.jobs) {
    if (j.labels.front().block != "legs") continue;
    for (const auto& stage : j.spec.development.plan) {
      int ankles = 0, knees = 0;
      for (const auto& entry : stage) {
        ankles += entry.group.find("ankle") != std::string::npos;
        knees += entry.group.find("knee") != std::string::npos;
      }
      CHECK((ankles == 0 || ankles == 2));
      CHECK((knees == 0 || knees == 2));
    }
  }
}

TEST_CASE("ids are the protocol's: canonical text, job id and configuration id", "[sweep]") {
  const auto e = expand_text(R"({"name": "ids", "seeds": [0, 1],
    "grid": [{}, {"name": "dl", "set": {"env": {"name": "dummy", "params": {"obs_dim": 3}},
                                       "algorithm.name": "dummy", "transfer.method": "ewc", "transfer.ewc.beta": 0.1},
                  "plans": {"explicit": [[[], ["all.state"], ["all.action"]]]}}]})");
  REQUIRE(e.jobs.size() == 4);
  // The spec {} (seed 0), in the newest job spec version: PROTOCOL.md's worked example (1.4).
  CHECK(e.jobs[0].id == "d78b96cb3b3841c914b519d4b074f68a");
  CHECK(e.jobs[0].configuration_id == e.jobs[0].id);
  CHECK(e.jobs[1].configuration_id == e.jobs[0].id);
  CHECK(e.jobs[1].id != e.jobs[0].id);
  // A dummy-env EWC job with a plan (seed 0), pinned: a change here changes the ids of stored jobs.
  CHECK(e.jobs[2].id == "dca63c81d801b6dcccc53c06f0d21e0a");
  CHECK(e.jobs[2].labels.front().assignment == "plan=[][all.state][all.action]");
  for (const auto& j : e.jobs) {
    CHECK(j.id == protocol::job_id(j.spec));
    CHECK(j.canonical_text == protocol::canonical_text(j.spec));
    CHECK(j.configuration_id == sweep::configuration_id(j.spec));
    CHECK(protocol::parse_job_spec(json::parse(j.canonical_text), "canonical") == j.spec);
  }
}

TEST_CASE("expansion is idempotent and adding seeds adds only new ids", "[sweep]") {
  const std::string head = R"({"name": "seeds", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},
    "grid": [{"axes": {"env.params.steps": [3, 4]}}], "seeds": )";
  const auto a = expand_text(head + "3}");
  const auto again = expand_text(head + "3}");
  CHECK(ids_of(a) == ids_of(again));
  const auto more = expand_text(head + "5}");
  CHECK(more.jobs.size() == 10);
  const auto ids_a = ids_of(a), ids_more = ids_of(more);
  const std::set<std::string> before(ids_a.begin(), ids_a.end()), after(ids_more.begin(), ids_more.end());
  for (const auto& id : before) CHECK(after.count(id) == 1);  // every old id is kept
  CHECK(after.size() - before.size() == 4);                    // 2 configurations x 2 new seeds
  CHECK(a.configurations == more.configurations);
}

TEST_CASE("bad sweep files: the error names file, path, value and expectation", "[sweep]") {
  SECTION("structure and types") {
    require_error(R"({"name": "x", "grid": [{}], "nmae": 1})", "/nmae", "unknown key", "one of");
    require_error(R"({"grid": [{}]})", "", "missing key \"name\"");
    require_error(R"({"name": "x y", "grid": [{}]})", "/name", "bad name");
    require_error(R"({"name": "x", "grid": {}})", "/grid", "wrong type", "an array");
    require_error(R"({"name": "x", "grid": []})", "/grid", "empty grid");
    require_error(R"({"name": "x", "grid": [{"axis": {}}]})", "/grid/0/axis", "unknown key", "axes");
    require_error(R"({"name": "x", "priority": 1.5, "grid": [{}]})", "/priority", "not an integer");
    require_error(R"({"name": "x", "base": [], "grid": [{}]})", "/base", "wrong type");
    require_error(R"({"name": "x", "grid": [{"axes": {"seed": 3}}]})", "/grid/0/axes/seed", "wrong type",
                  "a list of values");
    require_error(R"({"name": "x", "grid": [{"name": "a"}, {"name": "a"}]})", "/grid/1/name", "used twice");
  }
  SECTION("seeds") {
    require_error(R"({"name": "x", "seeds": "all", "grid": [{}]})", "/seeds", "wrong type");
    require_error(R"({"name": "x", "seeds": 0, "grid": [{}]})", "/seeds", "out of range");
    require_error(R"({"name": "x", "seeds": {"from": 5, "to": 2}, "grid": [{}]})", "/seeds/to", "out of range",
                  "[5, ");
    require_error(R"({"name": "x", "seeds": [1, 1], "grid": [{}]})", "/seeds/1", "twice");
    require_error(R"({"name": "x", "grid": [{"seeds": [-1]}]})", "/grid/0/seeds/0", "out of range");
    require_error(R"({"name": "x", "seeds": 2, "grid": [{"axes": {"seed": [1, 2]}}]})", "/grid/0/axes/seed",
                  "overlaps");
  }
  SECTION("dotted keys") {
    require_error(R"({"name": "x", "grid": [{"axes": {"env..name": ["dummy"]}}]})", "/grid/0/axes/env..name",
                  "bad dotted key");
    require_error(R"({"name": "x", "grid": [{"set": {"env": {"name": "dummy"}},
                     "axes": {"env.params.steps": [1]}}]})",
                  "/grid/0/axes/env.params.steps", "overlaps");
    require_error(R"({"name": "x", "grid": [{"plans": {"explicit": [[]]}, "set": {"development.plan": []}}]})",
                  "/grid/0/set/development.plan", "overlaps");
    // A key the job spec does not have: named at the axis, with the block.
    require_error(R"({"name": "x", "grid": [{"name": "b", "axes": {"algorithm.params.tua": [0.1]}}]})",
                  "/grid/0/axes/algorithm.params.tua", "unknown key \"tua\"", "tau");
    require_error(R"({"name": "x", "grid": [{"name": "b", "axes": {"algorithm.params.tua": [0.1]}}]})",
                  "/grid/0/axes/algorithm.params.tua", "block \"b\"");
    require_error(R"({"name": "x", "grid": [{"set": {"budjet.test_episodes": 2}}]})", "/grid/0/set/budjet.test_episodes",
                  "unknown key");
    require_error(R"({"name": "x", "base": {"budget": 3}, "grid": [{"set": {"budget.test_episodes": 2}}]})",
                  "/grid/0/set/budget.test_episodes", "not an object");
  }
  SECTION("values out of range, found through the job spec") {
    require_error(R"({"name": "x", "base": {"env": {"name": "half_cheetah"}},
      "grid": [{}, {"name": "dl-ewc", "set": {"transfer.method": "ewc"},
                    "plans": {"explicit": [[[], ["ankles"]]]},
                    "axes": {"transfer.ewc.beta": [0.1, 1.0, -2]}}]})",
                  "/grid/1/axes/transfer.ewc.beta/2", "value out of range", ">= 0");
    require_error(R"({"name": "x", "base": {"algorithm": {"params": {"tau": 0}}}, "grid": [{}]})",
                  "/base/algorithm/params/tau", "value out of range", "(0, 1]");
    require_error(R"({"name": "x", "grid": [{"axes": {"env.params": [{"dims": 2}, {"dims": 0}]}}]})",
                  "/grid/0/axes/env.params/1/dims", "value out of range");
    require_error(R"({"name": "x", "grid": [{"set": {"algorithm.params.noise": "pink"}}]})",
                  "/grid/0/set/algorithm.params.noise", "unknown name", "truncated_gaussian");
  }
  SECTION("envs, limb groups and plans") {
    require_error(R"({"name": "x", "grid": [{"set": {"env.name": "cheetah"}}]})", "/grid/0/set/env.name",
                  "unknown env", "half_cheetah");
    require_error(R"({"name": "x", "base": {"env": {"name": "half_cheetah"}, "transfer": {"method": "ewc"}},
                     "grid": [{"plans": {"explicit": [[[], ["ankles"]], [["knees"], ["elbows"]]]}}]})",
                  "/grid/0/plans/explicit/1/1/0", "unknown limb group \"elbows\"", "ankles");
    require_error(R"({"name": "x", "base": {"env": {"name": "half_cheetah"}, "transfer": {"method": "ewc"}},
                     "grid": [{"plans": {"explicit": [[["knees.action"], ["knees.state"]]]}}]})",
                  "/grid/0/plans/explicit/0/0/0", "before its state part");
    require_error(R"({"name": "x", "base": {"env": {"name": "half_cheetah"}, "transfer": {"method": "ewc"}},
                     "grid": [{"plans": {"generate": {"groups": ["ankles", "elbows"]}}}]})",
                  "/grid/0/plans/generate/groups/1", "unknown limb group \"elbows\" for env half_cheetah", "knees");
    require_error(R"({"name": "x", "base": {"env": {"name": "half_cheetah"}, "transfer": {"method": "ewc"}},
                     "grid": [{"plans": {"generate": {"groups": ["ankles", "back_ankle"]}}}]})",
                  "/grid/0/plans/generate", "twice");
    require_error(R"({"name": "x", "grid": [{"plans": {"generate": {"groups": ["a", "b"], "ties": [["a", "c"]]}}}]})",
                  "/grid/0/plans/generate/ties/0/1", "not in groups");
    require_error(R"({"name": "x", "grid": [{"plans": {"generate": {"groups": ["a", "a"]}}}]})",
                  "/grid/0/plans/generate/groups/1", "twice");
    require_error(R"({"name": "x", "grid": [{"plans": {"explicit": []}}]})", "/grid/0/plans/explicit", "empty");
    require_error(R"({"name": "x", "grid": [{"plans": {}}]})", "/grid/0/plans", "exactly one");
    require_error(R"({"name": "x", "grid": [{"plans": {"explicit": [[[1]]]}}]})", "/grid/0/plans/explicit/0/0/0",
                  "wrong type");
    require_error(R"({"name": "x", "grid": [{"set": {"transfer.method": "ewc"}}]})", "/grid/0",
                  "needs a development plan");
    require_error(R"({"name": "x", "grid": [{"plans": {"generate": {"groups":
                       ["a", "b", "c", "d", "e", "f", "g", "h", "i"]}}}]})",
                  "/grid/0/plans/generate", "too many plans");
  }
  SECTION("empty grids and exclusions") {
    require_error(R"({"name": "x", "grid": [{"axes": {"budget.test_episodes": []}}]})",
                  "/grid/0/axes/budget.test_episodes", "empty axis");
    require_error(R"({"name": "x", "grid": [{"name": "b", "exclude": [{"seed": 0}]}]})", "/grid/0", "no job left");
    require_error(R"({"name": "x", "exclude": [{"transfer.metod": "none"}], "grid": [{}]})",
                  "/exclude/0/transfer.metod", "names no field");
    require_error(R"({"name": "x", "exclude": [{}], "grid": [{}]})", "/exclude/0", "empty exclusion");
    require_error(R"({"name": "x", "grid": [{"seeds": 1000000, "axes": {"budget.test_episodes": [1, 2]}}]})",
                  "/grid/0", "too many combinations");
  }
}

TEST_CASE("nothing partial: a bad block after good ones gives an error, not the good jobs", "[sweep]") {
  const auto file = parse(R"({"name": "x", "seeds": 50,
    "grid": [{"name": "good"}, {"name": "bad", "set": {"budget.learning_episodes": 0}}]})", "bad.json");
  CHECK_THROWS_AS(sweep::expand(file), util::InputError);
}

TEST_CASE("sweep files: comments, load errors, and the files in sweeps/", "[sweep]") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sprout_sweep_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "comments.json") << "// a comment\n{\"name\": \"c\", /* inline */ \"grid\": [{}]}\n";
    std::ofstream(dir / "broken.json") << "{\"name\": \"c\", \"grid\": [{}]";
  }
  CHECK(sweep::load_sweep_file((dir / "comments.json").string()).name == "c");
  try {
    sweep::load_sweep_file((dir / "broken.json").string());
    FAIL("no error");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find("broken.json: not valid JSON") != std::string::npos);
  }
  CHECK_THROWS_AS(sweep::load_sweep_file((dir / "missing.json").string()), util::InputError);
  std::filesystem::remove_all(dir);

  const std::filesystem::path sweeps = std::filesystem::path(SPROUT_SOURCE_DIR) / "sweeps";
  const auto smoke = sweep::expand(sweep::load_sweep_file((sweeps / "smoke.json").string()));
  CHECK(smoke.jobs.size() == 12);
  for (const auto& j : smoke.jobs) CHECK(j.spec.env.name == "half_cheetah");
  const auto dummy = sweep::expand(sweep::load_sweep_file((sweeps / "dummy-50.json").string()));
  CHECK(dummy.jobs.size() >= 50);
  for (const auto& j : dummy.jobs) CHECK(j.spec.algorithm.name == protocol::Algorithm::dummy);
}

TEST_CASE("`sprout sweep expand` prints counts, --json every job, and exits 2 on a bad file", "[sweep]") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sprout_cli_sweep_test";
  std::filesystem::create_directories(dir);
  const std::string exe = SPROUT_CLI_EXE;
  const std::string smoke = std::string(SPROUT_SOURCE_DIR) + "/sweeps/smoke.json";
  const auto run = [&](const std::string& args, const std::string& out) {
    const std::string command = "'" + exe + "' " + args + " > '" + (dir / out).string() + "' 2> '" +
                                (dir / (out + ".err")).string() + "'";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };

  REQUIRE(run("sweep expand '" + smoke + "'", "summary.txt") == 0);
  const std::string summary = read_file(dir / "summary.txt");
  INFO(summary);
  CHECK(summary.find("total jobs: 12") != std::string::npos);
  CHECK(summary.find("distinct configurations: 6") != std::string::npos);
  CHECK(summary.find("plans generated: 0") != std::string::npos);
  CHECK(summary.find("no-dl") != std::string::npos);

  REQUIRE(run("sweep expand --json '" + smoke + "'", "jobs.json") == 0);
  const json j = json::parse(read_file(dir / "jobs.json"));
  REQUIRE(j.at("jobs").size() == 12);
  const auto library = sweep::expand(sweep::load_sweep_file(smoke));
  for (std::size_t i = 0; i < 12; ++i) {
    const json& job = j["jobs"][i];
    CHECK(job.at("id") == library.jobs[i].id);
    CHECK(job.at("configuration") == library.jobs[i].configuration_id);
    CHECK(job.at("block") == library.jobs[i].labels.front().block);
    CHECK(job.at("assignment").is_string());
    CHECK(protocol::job_id(protocol::parse_job_spec(job.at("spec"), "cli")) == library.jobs[i].id);
  }

  std::ofstream(dir / "bad.json") << R"({"name": "x", "grid": [{"axes": {"algorithm.params.tau": [0.1, 2]}}]})";
  CHECK(run("sweep expand '" + (dir / "bad.json").string() + "'", "bad.txt") == 2);
  const std::string err = read_file(dir / "bad.txt.err");
  INFO(err);
  CHECK(err.find("bad.json: /grid/0/axes/algorithm.params.tau/1: value out of range") != std::string::npos);
  CHECK(read_file(dir / "bad.txt").empty());
  std::filesystem::remove_all(dir);
}

TEST_CASE("every sweep file of the repository expands into valid jobs", "[sweep]") {
  namespace fs = std::filesystem;
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(SPROUT_SOURCE_DIR) / "sweeps")) {
    if (entry.path().extension() != ".json") continue;
    INFO(entry.path().string());
    std::size_t jobs = 0;
    CHECK_NOTHROW(sweep::expand_each(sweep::load_sweep_file(entry.path().string()), [&](sweep::ExpandedJob&&) { ++jobs; }));
    CHECK(jobs > 0);
    ++files;
  }
  CHECK(files >= 30);
}

TEST_CASE("an explicit plan's label is the plan as its jobs hold it, as the report's plan column shows it", "[sweep]") {
  const nlohmann::json doc = nlohmann::json::parse(R"({
    "name": "order", "base": {"env": {"name": "half_cheetah"}, "algorithm": {"name": "nfac"},
                              "transfer": {"method": "initialization"}, "budget": {"learning_episodes": 10}},
    "seeds": 1,
    "grid": [{"name": "b", "plans": {"explicit": [[["thighs", "knees"], ["ankles.action", "ankles.state"]]]}}]})");
  const sweep::Expansion e = sweep::expand(sweep::parse_sweep(doc, "order.json"));
  REQUIRE(e.jobs.size() == 1);
  CHECK(e.jobs[0].labels.front().assignment == "plan=[knees,thighs][ankles]");
  CHECK(sweep::plan_label(e.jobs[0].spec.development.plan) == "[knees,thighs][ankles]");
}

TEST_CASE("assignment_values reads back each job's axis values and plan from its label", "[sweep]") {
  const auto file = parse(R"({
    "name": "values", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},
    "seeds": 1,
    "grid": [
      {"name": "a", "set": {"transfer.method": "initialization"},
       "axes": {"env.params.steps": [1, 10, 100], "algorithm.params.sleep_ms": [0, 5]},
       "plans": {"explicit": [[[], ["all"]], [["all.state"], ["all.action"]]]}}
    ]})");
  const auto e = sweep::expand(file);
  REQUIRE(e.jobs.size() == 12);
  std::set<std::string> seen;
  for (const auto& j : e.jobs) {
    const auto values = sweep::assignment_values(file.grid[0], j.labels.front().assignment);
    REQUIRE(values.size() == 3);
    CHECK(values[0].first == "algorithm.params.sleep_ms");  // in key order, as the block holds them
    CHECK(values[0].second.is_number_integer());
    CHECK(values[1].first == "env.params.steps");
    CHECK(values[1].second == j.spec.env.params.at("steps"));  // 1 is not read as the 1 of 10 or 100
    CHECK(values[2].first == "plan");
    seen.insert(values[0].second.dump() + " " + values[1].second.dump() + " " + values[2].second.get<std::string>());
  }
  CHECK(seen.size() == 12);  // every combination told apart
  CHECK(sweep::assignment_values(file.grid[0], "plan=[x][y]")[2].second == "[x][y]");  // a plan not listed
  CHECK(sweep::assignment_values(file.grid[0], "")[0].second.is_null());
}
