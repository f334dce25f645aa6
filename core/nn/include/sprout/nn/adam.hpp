#pragma once
// Adam with the reference's semantics (REFERENCE.md 6, 19.16): m <- b1 m + (1-b1) g, v <- b2 v + (1-b2) g^2,
//   theta <- theta - lr * sqrt(1 - b2^t) / (1 - b1^t) * m / (sqrt(v) + eps),   t = update count + 1.
// Defaults b1 = 0, b2 = 0.999, eps = 1e-8. The state is aligned with a network's flat parameter layout.
#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::nn {

struct AdamConfig {
  double learning_rate = 1e-3;
  double beta1 = 0.0;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

class Adam {
 public:
  Adam(Eigen::Index num_params, AdamConfig config);

  // One step on params with the gradient grad (same size).
  void step(Vector& params, const Vector& grad);
  // Forgets m, v and t.
  void reset();
  long steps() const { return t_; }
  const Vector& first_moment() const { return m_; }
  const Vector& second_moment() const { return v_; }
  const AdamConfig& config() const { return config_; }
  // m, v and t, for checkpoints (the config comes from the job).
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  AdamConfig config_;
  Vector m_, v_;
  long t_ = 0;
};

}  // namespace sprout::nn
