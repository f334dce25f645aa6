#pragma once
// Sub-stream seeds: H(seed, stream name) and nothing else, so jobs with the same seed in different
// configurations share their initial weights and noise (paired comparisons).
#include <cstdint>
#include <string_view>

#include "sprout/util/rng.hpp"

namespace sprout::util {

// The stream names of one job's randomness.
namespace stream {
inline constexpr std::string_view kInitialWeights = "initial_weights";
inline constexpr std::string_view kExploration = "exploration";
inline constexpr std::string_view kMinibatch = "minibatch";
inline constexpr std::string_view kEnv = "env";
inline constexpr std::string_view kRamp = "ramp";  // a stochastic gradual transfer's per-step openings
}  // namespace stream

// A 64-bit seed for the named sub-stream of a job seed (FNV-1a of the name, mixed with splitmix64).
std::uint64_t stream_seed(std::uint64_t seed, std::string_view stream_name);

// A generator for the named sub-stream of a job seed.
inline Rng stream_rng(std::uint64_t seed, std::string_view stream_name) {
  return Rng(stream_seed(seed, stream_name), 0);
}

}  // namespace sprout::util
