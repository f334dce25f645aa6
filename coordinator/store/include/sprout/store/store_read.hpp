#pragma once
// The store's read API: the typed questions that the coordinator's other modules (status, search, report, the
// dashboard and the CLI) ask of a database, so that SQL stays in the store and a schema change touches one module.
// Each is one statement; none changes anything, so they run on a read-only Store too. Grouped by subject:
// store_read_jobs.hpp (one job, workers), store_read_tables.hpp (`sprout query`'s per-sweep tables) and
// store_read_curves.hpp (the report's loader, row by row).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprout/store/store.hpp"

namespace sprout::store {

// The sweep file text a sweep was stored with (sweeps.source); "" for an unknown sweep.
std::string sweep_source(Store& store, const std::string& sweep);

// The canonical spec text of a job (jobs.spec); "" for an unknown job.
std::string job_spec_text(Store& store, const std::string& job_id);

// Every sweep's name, by priority (highest first), then name.
std::vector<std::string> sweep_names(Store& store);

// A search's jobs at one rung: how many, and how many have finished (done or diverged).
struct RungCount {
  int rung = 0;
  std::int64_t jobs = 0;
  std::int64_t finished = 0;
};
// The rungs of a search sweep's jobs (those of its halving blocks), by rung; empty for a sweep that is no search.
std::vector<RungCount> rung_counts(Store& store, const std::string& sweep);

// The results stored after `since`: how many, and when the first and the last of them arrived (0 when none).
struct RecentResults {
  std::int64_t count = 0;
  UnixSeconds first = 0, last = 0;
};
RecentResults results_since(Store& store, UnixSeconds since);
// The same of one sweep's jobs' results (a job in two sweeps counts in both).
RecentResults sweep_results_since(Store& store, const std::string& sweep, UnixSeconds since);

// The active sweeps with a search's job below its last rung (keep_state): those a restarted broker decides on.
std::vector<std::string> active_search_sweeps(Store& store);

// The sweeps in which `job_id` is a search's job below its last rung (keep_state): its result may promote.
std::vector<std::string> search_sweeps_of(Store& store, const std::string& job_id);

// A sweep's own row; nullopt for an unknown sweep.
struct SweepInfo {
  std::string description;
  std::int64_t priority = 0;
  std::string state;  // active | cancelled
  UnixSeconds created = 0;
};
std::optional<SweepInfo> sweep_info(Store& store, const std::string& sweep);

// Whether the database has a sweep of that name.
bool has_sweep(Store& store, const std::string& sweep);

// How many rows the main tables hold (`sprout db info`).
struct RowCounts {
  std::int64_t sweeps = 0, jobs = 0, results = 0, curve_rows = 0, workers = 0;
};
RowCounts row_counts(Store& store);

// A configuration whose results come from more than one build (the mixed_builds view).
struct MixedBuild {
  std::string configuration;
  std::int64_t builds = 0;
  std::string build_ids;  // comma-separated
};
// Every such configuration, by configuration id.
std::vector<MixedBuild> mixed_builds(Store& store);

// A checkpoint kept for a search whose job is finished and whose sweeps have nothing left to run.
struct PrunableCheckpoint {
  std::string job_id;
  std::string path;
  std::int64_t bytes = 0;
};
std::vector<PrunableCheckpoint> prunable_checkpoints(Store& store);

// Per run of a sweep with a result (`sprout run`'s summary), by block, label, configuration (a search's rungs share
// a label) and seed: its undiscounted best and final test returns, transfers and wall time, and whether it fell at
// its end: its final test episode ended before its longest one did (an absorbing state; a time limit truncates
// every test episode at the same length).
struct RunOutcome {
  std::string configuration, block, label;
  std::uint64_t seed = 0;
  bool diverged = false, fell = false;
  double best_test_return = 0, final_test_return = 0, wall_time_s = 0;  // NULL: 0
  std::int64_t transfers = 0;
};
std::vector<RunOutcome> run_outcomes(Store& store, const std::string& sweep);

}  // namespace sprout::store
