#pragma once
// The store's read API (store_read.hpp) about one job and about the workers: what the dashboard's job page and
// `sprout query curve` show. Jobs are named by their hex id.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprout/store/store.hpp"

namespace sprout::store {

// The ids of the jobs that start with `prefix`, by id, at most `limit` (2 tells a unique prefix from an
// ambiguous one).
std::vector<std::string> job_ids_with_prefix(Store& store, const std::string& prefix, int limit = 2);

// A job's row with its seed and spec; nullopt for an unknown job.
struct JobDetail {
  std::string id, configuration;
  std::int64_t seed = 0;
  std::string state;  // jobs.state
  std::int64_t attempts = 0, priority = 0;
  std::string spec;  // canonical spec text
  std::optional<std::string> last_error_class, last_error, lease_owner;
  std::optional<UnixSeconds> lease_expiry;
};
std::optional<JobDetail> job_detail(Store& store, const std::string& job_id);

// A job's place in one sweep.
struct Membership {
  std::string sweep, block, label;
};
// The sweeps of a job, in their creation order.
std::vector<Membership> memberships_of(Store& store, const std::string& job_id);

// A job's result row; nullopt while it has none.
struct ResultRow {
  std::string build_id, status;  // status: completed | diverged
  std::optional<std::int64_t> diverged_episode;
  std::optional<std::string> diverged_reason;
  double wall_time_s = 0;
  std::optional<std::string> resumed_from;  // JSON array of episodes; nullopt: never interrupted
};
std::optional<ResultRow> result_of(Store& store, const std::string& job_id);

// One learning episode of a job's curve: its train row and the means over its test episodes (absent: NULL).
struct CurveEpisode {
  std::int64_t episode = 0;
  std::optional<std::int64_t> stage, steps;  // the highest of the episode's rows
  std::optional<double> train_return, train_discounted_return;  // the highest of the episode's rows
  std::optional<double> test_return, test_discounted_return, test_steps, test_distance;  // means
  std::int64_t tests = 0;  // test episodes with a return
};
// A job's curve by episode; empty for a job without a result (or an unknown one).
std::vector<CurveEpisode> curve_of(Store& store, const std::string& job_id);

// The learning episodes at which a job's transfers happened, by stage.
std::vector<std::int64_t> transfer_episodes(Store& store, const std::string& job_id);

// A stored worker.
struct WorkerRow {
  std::string id;
  std::string info;  // worker_info JSON text
  std::int64_t slots = 0;
  std::string state;
  UnixSeconds last_seen = 0;
};
// The workers, last seen first, at most `limit`.
std::vector<WorkerRow> workers_by_last_seen(Store& store, int limit);

}  // namespace sprout::store
