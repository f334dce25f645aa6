// A stage-wise plan search (issue 12): the candidates of each race, and the races a store of crafted results
// leads to (search::advance_search): each closed race's best fixes one more stage while it beats the races
// before; deciding again, or afresh as a restarted coordinator does, adds nothing.
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "sprout/search/search.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/sweep/plan_generator.hpp"
#include "sprout/sweep/sweep.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;

namespace {

sweep::PlanGeneration split_two(bool start_empty = false) { return {{{"a"}, {"b"}}, true, start_empty}; }

std::set<std::string> labels(const std::vector<sweep::Plan>& plans) {
  std::set<std::string> out;
  for (const auto& p : plans) out.insert(sweep::plan_label(p));
  return out;
}

// A plan of whole groups and parts: {{"a"}, {"b.state"}} is [a][b.state].
sweep::Plan fixed_of(const std::vector<std::vector<std::string>>& stages) {
  sweep::Plan out;
  for (const auto& stage : stages) {
    protocol::Stage entries;
    for (const auto& e : stage) {
      const auto dot = e.find('.');
      const auto part = dot == std::string::npos   ? protocol::StageEntry::Part::both
                        : e.substr(dot + 1) == "state" ? protocol::StageEntry::Part::state
                                                       : protocol::StageEntry::Part::action;
      entries.push_back({e.substr(0, dot), part});
    }
    out.push_back(std::move(entries));
  }
  return out;
}

}  // namespace

TEST_CASE("a stage-wise race's candidates are valid plans, one more stage fixed each race, never in two races",
          "[stagewise]") {
  const auto g = split_two();
  const auto all = labels(sweep::generate_plans(g));
  const auto first = sweep::stage_candidates(g, sweep::stagewise_start(g));
  // Stage 0: per unit nothing, its state or both, but not everything.
  CHECK(first.size() == 8);
  CHECK(labels(first).count("[][a,b]"));
  CHECK(labels(first).count("[a.state][a.action,b]"));
  CHECK_FALSE(labels(first).count("[a.action][a.state,b]"));  // an action before its state
  std::set<std::string> seen;
  // Walk every chain of winners: each race's plans are valid, and none is a candidate of two races.
  std::vector<sweep::Plan> frontier{sweep::stagewise_start(g)};
  while (!frontier.empty()) {
    const sweep::Plan fixed = frontier.back();
    frontier.pop_back();
    for (const auto& plan : sweep::stage_candidates(g, fixed)) {
      const std::string label = sweep::plan_label(plan);
      CHECK(all.count(label));
      CHECK(seen.insert(label).second);
      REQUIRE(plan.size() == fixed.size() + 2);
      frontier.emplace_back(plan.begin(), plan.end() - 1);
    }
  }
  CHECK(seen == all);  // every plan is reachable by exactly one chain of races
  CHECK(labels(sweep::stage_candidates(g, fixed_of({{"a"}}))) ==
        std::set<std::string>{"[a][b.state][b.action]"});
  CHECK(sweep::stage_candidates(g, fixed_of({{"a"}, {"b.state"}})).empty());  // one part left: nothing to split
}

TEST_CASE("with start_empty, the first race picks the first transfer's stage", "[stagewise]") {
  const auto g = sweep::PlanGeneration{{{"a"}, {"b"}}, false, true};
  CHECK(labels(sweep::stage_candidates(g, sweep::stagewise_start(g))) ==
        std::set<std::string>{"[][a][b]", "[][b][a]", "[][a,b]"});
  CHECK(sweep::stage_candidates(g, fixed_of({{}, {"a"}})).empty());
}

