#pragma once
// The `dummy` env: no physics, deterministic and instant, for the sweep system's tests and benchmarks.
// Observation i at step t is sin(t + i); reward is -sum a^2 (term "control"); truncated after `steps`.
#include <vector>

#include "sprout/envs/env.hpp"

namespace sprout::envs {

class DummyEnv final : public Env {
 public:
  explicit DummyEnv(const EnvParams& params);

  const EnvInfo& info() const override { return info_; }
  std::span<const double> reset(std::uint64_t seed) override;
  double reset_reward() const override { return 0.0; }
  const StepResult& step(std::span<const double> action) override;

 private:
  void observe();
  EnvInfo info_;
  long steps_;
  long t_ = 0;
  std::vector<double> obs_, terms_;
  StepResult result_;
};

}  // namespace sprout::envs
