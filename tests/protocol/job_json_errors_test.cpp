// Bad job specs: every kind of error names the file, the JSON path, the value and what was expected.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "sprout/protocol/job_json.hpp"
#include "sprout/util/error.hpp"

using nlohmann::json;
using namespace sprout::protocol;
using sprout::util::InputError;

namespace {

// A valid two-stage EWC job; each case patches it (RFC 7386 merge patch) into an invalid one.
json base_spec() {
  return json::parse(R"({
    "env": {"name": "point_mass"},
    "algorithm": {"name": "ddpg", "params": {}},
    "development": {"plan": [["dim0", "dim1"], ["dim2", "dim3"]]},
    "transfer": {"method": "ewc"}
  })");
}

struct BadCase {
  const char* patch;     // JSON merge patch applied to base_spec()
  const char* path;      // the JSON path the error must name
  const char* expected;  // a part of what the error says was expected
};

}  // namespace

TEST_CASE("the base of the bad-input cases is valid", "[protocol]") {
  CHECK_NOTHROW(parse_job_spec(base_spec(), "base.json"));
}

TEST_CASE("bad job specs give InputError with file, path, value and expectation", "[protocol]") {
  const BadCase cases[] = {
      // unknown keys, anywhere
      {R"({"sede": 1})", "/sede", "seed"},
      {R"({"algorithm": {"params": {"taus": 0.1}}})", "/algorithm/params/taus", "tau"},
      {R"({"network": {"hidden": [3]}})", "/network/hidden", "actor_hidden"},
      {R"({"transfer": {"ewc": {"decay": 0.9}}})", "/transfer/ewc/decay", "eta"},
      {R"({"budget": {"episodes": 10}})", "/budget/episodes", "learning_episodes"},
      {R"({"development": {"trigger": {"kind": "fixed_episodes", "episodes": [5], "sm": 3}}})",
       "/development/trigger/sm", "episodes"},
      // the other algorithm's params
      {R"({"algorithm": {"params": {"lambda": 0.5}}})", "/algorithm/params/lambda", "tau"},
      {R"({"algorithm": {"name": "nfac", "params": {"tau": 0.5}}})", "/algorithm/params/tau", "lambda"},
      // wrong types
      {R"({"algorithm": {"params": {"tau": "0.1"}}})", "/algorithm/params/tau", "(0, 1]"},
      {R"({"algorithm": {"params": {"minibatch": 2.5}}})", "/algorithm/params/minibatch", "an integer"},
      {R"({"algorithm": {"params": {"reset_replay_at_transfer": 1}}})", "/algorithm/params/reset_replay_at_transfer",
       "true or false"},
      {R"({"network": {"actor_hidden": 50}})", "/network/actor_hidden", "an array"},
      {R"({"env": "point_mass"})", "/env", "an object"},
      {R"({"development": {"plan": [["dim0", 1]]}})", "/development/plan/0/1", "a string"},
      // out of range
      {R"({"algorithm": {"params": {"tau": 0}}})", "/algorithm/params/tau", "(0, 1]"},
      {R"({"algorithm": {"params": {"tau": 1.5}}})", "/algorithm/params/tau", "(0, 1]"},
      {R"({"algorithm": {"params": {"alpha_actor": 0}}})", "/algorithm/params/alpha_actor", "(0, 1]"},
      {R"({"algorithm": {"params": {"alpha_critic": -0.001}}})", "/algorithm/params/alpha_critic", "(0, 1]"},
      {R"({"algorithm": {"params": {"gamma": 1.0}}})", "/algorithm/params/gamma", "[0, 1)"},
      {R"({"algorithm": {"params": {"minibatch": 0}}})", "/algorithm/params/minibatch", "[1, "},
      {R"({"algorithm": {"params": {"noise": "truncated_gaussian", "noise_sigma": 0}}})",
       "/algorithm/params/noise_sigma", "(0, 10]"},
      {R"({"algorithm": {"params": {"noise": "gaussian"}}})", "/algorithm/params/noise", "ou, truncated_gaussian"},
      {R"({"algorithm": {"name": "nfac", "params": {"lambda": 1.5}}})", "/algorithm/params/lambda", "<= 1"},
      {R"({"algorithm": {"name": "sac"}})", "/algorithm/name", "ddpg, nfac, dummy"},
      // the dummy agent's quality curve (its knobs are checked with or without a quality)
      {R"({"algorithm": {"name": "dummy", "params": {"quality": 50, "tau": 0}}})", "/algorithm/params/tau", "> 0"},
      {R"({"algorithm": {"name": "dummy", "params": {"tau": -3}}})", "/algorithm/params/tau", "> 0"},
      {R"({"algorithm": {"name": "dummy", "params": {"quality": 50, "seed_sd": -1}}})", "/algorithm/params/seed_sd",
       ">= 0"},
      {R"({"algorithm": {"name": "dummy", "params": {"quality": 50, "episode_sd": -0.5}}})",
       "/algorithm/params/episode_sd", ">= 0"},
      {R"({"algorithm": {"name": "dummy", "params": {"quality": 1001}}})", "/algorithm/params/quality",
       "[-1000, 1000]"},
      {R"({"algorithm": {"name": "dummy", "params": {"quality": "high"}}})", "/algorithm/params/quality",
       "[-1000, 1000]"},
      {R"({"algorithm": {"params": {"quality": 50}}})", "/algorithm/params/quality", "tau"},
      {R"({"network": {"activation": "gelu"}})", "/network/activation", "leaky_relu"},
      {R"({"network": {"critic_hidden": [50, 0]}})", "/network/critic_hidden/1", "[1, 100000]"},
      {R"({"network": {"init_std": 0}})", "/network/init_std", "(0, 10]"},
      {R"({"development": {"trigger": {"sm": 0}}})", "/development/trigger/sm", "[1, "},
      {R"({"development": {"trigger": {"wi": -3}}})", "/development/trigger/wi", "[1, "},
      {R"({"development": {"trigger": {"kind": "plateau"}}})", "/development/trigger/kind", "intrinsic_motivation"},
      {R"({"transfer": {"method": "ewcc"}})", "/transfer/method", "none, initialization, ewc"},
      {R"({"transfer": {"ewc": {"fisher_beta": 1.5}}})", "/transfer/ewc/fisher_beta", "[0, 1]"},
      {R"({"transfer": {"ewc": {"eta": 2}}})", "/transfer/ewc/eta", "<= 1"},
      {R"({"transfer": {"ewc": {"beta": -1}}})", "/transfer/ewc/beta", ">= 0"},
      {R"({"budget": {"learning_episodes": 0}})", "/budget/learning_episodes", "[1, "},
      {R"({"budget": {"test_episodes": -1}})", "/budget/test_episodes", "[0, "},
      {R"({"seed": -1})", "/seed", "[0, 9007199254740991]"},
      {R"({"seed": 18446744073709551615})", "/seed", "[0, 9007199254740991]"},
      {R"({"spec_version": 3})", "/spec_version", "[1, 2]"},
      {R"({"spec_version": 0})", "/spec_version", "[1, 2]"},
      {R"({"spec_version": "2"})", "/spec_version", "[1, 2]"},
      // env and its parameters (the catalogue)
      {R"({"env": {"name": "half_cheetha"}})", "/env/name", "point_mass"},
      {R"({"env": {"params": {"max_step": 10}}})", "/env/params/max_step", "max_steps"},
      {R"({"env": {"params": {"step_size": 2.0}}})", "/env/params/step_size", "[1e-06, 1]"},
      {R"({"env": {"params": {"dims": 0}}})", "/env/params/dims", "[1, 64]"},
      {R"({"env": {"params": {"dims": 4.5}}})", "/env/params/dims", "[1, 64]"},
      {R"({"env": {"params": {"wall": 1}}})", "/env/params/wall", "true or false"},
      // plans
      {R"({"development": {"plan": [["dim0"], ["dim9"]]}})", "/development/plan/1/0", "dim0, dim1"},
      {R"({"development": {"plan": [["dim0.foot"]]}})", "/development/plan/0/0", "group.state"},
      {R"({"development": {"plan": [["dim0.action"], ["dim0.state"]]}})", "/development/plan/0/0",
       "in stage 1 or later"},
      {R"({"development": {"plan": [["dim0"], ["first_half"]]}})", "/development/plan/1/0", "at most one"},
      {R"({"development": {"plan": [["dim0", "dim0.state"]]}})", "/development/plan/0/1", "at most one"},
      {R"({"development": {"plan": [["dim0"], []]}})", "/development/plan/1", "at least one"},
      {R"({"development": {"plan": []}})", "/development/plan", "at least stage 0"},
      {R"({"development": {"plan": "dim0"}})", "/development/plan", "an array"},
      {R"({"env": {"params": {"dims": 3}}})", "/development/plan/1/1", "one of dim0, dim1, dim2, first_half"},
      // pi_plus
      {R"({"development": {"pi_plus": [0, 0, 0]}})", "/development/pi_plus", "4 numbers"},
      {R"({"development": {"pi_plus": 1.5}})", "/development/pi_plus", "[-1, 1]"},
      {R"({"development": {"pi_plus": [0, 0, 2, 0]}})", "/development/pi_plus/2", "[-1, 1]"},
      {R"({"development": {"pi_plus": "zero"}})", "/development/pi_plus", "a number in [-1, 1]"},
      // fixed_episodes triggers
      {R"({"development": {"trigger": {"kind": "fixed_episodes", "episodes": [5, 10]}}})",
       "/development/trigger/episodes", "1 episodes"},
      {R"({"development": {"plan": [["dim0"], ["dim1"], ["dim2"]],
                          "trigger": {"kind": "fixed_episodes", "episodes": [20, 10]}}})",
       "/development/trigger/episodes/1", "> 20"},
      {R"({"development": {"plan": [["dim0"], ["dim1"], ["dim2"]],
                          "trigger": {"kind": "fixed_episodes", "episodes": [20, 20]}}})",
       "/development/trigger/episodes/1", "> 20"},
      {R"({"development": {"trigger": {"kind": "fixed_episodes", "episodes": [0]}}})",
       "/development/trigger/episodes/0", "[1, "},
      {R"({"budget": {"learning_episodes": 10}, "development": {"trigger": {"kind": "fixed_episodes", "episodes": [10]}}})",
       "/development/trigger/episodes/0", "< learning_episodes (10)"},
  };
  for (const auto& c : cases) {
    json spec = base_spec();
    spec.merge_patch(json::parse(c.patch));
    INFO("patch: " << c.patch);
    try {
      parse_job_spec(spec, "sweeps/bad.json");
      FAIL("accepted");
    } catch (const InputError& e) {
      INFO("error: " << e.what());
      CHECK(e.context().file == "sweeps/bad.json");
      CHECK(e.context().path == c.path);
      CHECK_FALSE(e.context().value.empty());
      CHECK_THAT(e.context().expected, Catch::Contains(c.expected));
      CHECK_THAT(e.what(), Catch::Contains("sweeps/bad.json") && Catch::Contains(c.path) &&
                               Catch::Contains(c.expected));
    }
  }
}

