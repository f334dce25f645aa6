#pragma once
// What a researcher choosing a method asks of a run besides the paper's best-so-far score (issue 22): the policy
// it ends with (the final policy: its mean test return over the last 10 % of its learning episodes), whether it
// walks (a gait, from the physics: each test episode's length and forward distance), and the claims table of
// `sprout query compare`: per arm, medians and quartiles before the first transfer and at the end, with exact
// two-sided rank-sum p-values against a baseline on paired seeds and Holm-adjusted ones. Pure computation.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprout/report/aggregate.hpp"

namespace sprout::report {

// The episodes the final policy is averaged over: the last 10 % of `episodes` (at least one), as Ranking::final.
std::size_t final_window(std::size_t episodes);
// The mean of the values of v[end - window, end) that are not NaN; NaN when there are none.
double window_mean(const std::vector<double>& v, std::size_t end, std::size_t window);
// The run's final policy: the mean of its test series over the final window of `episodes` (NaN without a value).
double final_policy(const Run& run, std::size_t episodes);

// A gait, from one test episode's physics. Half-Cheetah: it covers at least min_distance metres forward (it cannot
// fall: min_steps 0). Humanoid: it stays up for at least min_steps steps and moves at least min_distance forward.
struct GaitRule {
  double min_distance = 0;  // m
  int min_steps = 0;
  bool is_gait(double steps, double distance) const { return steps >= min_steps && distance >= min_distance; }
};
// Half-Cheetah: a gait covers kHalfCheetahGaitDistance in its 500 steps (25 s); Humanoid: it does not fall in its
// 1,000 steps and moves kHumanoidGaitDistance forward. docs/results.md "Gaits from the physics" gives the data.
inline constexpr double kHalfCheetahGaitDistance = 25;  // m: 1 m/s
inline constexpr int kHumanoidGaitSteps = 1000;
inline constexpr double kHumanoidGaitDistance = 1;  // m
// The project's rule for an env (docs/results.md "Gaits" justifies the numbers); nullopt for envs without one.
std::optional<GaitRule> default_gait_rule(const std::string& env);
// Whether round 1's return threshold (kGaitReturn) means a gait on the env: Half-Cheetah only (a Humanoid return
// of 300 is a few seconds standing).
inline bool has_return_gait(const std::string& env) { return env == "half_cheetah"; }
// How a run ends, from its last final_window(episodes) test episodes (needs the gait columns of Selection::gaits).
struct RunEnd {
  double gait_fraction = std::nan("");  // the share of those with a gait (NaN without distances)
  double mean_undiscounted = std::nan("");
  bool holds_gait() const { return gait_fraction >= 0.5; }              // at least half of them walk
  bool holds_return() const { return mean_undiscounted >= kGaitReturn; }  // mean return >= 300 (round 1's gait)
};
RunEnd run_end(const Run& run, std::size_t episodes, const GaitRule& rule);
// How a configuration's finished runs (completed or diverged) end over its `episodes`: the medians of their final
// policy (in the loaded returns) and of its undiscounted mean, and how many hold a gait (-1: the env has no rule).
struct ConfigurationEnd {
  double final_policy = std::nan("");
  double undiscounted = std::nan("");
  int gaits = -1;
};
ConfigurationEnd configuration_end(const std::vector<Run>& runs, std::size_t episodes, const std::string& env);

// The exact two-sided Wilcoxon rank-sum (Mann-Whitney) p-value of samples a and b: the share of all splits of the
// pooled values into groups of their sizes whose rank sum is at least as far from its mean as the observed one,
// ties taking mid-ranks (the permutation distribution, exact with ties too). NaN when a sample is empty.
double rank_sum_p(const std::vector<double>& a, const std::vector<double>& b);
// Holm's step-down adjustment of a family of p-values (NaNs are left out of the family and stay NaN).
std::vector<double> holm(const std::vector<double>& p);

// Which score a claim is judged on.
enum class ClaimMetric {
  best,          // the paper's: the running maximum of the test return at the episode (the best-so-far score)
  final_policy,  // the mean test return over the final window before the episode
};
const char* claim_metric_name(ClaimMetric m);

// A run's score at `end` (its first `end` episodes): best, the maximum of its test series over them;
// final_policy, the window mean over final_window(budget) episodes before `end`.
double score_at(const Run& run, ClaimMetric metric, std::size_t end, std::size_t budget);

// The median and quartiles (type 7) of the values that are not NaN.
struct Quartiles {
  int n = 0;
  double q1 = std::nan(""), median = std::nan(""), q3 = std::nan("");
};
Quartiles quartiles(std::vector<double> values);

// One arm's comparison with its baseline (same env and algorithm), on the seeds both ran.
struct ArmComparison {
  std::vector<std::int64_t> seeds;  // paired: finished runs of both
  std::optional<std::size_t> t1;    // the arm's median first-transfer episode (none without transfers)
  // Before T1: each run's score up to its own first transfer, and the same seed's baseline run's up to that episode.
  Quartiles before_t1, baseline_before_t1, end, baseline_end;
  double p_before_t1 = std::nan(""), p_end = std::nan("");
  std::optional<std::size_t> episodes_to_reach;  // first episode its median best-so-far reaches the baseline's end
  int gaits_end = 0, gaits_end_return = 0;       // runs holding a gait at the end (distance rule; return >= 300)
  int runs_with_distance = 0;                    // runs whose last episodes have distances
};
// Compares `arm` with `baseline` over `budget` episodes on `metric`; runs are a configuration's, by seed.
ArmComparison compare_arm(const std::vector<Run>& arm, const std::vector<Run>& baseline, std::size_t budget,
                          ClaimMetric metric, const std::optional<GaitRule>& rule);

}  // namespace sprout::report
