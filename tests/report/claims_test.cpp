// The claims table's statistics: exact rank-sum p-values against scipy (python3-scipy: mannwhitneyu's exact method
// on untied samples; on tied ones scipy's exact permutation test of the mid-rank sum, which is what rank_sum_p
// computes: scipy's "exact" Mann-Whitney ignores ties in its null distribution), Holm's adjustment, the final policy, gaits and an
// arm's comparison with its baseline on paired seeds.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>

#include <unistd.h>

#include "sprout/report/claims.hpp"

using namespace sprout::report;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string py_list(const std::vector<double>& v) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? "," : "") << v[i];
  return out.str() + "]";
}

// scipy's p-value for a and b: "mwu" (mannwhitneyu, method exact) or "perm" (permutation_test over every split of
// the distance of the mid-rank sum from its mean: two-sided as |W - E| >= |w - E|, the convention of every p-value
// in docs/results.md; with unequal tie groups the distribution is not symmetric, and twice the smaller tail differs).
double scipy_p(const std::string& how, const std::vector<double>& a, const std::vector<double>& b) {
  const std::string script =
      "import numpy as np\nfrom scipy.stats import mannwhitneyu, permutation_test, rankdata\n"
      "a = " + py_list(a) + "\nb = " + py_list(b) + "\n"
      "if '" + how + "' == 'mwu':\n  print(repr(mannwhitneyu(a, b, method='exact').pvalue))\n"
      "else:\n"
      "  mean = len(a) * (len(a) + len(b) + 1) / 2\n"
      "  def w(x, y, axis=-1):\n"
      "    r = rankdata(np.concatenate([x, y], axis=axis), axis=axis)[..., :len(a)].sum(axis=axis)\n"
      "    return np.abs(r - mean)\n"
      "  print(repr(permutation_test((a, b), w, permutation_type='independent', n_resamples=np.inf,\n"
      "                              alternative='greater').pvalue))\n";
  const std::string path = "/tmp/sprout_claims_scipy_" + std::to_string(::getpid()) + ".py";
  std::FILE* f = std::fopen(path.c_str(), "w");
  REQUIRE(f);
  std::fputs(script.c_str(), f);
  std::fclose(f);
  std::FILE* p = ::popen(("/usr/bin/python3 " + path).c_str(), "r");
  REQUIRE(p);
  char line[128] = {};
  const bool read = std::fgets(line, sizeof line, p) != nullptr;
  const int rc = ::pclose(p);
  std::remove(path.c_str());
  INFO("python3-scipy must be installed (scripts/install-deps)");
  REQUIRE(read);
  REQUIRE(rc == 0);
  return std::stod(line);
}

// Deterministic pseudo-random samples: values on a grid of `levels` (few levels: ties).
std::vector<double> sample(unsigned seed, std::size_t n, int levels, double shift) {
  std::vector<double> out;
  unsigned x = seed * 2654435761u + 1;
  for (std::size_t i = 0; i < n; ++i) {
    x = x * 1664525u + 1013904223u;
    out.push_back(static_cast<double>((x >> 8) % static_cast<unsigned>(levels)) + shift);
  }
  return out;
}

Run run_of(std::int64_t seed, std::vector<double> test, std::vector<std::int64_t> transfers = {}) {
  Run r;
  r.seed = seed;
  r.state = RunState::completed;
  r.test = std::move(test);
  r.transfers = std::move(transfers);
  return r;
}

}  // namespace

TEST_CASE("rank_sum_p equals scipy's exact Mann-Whitney p-value on untied samples", "[report][claims]") {
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> cases = {
      {{1.5, 2.25, 9, 11}, {3, 4, 5, 6, 7}},
      {sample(1, 10, 1000000, 0.0), sample(2, 10, 1000000, 0.5)},
      {sample(3, 20, 1000000, 0.0), sample(4, 20, 1000000, 100000.25)},
      {sample(5, 7, 1000000, 0.0), sample(6, 13, 1000000, 300000.75)},
  };
  for (const auto& [a, b] : cases) {
    const double ours = rank_sum_p(a, b);
    const double theirs = scipy_p("mwu", a, b);
    INFO(py_list(a) << " vs " << py_list(b));
    CHECK(ours == Approx(theirs).epsilon(1e-9));
  }
  CHECK(rank_sum_p({1, 2, 3}, {4, 5, 6}) == Approx(0.1));  // 2 of the 20 splits are as extreme
}

