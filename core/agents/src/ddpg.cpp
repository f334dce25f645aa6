#include "sprout/agents/ddpg.hpp"

#include <algorithm>
#include <cmath>

#include "sprout/util/seed.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

using nn::Mode;
using nn::Scalar;

Ddpg::Ddpg(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims)
    : ActorAgent(spec, obs_dim, action_dim, std::move(dims), spec.algorithm.ddpg.gamma, spec.algorithm.ddpg.alpha_actor,
                 spec.algorithm.ddpg.adam_beta1, spec.algorithm.ddpg.adam_beta2),
      params_(spec.algorithm.ddpg),
      minibatch_rng_(util::stream_rng(spec.seed, util::stream::kMinibatch)),
      critic_(critic_shape(spec, obs_dim + action_dim)),
      target_actor_(actor_.shape()),
      target_critic_(critic_.shape()),
      critic_adam_(critic_.num_params(), {params_.alpha_critic, params_.adam_beta1, params_.adam_beta2, 1e-8}),
      replay_(obs_dim, action_dim, params_.replay_capacity),
      ou_state_(static_cast<std::size_t>(action_dim), 0.0),
      action_scalar_(static_cast<std::size_t>(action_dim)),
      next_obs_scalar_(static_cast<std::size_t>(obs_dim)) {
  critic_.init_normal(init_rng_, static_cast<Scalar>(spec.network.init_std));
  gate_q_input(critic_);
  target_actor_.copy_from(actor_);
  target_critic_.copy_from(critic_);
}

void Ddpg::explore(std::vector<double>& action) {
  if (params_.noise == protocol::DdpgNoise::truncated_gaussian) {
    const double sigma = params_.noise_sigma;
    for (double& a : action) a = explore_rng_.truncated_normal(std::clamp(a, -1.0 - 3 * sigma, 1.0 + 3 * sigma), sigma, -1.0, 1.0);
    return;
  }
  const double decay = params_.ou_theta * params_.ou_dt, scale = params_.noise_sigma * std::sqrt(params_.ou_dt);
  for (std::size_t j = 0; j < action.size(); ++j) {
    ou_state_[j] += -decay * ou_state_[j] + scale * explore_rng_.normal();
    action[j] = std::clamp(action[j] + ou_state_[j], -1.0, 1.0);
  }
}

void Ddpg::on_begin_learning_episode() { std::fill(ou_state_.begin(), ou_state_.end(), 0.0); }

bool Ddpg::ready() const { return replay_.size() >= std::max<long>(params_.warmup, params_.minibatch); }

void Ddpg::store(const nn::Matrix& obs, const std::vector<double>& action, double reward,
                 std::span<const double> next_obs, bool absorbing) {
  std::transform(action.begin(), action.end(), action_scalar_.begin(), [](double v) { return static_cast<Scalar>(v); });
  std::transform(next_obs.begin(), next_obs.end(), next_obs_scalar_.begin(), [](double v) { return static_cast<Scalar>(v); });
  replay_.add(obs.data(), action_scalar_.data(), reward, next_obs_scalar_.data(), absorbing);
  run_rounds(1 + params_.force_more_update);
}

void Ddpg::on_end_learning_episode() {
  run_rounds(1);
  if (using_ewc()) ewc_->offer_source(discounted_return(), actor_.params());
}

void Ddpg::run_rounds(int rounds) {
  if (!ready()) return;
  for (int i = 0; i < rounds; ++i) {
    const double loss = update_round();
    if (!std::isfinite(loss)) mark_diverged("non-finite critic loss");
  }
  acting_.copy_from(actor_);
}

void Ddpg::concat(const nn::Matrix& s, const nn::Matrix& a, nn::Matrix& out) const {
  out.resize(obs_dim_ + action_dim_, s.cols());
  out.topRows(obs_dim_) = s;
  out.bottomRows(action_dim_) = a;
}

double Ddpg::update_round() {
  const int n = params_.minibatch;
  replay_.sample(minibatch_rng_, n, s_, a_, r_, s2_, not_absorbing_);

  // Critic: y = r + gamma * Q'(s', mu'(s')) on non-absorbing transitions.
  concat(s2_, target_actor_.forward(s2_, Mode::train), s2a2_);
  const nn::Matrix& q_next = target_critic_.forward(s2a2_, Mode::train);
  y_ = r_ + static_cast<Scalar>(params_.gamma) * not_absorbing_.cwiseProduct(q_next.row(0).transpose());
  concat(s_, a_, sa_);
  const nn::Matrix& q = critic_.forward(sa_, Mode::train);
  dq_ = (q - y_.transpose()) / static_cast<Scalar>(n);
  const double loss = 0.5 * static_cast<double>(n) * static_cast<double>(dq_.squaredNorm());
  critic_.backward(dq_, true, false);
  critic_adam_.step(critic_.params(), critic_.grads());

  // Actor: ascend Q(s, mu(s)); dQ/dmu seeded with -1 per sample (a sum over the batch).
  const nn::Matrix& mu = actor_.forward(s_, Mode::train);
  concat(s_, mu, sa_);
  critic_.forward(sa_, Mode::train);
  dq_.setConstant(1, n, Scalar(-1));
  critic_.backward(dq_, false, true);
  da_ = critic_.input_grad().bottomRows(action_dim_);  // d(-sum Q)/da: negative where Q rises with a
  if (params_.inverting_grad)
    da_ = (da_.array() < Scalar(0))
              .select(da_.array() * (Scalar(1) - mu.array()) / Scalar(2), da_.array() * (mu.array() + Scalar(1)) / Scalar(2))
              .matrix();
  actor_.backward(da_, true, false);
  actor_step(n);

  target_actor_.soft_update_from(actor_, static_cast<Scalar>(params_.tau));
  target_critic_.soft_update_from(critic_, static_cast<Scalar>(params_.tau));
  ++updates_;
  return loss;
}

void Ddpg::regate() {
  gate_q_input(critic_);
  gate_actor_like(target_actor_);
  gate_q_input(target_critic_);
}

void Ddpg::on_transfer() {
  regate();
  if (spec_.transfer.reset_adam) critic_adam_.reset();
  if (params_.reset_replay_at_transfer) replay_.clear();
}

// The update buffers are scratch: every round overwrites them before reading.
template <class Archive, class Self>
void Ddpg::fields(Archive& a, Self& self) {
  a.section("minibatch_rng", self.minibatch_rng_);
  a.section("critic", self.critic_);
  a.section("target_actor", self.target_actor_);
  a.section("target_critic", self.target_critic_);
  a.section("critic_adam", self.critic_adam_);
  a.section("replay", self.replay_);
  a.field("ou_state", std::span(self.ou_state_));  // sized by the action dim
  a.field("updates", self.updates_);
}

void Ddpg::algorithm_fields(util::StateWriter& out) const { fields(out, *this); }
void Ddpg::algorithm_fields(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
