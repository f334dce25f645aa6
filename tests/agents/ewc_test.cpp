// EWC: the penalty gradient, the Fisher estimate and its normalisation, theta_source selection.
#include <catch2/catch.hpp>

#include "../nn/gradient_check.hpp"
#include "sprout/agents/ewc.hpp"

using namespace sprout::agents;
using namespace sprout::nn;

namespace {
Vector vec(std::initializer_list<Scalar> values) {
  Vector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (Scalar s : values) v[i++] = s;
  return v;
}
}  // namespace

TEST_CASE("the EWC penalty gradient is the gradient of (beta/2) eta^(t-t0) sum F (theta - theta_source)^2", "[agents]") {
  Ewc ewc(3, EwcConfig{2.0, 0.9, 0.5});
  ewc.accumulate_fisher(vec({1, 2, 0}), 4);
  ewc.accumulate_fisher(vec({3, 0, 0}), 2);
  Vector actor = vec({0.1, 0.2, 0.3});
  ewc.offer_source(5.0, vec({1, 1, 1}));
  REQUIRE(ewc.transfer(actor));
  ewc.end_learning_episode();
  ewc.end_learning_episode();  // multiplier 0.81
  CHECK(ewc.multiplier() == Approx(0.81));
  Vector theta = vec({0.5, -0.25, 2.0});
  Vector grad = Vector::Zero(3);
  ewc.add_penalty(grad, theta);
  const auto penalty = [&] {
    return 0.5 * 2.0 * 0.81 * (ewc.fisher().array() * (theta - ewc.source()).array().square()).sum();
  };
  const Vector numeric = testing::numeric_gradient(theta, penalty);
  CHECK(testing::max_relative_error(grad, numeric) < testing::kFdTolerance);
}

TEST_CASE("Fisher: decaying average of N g^2 over N, normalised by its maximum at the transfer", "[agents]") {
  Ewc ewc(2, EwcConfig{1.0, -1.0, 0.5});
  ewc.accumulate_fisher(vec({1, 2}), 4);  // sum = (4, 16), n = 4
  ewc.accumulate_fisher(vec({3, 1}), 2);  // sum = 0.5 (4, 16) + 2 (9, 1) = (20, 10), n = 0.5*4 + 2 = 4
  CHECK(ewc.fisher_sum()[0] == Approx(20));
  Vector actor = vec({0, 0});
  ewc.transfer(actor);
  CHECK(ewc.fisher()[0] == Approx(1.0));  // (5, 2.5) / 5
  CHECK(ewc.fisher()[1] == Approx(0.5));
  CHECK(ewc.fisher_sum().isZero());       // a new estimate starts
  ewc.end_learning_episode();
  CHECK(ewc.multiplier() == 1.0);         // eta < 0: no decay
}

TEST_CASE("theta_source is the best offered episode, ties keep the earlier, and resets at a transfer", "[agents]") {
  Ewc ewc(1, EwcConfig{});
  ewc.offer_source(1.0, vec({10}));
  ewc.offer_source(3.0, vec({30}));
  ewc.offer_source(3.0, vec({31}));  // tie: the earlier stays
  ewc.offer_source(2.0, vec({20}));
  Vector actor = vec({0});
  CHECK_FALSE(ewc.active());
  ewc.transfer(actor);
  CHECK(actor[0] == 30);             // written into the actor
  CHECK(ewc.active());
  ewc.offer_source(-5.0, vec({7}));  // the best restarts: a low score now wins
  ewc.transfer(actor);
  CHECK(actor[0] == 7);
}
