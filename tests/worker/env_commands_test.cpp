// `sprout-worker env list | info | rollout`, run as a user runs them (the real executable in a temp dir).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "worker_exe.hpp"

using nlohmann::json;
using namespace sprout::worker_test;

namespace {

json limb_group(const json& info, const std::string& name) {
  for (const auto& g : info["limb_groups"])
    if (g["name"] == name) return g;
  FAIL("no limb group " << name);
  return {};
}

}  // namespace

TEST_CASE("env list names every env", "[worker]") {
  TempDir dir;
  const Run r = run_worker(dir, {"env", "list"});
  REQUIRE(r.exit_code == 0);
  const auto names = r.lines();
  for (const char* env : {"point_mass", "dummy", "half_cheetah", "humanoid"})
    CHECK(std::find(names.begin(), names.end(), env) != names.end());
}

TEST_CASE("env info --json gives dims, names, limb groups, parameters and mass", "[worker]") {
  TempDir dir;
  const Run hc = run_worker(dir, {"env", "info", "half_cheetah", "--json"});
  REQUIRE(hc.exit_code == 0);
  const json c = json::parse(hc.out);
  CHECK(c["obs_dim"] == 18);
  CHECK(c["action_dim"] == 6);
  CHECK(c["observation_names"].size() == 18);
  CHECK(c["action_names"].size() == 6);
  CHECK(c["reward_terms"] == json({"forward", "control", "alive", "terminal"}));
  CHECK(c["total_mass"].get<double>() == Approx(14.0003).margin(1e-4));
  CHECK(limb_group(c, "knees")["state"] == json({4, 7, 13, 16}));
  CHECK(limb_group(c, "knees")["action"] == json({1, 4}));
  CHECK(limb_group(c, "back_ankle")["action"] == json({2}));
  CHECK(c["params"]["max_steps"]["default"] == 500);
  CHECK(c["params"]["max_steps"]["value"] == 500);
  CHECK(c["params"]["pd_controller"]["default"] == false);
  CHECK(!c["params"]["soft_cfm"]["doc"].get<std::string>().empty());

  const Run hu = run_worker(dir, {"env", "info", "humanoid", "--json", "--param", "max_steps=7"});
  REQUIRE(hu.exit_code == 0);
  const json h = json::parse(hu.out);
  CHECK(h["obs_dim"] == 45);
  CHECK(h["action_dim"] == 17);
  CHECK(h["total_mass"].get<double>() == Approx(39.6458).margin(1e-4));
  CHECK(h["params"]["max_steps"]["value"] == 7);
  CHECK(limb_group(h, "abdomen")["action"] == json({0, 1, 2}));
  CHECK(limb_group(h, "abdomen")["state"] == json({5, 6, 7, 28, 29, 30}));
  for (const auto& g : h["limb_groups"]) {
    for (int i : g["state"]) CHECK((i >= 0 && i < 45));
    for (int i : g["action"]) CHECK((i >= 0 && i < 17));
  }

  const Run text = run_worker(dir, {"env", "info", "half_cheetah"});
  REQUIRE(text.exit_code == 0);
  CHECK_THAT(text.out, Catch::Contains("obs_dim 18, action_dim 6") && Catch::Contains("knees") &&
                           Catch::Contains("max_steps"));
}

TEST_CASE("env info rejects unknown envs and bad parameters with exit code 2", "[worker]") {
  TempDir dir;
  const Run unknown = run_worker(dir, {"env", "info", "cheetah"});
  CHECK(unknown.exit_code == 2);
  CHECK_THAT(unknown.err, Catch::Contains("unknown env") && Catch::Contains("cheetah") && Catch::Contains("half_cheetah"));
  const Run key = run_worker(dir, {"env", "info", "half_cheetah", "--param", "max_step=3"});
  CHECK(key.exit_code == 2);
  CHECK_THAT(key.err, Catch::Contains("max_step") && Catch::Contains("max_steps"));
  const Run range = run_worker(dir, {"env", "info", "half_cheetah", "--param", "max_steps=0"});
  CHECK(range.exit_code == 2);
  CHECK_THAT(range.err, Catch::Contains("max_steps") && Catch::Contains("out of range"));
  const Run form = run_worker(dir, {"env", "info", "half_cheetah", "--param", "max_steps"});
  CHECK(form.exit_code == 2);
  CHECK_THAT(form.err, Catch::Contains("KEY=VALUE"));
}

