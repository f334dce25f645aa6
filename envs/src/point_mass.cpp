#include "sprout/envs/point_mass.hpp"

#include <algorithm>
#include <cmath>

namespace sprout::envs {

PointMass::PointMass(const EnvParams& p)
    : dims_(static_cast<int>(p.at("dims"))),
      max_steps_(static_cast<int>(p.at("max_steps"))),
      step_size_(p.at("step_size")),
      target_(p.at("target")),
      control_cost_(p.at("control_cost")),
      wall_(p.at("wall") != 0.0),
      x_(dims_, 0.0),
      terms_(2, 0.0) {
  info_ = info_from_catalogue("point_mass", p, {"distance", "control"});
}

double PointMass::distance_term() const {
  double d = 0.0;
  for (double xi : x_) d += std::abs(xi - target_);
  return -d;
}

std::span<const double> PointMass::reset(std::uint64_t) {
  std::fill(x_.begin(), x_.end(), 0.0);
  t_ = 0;
  return x_;
}

double PointMass::reset_reward() const { return -dims_ * std::abs(target_); }

const StepResult& PointMass::step(std::span<const double> action) {
  check_action(info_.name, t_, action, info_.action_dim);
  double control = 0.0;
  bool hit_wall = false;
  for (int i = 0; i < dims_; ++i) {
    const double a = std::clamp(action[i], -1.0, 1.0);
    control += a * a;
    x_[i] = std::clamp(x_[i] + step_size_ * a, -1.0, 1.0);
    hit_wall = hit_wall || std::abs(x_[i]) >= 1.0;
  }
  ++t_;
  result_ = StepResult{};
  result_.observation = x_;
  if (wall_ && hit_wall) {
    terms_ = {-100.0, 0.0};
    result_.terminated = true;
  } else {
    terms_ = {distance_term(), -control_cost_ * control};
  }
  result_.reward = terms_[0] + terms_[1];
  result_.reward_terms = terms_;
  result_.truncated = !result_.terminated && t_ >= max_steps_;
  return result_;
}

double PointMass::optimal_return() const {
  double total = 0.0;
  double distance = std::abs(target_);
  for (int t = 0; t < max_steps_; ++t) {
    const double move = std::min(distance, step_size_);
    distance -= move;
    const double a = move / step_size_;
    total += -dims_ * distance - control_cost_ * dims_ * a * a;
  }
  return total;
}

}  // namespace sprout::envs
