#pragma once
// The coordinator's status: what STATUS_REPLY, `sprout status` and the dashboard show of the sweeps and the
// workers. The sweeps' counts come from the store; the workers and the throughput only the running broker knows,
// and it publishes them on a LiveBoard for readers on other threads.
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/store/store.hpp"

namespace sprout::status {

// One point of a running job's curve, from a HEARTBEAT's progress (PROTOCOL.md 3.3): the learning episodes done,
// the stage, the last learning episode's return and the last test episode's (undiscounted; NaN: none).
struct LivePoint {
  std::int32_t episode = 0;   // clamped to 0 .. INT32_MAX
  float train = 0, test = 0;  // a chart shows 5 digits: 16 bytes a point, 4 kB a full curve
  std::int32_t stage = 0;
};

// A running job's curve as its heartbeats tell it, in bounded memory whatever the worker sends: at most kMaxPoints
// points sampled uniformly over its heartbeats (when full, every other point goes and the sampling halves), plus the
// newest one. A heartbeat whose episode is not past the last one's changes nothing.
class LiveCurve {
 public:
  static constexpr std::size_t kMaxPoints = 256;
  void add(const LivePoint& point);
  const std::vector<LivePoint>& points() const { return points_; }

 private:
  std::vector<LivePoint> points_;
  std::int64_t offered_ = 0, stride_ = 1;  // heartbeats' points offered; one in stride_ is kept
  bool provisional_ = false;               // the last point is the newest, off the sampling: the next replaces it
};

// What only the running broker knows, its workers and its throughput, published about once a second for readers on
// other threads: the dashboard answers from it without a round trip through the broker's loop.
struct LiveSnapshot {
  // As in STATUS_REPLY, with last_seen_unix instead of last_seen_s (a reader computes the age when it answers).
  nlohmann::json workers = nlohmann::json::array();
  std::int64_t completed = 0;  // results recorded since the broker started
  double started_unix = 0;
  // Per leased job with a heartbeat's progress, its live curve (shared: the broker copies one only to change it).
  std::unordered_map<std::string, std::shared_ptr<const LiveCurve>> curves;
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
