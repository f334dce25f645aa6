#include "sprout/envs/dummy_env.hpp"

#include <cmath>

namespace sprout::envs {

DummyEnv::DummyEnv(const EnvParams& p) : steps_(static_cast<long>(p.at("steps"))) {
  info_ = info_from_catalogue("dummy", p, {"control"});
  obs_.assign(info_.obs_dim, 0.0);
  terms_.assign(1, 0.0);
}

void DummyEnv::observe() {
  for (int i = 0; i < info_.obs_dim; ++i) obs_[i] = std::sin(static_cast<double>(t_ + i));
}

std::span<const double> DummyEnv::reset(std::uint64_t) {
  t_ = 0;
  observe();
  return obs_;
}

const StepResult& DummyEnv::step(std::span<const double> action) {
  check_action(info_.name, t_, action, info_.action_dim);
  double c = 0.0;
  for (double a : action) c += a * a;
  ++t_;
  observe();
  terms_[0] = -c;
  result_ = StepResult{};
  result_.observation = obs_;
  result_.reward = terms_[0];
  result_.reward_terms = terms_;
  result_.truncated = t_ >= steps_;
  return result_;
}

}  // namespace sprout::envs
