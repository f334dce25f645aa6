#include "sprout/report/aggregate.hpp"

#include "sprout/report/claims.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sprout::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool plotted(RunState s) { return s == RunState::completed || s == RunState::diverged; }

void count(RunCounts& c, RunState s) {
  switch (s) {
    case RunState::completed: ++c.completed; ++c.used; break;
    case RunState::diverged: ++c.diverged; ++c.used; break;
    case RunState::running: ++c.running; break;
    case RunState::pending: ++c.pending; break;
    case RunState::failed: ++c.failed; break;
    case RunState::cancelled: ++c.cancelled; break;
  }
}

// Mean, min, max and quartiles of `values` (unsorted, non-empty; sorted in place).
void summarise(std::vector<double>& values, Band& band, std::size_t e) {
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  band.n[e] = static_cast<int>(values.size());
  band.mean[e] = sum / static_cast<double>(values.size());
  band.min[e] = values.front();
  band.max[e] = values.back();
  band.q1[e] = quantile7(values, 0.25);
  band.median[e] = quantile7(values, 0.5);
  band.q3[e] = quantile7(values, 0.75);
}

}  // namespace

double quantile7(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("quantile7 of no values");
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

std::vector<double> series(const Run& run, Metric metric, std::size_t episodes) {
  const std::vector<double>& raw = metric == Metric::train ? run.train : run.test;
  std::vector<double> out(episodes, kNaN);
  std::copy_n(raw.begin(), std::min(raw.size(), episodes), out.begin());
  if (metric != Metric::best) return out;
  double best = kNaN;
  for (double& v : out) {
    if (!std::isnan(v)) best = std::isnan(best) ? v : std::max(best, v);
    v = best;  // episodes without a value (none before the first, a diverged run's tail) keep the maximum so far
  }
  return out;
}

Aggregate aggregate(const std::vector<Run>& runs, Metric metric, std::size_t episodes) {
  Aggregate a;
  std::vector<std::vector<double>> columns;  // per used run, its series
  for (const Run& run : runs) {
    count(a.runs, run.state);
    if (!plotted(run.state)) continue;
    columns.push_back(series(run, metric, episodes));
    if (!run.build_id.empty()) a.builds.insert(run.build_id);
  }
  Band& b = a.band;
  for (auto* v : {&b.median, &b.q1, &b.q3, &b.mean, &b.min, &b.max}) v->assign(episodes, kNaN);
  b.n.assign(episodes, 0);
  std::vector<double> values;
  values.reserve(columns.size());
  for (std::size_t e = 0; e < episodes; ++e) {
    values.clear();
    for (const auto& c : columns)
      if (!std::isnan(c[e])) values.push_back(c[e]);
    if (!values.empty()) summarise(values, b, e);
  }
  for (std::size_t k = 1;; ++k) {
    std::vector<double> at;
    for (const Run& run : runs)
      if (plotted(run.state) && run.transfers.size() >= k) at.push_back(static_cast<double>(run.transfers[k - 1]));
    if (at.empty()) break;
    std::sort(at.begin(), at.end());
    double sum = 0;
    for (double v : at) sum += v;
    a.transfers.push_back({static_cast<int>(k), static_cast<int>(at.size()), sum / static_cast<double>(at.size()),
                           quantile7(at, 0.25), quantile7(at, 0.5), quantile7(at, 0.75)});
  }
  return a;
}

Ranking rank(const Band& band) {
  Ranking r{kNaN, -1, kNaN, 0.0};
  const std::size_t n = band.size();
  for (std::size_t e = 0; e < n; ++e) {
    const double m = band.median[e];
    if (std::isnan(m)) continue;
    r.area += m;
    if (r.max_episode < 0 || m > r.max_median) {
      r.max_median = m;
      r.max_episode = static_cast<std::int64_t>(e);
    }
  }
  const std::size_t tail = std::max<std::size_t>(1, (n + 9) / 10);
  double sum = 0;
  int count = 0;
  for (std::size_t e = n > tail ? n - tail : 0; e < n; ++e)
    if (!std::isnan(band.median[e])) sum += band.median[e], ++count;
  if (count > 0) r.final_median = sum / count;
  return r;
}

namespace {
// Whether the run walked (rule) in the test episode before transfer episode t, and again within the shock window.
void count_walking(const Run& r, std::size_t t, const GaitRule& rule, ShockSummary& s) {
  auto walks = [&](std::size_t e) {
    return e < r.test_distance.size() && e < r.test_steps.size() && !std::isnan(r.test_distance[e]) &&
           rule.is_gait(r.test_steps[e], r.test_distance[e]);
  };
  if (t == 0 || t - 1 >= r.test_distance.size() || std::isnan(r.test_distance[t - 1])) return;
  s.walking_before = std::max(s.walking_before, 0);
  s.walking_kept = std::max(s.walking_kept, 0);
  if (!walks(t - 1)) return;
  ++s.walking_before;
  for (std::size_t e = t; e < t + protocol::kShockWindow; ++e)
    if (walks(e)) {
      ++s.walking_kept;
      return;
    }
}

double median_of(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  return quantile7(values, 0.5);
}
}  // namespace

std::vector<ShockSummary> summarize_shocks(const std::vector<Run>& runs, double gait_return, const GaitRule* rule) {
  std::size_t transfers = 0;
  for (const Run& r : runs) transfers = std::max(transfers, r.shocks.size());
  std::vector<ShockSummary> out;
  for (std::size_t k = 0; k < transfers; ++k) {
    ShockSummary s;
    s.transfer = static_cast<int>(k) + 1;
    std::vector<double> before, after, drop;
    for (const Run& r : runs) {
      if (k >= r.shocks.size()) continue;
      const protocol::TransferShock& shock = r.shocks[k];
      if (rule) count_walking(r, static_cast<std::size_t>(shock.episode), *rule, s);
      if (!shock.test_before || !shock.test_after) continue;
      ++s.reached;
      before.push_back(*shock.test_before);
      after.push_back(*shock.test_after);
      drop.push_back(*shock.test_before - *shock.test_after);
      if (*shock.test_before < gait_return) continue;
      ++s.gaits_before;
      if (shock.test_max_window && *shock.test_max_window >= *shock.test_before / 2) ++s.gaits_kept;
    }
    s.median_before = median_of(before);
    s.median_after = median_of(after);
    s.median_drop = median_of(drop);
    out.push_back(s);
  }
  return out;
}

const char* run_state_name(RunState s) {
  switch (s) {
    case RunState::completed: return "completed";
    case RunState::diverged: return "diverged";
    case RunState::running: return "running";
    case RunState::pending: return "pending";
    case RunState::failed: return "failed";
    case RunState::cancelled: return "cancelled";
  }
  return "?";
}

}  // namespace sprout::report
