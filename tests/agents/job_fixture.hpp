#pragma once
// Job specs on the point_mass test env for the agent and runner tests.
#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"

namespace sprout::testing {

// A point_mass job (4 dims, 50 steps) with the quick examples' hyperparameters; `patch` is merged over it.
inline protocol::JobSpec point_mass_job(const std::string& algorithm, const nlohmann::json& patch = nlohmann::json::object()) {
  nlohmann::json j = {{"spec_version", 1},
                      {"env", {{"name", "point_mass"}, {"params", {{"dims", 4}, {"max_steps", 50}}}}},
                      {"seed", 0},
                      {"budget", {{"learning_episodes", 20}, {"test_episodes", 1}}}};
  if (algorithm == "ddpg")
    j["algorithm"] = {{"name", "ddpg"}, {"params", {{"noise", "truncated_gaussian"}, {"noise_sigma", 0.3}}}};
  else
    j["algorithm"] = {{"name", "nfac"}, {"params", {{"noise_sigma", 0.1}, {"alpha_actor", 3e-3}, {"alpha_critic", 1e-2}}}};
  j.merge_patch(patch);
  return protocol::parse_job_spec(j, "test job");
}

// The patch of a two-stage plan hiding dims 2 and 3 first, transferred at `episode` (fixed trigger).
inline nlohmann::json hide_dims_23(const std::string& method, int episode, nlohmann::json pi_plus = 0.0) {
  return {{"development", {{"plan", nlohmann::json::array({nlohmann::json::array({"dim0", "dim1"}), nlohmann::json::array({"dim2", "dim3"})})}, {"pi_plus", pi_plus},
                           {"trigger", {{"kind", "fixed_episodes"}, {"episodes", {episode}}}}}},
          {"transfer", {{"method", method}}}};
}

}  // namespace sprout::testing
