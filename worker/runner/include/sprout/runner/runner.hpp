#pragma once
// The runner: one job spec in, one result out, locally, with no network. This is where envs and agents meet.
#include <functional>
#include <memory>
#include <string>
#include <vector>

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
  double elapsed_s = 0.0;     // of the whole job, the runs before a resume included
  std::string checkpoint;      // the checkpoint written after this episode, or empty
};

struct RunOptions {
  std::function<void(const Progress&)> on_progress;  // may be empty
  // With a directory: after every checkpoint_every-th learning episode (when > 0), and after the first one that
  // ends checkpoint_every_s seconds or more after the last checkpoint (when > 0), its update and test episodes
  // done, the job's whole state replaces checkpoint_path(checkpoint_dir, job id), atomically. The budget's last
  // episode is followed by one only with checkpoint_at_end (to continue the run to a larger budget).
  std::string checkpoint_dir;
  int checkpoint_every = 0;
  double checkpoint_every_s = 0.0;
  bool checkpoint_at_end = false;
  // A checkpoint of this job (same spec and build), or of a shorter or longer job of its run (protocol::run_id) that
  // stopped within this budget, to continue from instead of starting: the result is the one of an uninterrupted
  // run, bit for bit, but for its wall time and its resumed_from.
  std::string resume_from;
  // Files that may hold a checkpoint of this job (a lease's, the worker's own): the run continues from the first
  // that loads. Those that do not (missing, of another job or build, damaged) are skipped and reported.
  std::vector<std::string> resume_candidates;
  std::function<void(const std::string& path, const std::string& why)> on_resume_skipped;  // may be empty
};

// Runs the job to its budget (or its divergence). Throws util::InputError for an invalid spec or a checkpoint that
// cannot be resumed and lets the agent's or env's exceptions through (a failed job); a divergence is a status in
// the result, not an error.
protocol::JobResult run_job(const protocol::JobSpec& spec, const RunOptions& options = {});

// Where run_job writes the checkpoints of job `job_id` in `dir`.
std::string checkpoint_path(const std::string& dir, const std::string& job_id);

// One episode's outcome.
struct EpisodeOutcome {
  int steps = 0;
  double return_ = 0.0;
  double discounted_return = 0.0;
  double distance = 0.0;  // m: the torso's forward travel from reset to the last step (Env::forward_position)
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
