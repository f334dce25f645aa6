#pragma once
// DDPG with developmental layers, as REFERENCE.md 10 and 19 describe the authors' agent:
//  - acting: acting net (BN running statistics) -> OU noise (or truncated Gaussian) -> clip -> pi+;
//  - every stored transition, once the buffer holds `warmup` (and a minibatch), runs 1 + force_more_update
//    update rounds, and each learning episode ends with one more round; the acting net is refreshed once after
//    the rounds of a call (so a_t comes from the weights after the previous transition's rounds);
//  - a round: critic on y = r + gamma Q'(s', mu'(s')) (y = r on absorbing states, bootstrap on time limits),
//    loss (1/2N) sum (Q - y)^2; actor along dQ/da seeded -1 per sample (summed, no 1/N), through the critic's
//    and actor's DL_a, with EWC; soft target updates of weights and biases only.
#include <memory>

#include "sprout/agents/actor_agent.hpp"
#include "sprout/agents/replay_buffer.hpp"

namespace sprout::agents {

class Ddpg final : public ActorAgent {
 public:
  Ddpg(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims);

  const nn::Mlp& critic() const { return critic_; }
  const nn::Mlp& target_actor() const { return target_actor_; }
  const nn::Mlp& target_critic() const { return target_critic_; }
  const ReplayBuffer& replay() const { return replay_; }
  long updates() const { return updates_; }
  // One update round on a sampled minibatch (public for benchmarks). Returns the critic loss.
  double update_round();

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
  bool ready() const;
  void run_rounds(int rounds);
  void concat(const nn::Matrix& s, const nn::Matrix& a, nn::Matrix& out) const;

  const protocol::DdpgSpec params_;
  util::Rng minibatch_rng_;
  nn::Mlp critic_, target_actor_, target_critic_;
  nn::Adam critic_adam_;
  ReplayBuffer replay_;
  std::vector<double> ou_state_;
  long updates_ = 0;
  // Update buffers.
  nn::Matrix s_, a_, s2_, sa_, s2a2_, dq_, da_;
  nn::Vector r_, not_absorbing_, y_;
  std::vector<nn::Scalar> action_scalar_, next_obs_scalar_;
};

}  // namespace sprout::agents
