// The figure statistics against hand-computed values: type-7 quartiles, running maxima, diverged and unfinished
// runs, transfer moments and rankings.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "sprout/report/aggregate.hpp"

using namespace sprout::report;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Run run(RunState state, std::vector<double> test, std::vector<std::int64_t> transfers = {}) {
  Run r;
  r.state = state;
  r.build_id = "b1";
  r.train = test;
  for (double& v : r.train) v = std::isnan(v) ? v : v / 2;
  r.test = std::move(test);
  r.transfers = std::move(transfers);
  return r;
}

// Three plotted runs (one diverged after episode 1) and three that must be left out.
std::vector<Run> runs() {
  return {run(RunState::completed, {1, 3, 2, 5}, {1, 3}), run(RunState::completed, {2, 1, 4, 4}, {2}),
          run(RunState::diverged, {0, 6, kNaN, kNaN}, {1}), run(RunState::running, {100, 100}, {0}),
          run(RunState::pending, {}), run(RunState::failed, {})};
}

}  // namespace

TEST_CASE("type-7 quantiles of odd, even and single counts", "[report]") {
  CHECK(quantile7({1, 2, 3, 4}, 0.25) == Approx(1.75));
  CHECK(quantile7({1, 2, 3, 4}, 0.5) == Approx(2.5));
  CHECK(quantile7({1, 2, 3, 4}, 0.75) == Approx(3.25));
  CHECK(quantile7({1, 2, 3, 4, 5}, 0.25) == Approx(2));
  CHECK(quantile7({1, 2, 3, 4, 5}, 0.75) == Approx(4));
  CHECK(quantile7({1, 3, 10}, 0.75) == Approx(6.5));
  CHECK(quantile7({7}, 0.25) == 7);
  CHECK(quantile7({7}, 0.75) == 7);
  CHECK_THROWS(quantile7({}, 0.5));
}

TEST_CASE("the best series is the running maximum and a diverged run keeps it to the end", "[report]") {
  const auto best = series(run(RunState::diverged, {kNaN, 2, 1, kNaN}), Metric::best, 5);
  REQUIRE(best.size() == 5);
  CHECK(std::isnan(best[0]));
  CHECK(best[1] == 2);
  CHECK(best[2] == 2);
  CHECK(best[4] == 2);  // past the end of its curve
  const auto test = series(run(RunState::diverged, {kNaN, 2, 1}), Metric::test, 4);
  CHECK(test[2] == 1);
  CHECK(std::isnan(test[3]));
}

TEST_CASE("the median, quartiles, mean, min, max and n per episode over the plotted runs", "[report]") {
  const Aggregate a = aggregate(runs(), Metric::best, 4);
  // best series: [1,3,3,5], [2,2,4,4], [0,6,6,6] (diverged, carried)
  const Band& b = a.band;
  REQUIRE(b.size() == 4);
  CHECK(b.n == std::vector<int>{3, 3, 3, 3});
  CHECK(b.median[0] == Approx(1));
  CHECK(b.q1[0] == Approx(0.5));
  CHECK(b.q3[0] == Approx(1.5));
  CHECK(b.mean[1] == Approx(11.0 / 3));
  CHECK(b.median[2] == Approx(4));
  CHECK(b.q1[2] == Approx(3.5));
  CHECK(b.q3[2] == Approx(5));
  CHECK(b.median[3] == Approx(5));
  CHECK(b.min[3] == 4);
  CHECK(b.max[3] == 6);
  CHECK(a.runs.used == 3);
  CHECK(a.runs.completed == 2);
  CHECK(a.runs.diverged == 1);
  CHECK(a.runs.running == 1);
  CHECK(a.runs.pending == 1);
  CHECK(a.runs.failed == 1);
  CHECK(a.builds == std::set<std::string>{"b1"});
}

TEST_CASE("with the plain test return a diverged run counts only where it has values", "[report]") {
  const Aggregate a = aggregate(runs(), Metric::test, 4);
  CHECK(a.band.n == std::vector<int>{3, 3, 2, 2});
  CHECK(a.band.median[2] == Approx(3));   // {2, 4}
  CHECK(a.band.q1[2] == Approx(2.5));
  const Aggregate t = aggregate(runs(), Metric::train, 4);
  CHECK(t.band.median[1] == Approx(1.5));  // train = test / 2: {1.5, 0.5, 3}
}

TEST_CASE("transfer moments are over the plotted runs that reached each transfer", "[report]") {
  const Aggregate a = aggregate(runs(), Metric::best, 4);
  REQUIRE(a.transfers.size() == 2);
  CHECK(a.transfers[0].transfer == 1);
  CHECK(a.transfers[0].reached == 3);  // the running run's transfer is left out
  CHECK(a.transfers[0].mean == Approx(4.0 / 3));
  CHECK(a.transfers[0].median == Approx(1));
  CHECK(a.transfers[0].q3 == Approx(1.5));
  CHECK(a.transfers[1].reached == 1);
  CHECK(a.transfers[1].mean == Approx(3));
}

TEST_CASE("a single run is its own median and band", "[report]") {
  const Aggregate a = aggregate({run(RunState::completed, {4, 2, 7})}, Metric::best, 3);
  CHECK(a.band.median == std::vector<double>{4, 4, 7});
  CHECK(a.band.q1 == a.band.median);
  CHECK(a.band.q3 == a.band.median);
  CHECK(a.transfers.empty());
}

TEST_CASE("rankings: maximum of the median and its first episode, final 10 percent, area", "[report]") {
  const Ranking r = rank(aggregate(runs(), Metric::best, 4).band);  // medians 1, 3, 4, 5
  CHECK(r.max_median == Approx(5));
  CHECK(r.max_episode == 3);
  CHECK(r.final_median == Approx(5));  // the last 10 % of 4 episodes is one episode
  CHECK(r.area == Approx(13));
  Band flat;
  flat.median = {2, 5, 5, 1, 1, 1, 1, 1, 1, 1, 1, 3, 4};
  flat.n.assign(flat.median.size(), 1);
  const Ranking f = rank(flat);
  CHECK(f.max_episode == 1);             // ties keep the first episode
  CHECK(f.final_median == Approx(3.5));  // the last 2 of 13 episodes
  const Ranking none = rank(aggregate({run(RunState::running, {1})}, Metric::best, 2).band);
  CHECK(std::isnan(none.max_median));
  CHECK(none.max_episode == -1);
}