TEST_CASE("NaN and infinities are rejected wherever a real is read", "[protocol]") {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    json spec = base_spec();
    spec["algorithm"]["params"]["tau"] = bad;
    spec["transfer"]["ewc"]["beta"] = 1.0;
    try {
      parse_job_spec(spec, "nan.json");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(e.context().path == "/algorithm/params/tau");
      CHECK(e.context().value == (std::isnan(bad) ? "NaN" : "inf"));
    }
    json beta = base_spec();
    beta["transfer"]["ewc"]["beta"] = bad;  // unbounded above, but still finite
    CHECK_THROWS_AS(parse_job_spec(beta, "nan.json"), InputError);
  }
}

TEST_CASE("the dummy agent's quality fields refuse NaN and infinities naming the field", "[protocol]") {
  for (const char* field : {"quality", "tau", "seed_sd", "episode_sd"}) {
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      json spec = {{"algorithm", {{"name", "dummy"}, {"params", {{"quality", 50.0}}}}}};
      spec["algorithm"]["params"][field] = bad;
      INFO(field << " = " << bad);
      CHECK_THROWS_WITH(parse_job_spec(spec, "nan.json"), Catch::Contains(std::string("/algorithm/params/") + field));
    }
  }
  JobSpec hand_built;  // built in memory: canonicalising writes its fields and reads them back, checked
  hand_built.algorithm.name = Algorithm::dummy;
  hand_built.algorithm.dummy.quality = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(to_json(hand_built), Catch::Contains("/algorithm/params/quality"));
  hand_built.algorithm.dummy.quality = 50.0;
  hand_built.algorithm.dummy.tau = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(job_id(hand_built), Catch::Contains("/algorithm/params/tau"));
}