TEST_CASE("rank_sum_p equals scipy's exact permutation test of the mid-rank sum on tied samples", "[report][claims]") {
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> cases = {
      {{1, 2, 2, 3, 5}, {2, 3, 4, 4, 6, 7}},  // scipy's mannwhitneyu "exact" gives 0.177 here: not a tie-exact test
      {sample(7, 8, 4, 0.0), sample(8, 8, 4, 1.0)},
      {sample(9, 10, 3, 0.0), sample(10, 9, 3, 0.0)},
      {{0, 0, 0, 0, 1}, {0, 0, 1, 1, 1, 1}},
  };
  for (const auto& [a, b] : cases) {
    const double ours = rank_sum_p(a, b);
    const double theirs = scipy_p("perm", a, b);
    INFO(py_list(a) << " vs " << py_list(b));
    CHECK(ours == Approx(theirs).epsilon(1e-9));
  }
  CHECK(rank_sum_p({5, 5, 5}, {5, 5, 5}) == Approx(1.0));
  CHECK(std::isnan(rank_sum_p({}, {1.0})));
}

TEST_CASE("Holm's adjustment steps down and stays monotone, NaNs left out", "[report][claims]") {
  const std::vector<double> adjusted = holm({0.01, 0.04, kNaN, 0.03, 0.5});
  CHECK(adjusted[0] == Approx(0.04));   // 4 x 0.01
  CHECK(adjusted[3] == Approx(0.09));   // 3 x 0.03
  CHECK(adjusted[1] == Approx(0.09));   // 2 x 0.04 = 0.08, raised to the step before
  CHECK(adjusted[4] == Approx(0.5));    // 1 x 0.5
  CHECK(std::isnan(adjusted[2]));
  CHECK(holm({0.6, 0.7})[0] == Approx(1.0));  // capped
}

TEST_CASE("the final policy is the mean test return over the last 10 % of episodes", "[report][claims]") {
  std::vector<double> test(20, 0.0);
  test[18] = 10;
  test[19] = kNaN;  // a missing value is left out, not counted as 0
  CHECK(final_window(20) == 2);
  CHECK(final_window(5) == 1);
  CHECK(final_policy(run_of(0, test), 20) == Approx(10));
  test[18] = kNaN;
  CHECK(std::isnan(final_policy(run_of(0, test), 20)));
  // The best-so-far score keeps a peak the final policy has lost.
  std::vector<double> peak = {0, 0, 500, 0, 0, 0, 0, 0, 0, -100};
  CHECK(score_at(run_of(0, peak), ClaimMetric::best, 10, 10) == 500);
  CHECK(score_at(run_of(0, peak), ClaimMetric::final_policy, 10, 10) == -100);
}

TEST_CASE("a run holds a gait when at least half of its last test episodes walk", "[report][claims]") {
  const GaitRule cheetah = *default_gait_rule("half_cheetah");
  const GaitRule humanoid = *default_gait_rule("humanoid");
  CHECK_FALSE(default_gait_rule("dummy"));
  CHECK(cheetah.is_gait(500, kHalfCheetahGaitDistance));
  CHECK_FALSE(cheetah.is_gait(500, kHalfCheetahGaitDistance - 0.1));
  CHECK_FALSE(humanoid.is_gait(kHumanoidGaitSteps - 1, 50));  // fell: no gait however far it got
  CHECK(humanoid.is_gait(kHumanoidGaitSteps, kHumanoidGaitDistance));
  Run r = run_of(0, std::vector<double>(20, 0.0));
  r.test_steps.assign(20, 500);
  r.test_distance.assign(20, 0.0);
  r.test_undiscounted.assign(20, 100);
  r.test_distance[18] = 2 * kHalfCheetahGaitDistance;
  CHECK(run_end(r, 20, cheetah).gait_fraction == Approx(0.5));
  CHECK(run_end(r, 20, cheetah).holds_gait());
  CHECK_FALSE(run_end(r, 20, cheetah).holds_return());
  r.test_distance[18] = kNaN;  // not measured: the share is over the measured episodes
  CHECK(run_end(r, 20, cheetah).gait_fraction == Approx(0.0));
}

