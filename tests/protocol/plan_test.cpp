// resolve_plan: development plans resolved to per-dim stages through the catalogue (plan.hpp).
#include <catch2/catch.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/util/error.hpp"

using nlohmann::json;
using namespace sprout::protocol;

namespace {
JobSpec with_plan(const char* plan, const char* method = "ewc", const json& env_params = json::object()) {
  return parse_job_spec({{"env", {{"name", "point_mass"}, {"params", env_params}}},
                         {"transfer", {{"method", method}}},
                         {"development", {{"plan", json::parse(plan)}}}},
                        "plan.json");
}
using V = std::vector<int>;
}  // namespace

TEST_CASE("resolve_plan: method none enables everything from the start", "[protocol]") {
  const ResolvedPlan p = resolve_plan(parse_job_spec({{"development", {{"plan", json::parse(R"([["dim0"], ["dim1"]])")}}}}, "x"));
  CHECK(p.state_stage == V{0, 0, 0, 0});
  CHECK(p.action_stage == V{0, 0, 0, 0});
  CHECK(p.num_stages == 1);
  // The plan of a hand-built none spec is ignored too.
  JobSpec s;
  s.development.plan = {{{"dim0", StageEntry::Part::both}}, {{"dim1", StageEntry::Part::both}}};
  CHECK(resolve_plan(s).num_stages == 1);
}

TEST_CASE("resolve_plan: two stages of two dims", "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["dim0", "dim1"], ["dim2", "dim3"]])"));
  CHECK(p.state_stage == V{0, 0, 1, 1});
  CHECK(p.action_stage == V{0, 0, 1, 1});
  CHECK(p.num_stages == 2);
}

TEST_CASE("resolve_plan: state and action parts staged apart", "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["dim0"], ["dim1.state"], ["dim1.action", "second_half"]])", "initialization"));
  CHECK(p.state_stage == V{0, 1, 2, 2});
  CHECK(p.action_stage == V{0, 2, 2, 2});
  CHECK(p.num_stages == 3);
}

TEST_CASE("resolve_plan: dims named in no stage are always enabled", "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["dim0"], ["dim1"]])"));
  CHECK(p.state_stage == V{0, 1, 0, 0});
  CHECK(p.action_stage == V{0, 1, 0, 0});
  // Delaying perception only (REFERENCE.md 19.12: a deliberate extension) leaves the action on.
  const ResolvedPlan q = resolve_plan(with_plan(R"([["dim0"], ["dim3.state"]])"));
  CHECK(q.state_stage == V{0, 0, 0, 1});
  CHECK(q.action_stage == V{0, 0, 0, 0});
}

TEST_CASE("resolve_plan: a plan with only stage 0 enables every dim from episode 0", "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["first_half", "second_half"]])"));
  CHECK(p.state_stage == V{0, 0, 0, 0});
  CHECK(p.action_stage == V{0, 0, 0, 0});
  CHECK(p.num_stages == 1);
}

TEST_CASE("resolve_plan follows the env's dims parameter", "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["dim0"], ["dim1"]])", "ewc", {{"dims", 6}}));
  CHECK(p.state_stage == V{0, 1, 0, 0, 0, 0});
  CHECK(p.action_stage.size() == 6);
  // With 2 dims there is no dim3 group: the error lists the groups of those dims.
  CHECK_THROWS_WITH(with_plan(R"([["dim0"], ["dim3"]])", "ewc", {{"dims", 2}}),
                    Catch::Contains("/development/plan/1/0") && Catch::Contains("unknown limb group \"dim3\"") &&
                        Catch::Contains("one of dim0, dim1, first_half, second_half"));
}

TEST_CASE("resolve_plan checks hand-built specs", "[protocol]") {
  JobSpec s = with_plan(R"([["dim0"], ["dim1"]])");
  s.development.plan[1][0].group = "elbows";
  CHECK_THROWS_WITH(resolve_plan(s, "mine"), Catch::Contains("mine") && Catch::Contains("/development/plan/1/0") &&
                                                Catch::Contains("unknown limb group"));
  s.env.name = "moon_lander";
  CHECK_THROWS_WITH(resolve_plan(s), Catch::Contains("/env/name"));
}

TEST_CASE("stage entry text", "[protocol]") {
  CHECK(stage_entry_text({"knees", StageEntry::Part::both}) == "knees");
  CHECK(stage_entry_text({"knees", StageEntry::Part::state}) == "knees.state");
  CHECK(stage_entry_text({"knees", StageEntry::Part::action}) == "knees.action");
}

TEST_CASE("resolve_plan: an env's groups follow its parameters (point_mass with 6 dims has dim5 and halves of 3)",
          "[protocol]") {
  const ResolvedPlan p = resolve_plan(with_plan(R"([["first_half"], ["dim5"]])", "ewc", {{"dims", 6}}));
  CHECK(p.state_stage == V{0, 0, 0, 0, 0, 1});
  CHECK(p.num_stages == 2);
  CHECK_THROWS_AS(resolve_plan(with_plan(R"([["dim0"], ["dim5"]])", "ewc", {{"dims", 4}})), sprout::util::InputError);
}
