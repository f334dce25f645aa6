// The registry of envs: one row per env. Add a new env here (name, a factory) and its entry to the env catalogue
// of sprout_protocol (parameters, names, limb groups).
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "sprout/envs/dummy_env.hpp"
#include "sprout/envs/env.hpp"
#include "sprout/envs/half_cheetah.hpp"
#include "sprout/envs/humanoid.hpp"
#include "sprout/envs/point_mass.hpp"
#include "sprout/util/error.hpp"

namespace sprout::envs {
namespace {

struct Registration {
  std::string name;
  std::function<std::unique_ptr<Env>(const EnvParams&)> make;
};

const std::vector<Registration>& registry() {
  static const std::vector<Registration> rows = {
      {"point_mass", [](const EnvParams& p) { return std::make_unique<PointMass>(p); }},
      {"dummy", [](const EnvParams& p) { return std::make_unique<DummyEnv>(p); }},
      {"half_cheetah", [](const EnvParams& p) { return std::make_unique<HalfCheetah>(p); }},
      {"humanoid", [](const EnvParams& p) { return std::make_unique<Humanoid>(p); }},
  };
  return rows;
}

const Registration& find(const std::string& name) {
  for (const auto& r : registry())
    if (r.name == name) return r;
  std::string known;
  for (const auto& r : registry()) known += (known.empty() ? "" : ", ") + r.name;
  throw util::InputError("unknown env", {"", "env", name, "one of " + known});
}

std::string number_text(double v) {
  std::string s = std::to_string(v);
  return s;
}

}  // namespace

EnvInfo info_from_catalogue(const std::string& env_name, const EnvParams& params,
                            std::vector<std::string> reward_term_names, double total_mass) {
  const protocol::CatalogueEntry entry = protocol::resolved_entry(catalogue_entry(env_name), params);
  EnvInfo info;
  info.name = entry.name;
  info.obs_dim = entry.obs_dim;
  info.action_dim = entry.action_dim;
  info.observation_names = entry.observation_names;
  info.action_names = entry.action_names;
  info.reward_term_names = std::move(reward_term_names);
  info.limb_groups = entry.limb_groups;
  info.total_mass = total_mass;
  return info;
}

const protocol::CatalogueEntry& catalogue_entry(const std::string& env_name) {
  const protocol::CatalogueEntry* entry = protocol::find_catalogue_entry(env_name);
  if (!entry) throw std::logic_error("env " + env_name + " has no entry in the env catalogue");
  return *entry;
}

const std::vector<ParamSpec>& env_param_specs(const std::string& env_name) {
  return catalogue_entry(find(env_name).name).params;
}

std::vector<std::string> env_names() {
  std::vector<std::string> names;
  for (const auto& r : registry()) names.push_back(r.name);
  return names;
}

EnvParams resolve_env_params(const std::string& env_name, const EnvParams& params) {
  const auto& specs = env_param_specs(env_name);
  for (const auto& [key, value] : params) {
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == key; });
    if (it == specs.end()) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + s.name;
      throw util::InputError("unknown parameter of env " + env_name, {"", key, number_text(value), "one of " + known});
    }
  }
  EnvParams resolved;
  for (const auto& s : specs) {
    const auto it = params.find(s.name);
    const double v = it == params.end() ? s.default_value : it->second;
    const std::string where = s.name;
    if (!std::isfinite(v) || v < s.min || v > s.max)
      throw util::InputError("parameter out of range for env " + env_name,
                             {"", where, number_text(v), "a value in [" + number_text(s.min) + ", " + number_text(s.max) + "]"});
    if (s.kind == ParamSpec::Kind::integer && v != std::floor(v))
      throw util::InputError("parameter must be a whole number for env " + env_name, {"", where, number_text(v), "an integer"});
    if (s.kind == ParamSpec::Kind::boolean && v != 0.0 && v != 1.0)
      throw util::InputError("parameter must be a boolean for env " + env_name, {"", where, number_text(v), "true or false"});
    resolved[s.name] = v;
  }
  return resolved;
}

std::unique_ptr<Env> make_env(const std::string& env_name, const EnvParams& params) {
  const auto& reg = find(env_name);
  return reg.make(resolve_env_params(env_name, params));
}

void check_action_finite(const std::string& env_name, long step, std::span<const double> action) {
  for (std::size_t i = 0; i < action.size(); ++i)
    if (!std::isfinite(action[i]))
      throw util::InputError("non-finite action given to env " + env_name + " at step " + std::to_string(step),
                             {"", "action[" + std::to_string(i) + "]", std::to_string(action[i]), "a finite number"});
}

void check_action(const std::string& env_name, long step, std::span<const double> action, int action_dim) {
  if (static_cast<int>(action.size()) != action_dim)
    throw util::InputError("wrong action size for env " + env_name,
                           {"", "action", std::to_string(action.size()), std::to_string(action_dim) + " values"});
  check_action_finite(env_name, step, action);
}

}  // namespace sprout::envs