TEST_CASE("an arm is compared with its baseline on paired seeds, before its first transfer and at the end",
          "[report][claims]") {
  // Arm: ahead before T1 (episode 4), then loses it; baseline flat. Seed 9 has no baseline run: left out.
  std::vector<Run> arm, base;
  for (int s = 0; s < 6; ++s) {
    arm.push_back(run_of(s, {0, 10.0 + s, 20.0 + s, 30.0 + s, -5, -5, -5, -5, -5, -5}, {4}));
    base.push_back(run_of(s, {0, 1, 1, 1, 1, 1, 1, 1, 1, 1.0 + 0.1 * s}));
  }
  arm.push_back(run_of(9, std::vector<double>(10, 100.0), {4}));
  const ArmComparison best = compare_arm(arm, base, 10, ClaimMetric::best, std::nullopt);
  CHECK(best.seeds.size() == 6);
  REQUIRE(best.t1);
  CHECK(*best.t1 == 4);
  CHECK(best.before_t1.median == Approx(32.5));  // the running maxima at episode 3: 30..35
  CHECK(best.baseline_before_t1.median == Approx(1));
  CHECK(best.p_before_t1 == Approx(rank_sum_p({30, 31, 32, 33, 34, 35}, {1, 1, 1, 1, 1, 1})));
  CHECK(best.p_end < 0.01);  // the peak is kept by the best-so-far score
  REQUIRE(best.episodes_to_reach);
  CHECK(*best.episodes_to_reach == 2);  // its median best-so-far passes the baseline's 1.25 after 2 episodes
  const ArmComparison final = compare_arm(arm, base, 10, ClaimMetric::final_policy, std::nullopt);
  CHECK(final.end.median == Approx(-5));  // the policy it ends with is worse than the baseline's
  CHECK(final.baseline_end.median > 1);
  CHECK(final.p_end < 0.01);
}

TEST_CASE("query shocks counts gaits by distance: walking before a transfer, and again within the window",
          "[report][claims]") {
  const GaitRule rule = *default_gait_rule("half_cheetah");
  auto walker = [&](std::int64_t seed, std::size_t falls_from, std::size_t back_at) {
    Run r = run_of(seed, std::vector<double>(60, 1.0), {30});
    r.test_steps.assign(60, 500);
    r.test_undiscounted.assign(60, 1.0);
    r.test_distance.assign(60, 2 * kHalfCheetahGaitDistance);
    for (std::size_t e = falls_from; e < back_at && e < 60; ++e) r.test_distance[e] = 0;
    sprout::protocol::TransferShock s;
    s.stage = 1;
    s.episode = 30;
    s.test_before = 1;
    s.test_after = 1;
    r.shocks = {s};
    return r;
  };
  // Seed 0 walks on after the transfer, seed 1 walks again 19 episodes on (within the window), seed 2 only after
  // it, seed 3 never walked before it.
  const std::vector<Run> runs = {walker(0, 60, 60), walker(1, 30, 49), walker(2, 30, 50), walker(3, 0, 60)};
  const auto shocks = summarize_shocks(runs, kGaitReturn, &rule);
  REQUIRE(shocks.size() == 1);
  CHECK(shocks[0].walking_before == 3);
  CHECK(shocks[0].walking_kept == 2);
  CHECK(summarize_shocks(runs)[0].walking_before == -1);  // without a rule: not measured
}
