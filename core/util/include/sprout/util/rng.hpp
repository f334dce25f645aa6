#pragma once
// A portable seeded generator with its own samplers: the same seed gives the same numbers on every
// compiler and standard library (std::*_distribution does not promise that). Not thread-safe: one per stream.
#include <cstdint>

#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::util {

// PCG-XSL-RR 128/64 (O'Neill): 128-bit LCG state, 64-bit output.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0);

  std::uint64_t next_u64();
  // Uniform in [0, 1) with 53 random bits.
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint64_t below(std::uint64_t n);
  // Standard normal N(0, 1) (Marsaglia polar method, one cached value).
  double normal();
  double normal(double mean, double std) { return mean + std * normal(); }
  // Exponential with rate 1.
  double exponential();
  // N(mean, std) truncated to [lo, hi] (lo < hi), exact: Robert's (1995) mixture of normal,
  // uniform and exponential rejection samplers, efficient even far in the tails.
  double truncated_normal(double mean, double std, double lo, double hi);

  // The whole state (the LCG, its increment and the cached normal), for checkpoints.
  void save(StateWriter& out) const;
  void load(StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  double standard_truncated(double a, double b);
  unsigned __int128 state_;
  unsigned __int128 increment_;
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
};

}  // namespace sprout::util