TEST_CASE("a stage-wise plan search needs halving and known groups", "[stagewise]") {
  const auto parse = [](const std::string& block) {
    return sweep::parse_sweep(nlohmann::json::parse(R"({"name": "s", "base": {"env": {"name": "point_mass",
      "params": {"dims": 2}}, "algorithm": {"name": "dummy"}, "transfer": {"method": "initialization"}},
      "grid": [)" + block + "]}"), "s.json");
  };
  CHECK_THROWS_WITH(parse(R"({"plans": {"stagewise": {"groups": ["dim0", "dim1"]}}})"),
                    Catch::Contains("/grid/0/plans/stagewise") && Catch::Contains("halving"));
  CHECK_THROWS_WITH(parse(R"({"plans": {"stagewise": {"groups": ["dim0"]}, "generate": {"groups": ["dim0"]}},
                              "halving": {"rungs": [2, 4]}})"),
                    Catch::Contains("/grid/0/plans"));
  CHECK_THROWS_WITH(sweep::expand(parse(R"({"plans": {"stagewise": {"groups": ["dim0", "legs"]}},
                                            "halving": {"rungs": [2, 4]}})")),
                    Catch::Contains("legs"));
  const auto ok = parse(R"({"plans": {"stagewise": {"groups": ["dim0", "dim1"], "split": true}},
                            "halving": {"rungs": [2, 4]}})");
  CHECK(sweep::expand(ok).jobs.size() == 8);  // the first race only
}

namespace {

// point_mass with 2 dims, the dim groups' parts apart: 8 first-race plans, one seed, rungs 2 and 4, half kept.
const char* kStagewise = R"({"name": "stages", "base": {"env": {"name": "point_mass", "params": {"dims": 2}},
  "algorithm": {"name": "dummy"}, "transfer": {"method": "initialization"},
  "budget": {"learning_episodes": 4, "test_episodes": 1}}, "seeds": 1,
  "grid": [{"name": "plans", "plans": {"stagewise": {"groups": ["dim0", "dim1"], "split": true}},
            "halving": {"rungs": [2, 4], "keep": 0.5}}]})";

struct StoredJob {
  std::string id, plan;
  int rung;
};

std::vector<StoredJob> stored_jobs(store::Store& s) {
  // The label is "plan=[...]", the plan's label.
  auto q = s.database().query("SELECT j.id, sj.label, j.rung FROM jobs j JOIN sweep_jobs sj ON sj.job = j.key "
                              "ORDER BY j.key");
  std::vector<StoredJob> out;
  while (q->step()) out.push_back({q->column_text(0), q->column_text(1).substr(5), static_cast<int>(q->column_int(2))});
  return out;
}

// Finishes every job without a result, its return the plan's value (0 when unlisted), and decides: the jobs added.
std::size_t finish_and_decide(store::Store& s, const std::map<std::string, double>& value, double& now) {
  for (const auto& j : stored_jobs(s)) {
    if (testing::count(s, "SELECT COUNT(*) FROM results JOIN jobs ON jobs.key = results.job WHERE jobs.id = '" + j.id + "'") > 0)
      continue;
    const auto it = value.find(j.plan);
    (void)s.record_result(testing::make_result(j.id, j.rung == 0 ? 2 : 4, 1, it == value.end() ? 0.0 : it->second),
                          now);
  }
  now += 1.0;
  return search::advance_search(s, "stages", now);
}

std::set<std::string> plans_of_race(store::Store& s, int race) {
  std::set<std::string> out;
  for (const auto& st : search::search_standings(s, "stages"))
    if (st.race == race) out.insert(st.label.substr(st.label.find("plan=") + 5));
  return out;
}

}  // namespace

