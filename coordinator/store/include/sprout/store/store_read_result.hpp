#pragma once
// The store's read API (store_read.hpp) for one job's whole result, as the worker wrote it: what `sprout env
// render --db` and the dashboard's gait strip hand to `sprout-worker env render --result`.
#include <optional>
#include <string>

#include "sprout/protocol/result.hpp"
#include "sprout/store/store.hpp"

namespace sprout::store {

// A job's stored result with its spec (jobs.spec), curves, transfers and actors; nullopt while it has none (or for
// an unknown job). An actor the database lacks stays empty (no parameters); has_best / has_final say which are
// there.
struct StoredResult {
  protocol::JobResult result;
  bool has_best = false, has_final = false;
};
std::optional<StoredResult> stored_result(Store& store, const std::string& job_id);

}  // namespace sprout::store
