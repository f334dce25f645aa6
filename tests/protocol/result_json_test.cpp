// Job result JSON: exact round trips and errors with paths (result_json.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/util/error.hpp"

using nlohmann::json;
using namespace sprout::protocol;

namespace {

JobResult sample_result() {
  JobResult r;
  r.job_id = "0123456789abcdef0123456789abcdef";
  r.build_id = "sprout 0.1.0 rev test isa x86-64-v3 scalar double Release";
  r.learning = {{0, 50, 1.0 / 3.0, -0.1, 0}, {1, 50, -0.0, 1e-300, 0}, {2, 17, 123456.789, 2.5e-7, 1}};
  r.tests = {{0, 0, 50, 0.1, 0.2}, {0, 1, 49, std::numeric_limits<double>::infinity(), -1e308},
             {1, 0, 50, 0.30000000000000004, 5e-324}};
  r.transfers = {{2, 1}};
  r.final_actor = {{0.1, -0.2, 1.0 / 7.0}, {3.0, 0.5, 0.25}, {1, 1, 0, 0}, {1, 0}, 2};
  r.best_actor = {{0.5}, {}, {1}, {1}, 1};
  r.wall_time_s = 12.345678901234567;
  return r;
}

sprout::util::InputError result_error(const json& j) {
  try {
    parse_job_result(j, "result.json");
  } catch (const sprout::util::InputError& e) {
    return e;
  }
  FAIL("accepted");
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("job results round-trip exactly, through objects and through text", "[protocol]") {
  const JobResult r = sample_result();
  CHECK(parse_job_result(to_json(r), "r") == r);
  const JobResult back = parse_job_result(json::parse(to_json(r).dump()), "r");
  CHECK(back == r);
  CHECK(std::signbit(back.learning[1].return_));  // -0.0 survives
  CHECK(back.tests[2].discounted_return == 5e-324);

  JobResult d = r;
  d.status = JobStatus::diverged;
  d.diverged_episode = 2;
  d.diverged_reason = "non-finite observation";
  d.learning[2].return_ = -std::numeric_limits<double>::infinity();
  CHECK(parse_job_result(json::parse(to_json(d).dump()), "d") == d);
  d.learning[2].discounted_return = std::numeric_limits<double>::quiet_NaN();
  CHECK(std::isnan(parse_job_result(to_json(d), "d").learning[2].discounted_return));

  CHECK(parse_job_result(to_json(JobResult{}), "empty") == JobResult{});
}

TEST_CASE("job results are stored column-wise", "[protocol]") {
  JobResult d = sample_result();
  d.status = JobStatus::diverged;
  d.diverged_episode = 2;
  d.diverged_reason = "speed";
  const json j = to_json(d);
  CHECK(j["learning"]["return"].size() == 3);
  CHECK(j["learning"]["stage"] == json({0, 0, 1}));
  CHECK(j["tests"]["return"][1] == "Infinity");
  CHECK(j["status"] == "diverged");
  CHECK(j["divergence"] == json({{"episode", 2}, {"reason", "speed"}}));
  CHECK(j["transfers"].size() == 1);
  CHECK(j["transfers"][0]["episode"] == 2);
  CHECK(j["transfers"][0]["stage"] == 1);
  CHECK(j["transfers"][0]["shock"]["train_after"] == 123456.789);
  CHECK(j["transfers"][0]["shock"]["test_after"].is_null());  // an infinite return has no finite shock value
  CHECK(to_json(sample_result())["divergence"].is_null());
  CHECK(to_json(sample_result())["wall_time_s"].is_number_float());
}

TEST_CASE("malformed job results give InputError with the path", "[protocol]") {
  const json good = to_json(sample_result());
  struct Case {
    std::function<void(json&)> edit;
    const char* path;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j.erase("build_id"); }, "/build_id"},
      {[](json& j) { j["extra"] = 1; }, "/extra"},
      {[](json& j) { j["status"] = "crashed"; }, "/status"},
      {[](json& j) { j["divergence"] = {{"episode", 1}, {"reason", "x"}}; }, "/divergence"},
      {[](json& j) { j["status"] = "diverged"; }, "/divergence"},
      {[](json& j) { j["learning"]["return"].erase(0); }, "/learning/return"},
      {[](json& j) { j["learning"]["steps"][1] = "fifty"; }, "/learning/steps/1"},
      {[](json& j) { j["tests"]["discounted_return"][0] = "lots"; }, "/tests/discounted_return/0"},
      {[](json& j) { j["transfers"][0]["stage"] = 0; }, "/transfers/0/stage"},
      {[](json& j) { j["final_actor"]["parameters"] = 3; }, "/final_actor/parameters"},
      {[](json& j) { j["best_actor"].erase("episode"); }, "/best_actor/episode"},
      {[](json& j) { j["wall_time_s"] = -1.0; }, "/wall_time_s"},
  };
  for (const auto& c : cases) {
    json j = good;
    c.edit(j);
    INFO("path " << c.path);
    const auto e = result_error(j);
    CHECK(e.context().file == "result.json");
    CHECK(e.context().path == c.path);
    CHECK_THAT(e.what(), Catch::Contains(c.path));
  }
  CHECK_THROWS_AS(parse_job_result(json::array(), "r"), sprout::util::InputError);
}

TEST_CASE("a job result may carry its job spec - results without one still read", "[protocol]") {
  JobResult r = sample_result();
  JobSpec spec;
  spec.seed = 7;
  spec.budget.learning_episodes = 3;
  r.spec = canonicalize(spec);
  const json j = to_json(r);
  REQUIRE(j.contains("spec"));
  CHECK(j["spec"] == to_json(spec));
  const JobResult back = parse_job_result(json::parse(j.dump()), "r");
  CHECK(back == r);
  REQUIRE(back.spec.has_value());
  CHECK(job_id(*back.spec) == job_id(spec));

  CHECK_FALSE(to_json(sample_result()).contains("spec"));  // absent when unknown, as results before the field
  json null_spec = to_json(sample_result());
  null_spec["spec"] = nullptr;
  CHECK_FALSE(parse_job_result(null_spec, "r").spec.has_value());

  json bad = j;
  bad["spec"]["seed"] = "seven";
  CHECK_THROWS_WITH(parse_job_result(bad, "result.json"), Catch::Contains("result.json at /spec") && Catch::Contains("/seed"));
}
