#include "sprout/agents/dummy_agent.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "sprout/util/seed.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::agents {

namespace {
constexpr std::string_view kSeedOffsetStream = "dummy_seed_offset";
constexpr std::string_view kEpisodeNoiseStream = "dummy_episode_noise";
}  // namespace

DummyAgent::DummyAgent(const protocol::JobSpec& spec, int obs_dim, int action_dim)
    : knobs_(spec.algorithm.dummy),
      seed_(spec.seed),
      seed_offset_(knobs_.seed_sd * util::stream_rng(spec.seed, kSeedOffsetStream).normal()),
      episode_noise_seed_(util::stream_seed(spec.seed, kEpisodeNoiseStream)),
      action_(static_cast<std::size_t>(action_dim), 0.0),
      actor_(nn::MlpShape{obs_dim, {}, action_dim, nn::Activation::linear, false}) {}

void DummyAgent::begin_episode(std::span<const double>, double, bool learning) {
  learning_ = learning;
  if (learning) {
    if (learning_episode_ == knobs_.fail_at)
      throw std::runtime_error("dummy agent: fail_at reached at learning episode " + std::to_string(learning_episode_));
    if (learning_episode_ == knobs_.diverge_at) diverged_ = "dummy agent: diverge_at reached";
    if (knobs_.sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(knobs_.sleep_ms));
  }
  if (knobs_.quality)
    set_quality_action();
  else
    set_sine_action();
}

// Actions shrink as "learning" goes on, so the reward -sum a^2 rises toward 0: a curve that improves.
void DummyAgent::set_sine_action() {
  const double scale = 1.0 / (1.0 + 0.1 * learning_episode_);
  for (std::size_t j = 0; j < action_.size(); ++j)
    action_[j] = scale * std::sin(static_cast<double>(seed_ % 1000) + static_cast<double>(j) + 1.0);
}

// The cost sum a^2 = 1 - min(L, C) / C spread evenly over the action dims (the header's level L).
void DummyAgent::set_quality_action() {
  const double n = learning_episode_;
  // One generator per episode (a PCG stream): the noise needs no state beyond n, so resumes see the same.
  const double noise = knobs_.episode_sd * util::Rng(episode_noise_seed_, static_cast<std::uint64_t>(n)).normal();
  const double level = *knobs_.quality * (1.0 - std::exp(-n / knobs_.tau)) + seed_offset_ + noise;
  constexpr double ceiling = protocol::DummyAgentSpec::kMaxQuality;
  const double cost = 1.0 - std::min(level, ceiling) / ceiling;
  std::fill(action_.begin(), action_.end(), std::sqrt(cost / static_cast<double>(action_.size())));
}

void DummyAgent::end_episode() {
  if (learning_) ++learning_episode_;
}

// The actions are recomputed at every begin_episode (the quality curve's from the seed and learning_episode_ alone)
// and the actor never changes.
template <class Archive, class Self>
void DummyAgent::fields(Archive& a, Self& self) {
  a.section("dummy_agent", [&] {
    a.field("learning_episode", self.learning_episode_);
    util::optional_field(a, "diverged", "diverged_reason", self.diverged_);
  });
}

void DummyAgent::save(util::StateWriter& out) const { fields(out, *this); }
void DummyAgent::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents
