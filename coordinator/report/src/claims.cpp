#include "sprout/report/claims.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <map>
#include <numeric>

namespace sprout::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finished(const Run& r) { return r.state == RunState::completed || r.state == RunState::diverged; }

// Twice the mid-ranks of `values` (integers: a tie group's mid-rank is a half-integer at worst).
std::vector<std::int64_t> doubled_midranks(const std::vector<double>& values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<std::int64_t> ranks(values.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) ++j;
    for (std::size_t k = i; k <= j; ++k) ranks[order[k]] = static_cast<std::int64_t>(i + j + 2);  // 2 * (i+j+2)/2
    i = j + 1;
  }
  return ranks;
}

}  // namespace

std::size_t final_window(std::size_t episodes) { return std::max<std::size_t>(1, (episodes + 9) / 10); }

double window_mean(const std::vector<double>& v, std::size_t end, std::size_t window) {
  end = std::min(end, v.size());
  double sum = 0;
  int n = 0;
  for (std::size_t e = end > window ? end - window : 0; e < end; ++e)
    if (!std::isnan(v[e])) sum += v[e], ++n;
  return n > 0 ? sum / n : kNaN;
}

double final_policy(const Run& run, std::size_t episodes) {
  return window_mean(run.test, episodes, final_window(episodes));
}

std::optional<GaitRule> default_gait_rule(const std::string& env) {
  if (env == "half_cheetah") return GaitRule{kHalfCheetahGaitDistance, 0};
  if (env == "humanoid") return GaitRule{kHumanoidGaitDistance, kHumanoidGaitSteps};
  return std::nullopt;
}

RunEnd run_end(const Run& run, std::size_t episodes, const GaitRule& rule) {
  RunEnd out;
  const std::size_t end = std::min(episodes, run.test_distance.size());
  const std::size_t window = final_window(episodes);
  int measured = 0, gaits = 0;
  for (std::size_t e = end > window ? end - window : 0; e < end; ++e) {
    if (std::isnan(run.test_distance[e]) || std::isnan(run.test_steps[e])) continue;
    ++measured;
    if (rule.is_gait(run.test_steps[e], run.test_distance[e])) ++gaits;
  }
  if (measured > 0) out.gait_fraction = static_cast<double>(gaits) / measured;
  out.mean_undiscounted = window_mean(run.test_undiscounted, episodes, window);
  return out;
}

ConfigurationEnd configuration_end(const std::vector<Run>& runs, std::size_t episodes, const std::string& env) {
  ConfigurationEnd out;
  const std::optional<GaitRule> rule = default_gait_rule(env);
  std::vector<double> policies, undiscounted;
  for (const Run& r : runs) {
    if (r.state != RunState::completed && r.state != RunState::diverged) continue;
    policies.push_back(final_policy(r, episodes));
    const RunEnd end = run_end(r, episodes, rule.value_or(GaitRule{}));
    undiscounted.push_back(end.mean_undiscounted);
    if (rule && !std::isnan(end.gait_fraction)) out.gaits = std::max(out.gaits, 0) + end.holds_gait();
  }
  out.final_policy = quartiles(policies).median;
  out.undiscounted = quartiles(undiscounted).median;
  return out;
}

double rank_sum_p(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) return kNaN;
  std::vector<double> pooled = a;
  pooled.insert(pooled.end(), b.begin(), b.end());
  const std::vector<std::int64_t> ranks = doubled_midranks(pooled);
  const std::size_t n = a.size(), total = pooled.size();
  const std::int64_t max_sum = std::accumulate(ranks.begin(), ranks.end(), std::int64_t{0});
  // ways[k][s]: the subsets of k of the values seen so far whose doubled ranks sum to s (doubles: C(120, 60) is
  // past any integer type, and only ratios are needed).
  std::vector<std::vector<double>> ways(n + 1, std::vector<double>(static_cast<std::size_t>(max_sum) + 1, 0.0));
  ways[0][0] = 1;
  for (std::size_t i = 0; i < total; ++i) {
    const auto r = static_cast<std::size_t>(ranks[i]);
    for (std::size_t k = std::min(n, i + 1); k >= 1; --k)
      for (std::size_t s = static_cast<std::size_t>(max_sum); s >= r; --s) ways[k][s] += ways[k - 1][s - r];
  }
  std::int64_t observed = 0;
  for (std::size_t i = 0; i < n; ++i) observed += ranks[i];
  const std::int64_t mean2 = static_cast<std::int64_t>(n * (total + 1));  // twice n (N + 1) / 2, doubled ranks
  const std::int64_t distance = std::llabs(observed - mean2);
  double extreme = 0, all = 0;
  for (std::int64_t s = 0; s <= max_sum; ++s) {
    all += ways[n][static_cast<std::size_t>(s)];
    if (std::llabs(s - mean2) >= distance) extreme += ways[n][static_cast<std::size_t>(s)];
  }
  return std::min(1.0, extreme / all);
}

