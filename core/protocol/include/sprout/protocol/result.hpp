#pragma once
// The result of one job: its curves, transfers, status, actor parameters, wall time and build id.
// PROTOCOL.md documents the JSON form (result_json.hpp).
#include <optional>
#include <string>
#include <vector>

#include "sprout/protocol/job_spec.hpp"

namespace sprout::protocol {

// One learning episode (with exploration).
struct LearningEpisode {
  int episode = 0;                 // learning episode index from 0
  int steps = 0;                   // control steps played
  double return_ = 0.0;            // undiscounted: sum of step rewards (reset reward excluded)
  double discounted_return = 0.0;  // sum_k gamma^k r_k, k = 0 the reset state's reward
  int stage = 0;                   // number of transfers done before this episode

  bool operator==(const LearningEpisode&) const = default;
};

// One test episode (no noise), played after learning episode `episode`.
struct TestEpisode {
  int episode = 0;
  int index = 0;                   // which test episode after that learning episode
  int steps = 0;
  double return_ = 0.0;
  double discounted_return = 0.0;
  double distance = 0.0;           // m: the torso's forward travel over the episode (0 for envs without bodies)

  bool operator==(const TestEpisode&) const = default;
};

struct Transfer {
  int episode = 0;  // the learning episode that started with the new stage enabled
  int stage = 0;    // the stage enabled (1 for the first transfer)

  bool operator==(const Transfer&) const = default;
};

// The returns around one transfer (issue 10), undiscounted; a learning episode's test return is the mean over its
// test episodes. "before" is the last learning episode before the transfer, "after" the first with the new stage,
// the window that episode and the ones after it. Empty where the curve has no value. The store's view
// transfer_shocks (schema/003_transfer_shocks.sql) gives the same numbers.
struct TransferShock {
  int stage = 0;
  int episode = 0;
  std::optional<double> train_before, test_before, train_after, test_after, test_max_window, test_min_window;

  bool operator==(const TransferShock&) const = default;
};

enum class JobStatus { completed, diverged };

// A flat parameter vector of the actor with its layout, for eval and analysis.
struct ActorSnapshot {
  std::vector<double> parameters;         // weights and biases, in the network's flat layout
  std::vector<double> bn_running;         // BN running statistics: count, then means, then variances
  std::vector<double> state_mask;         // DL_s gates (1 enabled, 0 disabled)
  std::vector<double> action_mask;        // DL_a gates
  int episode = -1;                       // the learning episode after which it was taken

  bool operator==(const ActorSnapshot&) const = default;
};

struct JobResult {
  std::string job_id;
  std::string build_id;
  JobStatus status = JobStatus::completed;
  std::optional<int> diverged_episode;  // set when status == diverged
  std::string diverged_reason;
  std::vector<LearningEpisode> learning;
  std::vector<TestEpisode> tests;
  std::vector<Transfer> transfers;
  ActorSnapshot final_actor;
  ActorSnapshot best_actor;             // the acting actor of the test episode with the best discounted return
  double wall_time_s = 0.0;
  std::vector<int> resumed_from;        // the learning episodes done when the run continued from a checkpoint
  std::optional<JobSpec> spec;          // the job that ran (canonical), so eval needs no job file; optional in JSON

  bool operator==(const JobResult&) const = default;
};

inline constexpr int kShockWindow = 20;  // learning episodes, from the first one with the new stage

// Bounds on a result's strings (PROTOCOL.md 2.1): a longer one is rejected.
inline constexpr std::size_t kMaxBuildIdChars = 256;
inline constexpr std::size_t kMaxDivergedReasonChars = 4096;

// Checks a result against the spec of its job (PROTOCOL.md 2.1): one learning row per episode 0 .. N-1 in order
// (N the budget, or up to the divergence's episode), budget.test_episodes test rows after each with indexes
// 0 .. T-1 in order (fewer only at a divergence's episode), finite values except at a divergence, stages and
// transfers within the plan, actors of the size the spec's network has, and the string bounds above. Throws
// util::InputError naming the field (a JSON pointer into the result) and what was expected.
void check_result_against_spec(const JobResult& result, const JobSpec& spec);

// The shock of each transfer of a result, from its curves.
std::vector<TransferShock> transfer_shocks(const JobResult& result, int window = kShockWindow);

}  // namespace sprout::protocol
