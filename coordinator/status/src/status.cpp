#include "sprout/status/status.hpp"

#include <algorithm>

#include "sprout/store/store_read.hpp"

namespace sprout::status {

std::string shown_sweep_state(const std::string& stored, std::int64_t total, std::int64_t left) {
  return stored == "active" && total > 0 && left == 0 ? "finished" : stored;
}

nlohmann::json sweeps_status(store::Store& store, const std::string& only) {
  const std::vector<std::string> names = only.empty() ? store::sweep_names(store) : std::vector<std::string>{only};
  nlohmann::json sweeps = nlohmann::json::array();
  for (const auto& name : names) {
    const auto p = store.progress(name);
    if (!p) continue;
    sweeps.push_back({{"name", name}, {"total", p->total()}, {"pending", p->pending}, {"running", p->leased},
                      {"done", p->done}, {"failed", p->failed}, {"diverged", p->diverged}, {"cancelled", p->cancelled}});
    // A search: its jobs per rung (`sprout query search` ranks them; this stays a count, cheap for the broker).
    for (const store::RungCount& r : store::rung_counts(store, name))
      sweeps.back()["rungs"].push_back({{"rung", r.rung}, {"jobs", r.jobs}, {"finished", r.finished}});
  }
  return sweeps;
}

void LiveCurve::add(const LivePoint& point) {
  if (!points_.empty() && point.episode <= points_.back().episode) return;
  if (provisional_) points_.pop_back();
  provisional_ = offered_++ % stride_ != 0;
  if (points_.size() == points_.capacity())  // grown by doubling up to the bound, never beyond it
    points_.reserve(std::min(std::max<std::size_t>(8, 2 * points_.size()), kMaxPoints + 1));
  points_.push_back(point);
  if (!provisional_ && points_.size() > kMaxPoints) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < points_.size(); i += 2) points_[kept++] = points_[i];
    points_.resize(kept);
    stride_ *= 2;
  }
}

void LiveBoard::publish(LiveSnapshot snapshot) {
  auto shared = std::make_shared<const LiveSnapshot>(std::move(snapshot));
  std::lock_guard lock(mutex_);
  snapshot_ = std::move(shared);
}

std::shared_ptr<const LiveSnapshot> LiveBoard::read() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

LiveSnapshot stored_snapshot(store::Store& store, double now, const std::string& sweep) {
  // The results since the first of the last hour, that one excluded: 12 results in 7 s are a rate over 7 s, not
  // 12 an hour, and a sweep that stopped long ago has no rate.
  const store::RecentResults recent = sweep.empty() ? store::results_since(store, now - 3600.0)
                                                    : store::sweep_results_since(store, sweep, now - 3600.0);
  if (recent.count < 2) return {nlohmann::json::array(), 0, now - 3600.0, {}};
  return {nlohmann::json::array(), recent.count - 1, recent.first, {}};
}

nlohmann::json status_body(nlohmann::json sweeps, const LiveSnapshot& live, double now) {
  std::int64_t remaining = 0;
  for (const auto& s : sweeps) remaining += s["pending"].get<std::int64_t>() + s["running"].get<std::int64_t>();
  nlohmann::json workers = nlohmann::json::array();
  for (nlohmann::json w : live.workers) {
    w["last_seen_s"] = std::max(0.0, now - w["last_seen_unix"].get<double>());
    w.erase("last_seen_unix");
    workers.push_back(std::move(w));
  }
  const Rate rate = rate_of(live, remaining, now);
  return {{"sweeps", std::move(sweeps)}, {"workers", std::move(workers)}, {"throughput_per_h", rate.per_hour},
          {"throughput_window_s", rate.window_s}, {"eta_s", rate.eta_s}};
}

Rate rate_of(const LiveSnapshot& live, std::int64_t remaining, double now) {
  const double hours = (now - live.started_unix) / 3600.0;
  const double per_hour = hours > 0 ? live.completed / hours : 0.0;
  return {per_hour, std::max(0.0, now - live.started_unix), per_hour > 0 ? remaining / per_hour * 3600.0 : -1.0};
}

}  // namespace sprout::status
