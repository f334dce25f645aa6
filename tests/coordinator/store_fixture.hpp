#pragma once
// Helpers of the store tests: temporary database files, jobs and results built in memory.
#include <atomic>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "sprout/protocol/result.hpp"
#include "sprout/store/store.hpp"
#include "../temp_dir.hpp"

namespace sprout::testing {

// A job of configuration `config` with `seed`; its id and spec are derived from both.
inline store::NewJob make_job(const std::string& config, std::uint64_t seed, const std::string& block = "grid") {
  store::NewJob j;
  j.id = config + "-s" + std::to_string(seed);
  j.configuration = config;
  j.spec = "{\"config\":\"" + config + "\",\"seed\":" + std::to_string(seed) + "}";
  j.env = "point_mass";
  j.algorithm = "ddpg";
  j.method = config.find("ewc") != std::string::npos ? "ewc" : "none";
  j.seed = seed;
  j.block = block;
  j.label = config;
  return j;
}

inline std::vector<store::NewJob> make_jobs(const std::string& config, std::uint64_t seeds, std::uint64_t first = 0) {
  std::vector<store::NewJob> jobs;
  for (std::uint64_t s = first; s < first + seeds; ++s) jobs.push_back(make_job(config, s));
  return jobs;
}

// A completed result of `episodes` learning episodes and `tests` test episodes after each. The test return of
// episode e is base + e; the train return base + e / 2.
inline protocol::JobResult make_result(const std::string& job_id, int episodes, int tests = 1, double base = 0.0) {
  protocol::JobResult r;
  r.job_id = job_id;
  r.build_id = "sprout test build";
  for (int e = 0; e < episodes; ++e) {
    r.learning.push_back({e, 50, base + e / 2.0, base + e / 4.0, e >= episodes / 2 ? 1 : 0});
    for (int k = 0; k < tests; ++k) r.tests.push_back({e, k, 50, base + e, base + e / 3.0});
  }
  if (episodes > 1) r.transfers.push_back({episodes / 2, 1});
  r.final_actor = {{0.5, -0.25, 1.0}, {1.0, 0.0, 1.0}, {1.0, 1.0}, {1.0}, episodes - 1};
  r.best_actor = {{0.125, 2.0}, {}, {1.0, 0.0}, {1.0}, episodes - 1};
  r.wall_time_s = 1.5;
  return r;
}

// COUNT(*) of a query on the store's connection.
inline std::int64_t count(store::Store& s, const std::string& sql) {
  store::Query q = s.database().query(sql);
  return q->step() ? q->column_int(0) : -1;
}

}  // namespace sprout::testing
