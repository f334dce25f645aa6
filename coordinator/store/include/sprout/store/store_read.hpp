#pragma once
// The store's read API: the typed questions that the coordinator's other modules (status, search, report, the
// dashboard and the CLI) ask of a database, so that SQL stays in the store and a schema change touches one module.
// Each is one statement; none changes anything, so they run on a read-only Store too.
#include <cstdint>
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

// The sweeps in which `job_id` is a search's job below its last rung (keep_state): its result may promote.
std::vector<std::string> search_sweeps_of(Store& store, const std::string& job_id);

}  // namespace sprout::store
