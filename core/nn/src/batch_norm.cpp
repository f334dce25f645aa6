#include "sprout/nn/batch_norm.hpp"

#include <stdexcept>

#include "sprout/nn/state_io.hpp"

namespace sprout::nn {

BatchNorm::BatchNorm(int dim) : mean_sum_(Vector::Zero(dim)), var_sum_(Vector::Zero(dim)) {}

void BatchNorm::normalize_batch(const Matrix& x, Matrix& y, Vector& mean, Vector& var) {
  const auto n = static_cast<Scalar>(x.cols());
  mean = x.rowwise().sum() / n;
  y = x.colwise() - mean;
  var = y.array().square().rowwise().sum() / n;
  inv_std_ = (var.array() + kEpsilon).rsqrt();
  y.array().colwise() *= inv_std_.array();
  normalized_ = y;
}

void BatchNorm::forward_train(const Matrix& x, Matrix& y) {
  Vector mean, var;
  normalize_batch(x, y, mean, var);
  add_to_running(mean, var, static_cast<Scalar>(x.cols()));
}

void BatchNorm::forward_train(const Matrix& x, Matrix& y, const Matrix& stats_x) {
  Vector mean, var;
  normalize_batch(x, y, mean, var);
  accumulate(stats_x);
}

void BatchNorm::accumulate(const Matrix& x) {
  if (x.rows() != dim()) throw std::invalid_argument("BatchNorm::accumulate: wrong number of rows");
  if (x.cols() == 0) return;
  const auto n = static_cast<Scalar>(x.cols());
  const Vector mean = x.rowwise().sum() / n;
  const Vector var = (x.colwise() - mean).array().square().rowwise().sum() / n;
  add_to_running(mean, var, n);
}

void BatchNorm::add_to_running(const Vector& mean, const Vector& var, Scalar n) {
  const Scalar unbias = n > 1 ? n / (n - 1) : Scalar(1);
  count_ = kDecay * count_ + n;
  mean_sum_ = kDecay * mean_sum_ + n * mean;
  var_sum_ = kDecay * var_sum_ + (n * unbias) * var;
}

void BatchNorm::forward_infer(const Matrix& x, Matrix& y) const {
  if (count_ == Scalar(0)) {
    y = x / std::sqrt(kEpsilon);
    return;
  }
  const Scalar inv_count = Scalar(1) / count_;
  y = x.colwise() - mean_sum_ * inv_count;
  y.array().colwise() *= ((var_sum_ * inv_count).array() + kEpsilon).rsqrt();
}

void BatchNorm::backward(const Matrix& dy, Matrix& dx) const {
  const auto n = static_cast<Scalar>(dy.cols());
  const Vector mean_dy = dy.rowwise().sum() / n;
  const Vector mean_dy_xhat = dy.cwiseProduct(normalized_).rowwise().sum() / n;
  dx = dy.colwise() - mean_dy;
  dx.array() -= normalized_.array().colwise() * mean_dy_xhat.array();
  dx.array().colwise() *= inv_std_.array();
}

void BatchNorm::set_running(Scalar count, const Vector& mean_sum, const Vector& var_sum) {
  if (mean_sum.size() != mean_sum_.size() || var_sum.size() != var_sum_.size())
    throw std::invalid_argument("BatchNorm::set_running: size mismatch");
  count_ = count;
  mean_sum_ = mean_sum;
  var_sum_ = var_sum;
}

void BatchNorm::reset_running() {
  count_ = 0;
  mean_sum_.setZero();
  var_sum_.setZero();
}

template <class Archive, class Self>
void BatchNorm::fields(Archive& a, Self& self) {
  a.field("count", self.count_);  // an f64 whatever the build's scalar
  a.field("mean_sum", sized(self.mean_sum_));
  a.field("var_sum", sized(self.var_sum_));
}

void BatchNorm::save(util::StateWriter& out) const { fields(out, *this); }
void BatchNorm::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::nn
