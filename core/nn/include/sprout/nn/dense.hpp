#pragma once
// Inner product (fully connected) layer. Its weights live in a flat parameter vector owned by the network:
// W (out x in, column-major) at `offset`, then the bias b (out) right after it.
//   forward:  Y = W X + b 1^T                (X: in x N, Y: out x N)
//   backward: dW = dY X^T, db = dY 1, dX = W^T dY
// Offsets and sizes are 64-bit: in * out overflows an int within the job spec's bounds (100000-wide layers).
#include "sprout/nn/types.hpp"

namespace sprout::nn {

class Dense {
 public:
  Dense(int in, int out, Eigen::Index offset) : in_(in), out_(out), offset_(offset) {}

  int in() const { return in_; }
  int out() const { return out_; }
  Eigen::Index offset() const { return offset_; }
  // Number of parameters: in*out weights then out biases.
  Eigen::Index weight_count() const { return Eigen::Index{in_} * out_; }
  Eigen::Index size() const { return weight_count() + out_; }

  ConstMatrixMap weights(const Scalar* params) const { return {params + offset_, out_, in_}; }
  ConstVectorMap bias(const Scalar* params) const { return {params + offset_ + weight_count(), out_}; }

  // Y = W X + b (Y is resized).
  void forward(const Scalar* params, const Matrix& x, Matrix& y) const;
  // Writes dW and db into grads (same layout as params): overwrites, does not accumulate.
  void param_grads(const Matrix& x, const Matrix& dy, Scalar* grads) const;
  // dX = W^T dY (dx is resized).
  void input_grad(const Scalar* params, const Matrix& dy, Matrix& dx) const;

 private:
  int in_, out_;
  Eigen::Index offset_;
};

}  // namespace sprout::nn
