#pragma once
// The `dummy` agent: no learning, instant, for the sweep system's tests and benchmarks. Its actions are a
// deterministic function of the seed and the episode, so curves differ between seeds. Knobs: sleep_ms per
// learning episode, fail_at (throws std::runtime_error at that learning episode), diverge_at (reports
// divergence at that learning episode).
// A known true quality (late fields quality, tau, seed_sd, episode_sd): after n learning episodes the agent aims
// at the level L(n) = quality (1 - exp(-n / tau)) + offset + noise(n), the offset ~ N(0, seed_sd) drawn from the
// job seed and noise(n) ~ N(0, episode_sd) from the seed and n; it plays the constant action whose per-step
// reward under a -sum a^2 reward (the dummy env's) is min(L, 1000) / 1000 - 1, so an episode's return is
// steps (L / 1000 - 1): increasing affine in L, and never above 0. The test episodes after learning episode t
// thus see L(t + 1). Both are functions of the seed and n alone, so a checkpoint needs no more than n.
#include "sprout/agents/agent.hpp"
#include "sprout/protocol/job_spec.hpp"

namespace sprout::agents {

class DummyAgent final : public Agent {
 public:
  DummyAgent(const protocol::JobSpec& spec, int obs_dim, int action_dim);

  void begin_episode(std::span<const double> obs, double reset_reward, bool learning) override;
  std::span<const double> act() override { return action_; }
  void observe(double, std::span<const double>, bool) override {}
  void end_episode() override;
  int stage() const override { return 0; }
  std::optional<std::string> diverged() const override { return diverged_; }
  nn::MlpState actor_state() const override { return actor_.state(); }
  void load_actor(const nn::MlpState& state) override { actor_.set_state(state); }
  void save(util::StateWriter& out) const override;
  void load(util::StateReader& in) override;

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  void set_quality_action();
  void set_sine_action();

  protocol::DummyAgentSpec knobs_;
  std::uint64_t seed_;
  double seed_offset_ = 0.0;              // of the quality curve
  std::uint64_t episode_noise_seed_ = 0;  // of the quality curve
  int learning_episode_ = 0;
  bool learning_ = false;
  std::vector<double> action_;
  nn::Mlp actor_;
  std::optional<std::string> diverged_;
};

}  // namespace sprout::agents
