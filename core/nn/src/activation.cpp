#include "sprout/nn/activation.hpp"

namespace sprout::nn {

void activate(Activation kind, Matrix& x) {
  switch (kind) {
    case Activation::leaky_relu: x = x.cwiseMax(kLeakySlope * x); break;
    case Activation::tanh: x = x.array().tanh().matrix(); break;
    case Activation::relu: x = x.cwiseMax(Scalar(0)); break;
    case Activation::linear: break;
  }
}

void activation_backward(Activation kind, const Matrix& y, Matrix& dy) {
  switch (kind) {
    case Activation::leaky_relu:
      dy = (y.array() > Scalar(0)).select(dy.array(), kLeakySlope * dy.array()).matrix();
      break;
    case Activation::tanh: dy.array() *= Scalar(1) - y.array().square(); break;
    case Activation::relu: dy = (y.array() > Scalar(0)).select(dy.array(), Scalar(0)).matrix(); break;
    case Activation::linear: break;
  }
}

}  // namespace sprout::nn