std::vector<double> holm(const std::vector<double>& p) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isnan(p[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return p[x] < p[y]; });
  std::vector<double> out(p.size(), kNaN);
  double running = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    running = std::max(running, std::min(1.0, static_cast<double>(order.size() - k) * p[order[k]]));
    out[order[k]] = running;
  }
  return out;
}

const char* claim_metric_name(ClaimMetric m) { return m == ClaimMetric::best ? "best" : "final-policy"; }

double score_at(const Run& run, ClaimMetric metric, std::size_t end, std::size_t budget) {
  if (metric == ClaimMetric::final_policy) return window_mean(run.test, end, final_window(budget));
  double best = kNaN;
  for (std::size_t e = 0; e < std::min(end, run.test.size()); ++e)
    if (!std::isnan(run.test[e])) best = std::isnan(best) ? run.test[e] : std::max(best, run.test[e]);
  return best;
}

Quartiles quartiles(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }), values.end());
  Quartiles q;
  q.n = static_cast<int>(values.size());
  if (values.empty()) return q;
  std::sort(values.begin(), values.end());
  q.q1 = quantile7(values, 0.25);
  q.median = quantile7(values, 0.5);
  q.q3 = quantile7(values, 0.75);
  return q;
}

ArmComparison compare_arm(const std::vector<Run>& arm, const std::vector<Run>& baseline, std::size_t budget,
                          ClaimMetric metric, const std::optional<GaitRule>& rule) {
  ArmComparison c;
  std::map<std::int64_t, const Run*> base_by_seed;
  for (const Run& r : baseline)
    if (finished(r)) base_by_seed[r.seed] = &r;
  std::vector<std::pair<const Run*, const Run*>> pairs;
  std::vector<double> firsts;
  for (const Run& r : arm) {
    if (!finished(r)) continue;
    const auto it = base_by_seed.find(r.seed);
    if (it == base_by_seed.end()) continue;
    pairs.emplace_back(&r, it->second);
    c.seeds.push_back(r.seed);
    if (!r.transfers.empty()) firsts.push_back(static_cast<double>(r.transfers.front()));
  }
  if (!firsts.empty()) c.t1 = static_cast<std::size_t>(std::llround(quartiles(firsts).median));
  auto scores = [&](bool of_arm, std::size_t end) {
    std::vector<double> out;
    for (const auto& [a, b] : pairs) out.push_back(score_at(of_arm ? *a : *b, metric, end, budget));
    return out;
  };
  const std::vector<double> arm_end = scores(true, budget), base_end = scores(false, budget);
  c.end = quartiles(arm_end);
  c.baseline_end = quartiles(base_end);
  c.p_end = rank_sum_p(arm_end, base_end);
  // Before T1: each run up to its own first transfer against the same seed's baseline run up to that episode.
  std::vector<double> arm_t1, base_t1;
  for (const auto& [a, b] : pairs) {
    if (a->transfers.empty() || a->transfers.front() <= 0) continue;
    const auto t1 = static_cast<std::size_t>(a->transfers.front());
    arm_t1.push_back(score_at(*a, metric, t1, budget));
    base_t1.push_back(score_at(*b, metric, t1, budget));
  }
  c.before_t1 = quartiles(arm_t1);
  c.baseline_before_t1 = quartiles(base_t1);
  c.p_before_t1 = rank_sum_p(arm_t1, base_t1);
  // Episodes to reach: on the paired runs' best-so-far curves, whatever the metric.
  std::vector<std::vector<double>> arm_best;
  std::vector<double> base_best_end;
  for (const auto& [a, b] : pairs) {
    arm_best.push_back(series(*a, Metric::best, budget));
    base_best_end.push_back(score_at(*b, ClaimMetric::best, budget, budget));
  }
  const double target = quartiles(base_best_end).median;
  for (std::size_t e = 0; e < budget && !std::isnan(target); ++e) {
    std::vector<double> at;
    for (const auto& curve : arm_best) at.push_back(curve[e]);
    if (quartiles(at).median >= target) {
      c.episodes_to_reach = e + 1;  // episodes played
      break;
    }
  }
  for (const auto& [a, b] : pairs) {
    if (a->test_undiscounted.empty()) continue;
    const RunEnd end = run_end(*a, budget, rule.value_or(GaitRule{}));
    if (rule && !std::isnan(end.gait_fraction)) ++c.runs_with_distance, c.gaits_end += end.holds_gait();
    c.gaits_end_return += end.holds_return();
  }
  return c;
}

}  // namespace sprout::report
