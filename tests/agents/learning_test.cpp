// DDPG and NFAC learn the point_mass task (optimal return -4, zero action -100) within a stated budget, with and
// without developmental layers, and a job is bit-for-bit reproducible.
#include <catch2/catch.hpp>

#include <algorithm>

#include "job_fixture.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;
using sprout::testing::hide_dims_23;
using sprout::testing::point_mass_job;

namespace {
double best_test_return(const protocol::JobResult& r) {
  double best = -1e300;
  for (const auto& t : r.tests) best = std::max(best, t.return_);
  return best;
}
nlohmann::json episodes(int n) { return {{"budget", {{"learning_episodes", n}}}}; }
nlohmann::json with(nlohmann::json a, const nlohmann::json& b) {
  a.merge_patch(b);
  return a;
}
}  // namespace

TEST_CASE("DDPG reaches -10 on point_mass within 400 episodes without DL, and -20 with DL", "[agents][learning]") {
  const auto no_dl = runner::run_job(point_mass_job("ddpg", episodes(400)));
  CHECK(best_test_return(no_dl) > -10.0);
  const auto dl = runner::run_job(point_mass_job("ddpg", with(hide_dims_23("initialization", 100), episodes(400))));
  CHECK(dl.transfers.size() == 1);
  // Before the transfer dims 2 and 3 stay at 0 (pi+ = 0): at best -52. Beating -20 needs the enabled dims learned.
  CHECK(best_test_return(dl) > -20.0);
}

// CACLA's delta is dominated by the critic's error when an action moves the mass little, so NFAC needs wider
// exploration here than on Half-Cheetah (sigma 0.3, a slower critic). The zero action's return is -100.
TEST_CASE("NFAC beats -50 on point_mass within 400 episodes, with and without DL", "[agents][learning]") {
  const nlohmann::json wide = {{"algorithm", {{"params", {{"noise_sigma", 0.3}, {"alpha_critic", 1e-3}, {"actor_steps", 10}}}}}};
  const auto no_dl = runner::run_job(point_mass_job("nfac", with(wide, episodes(400))));
  CHECK(best_test_return(no_dl) > -50.0);
  const auto dl = runner::run_job(point_mass_job("nfac", with(with(wide, hide_dims_23("initialization", 100)), episodes(400))));
  CHECK(best_test_return(dl) > -50.0);
}

TEST_CASE("the same job run twice gives bit-identical curves", "[agents]") {
  for (const std::string algorithm : {"ddpg", "nfac"}) {
    const auto spec = point_mass_job(algorithm, hide_dims_23("ewc", 8));
    const auto a = runner::run_job(spec), b = runner::run_job(spec);
    INFO(algorithm);
    REQUIRE(a.learning.size() == b.learning.size());
    for (std::size_t i = 0; i < a.learning.size(); ++i) {
      CHECK(a.learning[i].discounted_return == b.learning[i].discounted_return);
      CHECK(a.tests[i].discounted_return == b.tests[i].discounted_return);
    }
    CHECK(a.final_actor.parameters == b.final_actor.parameters);
  }
}

TEST_CASE("a plan with every dim enabled from episode 0 gives the same curve, bit for bit, as no DL", "[agents]") {
  for (const std::string algorithm : {"ddpg", "nfac"}) {
    const auto no_dl = point_mass_job(algorithm);
    const auto all_enabled = point_mass_job(
        algorithm, {{"development", {{"plan", nlohmann::json::array({nlohmann::json::array({"dim0", "dim1", "dim2", "dim3"})})}}}, {"transfer", {{"method", "initialization"}}}});
    const auto a = runner::run_job(no_dl), b = runner::run_job(all_enabled);
    INFO(algorithm);
    REQUIRE(a.learning.size() == b.learning.size());
    for (std::size_t i = 0; i < a.learning.size(); ++i) {
      CHECK(a.learning[i].discounted_return == b.learning[i].discounted_return);
      CHECK(a.tests[i].discounted_return == b.tests[i].discounted_return);
    }
    CHECK(a.final_actor.parameters == b.final_actor.parameters);
  }
}