TEST_CASE("a stage-wise search fixes a stage per race while the race's best beats the races before", "[stagewise]") {
  // The first race's best starts empty; the second race's best enables dim0 next; the third splits dim1's parts.
  const bool third_wins = GENERATE(true, false);
  const std::map<std::string, double> value{{"[][dim0,dim1]", 10.0}, {"[][dim0][dim1]", 20.0},
                                            {"[][dim0][dim1.state][dim1.action]", third_wins ? 30.0 : 5.0}};
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("stages.db"));
  (void)ingest::store_sweep(store, sweep::parse_sweep(nlohmann::json::parse(kStagewise), "s.json"), kStagewise, 1.0);
  REQUIRE(stored_jobs(store).size() == 8);
  double now = 2.0;
  CHECK(finish_and_decide(store, value, now) == 4);   // half the first race to rung 1
  CHECK(finish_and_decide(store, value, now) > 4);    // the first race closed: the second race's plans
  CHECK(plans_of_race(store, 1).count("[][dim0][dim1]"));
  for (const auto& plan : plans_of_race(store, 1)) CHECK(plan.rfind("[][", 0) == 0);
  // The second race through its rungs, then the third: one plan, [][dim0] fixed and dim1's parts split.
  while (plans_of_race(store, 2).empty()) REQUIRE(finish_and_decide(store, value, now) > 0);
  CHECK(plans_of_race(store, 2) == std::set<std::string>{"[][dim0][dim1.state][dim1.action]"});
  // The third race runs its one plan to the full budget; whether it wins or not, nothing is left to race.
  while (finish_and_decide(store, value, now) > 0) {}
  CHECK(plans_of_race(store, 3).empty());
  const auto before = stored_jobs(store).size();
  search::SearchCache fresh;  // a restarted coordinator decides the same from the stored results
  CHECK(search::advance_search(store, "stages", now + 1.0, &fresh) == 0);
  CHECK(stored_jobs(store).size() == before);
  // Every configuration ran each of its rungs once, and each race's standing names the stages it fixed.
  std::set<std::pair<std::string, int>> once;
  for (const auto& j : stored_jobs(store)) CHECK(once.insert({j.plan, j.rung}).second);
  for (const auto& st : search::search_standings(store, "stages")) {
    CHECK((st.state == search::StandingState::finished || st.state == search::StandingState::stopped));
    if (st.race == 1) CHECK(st.fixed == "[]");
    if (st.race == 2) CHECK(st.fixed == "[][dim0]");
  }
}

TEST_CASE("a stage-wise race whose best loses to the race before ends the search", "[stagewise]") {
  // The second race's best scores below the first race's best, which stays the search's pick: no third race,
  // though its best, [][dim0][dim1], had parts left to split.
  const std::map<std::string, double> value{{"[][dim0,dim1]", 50.0}, {"[][dim0][dim1]", 40.0}};
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("stages.db"));
  (void)ingest::store_sweep(store, sweep::parse_sweep(nlohmann::json::parse(kStagewise), "s.json"), kStagewise, 1.0);
  double now = 2.0;
  while (finish_and_decide(store, value, now) > 0) {}
  CHECK(plans_of_race(store, 1).count("[][dim0][dim1]"));
  CHECK(plans_of_race(store, 2).empty());
}

TEST_CASE("a stage-wise search with seeds per rung starts each race on the first rung's seeds", "[stagewise]") {
  nlohmann::json doc = nlohmann::json::parse(kStagewise);
  doc["seeds"] = 2;
  doc["grid"][0]["halving"]["seeds"] = {1, 2};  // one seed at rung 0, both at rung 1
  const std::string text = doc.dump();
  const std::map<std::string, double> value{{"[][dim0,dim1]", 10.0}, {"[][dim0][dim1]", 20.0}};
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("stages.db"));
  (void)ingest::store_sweep(store, sweep::parse_sweep(doc, "s.json"), text, 1.0);
  REQUIRE(stored_jobs(store).size() == 8);
  double now = 2.0;
  while (finish_and_decide(store, value, now) > 0) {}
  REQUIRE_FALSE(plans_of_race(store, 1).empty());
  std::map<std::pair<std::string, int>, int> runs;  // (plan, rung) -> its jobs
  for (const auto& j : stored_jobs(store)) ++runs[{j.plan, j.rung}];
  for (const auto& [at, n] : runs) {
    INFO(at.first << " at rung " << at.second);
    CHECK(n == (at.second == 0 ? 1 : 2));
  }
  for (const auto& st : search::search_standings(store, "stages")) CHECK(st.seeds == (st.rung == 0 ? 1 : 2));
}
