// Job spec JSON: defaults, canonical form, round trips and the job id (job_json.hpp).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "sprout/protocol/job_json.hpp"
#include "sprout/util/error.hpp"

using nlohmann::json;
using namespace sprout::protocol;

namespace {

// A DL job on point_mass with every section given.
json dl_spec() {
  return json::parse(R"({
    "spec_version": 1,
    "env": {"name": "point_mass", "params": {"max_steps": 30, "wall": true}},
    "algorithm": {"name": "ddpg", "params": {"tau": 0.01, "noise": "truncated_gaussian", "noise_sigma": 0.2}},
    "network": {"actor_hidden": [8], "critic_hidden": [16, 8], "activation": "tanh"},
    "development": {"plan": [["dim0", "dim1"], ["dim2.state"], ["dim2.action", "dim3"]],
                    "pi_plus": [0.1, 0.2, 0.3, -0.4], "informed": false,
                    "trigger": {"kind": "fixed_episodes", "episodes": [5, 12]}},
    "transfer": {"method": "ewc", "ewc": {"beta": 2, "eta": -1, "fisher_beta": 0.9}, "reset_adam": true},
    "seed": 7,
    "budget": {"learning_episodes": 20, "test_episodes": 2}
  })");
}

}  // namespace

TEST_CASE("an empty job spec takes every default", "[protocol]") {
  const JobSpec spec = parse_job_spec(json::object(), "empty.json");
  JobSpec expected;
  expected.env.params = {{"dims", 4}, {"max_steps", 50}, {"step_size", 0.1},
                         {"target", 0.5}, {"control_cost", 0.0}, {"wall", 0}};
  expected.development.pi_plus = {0.0, 0.0, 0.0, 0.0};
  CHECK(spec == expected);
  CHECK(spec.algorithm.ddpg.tau == 0.001);
  CHECK(spec.budget.learning_episodes == 2000);
}

TEST_CASE("parsed values land in the spec", "[protocol]") {
  const JobSpec s = parse_job_spec(dl_spec(), "dl.json");
  CHECK(s.env.params.at("max_steps") == 30);
  CHECK(s.env.params.at("wall") == 1);
  CHECK(s.algorithm.ddpg.tau == 0.01);
  CHECK(s.algorithm.ddpg.noise == DdpgNoise::truncated_gaussian);
  CHECK(s.network.actor_hidden == std::vector<int>{8});
  CHECK(s.network.activation == HiddenActivation::tanh);
  REQUIRE(s.development.plan.size() == 3);
  CHECK(s.development.plan[1] == Stage{{"dim2", StageEntry::Part::state}});
  CHECK(s.development.pi_plus == std::vector<double>{0.1, 0.2, 0.3, -0.4});
  CHECK_FALSE(s.development.informed);
  CHECK(s.development.trigger.kind == TriggerKind::fixed_episodes);
  CHECK(s.development.trigger.episodes == std::vector<int>{5, 12});
  CHECK(s.transfer.method == TransferMethod::ewc);
  CHECK(s.transfer.ewc_beta == 2.0);
  CHECK(s.transfer.ewc_eta == -1.0);
  CHECK(s.transfer.reset_adam);
  CHECK(s.seed == 7);
  CHECK(s.budget.test_episodes == 2);
}

TEST_CASE("job specs round-trip through their canonical JSON", "[protocol]") {
  const std::vector<json> inputs = {
      json::object(), dl_spec(),
      json::parse(R"({"algorithm": {"name": "nfac", "params": {"lambda": -1, "gae": true}}})"),
      json::parse(R"({"env": {"name": "dummy", "params": {"steps": 3}}, "algorithm": {"name": "dummy",
                      "params": {"fail_at": 2}}, "seed": 9007199254740991})"),
      json::parse(R"({"transfer": {"method": "initialization"}, "development": {"plan": [["first_half"],
                      ["second_half"]], "pi_plus": 0.5}})")};
  for (const auto& input : inputs) {
    const JobSpec x = parse_job_spec(input, "in.json");
    CHECK(parse_job_spec(to_json(x), "canonical") == x);
    CHECK(parse_job_spec(json::parse(canonical_text(x)), "text") == x);
    CHECK(canonicalize(x) == x);
    CHECK(canonical_text(parse_job_spec(to_json(x), "again")) == canonical_text(x));
  }
}

