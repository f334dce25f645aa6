#pragma once
// The test environment: a point mass in `dims` dimensions with known structure and a known optimal return,
// so that learning tests run in seconds. Each dim is its own limb group, so plans can hide dims.
//
// State: positions x_i in [-1, 1], starting at 0. Action a_i in [-1, 1]: x_i <- clip(x_i + step_size * a_i).
// Reward terms: distance = -sum_i |x_i - target|, control = -control_cost * sum_i a_i^2.
// With `wall`, touching |x_i| = 1 is absorbing with reward exactly -100 (it replaces the terms, as the
// Half-Cheetah's head contact does). Truncated after max_steps steps.
#include <vector>

#include "sprout/envs/env.hpp"

namespace sprout::envs {

class PointMass final : public Env {
 public:
  // params must be resolved (resolve_env_params).
  explicit PointMass(const EnvParams& params);

  const EnvInfo& info() const override { return info_; }
  std::span<const double> reset(std::uint64_t seed) override;
  double reset_reward() const override;
  const StepResult& step(std::span<const double> action) override;

  // The undiscounted return (reset reward excluded) of the optimal policy: moving every dim straight to
  // the target at full speed is optimal because the cost is separable and monotone in each distance.
  double optimal_return() const;

 private:
  double distance_term() const;
  EnvInfo info_;
  int dims_;
  int max_steps_;
  double step_size_, target_, control_cost_;
  bool wall_;
  std::vector<double> x_, terms_;
  long t_ = 0;
  StepResult result_;
};

}  // namespace sprout::envs