TEST_CASE("a transfer method other than none needs a plan - stage 0 alone is a plan", "[protocol]") {
  for (const char* method : {"initialization", "ewc"}) {
    CHECK_THROWS_WITH(parse_job_spec({{"transfer", {{"method", method}}}}, "x.json"),
                      Catch::Contains("/development/plan"));
    const JobSpec all = parse_job_spec(
        {{"transfer", {{"method", method}}}, {"development", {{"plan", json::parse(R"([["first_half", "second_half"]])")}}}}, "x.json");
    CHECK(all.development.plan.size() == 1);
  }
}

TEST_CASE("a plan given with transfer method none is checked, then dropped", "[protocol]") {
  const json bad = json::parse(R"({"transfer": {"method": "none"}, "development": {"plan": [["dim0"], ["dim9"]]}})");
  CHECK_THROWS_WITH(parse_job_spec(bad, "x.json"), Catch::Contains("/development/plan/1/0"));
  const json good = json::parse(R"({"transfer": {"method": "none"}, "development": {"plan": [["dim0"], ["dim1"]]}})");
  CHECK(parse_job_spec(good, "x.json").development.plan.empty());
}

TEST_CASE("the root of a job spec must be an object", "[protocol]") {
  CHECK_THROWS_AS(parse_job_spec(json::array(), "x.json"), InputError);
  CHECK_THROWS_AS(parse_job_spec(json(), "x.json"), InputError);
  CHECK_THROWS_WITH(parse_job_spec(json::array(), "x.json"), Catch::Contains("x.json") && Catch::Contains("an object"));
}

TEST_CASE("to_json rejects an invalid hand-built spec", "[protocol]") {
  JobSpec s;
  s.algorithm.ddpg.gamma = 1.5;
  CHECK_THROWS_WITH(to_json(s), Catch::Contains("/algorithm/params/gamma"));
  JobSpec t;
  t.transfer.method = TransferMethod::ewc;  // and no plan
  CHECK_THROWS_AS(job_id(t), InputError);
  JobSpec u;
  u.env.params["dims"] = 4.5;
  CHECK_THROWS_WITH(to_json(u), Catch::Contains("/env/params/dims"));
  JobSpec w;
  w.env.params["wall"] = 0.5;
  CHECK_THROWS_WITH(to_json(w), Catch::Contains("/env/params/wall"));
  JobSpec v;
  v.env.params["gravity"] = 9.8;
  CHECK_THROWS_WITH(to_json(v), Catch::Contains("/env/params/gravity"));
}
