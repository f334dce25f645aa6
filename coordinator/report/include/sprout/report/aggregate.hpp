#pragma once
// Aggregation of the runs of one configuration into the paper's figure statistics (DEFAULTS.md "Runs, seeds and
// curves"): per run a score series (by default the running maximum of the discounted test return, "best
// registered performance"), then per learning episode the median, first and third quartile (type 7), mean, min,
// max and count over the runs; and per transfer the mean and quartiles of its episode over the runs that
// reached it. Pure computation: no database, no I/O.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sprout/protocol/result.hpp"
#include "sprout/sweep/scoring.hpp"

namespace sprout::report {

// What is plotted per run and episode (best, test, train: sweep/scoring.hpp, the one source of the names).
using Metric = sweep::Metric;
using sweep::metric_name;
// Which return: discounted (Σ γ^k r_k, as the paper plots) or undiscounted.
enum class Returns { discounted, undiscounted };

// Where a run stands. Only completed and diverged runs have curves; the others are counted, never plotted.
enum class RunState { completed, diverged, running, pending, failed, cancelled };

// One run (job) of a configuration. Curves are indexed by learning episode; NaN where the episode has no value
// (a diverged run's missing tail, or no test episode).
struct Run {
  std::string job_id;
  std::int64_t seed = 0;
  RunState state = RunState::pending;
  std::string build_id;                    // of its result ("" without one)
  std::optional<std::int64_t> diverged_episode;
  std::vector<double> train;               // learning episode's return
  std::vector<double> test;                // mean over the test episodes after that learning episode
  // Read only with Selection::gaits (empty otherwise): per learning episode, the mean over its test episodes of
  // the length in steps, the forward distance in metres (NaN for rows stored before schema 8) and the
  // undiscounted return, whatever Selection::returns says.
  std::vector<double> test_steps, test_distance, test_undiscounted;
  std::vector<std::int64_t> transfers;     // transfers[k-1]: the first learning episode of stage k
  std::vector<protocol::TransferShock> shocks;  // shocks[k-1]: the returns around transfer k (undiscounted)
  double received = 0;                     // when its result was stored (0 without one)
};

// The per-episode statistics over runs, for episodes 0 .. size-1.
struct Band {
  std::vector<double> median, q1, q3, mean, min, max;  // NaN where n == 0
  std::vector<int> n;                                  // runs with a value at that episode
  std::size_t size() const { return n.size(); }
};

// The episode of transfer k over the runs that reached it.
struct TransferMoment {
  int transfer = 1;  // k: the transfer into stage k
  int reached = 0;   // runs that reached it
  double mean = 0, q1 = 0, median = 0, q3 = 0;
};

// How the runs of a configuration were used.
struct RunCounts {
  int used = 0;       // plotted: completed + diverged
  int completed = 0;
  int diverged = 0;   // plotted and flagged (a diverged run keeps its running maximum to the end)
  int running = 0;    // left out: still running
  int pending = 0;    // left out: not started
  int failed = 0;     // left out: no result
  int cancelled = 0;  // left out: no result
};

struct Aggregate {
  Band band;
  std::vector<TransferMoment> transfers;
  RunCounts runs;
  std::set<std::string> builds;  // the build ids of the results used (more than one: mixed builds)
};

// The type-7 quantile (linear interpolation between order statistics) of sorted, non-empty values, p in [0, 1].
double quantile7(const std::vector<double>& sorted, double p);

// The run's series under `metric` over `episodes` learning episodes (a shorter curve is padded with NaN, a
// longer one cut). For `best`, the running maximum over the episodes with a value; a diverged run carries its
// maximum to the last episode. For `test` and `train` a diverged run has no value after its curve ends.
std::vector<double> series(const Run& run, Metric metric, std::size_t episodes);

// Aggregates the completed and diverged runs over `episodes` learning episodes (the configuration's budget);
// the other runs are only counted.
Aggregate aggregate(const std::vector<Run>& runs, Metric metric, std::size_t episodes);

// Rankings of one aggregated curve, as the authors compared configurations.
struct Ranking {
  double max_median = 0;          // the maximum of the median curve (NaN when empty)
  std::int64_t max_episode = -1;  // its first episode
  double final_median = 0;        // the median curve's mean over the last 10 % of episodes (at least one)
  double area = 0;                // the area under the median curve: its sum over episodes with a value
};
Ranking rank(const Band& band);

// What transfer k did to the runs that reached it (issue 10), from their undiscounted test returns. A run "had a
// gait" when its test return before the transfer was at least `gait_return`; it "kept" it when the test return
// came back to at least half of that within the shock window (protocol::kShockWindow episodes).
struct ShockSummary {
  int transfer = 1;
  int reached = 0;                // runs that reached it (with a test return before and after it)
  double median_before = 0, median_after = 0;
  double median_drop = 0;         // the median over runs of (test before - test after)
  int gaits_before = 0, gaits_kept = 0;
  // The same from the physics (claims.hpp's GaitRule), for runs read with their gait columns: a gait in the test
  // episode before the transfer, and one again within the shock window. -1 when not measured.
  int walking_before = -1, walking_kept = -1;
};
inline constexpr double kGaitReturn = 300;  // Half-Cheetah: an undiscounted test return of a running gait
struct GaitRule;
std::vector<ShockSummary> summarize_shocks(const std::vector<Run>& runs, double gait_return = kGaitReturn,
                                           const GaitRule* rule = nullptr);

const char* run_state_name(RunState s);

}  // namespace sprout::report
