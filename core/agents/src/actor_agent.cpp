#include "sprout/agents/actor_agent.hpp"

#include <algorithm>
#include <cmath>

#include "sprout/util/seed.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

using nn::Scalar;
using protocol::TransferMethod;

nn::Activation to_activation(protocol::HiddenActivation a) {
  switch (a) {
    case protocol::HiddenActivation::leaky_relu: return nn::Activation::leaky_relu;
    case protocol::HiddenActivation::tanh: return nn::Activation::tanh;
    case protocol::HiddenActivation::relu: return nn::Activation::relu;
    case protocol::HiddenActivation::linear: return nn::Activation::linear;
  }
  return nn::Activation::leaky_relu;
}

nn::MlpShape actor_shape(const protocol::JobSpec& spec, int obs_dim, int action_dim) {
  return {obs_dim, spec.network.actor_hidden, action_dim, to_activation(spec.network.activation),
          spec.network.actor_input_batch_norm, spec.transfer.ungated_bn_statistics};
}

nn::MlpShape critic_shape(const protocol::JobSpec& spec, int input_dim) {
  return {input_dim, spec.network.critic_hidden, 1, to_activation(spec.network.activation), false};
}

namespace {
TriggerConfig trigger_config(const protocol::TriggerSpec& t) {
  TriggerConfig c;
  c.kind = t.kind == protocol::TriggerKind::fixed_episodes ? TriggerConfig::Kind::fixed_episodes
                                                           : TriggerConfig::Kind::intrinsic_motivation;
  c.sm = t.sm;
  c.wi = t.wi;
  c.episodes = t.episodes;
  return c;
}
}  // namespace

ActorAgent::ActorAgent(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims, double gamma,
                       double alpha_actor, double adam_beta1, double adam_beta2)
    : spec_(spec),
      obs_dim_(obs_dim),
      action_dim_(action_dim),
      gamma_(gamma),
      init_rng_(util::stream_rng(spec.seed, util::stream::kInitialWeights)),
      explore_rng_(util::stream_rng(spec.seed, util::stream::kExploration)),
      ramp_rng_(util::stream_rng(spec.seed, util::stream::kRamp)),
      actor_(actor_shape(spec, obs_dim, action_dim)),
      acting_(actor_.shape()),
      actor_adam_(actor_.num_params(), {alpha_actor, adam_beta1, adam_beta2, 1e-8}),
      obs_(obs_dim, 1),
      action_(static_cast<std::size_t>(action_dim), 0.0) {
  actor_.init_normal(init_rng_, static_cast<Scalar>(spec.network.init_std));
  if (spec.transfer.method != TransferMethod::none) {
    development_.emplace(std::move(dims), trigger_config(spec.development.trigger), spec.transfer.ramp_episodes);
    pi_plus_ = spec.development.pi_plus;
    pi_plus_.resize(static_cast<std::size_t>(action_dim), 0.0);
    gate_actor_like(actor_);
  }
  if (spec.transfer.method == TransferMethod::ewc)
    ewc_.emplace(actor_.num_params(),
                 EwcConfig{spec.transfer.ewc_beta, spec.transfer.ewc_eta, spec.transfer.ewc_fisher_beta});
  acting_.copy_from(actor_);
}

// A linear gradual transfer gates every network with the ramp's gates; otherwise (the reference, and the
// stochastic form, whose learners see the plan) with theta.
void ActorAgent::gate_actor_like(nn::Mlp& net) const {
  if (!development_) return;
  if (!ramp_linear()) {
    net.input_dl().set_theta(development_->state_theta());
    net.output_dl().set_theta(development_->action_theta());
    return;
  }
  net.input_dl().set_gate(development_->state_gate(learning_episode_));
  net.output_dl().set_gate(development_->action_gate(learning_episode_));
}

void ActorAgent::gate_q_input(nn::Mlp& net) const {
  if (!development_) return;
  nn::Vector gate(obs_dim_ + action_dim_);
  if (!ramp_linear()) {
    gate << development_->state_theta(), development_->action_theta();
    return net.input_dl().set_theta(gate);
  }
  gate << development_->state_gate(learning_episode_), development_->action_gate(learning_episode_);
  net.input_dl().set_gate(gate);
}

void ActorAgent::gate_v_input(nn::Mlp& net) const {
  if (!development_) return;
  if (!ramp_linear()) return net.input_dl().set_theta(development_->state_theta());
  net.input_dl().set_gate(development_->state_gate(learning_episode_));
}

void ActorAgent::begin_episode(std::span<const double> obs, double reset_reward, bool learning) {
  learning_ = learning;
  if (learning && development_ && development_->should_transfer(learning_episode_)) transfer();
  if (ramp_linear()) {  // the gates of this episode (a test episode has its learning episode's)
    gate_actor_like(actor_);
    gate_actor_like(acting_);
    regate();
  }
  if (learning) last_episode_obs_.clear();
  for (int i = 0; i < obs_dim_; ++i) obs_(i, 0) = static_cast<Scalar>(obs[static_cast<std::size_t>(i)]);
  discounted_return_ = reset_reward;
  discount_ = 1.0;
  if (learning) on_begin_learning_episode();
}

void ActorAgent::transfer() {
  if (ewc_) ewc_->transfer(actor_.params());
  development_->transfer(learning_episode_);
  gate_actor_like(actor_);
  if (spec_.transfer.reset_batch_norm) restart_batch_norm();
  if (spec_.transfer.reset_adam) actor_adam_.reset();
  acting_.copy_from(actor_);
  on_transfer();
}

