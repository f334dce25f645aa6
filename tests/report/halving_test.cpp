// Seed-aware asynchronous successive halving (issue 12): which configurations go on to the next rung, against
// hand-worked cases; the median over seeds, not one lucky seed, ranks a configuration; bad plans are refused.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "sprout/report/halving.hpp"
#include "sprout/util/error.hpp"

using namespace sprout::report;

namespace {

const HalvingPlan kPlan{{100, 300, 900}, 1.0 / 3.0, Score::final};

Contender at_first_rung(const std::string& id, double score) { return {id, {score}, 0}; }

std::vector<std::string> ids(const std::vector<Promotion>& ps, int rung) {
  std::vector<std::string> out;
  for (const auto& p : ps)
    if (p.rung == rung) out.push_back(p.id);
  return out;
}

Run run_with(std::vector<double> test) {
  Run r;
  r.state = RunState::completed;
  r.train = test;
  r.test = std::move(test);
  return r;
}

}  // namespace

TEST_CASE("halving admits the best third of the configurations that completed a rung, asynchronously", "[report]") {
  // Nine configurations, three still running their first rung.
  std::vector<Contender> cs = {at_first_rung("a", 5), at_first_rung("b", 9)};
  for (const char* id : {"g", "h", "i"}) cs.push_back({id, {}, 0});
  CHECK(promotions(cs, kPlan).empty());  // 2 completed: a third of them is none yet
  cs.push_back(at_first_rung("c", 1));
  CHECK(promotions(cs, kPlan) == std::vector<Promotion>{{"b", 1}});  // 3 completed: the best goes on at once
  cs[1].admitted = 1;  // b's seeds were queued for rung 1
  CHECK(promotions(cs, kPlan).empty());
  // Three more complete, one better than b: the quota is now 2, so it goes on too, without waiting for the rest.
  for (auto [id, score] : {std::pair{"d", 12.0}, {"e", 0.5}, {"f", 2.0}}) cs.push_back(at_first_rung(id, score));
  CHECK(promotions(cs, kPlan) == std::vector<Promotion>{{"d", 1}});
  cs[6].admitted = 1;  // d
  // b completes rung 1 while d runs: of 1 completed there, none goes on to rung 2 yet.
  cs[1].scores.push_back(20);
  CHECK(ids(promotions(cs, kPlan), 2).empty());
  // d completes too. Every configuration admitted to rung 1 has completed it, but rung 0 is still open (g, h and
  // i run): a later result there may admit more to rung 1, so rung 1 is not closed and nothing goes on yet.
  cs[6].scores.push_back(30);
  CHECK_FALSE(rung_closed(cs, 1, kPlan.keep));
  CHECK(ids(promotions(cs, kPlan), 2).empty());
  // g, h and i complete rung 0, which closes: its quota is now 3 of 9, so a goes on too, and rung 1 waits for it.
  for (std::size_t i = 2; i < 5; ++i) cs[i].scores.push_back(0.1 * static_cast<double>(i));
  CHECK(rung_closed(cs, 0, kPlan.keep));
  CHECK(promotions(cs, kPlan) == std::vector<Promotion>{{"a", 1}});
  cs[0].admitted = 1;
  CHECK_FALSE(rung_closed(cs, 1, kPlan.keep));
  CHECK(ids(promotions(cs, kPlan), 2).empty());
  // a completes rung 1, which closes: its best goes on to the full budget.
  cs[0].scores.push_back(25);
  CHECK(rung_closed(cs, 1, kPlan.keep));
  CHECK(ids(promotions(cs, kPlan), 2) == std::vector<std::string>{"d"});
}

TEST_CASE("halving's decisions depend on the scores only: order, ties and NaN", "[report]") {
  std::vector<Contender> cs;
  for (int i = 0; i < 9; ++i) cs.push_back(at_first_rung("c" + std::to_string(i), i % 3 == 0 ? 7.0 : i));
  cs.push_back(at_first_rung("nan", std::numeric_limits<double>::quiet_NaN()));  // no test return yet: last
  cs.push_back(at_first_rung("top", std::numeric_limits<double>::quiet_NaN()));
  cs.back().scores[0] = 100;
  // 11 completed: 3 admitted: top (100), c8 (8), then of the 7s (c0, c3, c6) the first id... c7 (7) ties with them.
  const auto expected = std::vector<std::string>{"top", "c8", "c0"};
  CHECK(ids(promotions(cs, kPlan), 1) == expected);
  std::mt19937 rng(3);
  for (int k = 0; k < 5; ++k) {
    std::shuffle(cs.begin(), cs.end(), rng);
    CHECK(ids(promotions(cs, kPlan), 1) == expected);  // a restarted coordinator lists them in another order
  }
  // Admitting ties: every 7 goes on with c0, the last one the quota admits; the 6 below them does not.
  HalvingPlan ties = kPlan;
  ties.admit_ties = true;
  auto admitted = ids(promotions(cs, ties), 1);
  std::sort(admitted.begin(), admitted.end());
  CHECK(admitted == std::vector<std::string>{"c0", "c3", "c6", "c7", "c8", "top"});
}

TEST_CASE("a configuration is ranked by its median over seeds, so one lucky seed does not carry it", "[report]") {
  // Three seeds each. "steady" has three good runs; "lucky" one excellent and two poor.
  const std::vector<Run> steady = {run_with({1, 5, 6, 6}), run_with({1, 4, 6, 7}), run_with({0, 5, 6, 6})};
  const std::vector<Run> lucky = {run_with({1, 9, 40, 50}), run_with({0, 1, 1, 1}), run_with({0, 0, 1, 2})};
  CHECK(rung_score(steady, 4, Score::final) > rung_score(lucky, 4, Score::final));
  CHECK(rung_score(steady, 4, Score::final) == Approx(6.0));  // best so far 6, 7, 6 at the end: median 6
  CHECK(rung_score(steady, 4, Score::max) == Approx(6.0));
  // Cut at a rung: only the first 2 episodes count.
  CHECK(rung_score(steady, 2, Score::final) == Approx(5.0));
  CHECK(rung_score(steady, 2, Score::area) == Approx(1.0 + 5.0));
  // The per-episode test return sees a fall after the best, which the best-so-far curve hides.
  const std::vector<Run> falls = {run_with({1, 9, 2, 2}), run_with({1, 9, 3, 2}), run_with({1, 9, 2, 3})};
  CHECK(rung_score(falls, 4, Score::final) == Approx(9.0));
  CHECK(rung_score(falls, 4, Score::final, Metric::test) == Approx(2.0));
  CHECK(rung_score(falls, 4, Score::final, Metric::test) < rung_score(steady, 4, Score::final, Metric::test));
}

TEST_CASE("a halving plan without rungs, with falling budgets or a keep outside (0, 1) is refused", "[report]") {
  CHECK_NOTHROW(check_plan(kPlan, "s.json"));
  CHECK_THROWS_WITH(check_plan({{}, 0.5, Score::final}, "s.json"), Catch::Contains("s.json") && Catch::Contains("/rungs"));
  CHECK_THROWS_WITH(check_plan({{100, 100}, 0.5, Score::final}, "s.json"), Catch::Contains("/rungs/1"));
  CHECK_THROWS_WITH(check_plan({{0, 100}, 0.5, Score::final}, "s.json"), Catch::Contains("/rungs/0"));
  CHECK_THROWS_WITH(check_plan({{100, 300}, 1.0, Score::final}, "s.json"), Catch::Contains("/keep"));
  CHECK_THROWS_WITH(check_plan({{100, 300}, 0.0, Score::final}, "s.json"), Catch::Contains("/keep"));
}
