#pragma once
// The `dummy` agent: no learning, instant, for the sweep system's tests and benchmarks. Its actions are a
// deterministic function of the seed and the episode, so curves differ between seeds. Knobs: sleep_ms per
// learning episode, fail_at (throws std::runtime_error at that learning episode), diverge_at (reports
// divergence at that learning episode).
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
  protocol::DummyAgentSpec knobs_;
  std::uint64_t seed_;
  int learning_episode_ = 0;
  bool learning_ = false;
  std::vector<double> action_;
  nn::Mlp actor_;
  std::optional<std::string> diverged_;
};

}  // namespace sprout::agents
