// The env catalogue (sprout_protocol, data only) is the one source of each env's names, dims, groups and
// parameters; the envs build their EnvInfo from it. These tests check what the entries mean for a running env: the
// dims of what it returns, groups that name the same joints on both sides, defaults that are what the env runs
// with, and parameters that reach the physics.
#include "sprout/protocol/catalogue.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <set>
#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/util/error.hpp"

using namespace sprout;

namespace {

// The joint a name of an ODE env's observation or action is about ("bthigh_angle" -> "bthigh"), or "" for a
// torso coordinate.
std::string joint_of(const std::string& name) {
  for (const std::string suffix : {"_angle", "_rate", "_torque"})
    if (name.size() > suffix.size() && name.ends_with(suffix)) return name.substr(0, name.size() - suffix.size());
  return "";
}

// The observations of `steps` steps of a constant action from a reset.
std::vector<double> rollout(envs::Env& env, int steps, double action) {
  std::vector<double> out;
  const std::vector<double> a(env.info().action_dim, action);
  env.reset(0);
  for (int t = 0; t < steps; ++t) {
    const auto& r = env.step(a);
    out.insert(out.end(), r.observation.begin(), r.observation.end());
    if (r.terminated || r.truncated) break;
  }
  return out;
}

}  // namespace

TEST_CASE("catalogue: every registered env has an entry and every entry an env", "[envs]") {
  for (const auto& name : envs::env_names()) CHECK(protocol::find_catalogue_entry(name) != nullptr);
  for (const auto& entry : protocol::env_catalogue()) {
    const auto names = envs::env_names();
    CHECK(std::find(names.begin(), names.end(), entry.name) != names.end());
  }
}

TEST_CASE("catalogue: an env returns observations of its entry's size and takes actions of its entry's size",
          "[envs]") {
  for (const auto& entry : protocol::env_catalogue()) {
    INFO("env " << entry.name);
    const auto env = envs::make_env(entry.name, {});
    CHECK(static_cast<int>(env->reset(0).size()) == entry.obs_dim);
    CHECK(static_cast<int>(entry.observation_names.size()) == entry.obs_dim);
    CHECK(static_cast<int>(entry.action_names.size()) == entry.action_dim);
    const auto& r = env->step(std::vector<double>(entry.action_dim, 0.0));
    CHECK(static_cast<int>(r.observation.size()) == entry.obs_dim);
    CHECK_THROWS_AS(env->step(std::vector<double>(entry.action_dim + 1, 0.0)), util::InputError);
  }
}

TEST_CASE("catalogue: an ODE env's limb group hides the same joints in the state as in the action", "[envs]") {
  for (const std::string name : {"half_cheetah", "humanoid"}) {
    const protocol::CatalogueEntry& entry = *protocol::find_catalogue_entry(name);
    for (const auto& group : entry.limb_groups) {
      INFO(name << " group " << group.name);
      std::set<std::string> state_joints, action_joints;
      for (int s : group.state) state_joints.insert(joint_of(entry.observation_names.at(s)));
      for (int a : group.action) action_joints.insert(joint_of(entry.action_names.at(a)));
      CHECK(!action_joints.empty());
      CHECK(state_joints == action_joints);
      // Each joint's angle and its rate: two state dims per action dim.
      CHECK(group.state.size() == 2 * group.action.size());
    }
  }
}

TEST_CASE("catalogue: Half-Cheetah's torso_x observation is the distance the gait measure uses", "[envs]") {
  const protocol::CatalogueEntry& entry = *protocol::find_catalogue_entry("half_cheetah");
  const auto x = std::find(entry.observation_names.begin(), entry.observation_names.end(), "torso_x");
  REQUIRE(x != entry.observation_names.end());
  const auto env = envs::make_env("half_cheetah", {});
  env->reset(0);
  const std::vector<double> action = {1, -1, 0.5, -1, 1, -0.5};
  for (int t = 0; t < 20; ++t) {
    const auto& r = env->step(action);
    CHECK(r.observation[x - entry.observation_names.begin()] == env->forward_position());
  }
}

TEST_CASE("catalogue: an env built without parameters runs with the entry's defaults, and a parameter reaches it",
          "[envs]") {
  for (const auto& entry : protocol::env_catalogue()) {
    INFO("env " << entry.name);
    envs::EnvParams defaults;
    for (const auto& p : entry.params) defaults[p.name] = p.default_value;
    const auto implicit = envs::make_env(entry.name, {});
    const auto explicit_defaults = envs::make_env(entry.name, defaults);
    CHECK(rollout(*implicit, 30, 0.7) == rollout(*explicit_defaults, 30, 0.7));
  }
  // Two of the reference quirks, each changing the physics when turned off.
  const auto quirk = envs::make_env("half_cheetah", {});
  const auto no_quirk = envs::make_env("half_cheetah", {{"first_substep_double_torque", 0}});
  CHECK(rollout(*quirk, 10, 0.7) != rollout(*no_quirk, 10, 0.7));
  const auto lag = envs::make_env("humanoid", {});
  const auto no_lag = envs::make_env("humanoid", {{"hip_angle_lag", 0}});
  CHECK(rollout(*lag, 10, 0.7) != rollout(*no_lag, 10, 0.7));
  // max_steps truncates where the entry says.
  for (const std::string name : {"half_cheetah", "humanoid", "point_mass"}) {
    const auto env = envs::make_env(name, {{"max_steps", 3}});
    const auto obs = rollout(*env, 10, 0.0);
    CHECK(static_cast<int>(obs.size()) == 3 * env->info().obs_dim);
  }
}

TEST_CASE("catalogue: an env whose dims follow a parameter has the names and groups the env builds with it",
          "[envs]") {
  for (const std::string name : {"point_mass", "dummy"}) {
    const std::string dims_param = name == "point_mass" ? "dims" : "obs_dim";
    for (int dims : {1, 3, 5, 6, 9}) {
      INFO(name << " with " << dims_param << " " << dims);
      const envs::EnvParams params = {{dims_param, dims}};
      const auto env = envs::make_env(name, params);
      const protocol::CatalogueEntry entry = protocol::resolved_entry(*protocol::find_catalogue_entry(name), params);
      CHECK(entry.obs_dim == dims);
      CHECK(static_cast<int>(env->reset(0).size()) == dims);
      CHECK(static_cast<int>(entry.observation_names.size()) == dims);
      for (const auto& g : entry.limb_groups)
        for (int s : g.state) CHECK((s >= 0 && s < dims));
    }
  }
  // point_mass's halves with 6 dims: the first three and the last three (the default entry's are of 4).
  const auto six = protocol::resolved_entry(*protocol::find_catalogue_entry("point_mass"), {{"dims", 6}});
  CHECK(six.limb_groups[6].name == "first_half");
  CHECK(six.limb_groups[6].state == std::vector<int>{0, 1, 2});
}