TEST_CASE("env rollout of zero actions on half_cheetah: per-step lines and a summary that add up", "[worker]") {
  TempDir dir;
  const Run r = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--param", "max_steps=200", "--steps", "200",
                                 "--actions", "zero"});
  REQUIRE(r.exit_code == 0);
  const auto lines = r.lines();
  REQUIRE(lines.size() == 201);
  double sum = 0.0, discounted = 0.0, discount = 1.0;
  for (int k = 1; k <= 200; ++k) {
    const json line = json::parse(lines[k - 1]);
    REQUIRE(line["step"] == k);
    CHECK(line["obs"].size() == 18);
    CHECK(line["action"] == json(std::vector<double>(6, 0.0)));
    double terms = 0.0;
    for (const auto& [name, value] : line["terms"].items()) terms += value.get<double>();
    CHECK(terms == Approx(line["reward"].get<double>()).margin(1e-12));
    CHECK(line["terminated"] == false);
    CHECK(line["truncated"] == (k == 200));
    sum += line["reward"].get<double>();
    discount *= 0.99;
    discounted += discount * line["reward"].get<double>();
  }
  const json s = json::parse(lines.back())["summary"];
  CHECK(s["steps"] == 200);
  CHECK(s["return"].get<double>() == Approx(0.4884).margin(5e-5));
  CHECK(s["return"].get<double>() == Approx(sum).margin(1e-12));
  CHECK(s["discounted_return"].get<double>() == Approx(discounted).margin(1e-12));  // reset reward 0
  CHECK(s["truncated"] == true);
  CHECK(s["terminated"] == false);
}

TEST_CASE("env rollout: the discounted return counts the reset reward as r_0 and stops at the step limit", "[worker]") {
  TempDir dir;
  const Run r = run_worker(dir, {"env", "rollout", "--env", "humanoid", "--steps", "3", "--actions", "const:0.1"});
  REQUIRE(r.exit_code == 0);
  const auto lines = r.lines();
  REQUIRE(lines.size() == 4);
  double expected = 3.0, discount = 1.0;  // humanoid's reset reward: the alive bonus
  for (int k = 0; k < 3; ++k) {
    const json line = json::parse(lines[k]);
    CHECK(line["action"] == json(std::vector<double>(17, 0.1)));
    discount *= 0.99;
    expected += discount * line["reward"].get<double>();
  }
  const json s = json::parse(lines.back())["summary"];
  CHECK(s["steps"] == 3);
  CHECK(s["discounted_return"].get<double>() == Approx(expected).margin(1e-12));
  CHECK(s["truncated"] == false);
}

TEST_CASE("env rollout plays an action file - a wrong line gives exit code 2 naming the line", "[worker]") {
  TempDir dir;
  write_file(dir.file("good.txt"), "0 0 0 0 0 0\n# a comment\n\n0.5, -0.5, 1, 0, 0, 0.25\n");
  const Run good = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", "good.txt"});
  REQUIRE(good.exit_code == 0);
  const auto lines = good.lines();
  REQUIRE(lines.size() == 3);
  CHECK(json::parse(lines[1])["action"] == json({0.5, -0.5, 1.0, 0.0, 0.0, 0.25}));
  CHECK(json::parse(lines[2])["summary"]["steps"] == 2);

  write_file(dir.file("bad.txt"), "0 0 0 0 0 0\n0 0 0 0 0 0\n0.1 0.2 0.3\n");
  const Run bad = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", "bad.txt"});
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Catch::Contains("bad.txt") && Catch::Contains("line 3") && Catch::Contains("3 values") &&
                          Catch::Contains("6 values"));
  CHECK(bad.out.empty());

  write_file(dir.file("nan.txt"), "0 0 zero 0 0 0\n");
  const Run nan = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", "nan.txt"});
  CHECK(nan.exit_code == 2);
  CHECK_THAT(nan.err, Catch::Contains("line 1") && Catch::Contains("zero"));

  const Run missing = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", "missing.txt"});
  CHECK(missing.exit_code == 2);
  CHECK_THAT(missing.err, Catch::Contains("missing.txt") && Catch::Contains("random:SEED"));

  const Run short_file = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", "good.txt", "--steps", "5"});
  CHECK(short_file.exit_code == 2);
  CHECK_THAT(short_file.err, Catch::Contains("2 action lines"));

  for (const char* form : {"const:", "const:1,2", "random:-3", "random:x"}) {
    const Run r = run_worker(dir, {"env", "rollout", "--env", "half_cheetah", "--actions", form});
    INFO(form << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("--actions"));
  }
  const Run env = run_worker(dir, {"env", "rollout", "--env", "cheetah", "--actions", "zero"});
  CHECK(env.exit_code == 2);
  CHECK_THAT(env.err, Catch::Contains("unknown env"));
}

TEST_CASE("env rollout with random actions is reproducible from its seed", "[worker]") {
  TempDir dir;
  const std::vector<std::string> args = {"env", "rollout", "--env", "point_mass", "--actions", "random:5", "--steps", "4"};
  const Run a = run_worker(dir, args), b = run_worker(dir, args);
  REQUIRE(a.exit_code == 0);
  CHECK(a.out == b.out);
  const json first = json::parse(a.lines()[0]);
  for (double v : first["action"]) CHECK((v >= -1.0 && v < 1.0));
  // Doubles print with digits that read back exactly: the observation is the previous one plus 0.1 * action.
  const json second = json::parse(a.lines()[1]);
  CHECK(second["obs"][0].get<double>() ==
        first["obs"][0].get<double>() + 0.1 * second["action"][0].get<double>());
}
