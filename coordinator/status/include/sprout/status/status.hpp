#pragma once
// The coordinator's status: what STATUS_REPLY, `sprout status` and the dashboard show of the sweeps and the
// workers. The sweeps' counts come from the store; the workers and the throughput only the running broker knows,
// and it publishes them on a LiveBoard for readers on other threads.
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/store/store.hpp"

namespace sprout::status {

// What only the running broker knows, its workers and its throughput, published about once a second for readers on
// other threads: the dashboard answers from it without a round trip through the broker's loop.
struct LiveSnapshot {
  // As in STATUS_REPLY, with last_seen_unix instead of last_seen_s (a reader computes the age when it answers).
  nlohmann::json workers = nlohmann::json::array();
  std::int64_t completed = 0;  // results recorded since the broker started
  double started_unix = 0;
};

class LiveBoard {
 public:
  void publish(LiveSnapshot snapshot);
  // The last snapshot, shared: a reader copies nothing (a thousand workers' JSON), whatever it reads.
  std::shared_ptr<const LiveSnapshot> read() const;

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const LiveSnapshot> snapshot_ = std::make_shared<const LiveSnapshot>();
};

// Without a coordinator (`sprout status --db`, `sprout dashboard`): no workers, and the throughput of the results
// stored in the hour before `now`, over the time since the first of them (none with fewer than two). With `sweep`,
// only that sweep's results (the dashboard's throughput per sweep).
LiveSnapshot stored_snapshot(store::Store& store, double now, const std::string& sweep = "");

// A throughput and the ETA of `remaining` jobs at it: what status_body reports, and the dashboard per sweep.
struct Rate {
  double per_hour = 0;
  double window_s = 0;  // the time the rate is over
  double eta_s = -1;    // -1: unknown (no rate)
};
Rate rate_of(const LiveSnapshot& live, std::int64_t remaining, double now);

// The body of STATUS_REPLY and of `sprout status --json`: the sweeps (sweeps_status), the live workers with their
// last_seen_s at `now` (Unix s), the throughput since the broker started (and that window's length) and the ETA of
// the sweeps' remaining jobs.
nlohmann::json status_body(nlohmann::json sweeps, const LiveSnapshot& live, double now);

// A sweep's state as users read it: the stored one (active | cancelled), except that an active sweep with jobs and
// none left to run (`left`: pending and running) is "finished".
std::string shown_sweep_state(const std::string& stored, std::int64_t total, std::int64_t left);

// Per sweep (all, or only `only`): {name, total, pending, running, done, failed, diverged, cancelled}, and a
// search's jobs per rung.
nlohmann::json sweeps_status(store::Store& store, const std::string& only = "");

}  // namespace sprout::status
