#pragma once
// Central-difference gradient checks for the nn tests.
#include <functional>

#include "sprout/nn/types.hpp"
#include "sprout/util/rng.hpp"

namespace sprout::nn::testing {

// Tolerance of a central difference in this build's scalar type.
inline constexpr double kFdStep = sizeof(Scalar) == 8 ? 1e-6 : 1e-2;
inline constexpr double kFdTolerance = sizeof(Scalar) == 8 ? 1e-6 : 2e-2;

// Numeric gradient of loss() with respect to the entries of x (x is perturbed in place and restored).
template <class Vec>
Vector numeric_gradient(Vec& x, const std::function<double()>& loss) {
  Vector g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const Scalar saved = x.data()[i];
    x.data()[i] = saved + Scalar(kFdStep);
    const double up = loss();
    x.data()[i] = saved - Scalar(kFdStep);
    const double down = loss();
    x.data()[i] = saved;
    g[i] = static_cast<Scalar>((up - down) / (2 * kFdStep));
  }
  return g;
}

// Largest |a - b| / max(1, |a|, |b|).
inline double max_relative_error(const Vector& a, const Vector& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double scale = std::max({1.0, std::abs(double(a[i])), std::abs(double(b[i]))});
    worst = std::max(worst, std::abs(double(a[i]) - double(b[i])) / scale);
  }
  return worst;
}

// A rows x cols matrix of N(0, 1) draws.
inline Matrix random_matrix(util::Rng& rng, int rows, int cols) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<Scalar>(rng.normal());
  return m;
}

}  // namespace sprout::nn::testing
