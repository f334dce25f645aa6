#pragma once
// The store's read API (store_read.hpp) for the per-sweep tables of `sprout query` and the dashboard: progress,
// configurations, seeds and failures. Absent values (SQL NULL) are nullopt, so that a caller prints them as such.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprout/store/store.hpp"

namespace sprout::store {

// A sweep and its job counts per state (the sweep_progress view).
struct SweepProgressRow {
  std::string sweep, state;  // state: active | cancelled
  std::int64_t priority = 0;
  std::int64_t total = 0;
  Progress jobs;
  std::string created_utc;  // "YYYY-MM-DD HH:MM:SS"
};
// Every sweep (or only `sweep`), by creation time, then name.
std::vector<SweepProgressRow> sweep_progress_rows(Store& store, const std::optional<std::string>& sweep);

// A configuration of a sweep: its seeds per state, and over its seeds with a result the mean, min and max of
// the final (last tested episode) and best test returns, undiscounted (nullopt: no result yet).
struct ConfigurationSummary {
  std::string block, label;
  std::int64_t seeds = 0, done = 0, diverged = 0, remaining = 0, failed = 0, cancelled = 0;
  std::int64_t results = 0;
  std::optional<double> mean_final, min_final, max_final, mean_best, min_best, max_best;
  std::int64_t builds = 0;  // distinct builds of its results
  std::string configuration;
};
// The sweep's configurations, by block, label, then id.
std::vector<ConfigurationSummary> configuration_summaries(Store& store, const std::string& sweep);

// The configuration ids of the sweep that start with `prefix`, at most two (unique or ambiguous).
std::vector<std::string> sweep_configurations_with_prefix(Store& store, const std::string& sweep,
                                                          const std::string& prefix);

// A seed of a sweep with a result (the seed_returns view).
struct SeedReturn {
  std::string block, label;
  std::int64_t seed = 0;
  std::string status;  // completed | diverged
  std::optional<std::int64_t> final_episode;  // the last tested episode
  std::optional<double> final_test_return, best_test_return;
  std::optional<std::int64_t> best_episode;
  std::optional<double> final_test_discounted_return, best_test_discounted_return;
  std::int64_t episodes = 0, transfers = 0;
  double wall_time_s = 0;
  std::optional<std::string> resumed_from;  // JSON array of episodes
  std::string build_id, job_id, configuration;
};
// The sweep's seeds with a result (only those of `configuration` when given), by block, label, configuration, seed.
std::vector<SeedReturn> seed_returns(Store& store, const std::string& sweep,
                                     const std::optional<std::string>& configuration);

// A failed or diverged job (the failures view): error class "diverged" and its reason for a diverged one.
struct Failure {
  std::string block, label;  // in the sweep asked about ("" from all_failures)
  std::optional<std::string> sweeps;  // all_failures only: the job's sweeps, comma-separated
  std::int64_t seed = 0;
  std::string state;
  std::int64_t attempts = 0;
  std::optional<std::string> error_class;
  std::optional<std::int64_t> diverged_episode;
  std::optional<std::string> message;
  std::string job_id, configuration;
};
// The sweep's failures, by block, label, configuration, seed.
std::vector<Failure> sweep_failures(Store& store, const std::string& sweep);
// The sweep's last `limit` failures, the latest first.
std::vector<Failure> recent_failures(Store& store, const std::string& sweep, int limit);
// Every failure of the database, by configuration, seed.
std::vector<Failure> all_failures(Store& store);

}  // namespace sprout::store
