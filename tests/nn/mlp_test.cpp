// The assembled actor and critics: gradients against central differences with DL gates on and off and BN in
// training mode, copies, soft updates and save/load.
#include <catch2/catch.hpp>

#include "gradient_check.hpp"
#include "sprout/nn/adam.hpp"
#include "sprout/nn/mlp.hpp"

using namespace sprout::nn;
using namespace sprout::nn::testing;

namespace {

void check_gradients(Mlp& net, sprout::util::Rng& rng, int batch) {
  Matrix x = random_matrix(rng, net.shape().input, batch), c = random_matrix(rng, net.shape().output, batch);
  const auto loss = [&] { return static_cast<double>(net.forward(x, Mode::train).cwiseProduct(c).sum()); };
  net.forward(x, Mode::train);
  net.backward(c, true, true);
  const Vector analytic_params = net.grads();
  const Matrix analytic_input = net.input_grad();
  CHECK(max_relative_error(analytic_params, numeric_gradient(net.params(), loss)) < 10 * kFdTolerance);
  Vector analytic_x = Eigen::Map<const Vector>(analytic_input.data(), analytic_input.size());
  CHECK(max_relative_error(analytic_x, numeric_gradient(x, loss)) < 10 * kFdTolerance);
}

Vector gates(std::initializer_list<Scalar> values) {
  Vector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (Scalar s : values) v[i++] = s;
  return v;
}
}  // namespace

TEST_CASE("actor gradients (DL_s -> BN -> hidden -> DL_a) match central differences", "[nn]") {
  sprout::util::Rng rng(5);
  for (auto act : {Activation::leaky_relu, Activation::tanh}) {
    Mlp actor(MlpShape{4, {6, 5}, 3, act, true});
    actor.init_normal(rng, 0.5);
    SECTION("gates open") { check_gradients(actor, rng, 7); }
    SECTION("gates closed on some state and action dims") {
      actor.input_dl().set_theta(gates({1, 0, 1, 0}));
      actor.output_dl().set_theta(gates({0, 1, 1}));
      check_gradients(actor, rng, 7);
    }
  }
}

TEST_CASE("Q and V critic gradients match central differences", "[nn]") {
  sprout::util::Rng rng(9);
  Mlp q(MlpShape{5, {6, 4}, 1, Activation::leaky_relu, false});
  q.init_normal(rng, 0.5);
  check_gradients(q, rng, 6);
  q.input_dl().set_theta(gates({1, 1, 0, 1, 0}));
  check_gradients(q, rng, 6);
}

TEST_CASE("a forward of the whole network computed by hand", "[nn]") {
  Mlp net(MlpShape{2, {2}, 1, Activation::leaky_relu, false});
  // fc0: W = [[1, -1], [2, 0.5]] (column-major 1, 2, -1, 0.5), b = (0, -3); fc1: W = [1, 2], b = 0.25.
  net.params() << 1, 2, -1, 0.5, 0, -3, 1, 2, 0.25;
  Matrix x(2, 1);
  x << 1, 2;
  // hidden: (1 - 2 + 0, 2 + 1 - 3) = (-1, 0) -> leaky (-0.01, 0); out = -0.01 + 0 + 0.25.
  CHECK(net.forward(x, Mode::infer)(0, 0) == Approx(0.24));
  net.input_dl().set_theta(gates({0, 1}));
  // x -> (0, 2): hidden (-2, 1 - 3 = -2) -> (-0.02, -0.02); out = -0.02 - 0.04 + 0.25.
  CHECK(net.forward(x, Mode::infer)(0, 0) == Approx(0.19));
}

TEST_CASE("save and load round trip gives the same function and state", "[nn]") {
  sprout::util::Rng rng(13);
  Mlp a(MlpShape{3, {4}, 2, Activation::leaky_relu, true});
  a.init_normal(rng, 0.3);
  Matrix batch = random_matrix(rng, 3, 8);
  a.forward(batch, Mode::train);  // fills BN statistics
  a.output_dl().set_theta(gates({1, 0}));
  Mlp b(a.shape());
  b.set_state(a.state());
  Matrix probe = random_matrix(rng, 3, 2);
  CHECK(a.forward(probe, Mode::infer) == b.forward(probe, Mode::infer));
  CHECK(b.batch_norm().count() == a.batch_norm().count());
  CHECK(b.output_dl().theta() == a.output_dl().theta());
  Mlp wrong(MlpShape{3, {5}, 2, Activation::leaky_relu, true});
  CHECK_THROWS(wrong.set_state(a.state()));
}

TEST_CASE("soft update blends weights and biases only, not BN statistics or theta", "[nn]") {
  sprout::util::Rng rng(17);
  Mlp learner(MlpShape{2, {3}, 1, Activation::leaky_relu, true}), target(learner.shape());
  learner.init_normal(rng, 1.0);
  target.init_normal(rng, 1.0);
  learner.forward(random_matrix(rng, 2, 4), Mode::train);
  learner.input_dl().set_theta(gates({0, 1}));
  const Vector before = target.params();
  target.soft_update_from(learner, Scalar(0.1));
  const Vector expected = Scalar(0.1) * learner.params() + Scalar(0.9) * before;
  CHECK(max_relative_error(target.params(), expected) < 1e-6);
  CHECK(target.batch_norm().count() == 0);
  CHECK(target.input_dl().all_enabled());
}

TEST_CASE("Adam steps equal hand-computed values (beta1 = 0, eps on the uncorrected sqrt(v))", "[nn]") {
  Adam adam(2, AdamConfig{0.1, 0.0, 0.999, 1e-8});
  Vector p(2), g(2);
  p << 1, -1;
  g << 0.5, -2;
  adam.step(p, g);
  // t = 1: m = g, v = 0.001 g^2, step = 0.1 * sqrt(1 - 0.999) * g / (sqrt(0.001) |g| + 1e-8).
  const double c1 = 0.1 * std::sqrt(1 - 0.999);
  CHECK(p[0] == Approx(1 - c1 * 0.5 / (std::sqrt(0.001 * 0.25) + 1e-8)).epsilon(1e-9));
  CHECK(p[1] == Approx(-1 + c1 * 2 / (std::sqrt(0.001 * 4) + 1e-8)).epsilon(1e-9));
  const double v0 = 0.001 * 0.25;
  g << 1, 0;
  const double p0 = p[0];
  adam.step(p, g);
  const double v = 0.999 * v0 + 0.001 * 1;
  const double c2 = 0.1 * std::sqrt(1 - 0.999 * 0.999);
  CHECK(p[0] == Approx(p0 - c2 * 1 / (std::sqrt(v) + 1e-8)).epsilon(1e-9));
  CHECK(adam.steps() == 2);
  // With beta1 = 0.9 the first moment and its correction enter.
  Adam momentum(1, AdamConfig{0.1, 0.9, 0.999, 1e-8});
  Vector q(1), h(1);
  q << 0;
  h << 2;
  momentum.step(q, h);
  const double m = 0.1 * 2, vv = 0.001 * 4;
  CHECK(q[0] == Approx(-0.1 * std::sqrt(0.001) / 0.1 * m / (std::sqrt(vv) + 1e-8)).epsilon(1e-9));
}
