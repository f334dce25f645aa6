// The runner: curves, divergence as a status, failures as exceptions, with the dummy env and agent.
#include <catch2/catch.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;

namespace {
protocol::JobSpec dummy_job(const nlohmann::json& knobs, int episodes = 6) {
  return protocol::parse_job_spec({{"env", {{"name", "dummy"}}},
                                   {"algorithm", {{"name", "dummy"}, {"params", knobs}}},
                                   {"budget", {{"learning_episodes", episodes}, {"test_episodes", 2}}}},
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
