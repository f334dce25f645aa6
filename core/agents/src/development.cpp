#include "sprout/agents/development.hpp"

#include <numeric>

#include "sprout/nn/state_io.hpp"

namespace sprout::agents {

bool intrinsic_motivation_fires(const std::vector<double>& scores, int sm, int wi) {
  const long e = static_cast<long>(scores.size()) - 1;
  if (e < sm + wi) return false;
  const auto mean = [&](long last) {
    return std::accumulate(scores.begin() + (last - sm + 1), scores.begin() + last + 1, 0.0) / sm;
  };
  return mean(e) - mean(e - wi) <= 0.0;
}

Development::Development(StagedDims dims, TriggerConfig trigger)
    : dims_(std::move(dims)),
      trigger_(std::move(trigger)),
      state_theta_(nn::Vector::Zero(static_cast<Eigen::Index>(dims_.state_stage.size()))),
      action_theta_(nn::Vector::Zero(static_cast<Eigen::Index>(dims_.action_stage.size()))) {
  // Before the first learning episode only stage 0 is visible (test episodes never come first, but a
  // consistent view costs nothing).
  enable_up_to(0);
}

void Development::enable_up_to(int stage) {
  for (std::size_t i = 0; i < dims_.state_stage.size(); ++i)
    if (dims_.state_stage[i] <= stage) state_theta_[static_cast<Eigen::Index>(i)] = 1;
  for (std::size_t i = 0; i < dims_.action_stage.size(); ++i)
    if (dims_.action_stage[i] <= stage) action_theta_[static_cast<Eigen::Index>(i)] = 1;
}

bool Development::can_transfer() const {
  for (std::size_t i = 0; i < dims_.state_stage.size(); ++i)
    if (dims_.state_stage[i] <= counter_ + 1 && state_theta_[static_cast<Eigen::Index>(i)] == 0) return true;
  for (std::size_t i = 0; i < dims_.action_stage.size(); ++i)
    if (dims_.action_stage[i] <= counter_ + 1 && action_theta_[static_cast<Eigen::Index>(i)] == 0) return true;
  return false;
}

bool Development::should_transfer(int learning_episode) {
  if (!started_) {
    started_ = true;
    enable_up_to(0);
    counter_ = 1;
    return false;
  }
  if (!can_transfer()) return false;
  if (trigger_.kind == TriggerConfig::Kind::fixed_episodes) {
    const auto k = static_cast<std::size_t>(transfers_);
    return k < trigger_.episodes.size() && learning_episode >= trigger_.episodes[k];
  }
  return intrinsic_motivation_fires(scores_, trigger_.sm, trigger_.wi);
}

void Development::transfer() {
  enable_up_to(counter_);
  ++counter_;
  ++transfers_;
  scores_.clear();
}

void Development::save(util::StateWriter& out) const {
  nn::save_vector(out, "state_theta", state_theta_);
  nn::save_vector(out, "action_theta", action_theta_);
  out.reals<double>("scores", scores_);
  out.i64("counter", counter_);
  out.i64("transfers", transfers_);
  out.flag("started", started_);
}

void Development::load(util::StateReader& in) {
  nn::load_vector(in, "state_theta", state_theta_);
  nn::load_vector(in, "action_theta", action_theta_);
  scores_ = in.reals<double>("scores");
  counter_ = static_cast<int>(in.i64("counter"));
  transfers_ = static_cast<int>(in.i64("transfers"));
  started_ = in.flag("started");
}

}  // namespace sprout::agents
