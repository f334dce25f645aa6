#include "sprout/util/rng.hpp"

#include <cassert>
#include <cmath>

#include "sprout/util/state_archive.hpp"

namespace sprout::util {
namespace {
constexpr unsigned __int128 kMultiplier =
    (static_cast<unsigned __int128>(2549297995355413924ULL) << 64) + 4865540595714422341ULL;
constexpr double kSqrt2Pi = 2.5066282746310002;
}  // namespace

Rng::Rng(std::uint64_t seed, std::uint64_t stream) : state_(0), increment_((static_cast<unsigned __int128>(stream) << 1) | 1u) {
  next_u64();
  state_ += seed;
  next_u64();
}

std::uint64_t Rng::next_u64() {
  state_ = state_ * kMultiplier + increment_;
  const auto hi = static_cast<std::uint64_t>(state_ >> 64);
  const auto lo = static_cast<std::uint64_t>(state_);
  const unsigned rot = static_cast<unsigned>(hi >> 58);
  const std::uint64_t x = hi ^ lo;
  return (x >> rot) | (x << ((64u - rot) & 63u));
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

std::uint64_t Rng::below(std::uint64_t n) {
  assert(n > 0);
  const std::uint64_t limit = (~std::uint64_t{0}) - ((~std::uint64_t{0}) % n);
  std::uint64_t x;
  do {
    x = next_u64();
  } while (x >= limit);
  return x % n;
}

double Rng::normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  cached_normal_ = v * f;
  has_cached_normal_ = true;
  return u * f;
}

double Rng::exponential() {
  double u;
  do {
    u = uniform();
  } while (u == 0.0);
  return -std::log(u);
}

// Standard normal truncated to [a, b].
double Rng::standard_truncated(double a, double b) {
  if (a < 0.0 && b > 0.0) {
    if (b - a >= kSqrt2Pi) {  // wide interval around 0: plain normal rejection
      for (;;) {
        const double z = normal();
        if (z >= a && z <= b) return z;
      }
    }
    for (;;) {  // narrow interval around 0: uniform proposal, accept with exp(-z^2/2)
      const double z = uniform(a, b);
      if (uniform() <= std::exp(-0.5 * z * z)) return z;
    }
  }
  if (b <= 0.0) return -standard_truncated(-b, -a);  // mirror the left tail onto the right
  // Right tail: a >= 0.
  const double alpha = 0.5 * (a + std::sqrt(a * a + 4.0));
  const double uniform_bound = 2.0 * std::sqrt(std::exp(1.0)) / (a + std::sqrt(a * a + 4.0)) *
                               std::exp(0.25 * (a * a - a * std::sqrt(a * a + 4.0)));
  if (b - a <= uniform_bound) {  // short interval: uniform proposal
    for (;;) {
      const double z = uniform(a, b);
      if (uniform() <= std::exp(0.5 * (a * a - z * z))) return z;
    }
  }
  for (;;) {  // exponential proposal shifted to a
    const double z = a + exponential() / alpha;
    if (z > b) continue;
    if (uniform() <= std::exp(-0.5 * (z - alpha) * (z - alpha))) return z;
  }
}

double Rng::truncated_normal(double mean, double std, double lo, double hi) {
  assert(lo < hi && std > 0.0);
  const double z = standard_truncated((lo - mean) / std, (hi - mean) / std);
  const double x = mean + std * z;
  return x < lo ? lo : (x > hi ? hi : x);
}

namespace {
std::uint64_t high(unsigned __int128 x) { return static_cast<std::uint64_t>(x >> 64); }
std::uint64_t low(unsigned __int128 x) { return static_cast<std::uint64_t>(x); }
unsigned __int128 join(std::uint64_t hi, std::uint64_t lo) { return (static_cast<unsigned __int128>(hi) << 64) | lo; }
}  // namespace

// The 128-bit words as 64-bit halves.
template <class Archive, class Self>
void Rng::fields(Archive& a, Self& self) {
  std::uint64_t state_hi = high(self.state_), state_lo = low(self.state_);
  std::uint64_t increment_hi = high(self.increment_), increment_lo = low(self.increment_);
  a.field("state_hi", state_hi);
  a.field("state_lo", state_lo);
  a.field("increment_hi", increment_hi);
  a.field("increment_lo", increment_lo);
  a.field("has_cached_normal", self.has_cached_normal_);
  a.field("cached_normal", self.cached_normal_);
  if constexpr (Archive::loading) {
    self.state_ = join(state_hi, state_lo);
    self.increment_ = join(increment_hi, increment_lo);
  }
}

void Rng::save(StateWriter& out) const { fields(out, *this); }
void Rng::load(StateReader& in) { fields(in, *this); }

}  // namespace sprout::util