// The statistics restart from the last learning episode's states, gated as from now on, as if one training
// forward had seen them: the acting network never normalises with an empty count after a transfer.
void ActorAgent::restart_batch_norm() {
  if (!actor_.has_batch_norm()) return;
  nn::BatchNorm& bn = actor_.batch_norm();
  bn.reset_running();
  nn::Matrix states = nn::ConstMatrixMap(last_episode_obs_.data(), obs_dim_,
                                         static_cast<Eigen::Index>(last_episode_obs_.size()) / obs_dim_);
  if (!actor_.shape().ungated_input_statistics) actor_.input_dl().apply(states);
  bn.accumulate(states);
}

// A disabled action dim plays pi+; with a gradual transfer, a dim of gate g in (0, 1) plays
// g (pi(s) + noise) + (1 - g) pi+: `policy` holds g pi(s), the output through its DL, before exploration.
void ActorAgent::overwrite_disabled_actions(const std::vector<double>* policy) {
  if (!development_ || !spec_.development.informed) return;
  const auto& gate = acting_.output_dl();
  for (int j = 0; j < action_dim_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double g = static_cast<double>(gate.gate()[j]);
    if (!gate.enabled(j)) action_[k] = pi_plus_[k];
    else if (policy && g < 1.0) action_[k] = (*policy)[k] + g * (action_[k] - (*policy)[k]) + (1.0 - g) * pi_plus_[k];
  }
}

// A stochastic gradual transfer: each dim on its ramp is open at this step with its gate's probability (gate 1),
// else closed (0), in the acting network only; the learners keep the plan's gates.
void ActorAgent::open_stochastically() {
  const auto draw = [&](nn::Vector gate) {
    for (Eigen::Index i = 0; i < gate.size(); ++i)
      if (gate[i] > 0 && gate[i] < 1) gate[i] = ramp_rng_.uniform() < static_cast<double>(gate[i]) ? 1 : 0;
    return gate;
  };
  acting_.input_dl().set_gate(draw(development_->state_gate(learning_episode_)));
  acting_.output_dl().set_gate(draw(development_->action_gate(learning_episode_)));
}

std::span<const double> ActorAgent::act() {
  if (ramp_stochastic()) open_stochastically();
  const nn::Matrix& out = acting_.forward(obs_, nn::Mode::infer);
  for (int j = 0; j < action_dim_; ++j) action_[static_cast<std::size_t>(j)] = static_cast<double>(out(j, 0));
  const bool blend = ramp_linear();
  if (blend) policy_ = action_;
  if (learning_) explore(action_);
  overwrite_disabled_actions(blend ? &policy_ : nullptr);
  for (double a : action_)
    if (!std::isfinite(a)) {
      mark_diverged("non-finite action from the actor");
      std::fill(action_.begin(), action_.end(), 0.0);
      break;
    }
  return action_;
}

void ActorAgent::observe(double reward, std::span<const double> next_obs, bool absorbing) {
  discount_ *= gamma_;
  discounted_return_ += discount_ * reward;
  if (learning_) {
    if (spec_.transfer.reset_batch_norm) last_episode_obs_.insert(last_episode_obs_.end(), obs_.data(), obs_.data() + obs_dim_);
    store(obs_, action_, reward, next_obs, absorbing);
  }
  for (int i = 0; i < obs_dim_; ++i) obs_(i, 0) = static_cast<Scalar>(next_obs[static_cast<std::size_t>(i)]);
}

void ActorAgent::end_episode() {
  if (!learning_) return;
  on_end_learning_episode();
  if (development_) development_->record_score(discounted_return_);
  if (ewc_) ewc_->end_learning_episode();
  if (!actor_.params().allFinite()) mark_diverged("non-finite actor weight");
  ++learning_episode_;
}

void ActorAgent::actor_step(double batch_size) {
  nn::Vector& grad = actor_.grads();
  if (ewc_) {
    ewc_->accumulate_fisher(grad, batch_size);
    ewc_->add_penalty(grad, actor_.params());
  }
  actor_adam_.step(actor_.params(), grad);
}

void ActorAgent::load_actor(const nn::MlpState& state) {
  actor_.set_state(state);
  acting_.copy_from(actor_);
}

// pi+ and the plan come from the job; obs_ and action_ are the last step's, rewritten before they are read.
template <class Archive, class Self>
void ActorAgent::fields(Archive& a, Self& self) {
  a.section("actor_agent", [&] {
    a.section("init_rng", self.init_rng_);
    a.section("explore_rng", self.explore_rng_);
    a.section("ramp_rng", self.ramp_rng_);
    a.section("actor", self.actor_);
    a.section("acting", self.acting_);
    a.section("actor_adam", self.actor_adam_);
    util::matching_flag(a, "has_development", self.development_.has_value(), "the development plan differs from this job's");
    if (self.development_) a.section("development", *self.development_);
    util::matching_flag(a, "has_ewc", self.ewc_.has_value(), "EWC differs from this job's");
    if (self.ewc_) a.section("ewc", *self.ewc_);
    a.field("last_episode_obs", self.last_episode_obs_);
    a.field("discounted_return", self.discounted_return_);
    a.field("discount", self.discount_);
    a.field("learning_episode", self.learning_episode_);
    util::optional_field(a, "diverged", "diverged_reason", self.diverged_);
  });
  a.section("algorithm", [&] { self.algorithm_fields(a); });
}

void ActorAgent::save(util::StateWriter& out) const { fields(out, *this); }
void ActorAgent::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
