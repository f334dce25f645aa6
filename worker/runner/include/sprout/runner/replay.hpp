#pragma once
// Replaying a saved actor: a job's env and agent rebuilt with an actor snapshot loaded, and the env seeds that
// run_job gave its test episodes, so that eval and pictures play what a result recorded. Not thread-safe (ODE
// envs: one thread at a time).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "sprout/agents/agent.hpp"
#include "sprout/envs/env.hpp"
#include "sprout/protocol/job_spec.hpp"
#include "sprout/protocol/result.hpp"

namespace sprout::runner {

// An env and an agent of one job, with a saved actor loaded. Play it with learning = false (no noise, no
// update), e.g. with play_episode.
struct Replay {
  std::unique_ptr<envs::Env> env;
  std::unique_ptr<agents::Agent> agent;
  double gamma = 0.99;  // job_gamma(spec)
};

// Builds the env and agent of `spec` and loads `actor` into the agent. Throws util::InputError naming
// `source_name` and the snapshot field when the snapshot does not fit the spec's actor (parameter count, batch
// norm statistics, mask lengths), or when the spec is invalid.
Replay make_replay(const protocol::JobSpec& spec, const protocol::ActorSnapshot& actor, const std::string& source_name);

// The env seed run_job passed to reset() for test episode `index` after learning episode `episode` (run_job
// draws from the job's env stream one seed per learning episode, then one per test episode). No throw.
std::uint64_t test_env_seed(const protocol::JobSpec& spec, int episode, int index);

// Which policy of a result to replay.
enum class Policy { best, final };

// The recorded test episode a result's snapshot was taken at: best -> the first test episode with the highest
// discounted return (the one run_job kept); final -> test episode 0 after the last learning episode. nullopt
// when the result has no such test episode (no tests, or a run that diverged before its last test).
std::optional<protocol::TestEpisode> recorded_test(const protocol::JobResult& result, Policy policy);

}  // namespace sprout::runner
