#pragma once
// The runner: one job spec in, one result out, locally, with no network. This is where envs and agents meet.
#include <functional>
#include <memory>

#include "sprout/agents/agent.hpp"
#include "sprout/envs/env.hpp"
#include "sprout/protocol/job_spec.hpp"
#include "sprout/protocol/result.hpp"

namespace sprout::runner {

// Reported after every learning episode and its test episodes.
struct Progress {
  int episode = 0;             // learning episodes done
  int total = 0;               // learning episodes of the budget
  int stage = 0;
  double train_return = 0.0;   // of the last learning episode (undiscounted)
  double test_return = 0.0;    // of the last test episode (undiscounted), NaN without tests
  double best_test_discounted = 0.0;
  double elapsed_s = 0.0;
};

struct RunOptions {
  std::function<void(const Progress&)> on_progress;  // may be empty
};

// Runs the job to its budget (or its divergence). Throws util::InputError for an invalid spec and lets the
// agent's or env's exceptions through (a failed job); a divergence is a status in the result, not an error.
protocol::JobResult run_job(const protocol::JobSpec& spec, const RunOptions& options = {});

// One episode's outcome.
struct EpisodeOutcome {
  int steps = 0;
  double return_ = 0.0;
  double discounted_return = 0.0;
  bool terminated = false;
  std::optional<std::string> diverged;
};

// Plays one episode of `agent` in `env` from reset(env_seed); `gamma` discounts the logged return (the reset
// state's reward is r_0).
EpisodeOutcome play_episode(envs::Env& env, agents::Agent& agent, std::uint64_t env_seed, bool learning, double gamma);

// The discount factor of the job's algorithm.
double job_gamma(const protocol::JobSpec& spec);

// Converts between the agent's network state and the result's actor snapshot.
protocol::ActorSnapshot to_snapshot(const nn::MlpState& state, int episode);
nn::MlpState from_snapshot(const protocol::ActorSnapshot& snapshot);

}  // namespace sprout::runner
