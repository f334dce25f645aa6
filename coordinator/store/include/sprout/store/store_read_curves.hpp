#pragma once
// The store's read API (store_read.hpp) for the report's loader: the jobs of a selection, their curve rows and
// their transfer shocks, handed over row by row (a figure may read millions of curve rows: none is held here).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sprout/store/store.hpp"

namespace sprout::store {

// Which jobs: those of these sweeps (empty: every job of the database) with a seed in [min_seed, max_seed].
struct JobSelection {
  std::vector<std::string> sweeps;
  std::int64_t min_seed = 0, max_seed = 0;
};

// A selected job with its place (the first block and label of its sweeps) and its result, if any.
struct SelectedJob {
  std::int64_t key = 0;  // the job's row key: what for_each_curve_row takes
  std::string id, configuration;
  std::string_view spec;  // canonical spec text; valid only during the callback (most callers never read it)
  std::int64_t seed = 0;
  std::string state;  // jobs.state
  std::string block, label;
  std::string build_id;  // "" without a result
  std::optional<std::int64_t> diverged_episode;
  std::optional<UnixSeconds> received;  // when its result was stored
};
// Calls `row` for each selected job, in no particular order.
void for_each_selected_job(Store& store, const JobSelection& selection,
                           const std::function<void(const SelectedJob&)>& row);

// Which returns a curve row carries: the discounted ones or the undiscounted.
enum class CurveReturns { discounted, undiscounted };
// One curve row: a learning episode's train return and one of its test episodes (absent: NULL).
struct CurveRow {
  std::int64_t episode = 0;
  std::optional<double> train, test;
  // With gaits only: the test episode's steps, distance and undiscounted return.
  std::optional<double> test_steps, test_distance, test_undiscounted;
};
// Calls `row` for each curve row of the job (its key), in primary-key order (episode, test index).
void for_each_curve_row(Store& store, std::int64_t job_key, CurveReturns returns, bool gaits,
                        const std::function<void(const CurveRow&)>& row);

// A transfer of a selected job with the returns around it (the transfer_shocks view).
struct TransferShockRow {
  std::int64_t job_key = 0;
  std::int64_t stage = 0, episode = 0;
  std::optional<double> train_before, test_before, train_after, test_after, test_max_window, test_min_window;
};
// Calls `row` for each transfer of the selected jobs, in no particular order.
void for_each_transfer_shock(Store& store, const JobSelection& selection,
                             const std::function<void(const TransferShockRow&)>& row);

}  // namespace sprout::store
