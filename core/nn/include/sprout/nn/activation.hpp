#pragma once
// Element-wise activations. The derivative is computed from the output, which has the sign of the input
// for every kind here (leaky slope 0.01 > 0), as the reference's layers do.
#include "sprout/nn/types.hpp"

namespace sprout::nn {

enum class Activation { leaky_relu, tanh, relu, linear };

inline constexpr Scalar kLeakySlope = Scalar(0.01);

// y = f(x), in place.
void activate(Activation kind, Matrix& x);
// dx = dy * f'(x), computed from y = f(x), in place on dy.
void activation_backward(Activation kind, const Matrix& y, Matrix& dy);

}  // namespace sprout::nn
