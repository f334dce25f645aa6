#include "sprout/nn/dense.hpp"

namespace sprout::nn {

void Dense::forward(const Scalar* params, const Matrix& x, Matrix& y) const {
  y.resize(out_, x.cols());
  y.noalias() = weights(params) * x;
  y.colwise() += bias(params);
}

void Dense::param_grads(const Matrix& x, const Matrix& dy, Scalar* grads) const {
  MatrixMap dw(grads + offset_, out_, in_);
  VectorMap db(grads + offset_ + weight_count(), out_);
  dw.noalias() = dy * x.transpose();
  db.noalias() = dy.rowwise().sum();
}

void Dense::input_grad(const Scalar* params, const Matrix& dy, Matrix& dx) const {
  dx.resize(in_, dy.cols());
  dx.noalias() = weights(params).transpose() * dy;
}

}  // namespace sprout::nn
