#pragma once
// Batch normalisation without learnable scale, with the reference's statistics (REFERENCE.md 6.1, 19.15):
//   training forward: y = (x - mean_B) / sqrt(var_B + eps) with batch mean and biased batch variance; then
//     S <- 0.999 S + N, M <- 0.999 M + N mean_B, V <- 0.999 V + N (N/(N-1)) var_B   (N = batch size)
//   inference forward: y = (x - M/S) / sqrt(V/S + eps), and with S = 0 the mean and variance are 0.
// The statistics are never optimised (they are not network parameters).
#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::nn {

class BatchNorm {
 public:
  static constexpr Scalar kEpsilon = Scalar(1e-5);
  static constexpr Scalar kDecay = Scalar(0.999);

  explicit BatchNorm(int dim);

  int dim() const { return static_cast<int>(mean_sum_.size()); }
  // Batch statistics; updates the running sums; keeps what backward needs.
  void forward_train(const Matrix& x, Matrix& y);
  // Like forward_train, but the running sums are updated from `stats_x` (same shape) instead of x.
  void forward_train(const Matrix& x, Matrix& y, const Matrix& stats_x);
  // Updates the running sums from a batch as a training forward would, without normalising anything.
  void accumulate(const Matrix& x);
  // Running statistics; changes nothing.
  void forward_infer(const Matrix& x, Matrix& y) const;
  // dX of the last forward_train (dx is resized).
  void backward(const Matrix& dy, Matrix& dx) const;

  // Running sums S, M, V.
  Scalar count() const { return count_; }
  const Vector& mean_sum() const { return mean_sum_; }
  const Vector& var_sum() const { return var_sum_; }
  void set_running(Scalar count, const Vector& mean_sum, const Vector& var_sum);
  void reset_running();
  // The running sums, for checkpoints (the per-batch buffers are rebuilt by the next training forward).
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  // y = (x - mean_B) / sqrt(var_B + eps); keeps what backward needs.
  void normalize_batch(const Matrix& x, Matrix& y, Vector& mean, Vector& var);
  void add_to_running(const Vector& mean, const Vector& var, Scalar n);

  Scalar count_ = 0;
  Vector mean_sum_, var_sum_;
  Matrix normalized_;  // x-hat of the last training forward
  Vector inv_std_;     // 1/sqrt(var_B + eps) of the last training forward
};

}  // namespace sprout::nn
