#include "sprout/agents/dummy_agent.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

DummyAgent::DummyAgent(const protocol::JobSpec& spec, int obs_dim, int action_dim)
    : knobs_(spec.algorithm.dummy),
      seed_(spec.seed),
      action_(static_cast<std::size_t>(action_dim), 0.0),
      actor_(nn::MlpShape{obs_dim, {}, action_dim, nn::Activation::linear, false}) {}

void DummyAgent::begin_episode(std::span<const double>, double, bool learning) {
  learning_ = learning;
  if (learning) {
    if (learning_episode_ == knobs_.fail_at)
      throw std::runtime_error("dummy agent: fail_at reached at learning episode " + std::to_string(learning_episode_));
    if (learning_episode_ == knobs_.diverge_at) diverged_ = "dummy agent: diverge_at reached";
    if (knobs_.sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(knobs_.sleep_ms));
  }
  // Actions shrink as "learning" goes on, so the reward -sum a^2 rises toward 0: a curve that improves.
  const double scale = 1.0 / (1.0 + 0.1 * learning_episode_);
  for (std::size_t j = 0; j < action_.size(); ++j)
    action_[j] = scale * std::sin(static_cast<double>(seed_ % 1000) + static_cast<double>(j) + 1.0);
}

void DummyAgent::end_episode() {
  if (learning_) ++learning_episode_;
}

// The actions are recomputed at every begin_episode and the actor never changes.
void DummyAgent::save(util::StateWriter& out) const {
  out.begin("dummy_agent");
  out.i64("learning_episode", learning_episode_);
  out.flag("diverged", diverged_.has_value());
  out.str("diverged_reason", diverged_.value_or(""));
  out.end();
}

void DummyAgent::load(util::StateReader& in) {
  in.begin("dummy_agent");
  learning_episode_ = static_cast<int>(in.i64("learning_episode"));
  const bool diverged = in.flag("diverged");
  std::string reason = in.str("diverged_reason");
  diverged_ = diverged ? std::optional(std::move(reason)) : std::nullopt;
  in.end();
}

}  // namespace sprout::agents