TEST_CASE("canonical text is the same with and without defaults written out", "[protocol]") {
  const json full = json::parse(R"({
    "env": {"name": "point_mass", "params": {"dims": 4, "max_steps": 50, "step_size": 0.1, "target": 0.5,
                                             "control_cost": 0, "wall": false}},
    "algorithm": {"name": "ddpg", "params": {"alpha_actor": 0.0001, "alpha_critic": 0.001, "gamma": 0.99,
                  "minibatch": 64, "replay_capacity": 1e6, "warmup": 250, "tau": 0.001, "force_more_update": 0,
                  "noise": "ou", "noise_sigma": 0.001, "ou_theta": 0.15, "ou_dt": 0.01,
                  "reset_replay_at_transfer": false, "inverting_grad": true, "adam_beta1": 0, "adam_beta2": 0.999}},
    "network": {"actor_hidden": [50, 25], "critic_hidden": [50, 25], "activation": "leaky_relu",
                "actor_input_batch_norm": true, "init_std": 0.01},
    "transfer": {"method": "none", "ewc": {"beta": 1, "eta": 0.995, "fisher_beta": 0.99},
                 "reset_batch_norm": false, "reset_adam": false},
    "seed": 0,
    "budget": {"learning_episodes": 2000, "test_episodes": 1}
  })");
  CHECK(canonical_text(parse_job_spec(full, "full.json")) == canonical_text(parse_job_spec(json::object(), "{}")));
  CHECK(canonical_text(JobSpec{}) == canonical_text(parse_job_spec(json::object(), "{}")));
}

TEST_CASE("what does not affect the run does not change the job id", "[protocol]") {
  const std::string base = job_id(parse_job_spec(json::object(), "a"));
  // No-DL jobs: the development section and the transfer options are canonicalised away.
  json with_dev = {{"development", {{"plan", {{"dim0"}, {"dim1"}}}, {"pi_plus", 0.3}}},
                   {"transfer", {{"method", "none"}, {"reset_adam", true}, {"ewc", {{"beta", 5}}}}}};
  CHECK(job_id(parse_job_spec(with_dev, "b")) == base);
  // EWC parameters only matter for the ewc method.
  json init = {{"transfer", {{"method", "initialization"}}}, {"development", {{"plan", {{"dim0"}, {"dim1"}}}}}};
  json init_beta = init;
  init_beta["transfer"]["ewc"] = {{"beta", 3.0}};
  CHECK(job_id(parse_job_spec(init, "c")) == job_id(parse_job_spec(init_beta, "d")));
  // Entry order within a stage, and a group's two parts named apart in one stage.
  const json a = json::parse(R"({"transfer": {"method": "ewc"},
                                 "development": {"plan": [["dim1", "dim0"], ["dim3", "dim2"]]}})");
  const json b = json::parse(R"({"transfer": {"method": "ewc"},
                                 "development": {"plan": [["dim0", "dim1"], ["dim2.action", "dim3", "dim2.state"]]}})");
  CHECK(job_id(parse_job_spec(a, "e")) == job_id(parse_job_spec(b, "f")));
  CHECK(parse_job_spec(b, "f").development.plan[1] == Stage{{"dim2", StageEntry::Part::both}, {"dim3", StageEntry::Part::both}});
  // ... while anything that matters does.
  CHECK(job_id(parse_job_spec({{"seed", 1}}, "g")) != base);
  CHECK(job_id(parse_job_spec({{"algorithm", {{"name", "nfac"}}}}, "h")) != base);
}

TEST_CASE("canonical JSON writes reals as reals and integers as integers", "[protocol]") {
  const std::string text = canonical_text(parse_job_spec(dl_spec(), "dl.json"));
  CHECK_THAT(text, Catch::Contains(R"("beta":2.0)"));
  CHECK_THAT(text, Catch::Contains(R"("eta":-1.0)"));
  CHECK_THAT(text, Catch::Contains(R"("minibatch":64)"));
  CHECK_THAT(text, Catch::Contains(R"("max_steps":30)"));
  CHECK_THAT(text, Catch::Contains(R"("control_cost":0.0)"));
  CHECK_THAT(text, Catch::Contains(R"("wall":true)"));
  CHECK_THAT(text, Catch::Contains(R"("alpha_actor":0.0001)"));
  CHECK_THAT(text, Catch::Contains(R"("plan":[["dim0","dim1"],["dim2.state"],["dim2.action","dim3"]])"));
  CHECK_THAT(text, Catch::Contains(R"("trigger":{"episodes":[5,12],"kind":"fixed_episodes"})"));
  CHECK(text.find(R"("lambda")") == std::string::npos);  // only the chosen algorithm's params
}

