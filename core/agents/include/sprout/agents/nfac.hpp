#pragma once
// NFAC(lambda) with a V critic and developmental layers, as REFERENCE.md 11 and 19 describe the authors' agent:
//  - on-policy: one learning episode's transitions, updated at its end, then forgotten;
//  - exploration: per dim a Gaussian (sigma) truncated to [-1, 1] around the actor's output (clamped to
//    [-1 - 3 sigma, 1 + 3 sigma]), then pi+;
//  - actor (CACLA): delta_t = r_t + gamma V(s_{t+1}) [not absorbing] - V(s_t); samples with delta > 0 pull the
//    output toward the executed action, error = output (running BN statistics, taken after each step's training
//    forward) - target, summed over samples; the batch is the whole episode, other samples with a zero error;
//    `actor_steps` full-batch Adam steps with the same targets (REFERENCE.md 19.20);
//  - critic: `fitted_iterations` times, lambda-return targets from the current V, then `critic_steps` full-batch
//    Adam steps on (1/2N) sum (V - Y)^2.
#include <functional>

#include "sprout/agents/actor_agent.hpp"

namespace sprout::agents {

// One CACLA update in the authors' order (REFERENCE.md 19.20). The batch is the whole episode (states, one per
// column), so the BN statistics see every state; a sample pulls toward its target where `pulls` is 1 and has a
// zero error where it is 0. Each of the `steps` steps runs the training forward first (it updates the running
// statistics), takes the error from the updated network's running-statistics output, back-propagates it through
// the training forward and calls `optimizer_step` on actor.grads(). With nothing to pull, one training forward
// still updates the statistics, and no step is taken.
void cacla_update(nn::Mlp& actor, const nn::Matrix& states, const nn::Matrix& targets, const nn::Vector& pulls,
                  int steps, const std::function<void()>& optimizer_step);

class Nfac final : public ActorAgent {
 public:
  Nfac(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims);

  const nn::Mlp& critic() const { return critic_; }
  // Number of positive-delta samples of the last actor update.
  int last_positive_samples() const { return last_positive_; }

 private:
  void explore(std::vector<double>& action) override;
  void store(const nn::Matrix& obs, const std::vector<double>& action, double reward, std::span<const double> next_obs,
             bool absorbing) override;
  void on_begin_learning_episode() override;
  void on_end_learning_episode() override;
  void on_transfer() override;
  void regate() override;
  void algorithm_fields(util::StateWriter& out) const override;
  void algorithm_fields(util::StateReader& in) override;
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  void update_actor();
  void update_critic();
  nn::Vector temporal_differences();

  const protocol::NfacSpec params_;
  nn::Mlp critic_;
  nn::Adam critic_adam_;
  nn::Vector playing_params_;      // the actor that plays the current episode (theta_source candidate)
  std::vector<double> policy_action_;
  // The episode's transitions, one per column.
  std::vector<nn::Scalar> obs_data_, action_data_, policy_data_, next_obs_data_;
  std::vector<nn::Scalar> reward_data_, not_absorbing_data_;
  int last_positive_ = 0;
};

}  // namespace sprout::agents
