#include "sprout/agents/development.hpp"

#include <algorithm>
#include <numeric>
#include <string>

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

Development::Development(StagedDims dims, TriggerConfig trigger, int ramp_episodes)
    : dims_(std::move(dims)),
      trigger_(std::move(trigger)),
      ramp_episodes_(ramp_episodes),
      state_theta_(nn::Vector::Zero(static_cast<Eigen::Index>(dims_.state_stage.size()))),
      action_theta_(nn::Vector::Zero(static_cast<Eigen::Index>(dims_.action_stage.size()))),
      state_opened_(dims_.state_stage.size(), -1),
      action_opened_(dims_.action_stage.size(), -1) {
  // Before the first learning episode only stage 0 is visible (test episodes never come first, but a
  // consistent view costs nothing).
  enable_up_to(0, -1);
}

void Development::enable_up_to(int stage, int learning_episode) {
  for (std::size_t i = 0; i < dims_.state_stage.size(); ++i)
    if (dims_.state_stage[i] <= stage && state_theta_[static_cast<Eigen::Index>(i)] == 0) {
      state_theta_[static_cast<Eigen::Index>(i)] = 1;
      state_opened_[i] = learning_episode;
    }
  for (std::size_t i = 0; i < dims_.action_stage.size(); ++i)
    if (dims_.action_stage[i] <= stage && action_theta_[static_cast<Eigen::Index>(i)] == 0) {
      action_theta_[static_cast<Eigen::Index>(i)] = 1;
      action_opened_[i] = learning_episode;
    }
}

nn::Vector Development::gate(const nn::Vector& theta, const std::vector<int>& opened, int learning_episode) const {
  nn::Vector g = theta;
  if (ramp_episodes_ <= 0) return g;
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    const int since = opened[static_cast<std::size_t>(i)];
    if (theta[i] == 0 || since < 0) continue;
    const double share = static_cast<double>(learning_episode - since + 1) / ramp_episodes_;
    g[i] = static_cast<nn::Scalar>(std::clamp(share, 0.0, 1.0));
  }
  return g;
}

nn::Vector Development::state_gate(int learning_episode) const {
  return gate(state_theta_, state_opened_, learning_episode);
}

nn::Vector Development::action_gate(int learning_episode) const {
  return gate(action_theta_, action_opened_, learning_episode);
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
    enable_up_to(0, -1);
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

void Development::transfer(int learning_episode) {
  enable_up_to(counter_, learning_episode);
  ++counter_;
  ++transfers_;
  scores_.clear();
}

template <class Archive, class Self>
void Development::fields(Archive& a, Self& self) {
  a.field("state_theta", nn::sized(self.state_theta_));
  a.field("action_theta", nn::sized(self.action_theta_));
  a.field("scores", self.scores_);
  a.field("counter", self.counter_);
  a.field("transfers", self.transfers_);
  a.field("started", self.started_);
  a.field("state_opened", self.state_opened_);
  a.field("action_opened", self.action_opened_);
  if constexpr (Archive::loading) self.check_loaded_dims(a);
}

void Development::check_loaded_dims(const util::StateReader& in) const {
  if (state_opened_.size() != dims_.state_stage.size() || action_opened_.size() != dims_.action_stage.size())
    in.fail("the development's dims differ from this job's", std::to_string(state_opened_.size()),
            std::to_string(dims_.state_stage.size()));
}

void Development::save(util::StateWriter& out) const { fields(out, *this); }
void Development::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
