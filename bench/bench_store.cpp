// bench_store: the store's curve ingest and restart costs on a real WAL file in the temp directory.
//   curve_rows_per_s  curve rows from in-memory JobResult objects (2,000 episodes, 1 test each) to committed rows
//                     through Store::record_result (one transaction per result: results, curves, transfers,
//                     actors, job state)
//   raw_rows_per_s    the bound: plain batched inserts of the same rows into the same curves table, one
//                     prepared statement, one transaction per 2,000 rows
//   restart_open_s    Store::open (version check, no migration) + grace_all_leases on 100,000 jobs
// Prints one JSON object. Usage: bench_store [results (default 40)]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "sprout/store/store.hpp"
#include "sprout/util/build_info.hpp"

using namespace sprout;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kEpisodes = 2000;
constexpr int kRestartJobs = 100000;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

store::NewJob job(const std::string& prefix, int i) {
  store::NewJob j;
  j.id = prefix + std::to_string(i);
  j.configuration = prefix + std::to_string(i % 20);
  j.spec = "{\"bench\":" + std::to_string(i) + "}";
  j.env = "half_cheetah";
  j.algorithm = "ddpg";
  j.method = "ewc";
  j.seed = static_cast<std::uint64_t>(i / 20);
  j.block = "grid";
  j.label = j.configuration;
  return j;
}

protocol::JobResult result(const std::string& id, int salt) {
  protocol::JobResult r;
  r.job_id = id;
  r.build_id = util::build_id();
  for (int e = 0; e < kEpisodes; ++e) {
    const double x = e * 0.37 + salt;
    r.learning.push_back({e, 500, x, x * 0.5, e >= 1000 ? 1 : 0});
    r.tests.push_back({e, 0, 500, x + 1.0, x * 0.25});
  }
  r.transfers.push_back({1000, 1});
  r.final_actor.parameters.assign(2000, 0.01);
  r.best_actor.parameters.assign(2000, 0.02);
  r.wall_time_s = 3600.0;
  return r;
}

double curve_ingest(const std::string& path, int results) {
  store::Store s = store::Store::open(path);
  std::vector<store::NewJob> jobs;
  for (int i = 0; i < results; ++i) jobs.push_back(job("ingest", i));
  (void)s.add_sweep("ingest", "", 0, "", jobs, 0.0);
  std::vector<protocol::JobResult> rs;
  for (int i = 0; i < results; ++i) rs.push_back(result(jobs[i].id, i));
  const auto t0 = Clock::now();
  for (const auto& r : rs)
    if (s.record_result(r, 1.0) != store::RecordOutcome::recorded) std::abort();
  return static_cast<double>(results) * kEpisodes / seconds_since(t0);
}

double raw_ingest(const std::string& path, int results) {
  store::Store s = store::Store::open(path);
  std::vector<store::NewJob> jobs;
  for (int i = 0; i < results; ++i) jobs.push_back(job("raw", i));
  (void)s.add_sweep("raw", "", 0, "", jobs, 0.0);
  auto& db = s.database();
  {
    store::Transaction tx(db);
    store::Query q = db.query(
        "INSERT INTO results (job, build_id, status, wall_time_s, received) "
        "SELECT key, 'raw', 'completed', 0, 0 FROM jobs WHERE id LIKE 'raw%'");
    q->run();
    tx.commit();
  }
  std::vector<std::int64_t> keys;
  {
    store::Query q = db.query("SELECT key FROM jobs WHERE id LIKE 'raw%' ORDER BY key");
    while (q->step()) keys.push_back(q->column_int(0));
  }
  const auto t0 = Clock::now();
  for (std::size_t k = 0; k < keys.size(); ++k) {
    store::Transaction tx(db);
    store::Query q = db.query(
        "INSERT INTO curves (job, episode, test_index, steps, train_return, train_discounted_return, stage, "
        "test_steps, test_return, test_discounted_return) VALUES (?1, ?2, 0, 500, ?3, ?4, ?5, 500, ?6, ?7)");
    q->bind(1, keys[k]);
    for (int e = 0; e < kEpisodes; ++e) {
      const double x = e * 0.37 + static_cast<double>(k);
      q->bind(2, e);
      q->bind(3, x);
      q->bind(4, x * 0.5);
      q->bind(5, e >= 1000 ? 1 : 0);
      q->bind(6, x + 1.0);
      q->bind(7, x * 0.25);
      q->run();
      q->rewind();
    }
    tx.commit();
  }
  return static_cast<double>(keys.size()) * kEpisodes / seconds_since(t0);
}

struct Restart {
  double open_s, add_sweep_s, lease_next_us;
};

Restart restart(const std::string& path) {
  Restart out{};
  {
    store::Store s = store::Store::open(path);
    std::vector<store::NewJob> jobs;
    for (int i = 0; i < kRestartJobs; ++i) jobs.push_back(job("queue", i));
    auto t0 = Clock::now();
    (void)s.add_sweep("queue", "", 0, "", jobs, 0.0);
    out.add_sweep_s = seconds_since(t0);
    constexpr int kLeases = 2000;
    t0 = Clock::now();
    for (int i = 0; i < kLeases; ++i)
      if (!s.lease_next("w" + std::to_string(i % 50), "L", 1.0, 60.0)) std::abort();
    out.lease_next_us = seconds_since(t0) / kLeases * 1e6;
  }
  const auto t0 = Clock::now();
  store::Store s = store::Store::open(path);
  (void)s.grace_all_leases(1000.0);
  out.open_s = seconds_since(t0);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int results = argc > 1 ? std::atoi(argv[1]) : 40;
  const auto dir = std::filesystem::temp_directory_path() / ("sprout_bench_store_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const double curve = curve_ingest((dir / "ingest.db").string(), results);
  const double raw = raw_ingest((dir / "raw.db").string(), results);
  const Restart r = restart((dir / "queue.db").string());
  std::filesystem::remove_all(dir);
  nlohmann::json out = {{"bench", "store"},
                        {"build_id", util::build_id()},
                        {"results", results},
                        {"episodes_per_result", kEpisodes},
                        {"curve_rows_per_s", curve},
                        {"raw_rows_per_s", raw},
                        {"restart_jobs", kRestartJobs},
                        {"restart_open_s", r.open_s},
                        {"add_sweep_100k_jobs_s", r.add_sweep_s},
                        {"lease_next_us", r.lease_next_us}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
