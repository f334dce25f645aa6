// The portable generator and its samplers (rng.hpp, seed.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "sprout/util/rng.hpp"
#include "sprout/util/seed.hpp"

using sprout::util::Rng;

namespace {

constexpr int kSamples = 100000;

// The mean of N(mu, sigma) truncated to [lo, hi]: mu + sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
double truncated_mean(double mu, double sigma, double lo, double hi) {
  const double a = (lo - mu) / sigma, b = (hi - mu) / sigma;
  const auto phi = [](double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); };
  // Phi(b) - Phi(a) through erfc, which keeps its precision in the tails.
  const double mass = a >= 0.0 ? 0.5 * (std::erfc(a / std::sqrt(2.0)) - std::erfc(b / std::sqrt(2.0)))
                               : 0.5 * (std::erfc(-b / std::sqrt(2.0)) - std::erfc(-a / std::sqrt(2.0)));
  return mu + sigma * (phi(a) - phi(b)) / mass;
}

struct Moments {
  double mean = 0.0;
  double variance = 0.0;
};

template <class F>
Moments moments(F&& draw) {
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double x = draw();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kSamples;
  return {mean, sum2 / kSamples - mean * mean};
}

}  // namespace

TEST_CASE("Rng is deterministic and its first value for a seed is pinned", "[util]") {
  // Pinned: a change here changes every initial weight and every noise sample of every job.
  CHECK(Rng(42).next_u64() == 4540806433264105130ULL);
  CHECK(Rng(0).next_u64() == 15347903478529588745ULL);
  Rng a(7), b(7), c(8);
  bool all_equal = true, any_differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next_u64();
    all_equal = all_equal && x == b.next_u64();
    any_differs = any_differs || x != c.next_u64();
  }
  CHECK(all_equal);
  CHECK(any_differs);
  CHECK(Rng(7, 1).next_u64() != Rng(7, 2).next_u64());  // streams differ
}

TEST_CASE("uniform lies in 0 to 1 with mean 1/2 and variance 1/12", "[util]") {
  Rng rng(1);
  double lo = 1.0, hi = 0.0;
  const Moments m = moments([&] {
    const double u = rng.uniform();
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    return u;
  });
  CHECK(lo >= 0.0);
  CHECK(hi < 1.0);
  CHECK(m.mean == Approx(0.5).margin(0.01));
  CHECK(m.variance == Approx(1.0 / 12.0).margin(0.005));
  for (int i = 0; i < 1000; ++i) {
    const auto k = rng.below(3);
    REQUIRE(k < 3);
  }
}

TEST_CASE("normal has mean 0 and variance 1", "[util]") {
  Rng rng(2);
  const Moments m = moments([&] { return rng.normal(); });
  CHECK(m.mean == Approx(0.0).margin(0.02));
  CHECK(m.variance == Approx(1.0).margin(0.03));
  const Moments shifted = moments([&] { return rng.normal(3.0, 0.5); });
  CHECK(shifted.mean == Approx(3.0).margin(0.01));
  CHECK(shifted.variance == Approx(0.25).margin(0.01));
}

TEST_CASE("truncated_normal stays in bounds and matches the truncated-normal mean", "[util]") {
  struct Case {
    double mu, sigma, lo, hi, margin;
  };
  const Case cases[] = {
      {0.0, 1.0, -1.0, 2.0, 0.01},      // centre, wide: normal rejection
      {0.3, 0.5, -1.0, 1.0, 0.01},      // NFAC's exploration: mean inside [-1, 1]
      {0.0, 1.0, -0.5, 0.5, 0.01},      // centre, narrow: uniform proposal
      {0.0, 1.0, 5.0, 7.0, 0.005},      // far right tail: the mean 5 sigma below the interval
      {1.0, 2.0, 11.0, 15.0, 0.01},     // the same, shifted and scaled
      {0.0, 1.0, -7.0, -5.0, 0.005},    // far left tail (mirrored)
      {0.0, 1.0, 5.0, 5.05, 0.001},     // short tail interval: uniform proposal in the tail
      {2.0, 0.1, -1.0, 1.0, 0.002},     // exploration mean clamped outside [-1, 1]
  };
  Rng rng(3);
  for (const auto& c : cases) {
    INFO("N(" << c.mu << ", " << c.sigma << ") on [" << c.lo << ", " << c.hi << "]");
    bool inside = true;
    const Moments m = moments([&] {
      const double x = rng.truncated_normal(c.mu, c.sigma, c.lo, c.hi);
      inside = inside && x >= c.lo && x <= c.hi;
      return x;
    });
    CHECK(inside);
    CHECK(m.mean == Approx(truncated_mean(c.mu, c.sigma, c.lo, c.hi)).margin(c.margin));
  }
}

TEST_CASE("stream_seed depends on the seed and the stream name only", "[util]") {
  using sprout::util::stream_seed;
  namespace stream = sprout::util::stream;
  CHECK(stream_seed(5, stream::kEnv) == stream_seed(5, std::string("env")));
  CHECK(stream_seed(5, stream::kEnv) != stream_seed(5, stream::kExploration));
  CHECK(stream_seed(5, stream::kInitialWeights) != stream_seed(5, stream::kMinibatch));
  CHECK(stream_seed(5, stream::kEnv) != stream_seed(6, stream::kEnv));
  CHECK(stream_seed(0, "env") == 10180905345249495515ULL);  // pinned
  CHECK(sprout::util::stream_rng(5, stream::kEnv).next_u64() == Rng(stream_seed(5, stream::kEnv), 0).next_u64());
}
