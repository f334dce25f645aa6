// Each layer three ways: a forward by hand, analytic against central-difference gradients, and its state.
#include <catch2/catch.hpp>

#include "gradient_check.hpp"
#include "sprout/nn/activation.hpp"
#include "sprout/nn/batch_norm.hpp"
#include "sprout/nn/dense.hpp"
#include "sprout/nn/developmental_layer.hpp"
#include "sprout/util/rng.hpp"

using namespace sprout::nn;
using namespace sprout::nn::testing;

namespace {
double weighted_sum(const Matrix& y, const Matrix& c) { return static_cast<double>(y.cwiseProduct(c).sum()); }
}  // namespace

TEST_CASE("dense forward by hand", "[nn]") {
  Dense layer(2, 2, 0);
  // W = [[1, 2], [3, 4]] column-major: 1, 3, 2, 4; b = (0.5, -1).
  Vector p(6);
  p << 1, 3, 2, 4, 0.5, -1;
  Matrix x(2, 1);
  x << 1, -2;
  Matrix y;
  layer.forward(p.data(), x, y);
  CHECK(y(0, 0) == Approx(1 * 1 + 2 * -2 + 0.5));
  CHECK(y(1, 0) == Approx(3 * 1 + 4 * -2 - 1));
}

TEST_CASE("dense gradients match central differences", "[nn]") {
  sprout::util::Rng rng(7);
  Dense layer(4, 3, 0);
  Vector p = random_matrix(rng, layer.size(), 1);
  Matrix x = random_matrix(rng, 4, 5), c = random_matrix(rng, 3, 5), y, dx;
  const auto loss = [&] { layer.forward(p.data(), x, y); return weighted_sum(y, c); };
  Vector g(layer.size());
  layer.param_grads(x, c, g.data());
  CHECK(max_relative_error(g, numeric_gradient(p, loss)) < kFdTolerance);
  layer.input_grad(p.data(), c, dx);
  Vector dx_flat = Eigen::Map<Vector>(dx.data(), dx.size());
  CHECK(max_relative_error(dx_flat, numeric_gradient(x, loss)) < kFdTolerance);
}

TEST_CASE("activations: values and derivatives", "[nn]") {
  sprout::util::Rng rng(3);
  Matrix leaky(1, 2);
  leaky << 2, -2;
  activate(Activation::leaky_relu, leaky);
  CHECK(leaky(0, 0) == Approx(2));
  CHECK(leaky(0, 1) == Approx(-0.02));
  for (auto kind : {Activation::leaky_relu, Activation::tanh, Activation::relu, Activation::linear}) {
    Matrix x = random_matrix(rng, 3, 4), c = random_matrix(rng, 3, 4);
    const auto loss = [&] { Matrix y = x; activate(kind, y); return weighted_sum(y, c); };
    Matrix y = x, dy = c;
    activate(kind, y);
    activation_backward(kind, y, dy);
    Vector analytic = Eigen::Map<Vector>(dy.data(), dy.size());
    CHECK(max_relative_error(analytic, numeric_gradient(x, loss)) < kFdTolerance);
  }
}

TEST_CASE("batch norm: training forward, running statistics and inference as the reference", "[nn]") {
  BatchNorm bn(1);
  Matrix x(1, 4), y;
  x << 1, 2, 3, 6;  // mean 3, biased variance (4 + 1 + 0 + 9) / 4 = 3.5
  bn.forward_train(x, y);
  CHECK(y(0, 0) == Approx((1 - 3) / std::sqrt(3.5 + 1e-5)));
  CHECK(bn.count() == Approx(4));
  CHECK(bn.mean_sum()[0] == Approx(4 * 3));
  CHECK(bn.var_sum()[0] == Approx(4 * (4.0 / 3.0) * 3.5));
  bn.forward_train(x, y);
  CHECK(bn.count() == Approx(0.999 * 4 + 4));
  Matrix probe(1, 1), out;
  probe << 5;
  bn.forward_infer(probe, out);
  const double mean = bn.mean_sum()[0] / bn.count(), var = bn.var_sum()[0] / bn.count();
  CHECK(out(0, 0) == Approx((5 - mean) / std::sqrt(var + 1e-5)));
  // Empty running count: mean 0 and variance 0, so x / sqrt(eps) (REFERENCE.md 19.15).
  BatchNorm empty(1);
  empty.forward_infer(probe, out);
  CHECK(out(0, 0) == Approx(5 / std::sqrt(1e-5)));
}

TEST_CASE("batch norm gradient matches central differences", "[nn]") {
  sprout::util::Rng rng(11);
  BatchNorm bn(3);
  Matrix x = random_matrix(rng, 3, 6), c = random_matrix(rng, 3, 6), y, dx;
  const auto loss = [&] { BatchNorm fresh(3); Matrix out; fresh.forward_train(x, out); return weighted_sum(out, c); };
  bn.forward_train(x, y);
  bn.backward(c, dx);
  Vector analytic = Eigen::Map<Vector>(dx.data(), dx.size());
  CHECK(max_relative_error(analytic, numeric_gradient(x, loss)) < 10 * kFdTolerance);
}

TEST_CASE("developmental layer gates forward and backward with theta >= 0.5", "[nn]") {
  DevelopmentalLayer dl(3);
  CHECK(dl.all_enabled());
  Vector theta(3);
  theta << 1, 0.49, 0.5;
  dl.set_theta(theta);
  CHECK_FALSE(dl.all_enabled());
  Matrix x(3, 2);
  x << 1, 2, 3, 4, 5, 6;
  dl.apply(x);
  CHECK(x(0, 1) == 2);
  CHECK(x(1, 0) == 0);
  CHECK(x(1, 1) == 0);
  CHECK(x(2, 0) == 5);
  Matrix dy = Matrix::Ones(3, 2);
  dl.backward(dy);
  CHECK(dy(1, 0) == 0);
  CHECK(dy(0, 0) == 1);
  // theta is clamped to [0, 1].
  theta << 2, -1, 0.7;
  dl.set_theta(theta);
  CHECK(dl.theta()[0] == 1);
  CHECK(dl.theta()[1] == 0);
}

TEST_CASE("dense and MLP parameter counts are 64-bit: 100000-wide layers do not overflow", "[nn]") {
  const Dense wide(100000, 100000, 5);
  CHECK(wide.size() == 10'000'100'000LL);
  CHECK(wide.weight_count() == 10'000'000'000LL);
}
