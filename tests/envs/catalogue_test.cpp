// The env catalogue (sprout_protocol, data only) must equal what each real env reports.
#include "sprout/protocol/catalogue.hpp"

#include <catch2/catch.hpp>

#include <algorithm>

#include "sprout/envs/env.hpp"

using namespace sprout;

namespace {

void check_entry_matches_env(const std::string& name) {
  INFO("env " << name);
  const protocol::CatalogueEntry* entry = protocol::find_catalogue_entry(name);
  REQUIRE(entry != nullptr);
  const auto env = envs::make_env(name, {});
  const envs::EnvInfo& info = env->info();
  CHECK(entry->name == info.name);
  CHECK(entry->obs_dim == info.obs_dim);
  CHECK(entry->action_dim == info.action_dim);
  CHECK(entry->observation_names == info.observation_names);
  CHECK(entry->action_names == info.action_names);
  CHECK(static_cast<int>(info.observation_names.size()) == info.obs_dim);
  CHECK(static_cast<int>(info.action_names.size()) == info.action_dim);
  CHECK(entry->total_mass == Approx(info.total_mass).epsilon(1e-12));
  REQUIRE(entry->limb_groups.size() == info.limb_groups.size());
  for (std::size_t i = 0; i < info.limb_groups.size(); ++i) {
    INFO("limb group " << info.limb_groups[i].name);
    CHECK(entry->limb_groups[i].name == info.limb_groups[i].name);
    CHECK(entry->limb_groups[i].state == info.limb_groups[i].state);
    CHECK(entry->limb_groups[i].action == info.limb_groups[i].action);
    for (int s : info.limb_groups[i].state) CHECK((s >= 0 && s < info.obs_dim));
    for (int a : info.limb_groups[i].action) CHECK((a >= 0 && a < info.action_dim));
  }
  const auto& specs = envs::env_param_specs(name);
  REQUIRE(entry->params.size() == specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    INFO("param " << specs[i].name);
    CHECK(entry->params[i].name == specs[i].name);
    CHECK(static_cast<int>(entry->params[i].kind) == static_cast<int>(specs[i].kind));
    CHECK(entry->params[i].default_value == specs[i].default_value);
    CHECK(entry->params[i].min == specs[i].min);
    CHECK(entry->params[i].max == specs[i].max);
    CHECK(entry->params[i].doc == specs[i].doc);
  }
}

}  // namespace

TEST_CASE("catalogue: every registered env has an entry and every entry an env", "[envs]") {
  for (const auto& name : envs::env_names()) CHECK(protocol::find_catalogue_entry(name) != nullptr);
  for (const auto& entry : protocol::env_catalogue()) {
    const auto names = envs::env_names();
    CHECK(std::find(names.begin(), names.end(), entry.name) != names.end());
  }
}

TEST_CASE("catalogue: half_cheetah entry equals the env", "[envs]") { check_entry_matches_env("half_cheetah"); }
TEST_CASE("catalogue: humanoid entry equals the env", "[envs]") { check_entry_matches_env("humanoid"); }
TEST_CASE("catalogue: point_mass entry equals the env", "[envs]") { check_entry_matches_env("point_mass"); }
TEST_CASE("catalogue: dummy entry equals the env", "[envs]") { check_entry_matches_env("dummy"); }

TEST_CASE("catalogue: an env whose dims follow a parameter has the names and groups the env builds with it",
          "[envs]") {
  for (const std::string name : {"point_mass", "dummy"}) {
    const std::string dims_param = name == "point_mass" ? "dims" : "obs_dim";
    for (int dims : {1, 3, 5, 6, 9}) {
      INFO(name << " with " << dims_param << " " << dims);
      const envs::EnvParams params = {{dims_param, dims}};
      const auto env = envs::make_env(name, params);
      const protocol::CatalogueEntry entry = protocol::resolved_entry(*protocol::find_catalogue_entry(name), params);
      CHECK(entry.obs_dim == env->info().obs_dim);
      CHECK(entry.observation_names == env->info().observation_names);
      CHECK(entry.action_names == env->info().action_names);
      REQUIRE(entry.limb_groups.size() == env->info().limb_groups.size());
      for (std::size_t i = 0; i < entry.limb_groups.size(); ++i) {
        CHECK(entry.limb_groups[i].name == env->info().limb_groups[i].name);
        CHECK(entry.limb_groups[i].state == env->info().limb_groups[i].state);
      }
    }
  }
  // point_mass's halves with 6 dims: the first three and the last three (the default entry's are of 4).
  const auto six = protocol::resolved_entry(*protocol::find_catalogue_entry("point_mass"), {{"dims", 6}});
  CHECK(six.limb_groups[6].name == "first_half");
  CHECK(six.limb_groups[6].state == std::vector<int>{0, 1, 2});
}
