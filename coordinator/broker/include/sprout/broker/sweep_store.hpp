#pragma once
// A sweep into the store as it is expanded: a million-job sweep never exists in memory whole.
#include <cstddef>
#include <string>
#include <vector>

#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::broker {

// The store row of an expanded job, under its first label.
store::NewJob to_new_job(const sweep::ExpandedJob& job);

struct StoredSweep {
  store::AddSweepReport report;
  sweep::Expansion counts;  // blocks, configurations, plans; `jobs` empty
  std::size_t jobs = 0;     // distinct jobs of the sweep
};

// Jobs per store call while streaming.
inline constexpr std::size_t kStoreChunkJobs = 4096;

// Expands `sweep` and adds it (with `source`, the sweep file's text, as sweeps.source) to `store` in one
// transaction, kStoreChunkJobs jobs at a time. Nothing is stored when the expansion fails (util::InputError).
StoredSweep store_sweep(store::Store& store, const sweep::SweepFile& sweep, const std::string& source, double now);

}  // namespace sprout::broker
