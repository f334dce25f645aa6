// The runner: curves, divergence as a status, failures as exceptions, with the dummy env and agent (and the
// agent's quality curve).
#include <catch2/catch.hpp>

#include <cmath>

#include "sprout/protocol/job_json.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;

namespace {
protocol::JobSpec dummy_job(const nlohmann::json& knobs, int episodes = 6, int test_episodes = 2, std::uint64_t seed = 0) {
  return protocol::parse_job_spec({{"env", {{"name", "dummy"}}},
                                   {"algorithm", {{"name", "dummy"}, {"params", knobs}}},
                                   {"seed", seed},
                                   {"budget", {{"learning_episodes", episodes}, {"test_episodes", test_episodes}}}},
                                  "dummy job");
}
}  // namespace

TEST_CASE("the runner records every learning and test episode of the budget", "[runner]") {
  const auto r = runner::run_job(dummy_job(nlohmann::json::object()));
  CHECK(r.status == protocol::JobStatus::completed);
  REQUIRE(r.learning.size() == 6);
  CHECK(r.tests.size() == 12);
  CHECK(r.learning[3].steps == 10);
  CHECK(r.tests[5].episode == 2);
  CHECK(r.tests[5].index == 1);
  CHECK(r.job_id == protocol::job_id(dummy_job(nlohmann::json::object())));
  // The dummy agent's actions shrink, so its returns (-sum a^2) rise.
  CHECK(r.learning[5].return_ > r.learning[0].return_);
}

TEST_CASE("a divergence is recorded with its episode and reason, not thrown", "[runner]") {
  const auto r = runner::run_job(dummy_job({{"diverge_at", 3}}));
  CHECK(r.status == protocol::JobStatus::diverged);
  REQUIRE(r.diverged_episode.has_value());
  CHECK(*r.diverged_episode == 3);
  CHECK(r.diverged_reason.find("diverge_at") != std::string::npos);
  CHECK(r.learning.size() == 4);
}

TEST_CASE("an agent failure propagates as an exception naming the episode", "[runner]") {
  CHECK_THROWS_WITH(runner::run_job(dummy_job({{"fail_at", 2}})), Catch::Contains("episode 2"));
}

namespace {
// A dummy job on the quality curve: 300 learning episodes of 10 steps, one test episode after each.
protocol::JobSpec quality_job(double quality, std::uint64_t seed, const nlohmann::json& knobs = nlohmann::json::object()) {
  nlohmann::json params = {{"quality", quality}, {"tau", 50.0}, {"seed_sd", 5.0}, {"episode_sd", 2.0}};
  params.update(knobs);
  return dummy_job(params, 300, 1, seed);
}

double late_test_mean(const protocol::JobResult& r, std::size_t late) {
  double sum = 0.0;
  for (std::size_t i = r.tests.size() - late; i < r.tests.size(); ++i) sum += r.tests[i].return_;
  return sum / static_cast<double>(late);
}
}  // namespace

TEST_CASE("without a quality the dummy agent's curve is the one it always had", "[runner]") {
  const auto r = runner::run_job(dummy_job(nlohmann::json::object()));
  // Seed 0, one action dim: a = sin(1) / (1 + 0.1 n) after n learning episodes, for 10 steps.
  for (const auto& e : r.learning) {
    const double a = std::sin(1.0) / (1.0 + 0.1 * e.episode);
    CHECK(e.return_ == Approx(-10.0 * a * a).epsilon(1e-12));
  }
}

TEST_CASE("a dummy job with a quality follows its curve, ranks by its quality, and its seeds differ", "[runner]") {
  SECTION("without noise the test return is steps (L / 1000 - 1), L = q (1 - exp(-(t + 1) / tau))") {
    const auto r = runner::run_job(quality_job(80.0, 0, {{"seed_sd", 0.0}, {"episode_sd", 0.0}}));
    for (const auto& e : r.tests) {
      const double level = 80.0 * (1.0 - std::exp(-(e.episode + 1) / 50.0));
      CHECK(e.return_ == Approx(10.0 * (level / 1000.0 - 1.0)).epsilon(1e-12));
    }
  }
  SECTION("a higher quality gives a higher late return, on every seed") {
    for (std::uint64_t seed : {0, 1}) {
      const double low = late_test_mean(runner::run_job(quality_job(20.0, seed)), 100);
      const double mid = late_test_mean(runner::run_job(quality_job(50.0, seed)), 100);
      const double high = late_test_mean(runner::run_job(quality_job(80.0, seed)), 100);
      CHECK(low < mid);
      CHECK(mid < high);
    }
  }
  SECTION("two seeds differ: their offsets and their noise") {
    const auto a = runner::run_job(quality_job(50.0, 0)), b = runner::run_job(quality_job(50.0, 1));
    CHECK(late_test_mean(a, 100) != late_test_mean(b, 100));
    CHECK(a.tests != b.tests);
    CHECK(runner::run_job(quality_job(50.0, 0)).tests == a.tests);  // deterministic
  }
}
