#include "sprout/agents/replay_buffer.hpp"

#include <algorithm>

#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

using nn::Scalar;

ReplayBuffer::ReplayBuffer(int obs_dim, int action_dim, long capacity)
    : obs_dim_(obs_dim), action_dim_(action_dim), capacity_(capacity) {}

void ReplayBuffer::add(const Scalar* obs, const Scalar* action, double reward, const Scalar* next_obs, bool absorbing) {
  if (size_ < capacity_) {
    obs_.insert(obs_.end(), obs, obs + obs_dim_);
    action_.insert(action_.end(), action, action + action_dim_);
    next_obs_.insert(next_obs_.end(), next_obs, next_obs + obs_dim_);
    reward_.push_back(static_cast<Scalar>(reward));
    not_absorbing_.push_back(absorbing ? Scalar(0) : Scalar(1));
    ++size_;
    next_ = size_ % capacity_;
    return;
  }
  std::copy(obs, obs + obs_dim_, obs_.begin() + next_ * obs_dim_);
  std::copy(action, action + action_dim_, action_.begin() + next_ * action_dim_);
  std::copy(next_obs, next_obs + obs_dim_, next_obs_.begin() + next_ * obs_dim_);
  reward_[static_cast<std::size_t>(next_)] = static_cast<Scalar>(reward);
  not_absorbing_[static_cast<std::size_t>(next_)] = absorbing ? Scalar(0) : Scalar(1);
  next_ = (next_ + 1) % capacity_;
}

void ReplayBuffer::clear() {
  obs_.clear();
  action_.clear();
  reward_.clear();
  next_obs_.clear();
  not_absorbing_.clear();
  size_ = next_ = 0;
}

void ReplayBuffer::sample(util::Rng& rng, int n, nn::Matrix& obs, nn::Matrix& action, nn::Vector& reward,
                          nn::Matrix& next_obs, nn::Vector& not_absorbing) const {
  obs.resize(obs_dim_, n);
  action.resize(action_dim_, n);
  next_obs.resize(obs_dim_, n);
  reward.resize(n);
  not_absorbing.resize(n);
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<long>(rng.below(static_cast<std::uint64_t>(size_)));
    std::copy_n(obs_.begin() + i * obs_dim_, obs_dim_, obs.col(k).data());
    std::copy_n(action_.begin() + i * action_dim_, action_dim_, action.col(k).data());
    std::copy_n(next_obs_.begin() + i * obs_dim_, obs_dim_, next_obs.col(k).data());
    reward[k] = reward_[static_cast<std::size_t>(i)];
    not_absorbing[k] = not_absorbing_[static_cast<std::size_t>(i)];
  }
}

template <class Archive, class Self>
void ReplayBuffer::fields(Archive& a, Self& self) {
  a.field("size", self.size_);
  a.field("next", self.next_);
  a.field("obs", self.obs_);
  a.field("action", self.action_);
  a.field("reward", self.reward_);
  a.field("next_obs", self.next_obs_);
  a.field("not_absorbing", self.not_absorbing_);
  if constexpr (Archive::loading) self.check_loaded_sizes(a);
}

void ReplayBuffer::check_loaded_sizes(const util::StateReader& in) const {
  const auto n = static_cast<std::size_t>(size_);
  if (size_ < 0 || size_ > capacity_ || next_ < 0 || next_ >= std::max(capacity_, 1L) || obs_.size() != n * obs_dim_ ||
      next_obs_.size() != n * obs_dim_ || action_.size() != n * action_dim_ || reward_.size() != n ||
      not_absorbing_.size() != n)
    in.fail("the replay buffer's sizes are inconsistent with this job's", std::to_string(size_) + " transitions",
            "at most " + std::to_string(capacity_));
}

void ReplayBuffer::save(util::StateWriter& out) const { fields(out, *this); }
void ReplayBuffer::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
