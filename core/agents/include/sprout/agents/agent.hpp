#pragma once
// The agent interface the runner drives. Agents never see envs: they get observations and rewards.
//
// One episode:
//   agent.begin_episode(obs0, reset_reward, learning);   // a learning episode may transfer here first
//   loop: a = agent.act(); ...env step...; agent.observe(reward, next_obs, absorbing);
//   agent.end_episode();
// Test episodes (learning = false) use no noise, store nothing, update nothing and never transfer.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sprout/nn/mlp.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::agents {

class Agent {
 public:
  virtual ~Agent() = default;
  virtual void begin_episode(std::span<const double> obs, double reset_reward, bool learning) = 0;
  // The action to execute for the current observation; valid until the next call.
  virtual std::span<const double> act() = 0;
  virtual void observe(double reward, std::span<const double> next_obs, bool absorbing) = 0;
  virtual void end_episode() = 0;

  // Transfers done so far (the current stage of the plan; 0 before the first transfer).
  virtual int stage() const = 0;
  // Set when a loss, weight or action became non-finite: the job is then recorded as diverged.
  virtual std::optional<std::string> diverged() const = 0;
  // The acting actor (the network that chooses actions), for results and eval.
  virtual nn::MlpState actor_state() const = 0;
  // Replaces the actor (learner and acting copy) by a saved one, for eval.
  virtual void load_actor(const nn::MlpState& state) = 0;

  // The whole learning state between episodes (after end_episode), for checkpoints: load() into an agent built
  // from the same job spec and env continues exactly as the saved agent would. load() throws util::InputError
  // when the archive holds another agent's state.
  virtual void save(util::StateWriter& out) const = 0;
  virtual void load(util::StateReader& in) = 0;
};

}  // namespace sprout::agents