TEST_CASE("the job id of the version-1 default spec is pinned", "[protocol]") {
  // PROTOCOL.md quotes this text and id; a change here changes every job id (a new default needs a new
  // spec_version instead, whose specs are written in version 1's terms).
  const std::string expected_text =
      R"({"algorithm":{"name":"ddpg","params":{"adam_beta1":0.0,"adam_beta2":0.999,"alpha_actor":0.0001,)"
      R"("alpha_critic":0.001,"force_more_update":0,"gamma":0.99,"inverting_grad":false,"minibatch":64,"noise":"ou","noise_sigma":0.001,)"
      R"("ou_dt":0.01,"ou_theta":0.15,"replay_capacity":1000000,"reset_replay_at_transfer":false,"tau":0.001,)"
      R"("warmup":250}},"budget":{"learning_episodes":2000,"test_episodes":1},"development":null,)"
      R"("env":{"name":"point_mass","params":{"control_cost":0.0,"dims":4,"max_steps":50,"step_size":0.1,)"
      R"("target":0.5,"wall":false}},"network":{"activation":"leaky_relu","actor_hidden":[50,25],)"
      R"("actor_input_batch_norm":true,"critic_hidden":[50,25],"init_std":0.01},"seed":0,"spec_version":1,)"
      R"("transfer":{"ewc":null,"method":"none","reset_adam":false,"reset_batch_norm":false}})";
  const JobSpec spec = parse_job_spec({{"spec_version", 1}}, "{}");
  CHECK(canonical_text(spec) == expected_text);
  CHECK(job_id(spec) == "219b81d70d8c2f9f4d2ae97ebb3487a4");
  // `{}`, read in the newest version, differs in inverting_grad only, and is still written as version 1.
  std::string newest_text = expected_text;
  newest_text.replace(newest_text.find(R"("inverting_grad":false)"), 22, R"("inverting_grad":true)");
  CHECK(canonical_text(parse_job_spec(json::object(), "{}")) == newest_text);
  CHECK(job_id(parse_job_spec(json::object(), "{}")) == "d78b96cb3b3841c914b519d4b074f68a");
  CHECK(job_id(spec).size() == 32);
}

TEST_CASE("job spec conveniences: integral reals, broadcast pi_plus, env-sized dims", "[protocol]") {
  CHECK(parse_job_spec({{"algorithm", {{"params", {{"replay_capacity", 1e5}}}}}}, "a").algorithm.ddpg.replay_capacity ==
        100000);
  CHECK(parse_job_spec({{"transfer", {{"method", "ewc"}}}, {"development", {{"plan", {{"dim0"}}}, {"pi_plus", 0.25}}}},
                       "b")
            .development.pi_plus == std::vector<double>(4, 0.25));
  const JobSpec eight = parse_job_spec({{"env", {{"params", {{"dims", 8}}}}}}, "c");
  CHECK(eight.development.pi_plus.size() == 8);
  CHECK(parse_job_spec({{"env", nullptr}, {"development", nullptr}}, "d") == parse_job_spec(json::object(), "d"));
}

TEST_CASE("the example jobs load and round-trip", "[protocol]") {
  int count = 0;
  for (const auto& file : std::filesystem::directory_iterator(std::string(SPROUT_SOURCE_DIR) + "/examples/jobs")) {
    if (file.path().extension() != ".json") continue;
    INFO(file.path().string());
    const JobSpec s = load_job_spec(file.path().string());
    CHECK(parse_job_spec(to_json(s), "canonical") == s);
    CHECK(job_id(s).size() == 32);
    ++count;
  }
  CHECK(count >= 3);
}

