#include "sprout/agents/nfac.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "sprout/nn/state_io.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

using nn::Matrix;
using nn::Mode;
using nn::Scalar;
using nn::Vector;

namespace {
nn::ConstMatrixMap columns(const std::vector<Scalar>& data, int rows) {
  return {data.data(), rows, static_cast<Eigen::Index>(data.size()) / rows};
}
nn::ConstVectorMap vector_of(const std::vector<Scalar>& data) {
  return {data.data(), static_cast<Eigen::Index>(data.size())};
}
}  // namespace

Nfac::Nfac(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims)
    : ActorAgent(spec, obs_dim, action_dim, std::move(dims), spec.algorithm.nfac.gamma, spec.algorithm.nfac.alpha_actor,
                 0.0, 0.999),
      params_(spec.algorithm.nfac),
      critic_(critic_shape(spec, obs_dim)),
      critic_adam_(critic_.num_params(), {params_.alpha_critic, 0.0, 0.999, 1e-8}),
      policy_action_(static_cast<std::size_t>(action_dim), 0.0) {
  critic_.init_normal(init_rng_, static_cast<Scalar>(spec.network.init_std));
  gate_v_input(critic_);
}

void Nfac::explore(std::vector<double>& action) {
  const double sigma = params_.noise_sigma;
  policy_action_ = action;
  for (double& a : action) a = explore_rng_.truncated_normal(std::clamp(a, -1.0 - 3 * sigma, 1.0 + 3 * sigma), sigma, -1.0, 1.0);
}

void Nfac::on_begin_learning_episode() {
  playing_params_ = actor_.params();
  for (auto* v : {&obs_data_, &action_data_, &policy_data_, &next_obs_data_, &reward_data_, &not_absorbing_data_})
    v->clear();
}

void Nfac::store(const Matrix& obs, const std::vector<double>& action, double reward, std::span<const double> next_obs,
                 bool absorbing) {
  obs_data_.insert(obs_data_.end(), obs.data(), obs.data() + obs_dim_);
  for (double a : action) action_data_.push_back(static_cast<Scalar>(a));
  for (double a : policy_action_) policy_data_.push_back(static_cast<Scalar>(a));
  for (double v : next_obs) next_obs_data_.push_back(static_cast<Scalar>(v));
  reward_data_.push_back(static_cast<Scalar>(reward));
  not_absorbing_data_.push_back(absorbing ? Scalar(0) : Scalar(1));
}

void Nfac::on_end_learning_episode() {
  if (using_ewc()) ewc_->offer_source(discounted_return(), playing_params_);
  if (!reward_data_.empty()) {
    if (params_.update_critic_first) update_critic();
    update_actor();
    if (!params_.update_critic_first) update_critic();
  }
  acting_.copy_from(actor_);
}

Vector Nfac::temporal_differences() {
  const Matrix s = columns(obs_data_, obs_dim_), s2 = columns(next_obs_data_, obs_dim_);
  const Vector v_next = critic_.forward(s2, Mode::infer).row(0).transpose();
  const Vector v = critic_.forward(s, Mode::infer).row(0).transpose();
  Vector delta = vector_of(reward_data_) + static_cast<Scalar>(params_.gamma) * vector_of(not_absorbing_data_).cwiseProduct(v_next) - v;
  if (params_.gae) {
    const auto decay = static_cast<Scalar>(params_.gamma * params_.lambda);
    for (Eigen::Index t = delta.size() - 2; t >= 0; --t) delta[t] += decay * delta[t + 1];
  }
  return delta;
}

void cacla_update(nn::Mlp& actor, const Matrix& states, const Matrix& targets, const Vector& pulls, int steps,
                  const std::function<void()>& optimizer_step) {
  if (pulls.sum() == 0) {
    actor.forward(states, Mode::train);  // no step, but the statistics still see the episode
    return;
  }
  Matrix error;
  for (int step = 0; step < steps; ++step) {
    const Matrix& out = actor.forward(states, Mode::train);
    error = actor.has_batch_norm() ? actor.predict(states) : out;
    error = (error - targets) * pulls.asDiagonal();
    actor.backward(error, true, false);
    optimizer_step();
  }
}

void Nfac::update_actor() {
  const Vector delta = temporal_differences();
  const auto executed = columns(action_data_, action_dim_), policy = columns(policy_data_, action_dim_);
  const Eigen::Index n = delta.size();
  Matrix target = Matrix::Zero(action_dim_, n);
  Vector pulls = Vector::Zero(n);
  last_positive_ = 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    if (delta[t] > 0) {
      target.col(t) = executed.col(t);
      pulls[t] = 1;
      ++last_positive_;
    } else if (params_.update_delta_neg) {
      target.col(t) = policy.col(t);
      pulls[t] = 1;
    }
  }
  cacla_update(actor_, columns(obs_data_, obs_dim_), target, pulls, params_.actor_steps,
               [this] { actor_step(static_cast<double>(last_positive_)); });
}

void Nfac::update_critic() {
  const Matrix s = columns(obs_data_, obs_dim_), s2 = columns(next_obs_data_, obs_dim_);
  const auto r = vector_of(reward_data_), not_absorbing = vector_of(not_absorbing_data_);
  const auto n = static_cast<Scalar>(r.size());
  const auto gamma = static_cast<Scalar>(params_.gamma), gamma_lambda = static_cast<Scalar>(params_.gamma * params_.lambda);
  for (int it = 0; it < params_.fitted_iterations; ++it) {
    if (params_.vnn_from_scratch) {
      critic_.init_normal(init_rng_, static_cast<Scalar>(spec_.network.init_std));
      critic_adam_.reset();
    }
    const Vector v_next = critic_.forward(s2, Mode::infer).row(0).transpose();
    const Vector v = critic_.forward(s, Mode::infer).row(0).transpose();
    Vector target = r + gamma * not_absorbing.cwiseProduct(v_next);
    if (params_.lambda >= 0) {
      Scalar acc = 0;
      for (Eigen::Index t = target.size() - 1; t >= 0; --t) {
        acc = (target[t] - v[t]) + gamma_lambda * acc;
        target[t] = v[t] + acc;
      }
    }
    for (int k = 0; k < params_.critic_steps; ++k) {
      const Matrix diff = (critic_.forward(s, Mode::train).row(0) - target.transpose()) / n;
      if (!diff.allFinite()) mark_diverged("non-finite critic loss");
      critic_.backward(diff, true, false);
      critic_adam_.step(critic_.params(), critic_.grads());
    }
  }
}

void Nfac::regate() { gate_v_input(critic_); }

void Nfac::on_transfer() {
  regate();
  if (spec_.transfer.reset_adam) critic_adam_.reset();
}

// The episode's transitions and policy_action_ are cleared or rewritten when the next learning episode starts.
template <class Archive, class Self>
void Nfac::fields(Archive& a, Self& self) {
  a.section("critic", self.critic_);
  a.section("critic_adam", self.critic_adam_);
  nn::resized_field(a, "playing_params", self.playing_params_);
  a.field("last_positive", self.last_positive_);
}

void Nfac::algorithm_fields(util::StateWriter& out) const { fields(out, *this); }
void Nfac::algorithm_fields(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
