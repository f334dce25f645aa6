#pragma once
// DDPG's FIFO experience replay: transitions (s, a, r, s', absorbing), uniform sampling with replacement.
// Storage grows as transitions arrive, up to the capacity; then the oldest is overwritten.
#include <vector>

#include "sprout/nn/types.hpp"
#include "sprout/util/rng.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::agents {

class ReplayBuffer {
 public:
  ReplayBuffer(int obs_dim, int action_dim, long capacity);

  void add(const nn::Scalar* obs, const nn::Scalar* action, double reward, const nn::Scalar* next_obs, bool absorbing);
  long size() const { return size_; }
  void clear();
  // The transitions and the write position, for checkpoints (obs_dim * capacity values for obs alone at capacity).
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);
  // Fills a batch of n transitions drawn uniformly with replacement (matrices are resized; one per column).
  void sample(util::Rng& rng, int n, nn::Matrix& obs, nn::Matrix& action, nn::Vector& reward, nn::Matrix& next_obs,
              nn::Vector& not_absorbing) const;

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  void check_loaded_sizes(const util::StateReader& in) const;
  int obs_dim_, action_dim_;
  long capacity_, size_ = 0, next_ = 0;
  std::vector<nn::Scalar> obs_, action_, reward_, next_obs_, not_absorbing_;
};

}  // namespace sprout::agents