TEST_CASE("load_job_spec names the file on unreadable or invalid JSON", "[protocol]") {
  try {
    load_job_spec("/nonexistent/dir/job.json");
    FAIL("no error");
  } catch (const sprout::util::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("/nonexistent/dir/job.json"));
  }
  const std::string path = (std::filesystem::temp_directory_path() / "sprout_protocol_bad_job.json").string();
  std::ofstream(path) << "{\"seed\": 1,";
  try {
    load_job_spec(path);
    FAIL("no error");
  } catch (const sprout::util::InputError& e) {
    CHECK(e.context().file == path);
    CHECK_THAT(e.what(), Catch::Contains("not valid JSON"));
  }
  std::filesystem::remove(path);
}

namespace {
// The dummy-env EWC job that tests/sweep/sweep_test.cpp pins through a sweep (seed 0), with `params` as its
// dummy algorithm's params.
json pinned_dummy_job(const json& params) {
  return {{"env", {{"name", "dummy"}, {"params", {{"obs_dim", 3}}}}},
          {"algorithm", {{"name", "dummy"}, {"params", params}}},
          {"transfer", {{"method", "ewc"}, {"ewc", {{"beta", 0.1}}}}},
          {"development", {{"plan", json::parse(R"([[], ["all.state"], ["all.action"]])")}}}};
}
}  // namespace

TEST_CASE("a dummy job without a quality keeps its canonical text and job id", "[protocol]") {
  const std::string pinned = "dca63c81d801b6dcccc53c06f0d21e0a";
  const JobSpec spec = parse_job_spec(pinned_dummy_job(json::object()), "dummy.json");
  CHECK(job_id(spec) == pinned);
  CHECK_FALSE(spec.algorithm.dummy.quality.has_value());
  CHECK_THAT(canonical_text(spec), Catch::Contains(R"("params":{"diverge_at":-1,"fail_at":-1,"sleep_ms":0}})"));
  // The quality curve's other knobs cannot matter without a quality: dropped, as in the canonical form.
  const JobSpec knobs_only =
      parse_job_spec(pinned_dummy_job({{"tau", 7.0}, {"seed_sd", 3.0}, {"episode_sd", 2.0}}), "knobs.json");
  CHECK(knobs_only == spec);
  CHECK(job_id(knobs_only) == pinned);
}

TEST_CASE("the dummy agent's quality fields round-trip and change the job id", "[protocol]") {
  const json with_quality = pinned_dummy_job({{"quality", 50}, {"tau", 200}, {"seed_sd", 20}, {"episode_sd", 10}});
  const JobSpec spec = parse_job_spec(with_quality, "quality.json");
  CHECK(spec.algorithm.dummy.quality == 50.0);
  CHECK(spec.algorithm.dummy.tau == 200.0);
  CHECK(spec.algorithm.dummy.seed_sd == 20.0);
  CHECK(spec.algorithm.dummy.episode_sd == 10.0);
  CHECK(parse_job_spec(to_json(spec), "canonical") == spec);
  CHECK(parse_job_spec(json::parse(canonical_text(spec)), "text") == spec);
  const std::string text = canonical_text(spec);
  CHECK_THAT(text, Catch::Contains(R"("episode_sd":10.0)") && Catch::Contains(R"("quality":50.0)") &&
                       Catch::Contains(R"("seed_sd":20.0)") && Catch::Contains(R"("tau":200.0)"));
  const std::string without = job_id(parse_job_spec(pinned_dummy_job(json::object()), "without.json"));
  CHECK(job_id(spec) != without);
  // A late field at its default is left out, so a quality alone writes only the quality.
  const JobSpec quality_only = parse_job_spec(pinned_dummy_job({{"quality", 50}}), "quality_only.json");
  CHECK(quality_only.algorithm.dummy.tau == 100.0);
  CHECK_THAT(canonical_text(quality_only),
             Catch::Contains(R"("params":{"diverge_at":-1,"fail_at":-1,"quality":50.0,"sleep_ms":0}})"));
  CHECK(job_id(quality_only) == job_id(parse_job_spec(pinned_dummy_job({{"quality", 50}, {"tau", 100}}), "tau.json")));
  CHECK(job_id(quality_only) != without);
  CHECK(job_id(quality_only) != job_id(spec));
}
