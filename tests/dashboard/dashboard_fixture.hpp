#pragma once
// A database for the dashboard's tests, written through the store: a sweep of two configurations (dummy env with 10
// and 40 steps per episode, so their curves are far apart) of three seeds each, their results, and one failed job.
// Names, labels and the failure message may carry markup: the store takes any text, so the dashboard must escape
// whatever it holds.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "fixtures/store_fixture.hpp"

namespace sprout::dashboard_test {

struct Names {
  std::string sweep = "figs";
  std::string block = "grid";
  std::string label = "steps";
  std::string description = "two configurations";
  std::string failure = "dummy agent: fail_at reached";
};

struct Made {
  std::vector<std::string> configurations;  // the two with results
  std::string failed_job;
  std::vector<std::string> jobs;
};

inline protocol::JobSpec dummy_spec(int steps, std::uint64_t seed, int episodes) {
  protocol::JobSpec spec = protocol::parse_job_spec(
      nlohmann::json{{"env", {{"name", "dummy"}, {"params", {{"steps", steps}}}}},
                     {"algorithm", {{"name", "dummy"}}},
                     {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}},
      "spec");
  spec.seed = seed;
  return spec;
}

// Writes the sweep into `store`: configurations of 10 and 40 steps with results (test return of episode e: base + e,
// base 0 and 100), and a third configuration's job that failed with `names.failure`.
inline Made make_sweep(store::Store& store, const Names& names = {}, int episodes = 20) {
  Made made;
  std::vector<store::NewJob> jobs;
  for (int steps : {10, 40}) {
    for (std::uint64_t seed = 0; seed < 3; ++seed)
      jobs.push_back(ingest::to_new_job(sweep::expanded_job(dummy_spec(steps, seed, episodes), {names.block, names.label + "=" + std::to_string(steps)})));
    made.configurations.push_back(jobs.back().configuration);
  }
  jobs.push_back(ingest::to_new_job(sweep::expanded_job(dummy_spec(7, 0, episodes), {names.block, names.label + "=7"})));
  (void)store.add_sweep(names.sweep, names.description, 0, "", jobs, 1000.0);
  for (std::size_t i = 0; i + 1 < jobs.size(); ++i) {
    const double base = i < 3 ? 0.0 : 100.0;
    (void)store.record_result(testing::make_result(jobs[i].id, episodes, 1, base), 1000.0 + i);
    made.jobs.push_back(jobs[i].id);
  }
  made.failed_job = jobs.back().id;
  const auto lease = store.lease_next("w1", "lease-1", 1100.0, 30.0);
  (void)store.record_failure({lease->job_id, "w1", "lease-1"}, "runtime_error", names.failure, 1, 1101.0);
  return made;
}

}  // namespace sprout::dashboard_test
