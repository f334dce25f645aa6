#pragma once
// The developmental layer (paper IV, REFERENCE.md 7.1, deterministic mode): one parameter theta_i per input,
// clamped to [0, 1]; output y_i = x_i if theta_i >= 0.5 else 0; the backward pass applies the same 0/1 mask.
// theta is not learned (the paper's staged plans set it to 0 or 1). A gradual transfer (transfer.ramp_episodes)
// sets the gate itself, in [0, 1]: y_i = gate_i x_i, and the backward pass the same.
#include "sprout/nn/types.hpp"

namespace sprout::nn {

class DevelopmentalLayer {
 public:
  static constexpr Scalar kThreshold = Scalar(0.5);

  // All dims enabled (theta = 1).
  explicit DevelopmentalLayer(int dim);

  int dim() const { return static_cast<int>(theta_.size()); }
  const Vector& theta() const { return theta_; }
  // Sets theta (clamped to [0, 1]) and recomputes the gate.
  void set_theta(const Vector& theta);
  void enable(int i) { theta_[i] = 1; gate_[i] = 1; all_enabled_ = gate_.minCoeff() == Scalar(1); }
  // A gate between 0 and 1 per dim (a gradual transfer); theta becomes 1 where the gate is above 0.
  void set_gate(const Vector& gate);
  bool enabled(int i) const { return gate_[i] != Scalar(0); }
  bool all_enabled() const { return all_enabled_; }
  // The mask: 0/1, or in [0, 1] after set_gate.
  const Vector& gate() const { return gate_; }

  // y = x * gate per row, in place (nothing to do when all dims are enabled).
  void apply(Matrix& x) const;
  // dX = dY * gate, in place (the same mask).
  void backward(Matrix& dy) const { apply(dy); }

 private:
  Vector theta_, gate_;
  bool all_enabled_ = true;
};

}  // namespace sprout::nn
