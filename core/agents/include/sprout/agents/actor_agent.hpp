#pragma once
// What DDPG and NFAC share: the actor with its acting copy, the development plan with its DL gates and
// transfers, pi+ on disabled action dims, EWC on the actor, and the discounted training return J-hat.
// Subclasses supply exploration, storage, updates and their critics.
#include <memory>
#include <optional>
#include <vector>

#include "sprout/agents/agent.hpp"
#include "sprout/agents/development.hpp"
#include "sprout/agents/ewc.hpp"
#include "sprout/nn/adam.hpp"
#include "sprout/nn/mlp.hpp"
#include "sprout/protocol/job_spec.hpp"
#include "sprout/util/rng.hpp"

namespace sprout::agents {

class ActorAgent : public Agent {
 public:
  void begin_episode(std::span<const double> obs, double reset_reward, bool learning) final;
  std::span<const double> act() final;
  void observe(double reward, std::span<const double> next_obs, bool absorbing) final;
  void end_episode() final;

  int stage() const final { return development_ ? development_->transfers() : 0; }
  std::optional<std::string> diverged() const final { return diverged_; }
  nn::MlpState actor_state() const final { return acting_.state(); }
  void load_actor(const nn::MlpState& state) final;
  void save(util::StateWriter& out) const final;
  void load(util::StateReader& in) final;

  // For tests and analysis.
  const nn::Mlp& actor() const { return actor_; }
  const nn::Mlp& acting_actor() const { return acting_; }
  const nn::Adam& actor_adam() const { return actor_adam_; }
  const Development* development() const { return development_ ? &*development_ : nullptr; }
  const Ewc* ewc() const { return ewc_ ? &*ewc_ : nullptr; }
  // J-hat of the episode so far (the last finished one after end_episode).
  double discounted_return() const { return discounted_return_; }
  int learning_episodes() const { return learning_episode_; }

 protected:
  // `critic_shape` lets the subclass build its critic from the same initial-weight stream right after the actor.
  ActorAgent(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims, double gamma,
             double alpha_actor, double adam_beta1, double adam_beta2);

  // Exploration for a learning step: turns the acting net's output into the executed action, in place.
  virtual void explore(std::vector<double>& action) = 0;
  // A learning step's transition (s, executed a, r, s', absorbing).
  virtual void store(const nn::Matrix& obs, const std::vector<double>& action, double reward,
                     std::span<const double> next_obs, bool absorbing) = 0;
  virtual void on_begin_learning_episode() {}
  virtual void on_end_learning_episode() = 0;
  // After the actor's gates changed at a transfer: gate the critics and targets the same way (regate), and what
  // else the algorithm does at a transfer.
  virtual void on_transfer() = 0;
  // Gates the critics and targets as the actor (at a transfer, and at each episode of a gradual one).
  virtual void regate() = 0;
  // The subclass's own state, after the shared state in a checkpoint: its save and its load (one visitor).
  virtual void algorithm_fields(util::StateWriter& out) const = 0;
  virtual void algorithm_fields(util::StateReader& in) = 0;

  // Applies the development gates to a network's DL layers (actor-like: DL_s in, DL_a out).
  void gate_actor_like(nn::Mlp& net) const;
  // Gates a Q critic's concat(s, a) input.
  void gate_q_input(nn::Mlp& net) const;
  // Gates a V critic's state input.
  void gate_v_input(nn::Mlp& net) const;
  // Takes one Adam step on the actor with its current grads() (adds EWC first; Fisher from a batch of n).
  void actor_step(double batch_size);
  void mark_diverged(const std::string& reason) {
    if (!diverged_) diverged_ = reason;
  }
  bool using_ewc() const { return ewc_.has_value(); }

  const protocol::JobSpec spec_;
  const int obs_dim_, action_dim_;
  const double gamma_;
  util::Rng init_rng_, explore_rng_, ramp_rng_;
  nn::Mlp actor_, acting_;
  nn::Adam actor_adam_;
  std::optional<Development> development_;
  std::optional<Ewc> ewc_;
  bool learning_ = false;
  nn::Matrix obs_;                 // current observation, obs_dim x 1
  std::vector<double> action_;     // the executed action of the current step

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  void transfer();
  void restart_batch_norm();
  void overwrite_disabled_actions(const std::vector<double>* policy);
  bool ramp_linear() const { return development_ && spec_.transfer.ramp_episodes > 0 && !spec_.transfer.ramp_stochastic; }
  bool ramp_stochastic() const { return development_ && spec_.transfer.ramp_episodes > 0 && spec_.transfer.ramp_stochastic; }
  void open_stochastically();
  std::vector<double> policy_;  // a gradual transfer's acting output before exploration (for the blend)
  std::vector<nn::Scalar> last_episode_obs_;  // the states of the last learning episode (for restart_batch_norm)
  std::vector<double> pi_plus_;
  double discounted_return_ = 0.0, discount_ = 1.0;
  int learning_episode_ = 0;
  std::optional<std::string> diverged_;
};

// Network shapes from the job spec.
nn::MlpShape actor_shape(const protocol::JobSpec& spec, int obs_dim, int action_dim);
nn::MlpShape critic_shape(const protocol::JobSpec& spec, int input_dim);
nn::Activation to_activation(protocol::HiddenActivation a);

}  // namespace sprout::agents
