#pragma once
// Reading the runs of configurations from a Sprout database for figures and rankings: one indexed SELECT over
// the curves of the selection (the sweep's jobs, or every job in a seed range), test returns averaged over the
// test episodes of each learning episode in C++.
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/report/aggregate.hpp"
#include "sprout/store/store.hpp"

namespace sprout::report {

// A configuration: the jobs that differ only in their seed.
struct Configuration {
  std::string id;             // the configuration id (the job id of its seed-0 job)
  std::string block, label;   // the first sweep membership of its jobs: grid block and assignment label
  nlohmann::json spec;        // the canonical job spec without its seed
  std::string env, algorithm, method;
  std::string plan;           // plan label ("[][ankles][knees]"), "" without DL
  std::size_t episodes = 0;   // learning episodes of each run (budget.learning_episodes)
  std::vector<Run> runs;      // by seed
};

struct Selection {
  std::vector<std::string> sweeps;  // only these sweeps' jobs (empty: every job of the database)
  std::int64_t min_seed = 0;
  std::int64_t max_seed = INT64_MAX;
  Returns returns = Returns::discounted;
  bool gaits = false;  // also read each test episode's length, distance and undiscounted return (Run::test_steps)
};

// What was read before, for a caller that loads the same selection again and again (a search's decisions, the
// dashboard's standings): configurations' descriptions (a configuration id is the hash of its spec, so they never
// change) and runs' curves. A stored result never changes either, so a run whose result is in the cache is not
// read again; runs are keyed by job id and the result's arrival time, so a retried job's new result is read anew.
// Holds the returns of one kind, with or without gaits (a load of another kind empties it). Not thread-safe.
class CurveCache {
 public:
  std::size_t size() const { return runs_.size(); }

 private:
  friend std::vector<Configuration> load_configurations(store::Store&, const Selection&, CurveCache*);
  Returns returns_ = Returns::discounted;
  bool gaits_ = false;
  std::unordered_map<std::string, Run> runs_;  // by job id
  std::unordered_map<std::string, Configuration> descriptions_;  // by configuration id, without runs
};

// The configurations of the selection, ordered by block, label and id; with `cache`, only the curves of runs
// not in it are read (and then added). Throws util::InputError for an unknown sweep (naming the database file)
// and store::StoreError on a SQLite failure.
std::vector<Configuration> load_configurations(store::Store& store, const Selection& selection,
                                               CurveCache* cache = nullptr);

// The value of a dotted key ("algorithm.params.tau") in a configuration's spec; null when absent.
nlohmann::json spec_value(const Configuration& c, const std::string& dotted_key);
// The same as text for labels and grouping: strings bare, development.plan as its plan label, others as JSON.
std::string spec_text(const Configuration& c, const std::string& dotted_key);

}  // namespace sprout::report
