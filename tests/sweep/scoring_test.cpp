// The ranking vocabulary (sweep/scoring.hpp): each name parses back to its value, and a sweep file naming another
// is refused with the choices.
#include "sprout/sweep/scoring.hpp"

#include <catch2/catch.hpp>

#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"

using namespace sprout;

namespace {
sweep::SweepFile with_halving(const std::string& halving) {
  const std::string text = R"({"name": "s", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "ddpg"},
      "budget": {"learning_episodes": 30}}, "seeds": 3,
      "grid": [{"name": "b", "axes": {"algorithm.params.alpha_actor": [0.001, 0.01]}, "halving": )" +
                           halving + "}]}";
  return sweep::parse_sweep(nlohmann::json::parse(text), "s.json");
}
}  // namespace

TEST_CASE("scoring: every metric and score name parses back to its value, others to nothing", "[sweep]") {
  for (const sweep::Metric m : sweep::kMetrics) CHECK(sweep::parse_metric(sweep::metric_name(m)) == m);
  for (const sweep::Score s : sweep::kScores) CHECK(sweep::parse_score(sweep::score_name(s)) == s);
  CHECK(!sweep::parse_metric("final"));
  CHECK(!sweep::parse_score("best"));
  CHECK(sweep::metric_choices() == "one of best, test, train");
  CHECK(sweep::score_choices() == "one of final, max, area");
}

TEST_CASE("scoring: a halving block's score and metric are read into their values, an unknown one is refused",
          "[sweep]") {
  const sweep::SweepFile ok = with_halving(R"({"rungs": [10, 30], "score": "area", "metric": "test"})");
  REQUIRE(ok.grid.at(0).halving);
  CHECK(ok.grid[0].halving->score == sweep::Score::area);
  CHECK(ok.grid[0].halving->metric == sweep::Metric::test);
  try {
    (void)with_halving(R"({"rungs": [10, 30], "metric": "final-policy"})");
    FAIL("an unknown metric was accepted");
  } catch (const util::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("/grid/0/halving/metric") && Catch::Contains("one of best, test, train"));
  }
}
