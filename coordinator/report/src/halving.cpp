#include "sprout/report/halving.hpp"

#include <algorithm>
#include <cmath>

#include "sprout/util/error.hpp"

namespace sprout::report {

namespace {
// The admissions from a rung that `completed` contenders completed: floor(completed x keep), and once the rung is
// closed at least its best, so that a search always ends with a configuration run to the full budget.
std::size_t quota_of(std::size_t completed, double keep, bool closed) {
  const auto quota = static_cast<std::size_t>(std::floor(static_cast<double>(completed) * keep + 1e-9));
  return closed && completed > 0 ? std::max<std::size_t>(quota, 1) : quota;
}
}  // namespace

bool rung_closed(const std::vector<Contender>& contenders, int k, double keep) {
  std::size_t admitted_below = 0;  // to rung j - 1
  for (int j = 0; j <= k; ++j) {
    std::size_t admitted = 0;
    for (const auto& c : contenders) {
      if (c.admitted < j) continue;
      ++admitted;
      if (static_cast<int>(c.scores.size()) <= j) return false;  // still running rung j
    }
    // Rung j - 1 is closed: until its last admissions are made, rung j can still grow.
    if (j > 0 && admitted < quota_of(admitted_below, keep, /*closed=*/true)) return false;
    admitted_below = admitted;
  }
  return true;
}

namespace {
// The contenders that completed rung k, best first.
std::vector<const Contender*> ranked_at(const std::vector<Contender>& contenders, int k) {
  std::vector<const Contender*> completed;
  for (const auto& c : contenders)
    if (static_cast<int>(c.scores.size()) > k) completed.push_back(&c);
  std::sort(completed.begin(), completed.end(), [k](const Contender* a, const Contender* b) {
    const double x = a->scores[k], y = b->scores[k];
    if (std::isnan(x) != std::isnan(y)) return std::isnan(y);
    if (x != y && !std::isnan(x)) return x > y;
    return a->id < b->id;
  });
  return completed;
}
}  // namespace

const Contender* winner(const std::vector<Contender>& contenders, const HalvingPlan& plan) {
  const auto ranked = ranked_at(contenders, static_cast<int>(plan.rungs.size()) - 1);
  return ranked.empty() ? nullptr : ranked.front();
}

std::vector<Promotion> promotions(const std::vector<Contender>& contenders, const HalvingPlan& plan) {
  std::vector<Promotion> out;
  for (int k = 0; k + 1 < static_cast<int>(plan.rungs.size()); ++k) {
    const std::vector<const Contender*> completed = ranked_at(contenders, k);
    std::size_t quota = quota_of(completed.size(), plan.keep, rung_closed(contenders, k, plan.keep));
    if (plan.admit_ties && quota > 0)
      while (quota < completed.size() && completed[quota]->scores[k] == completed[quota - 1]->scores[k]) ++quota;
    for (std::size_t i = 0; i < quota && i < completed.size(); ++i)
      if (completed[i]->admitted <= k) out.push_back({completed[i]->id, k + 1});
  }
  return out;
}

double rung_score(const std::vector<Run>& runs, int budget, Score score, Metric metric) {
  const Ranking r = rank(aggregate(runs, metric, static_cast<std::size_t>(budget)).band);
  switch (score) {
    case Score::max: return r.max_median;
    case Score::area: return r.area;
    case Score::final: break;
  }
  return r.final_median;
}

void check_plan(const HalvingPlan& plan, const std::string& where) {
  const auto fail = [&](const std::string& field, const std::string& got, const std::string& expected) {
    throw util::InputError("bad successive-halving search", {where, field, got, expected});
  };
  if (plan.rungs.empty()) fail("/rungs", "[]", "at least one rung budget");
  for (std::size_t k = 0; k < plan.rungs.size(); ++k)
    if (plan.rungs[k] <= 0 || (k > 0 && plan.rungs[k] <= plan.rungs[k - 1]))
      fail("/rungs/" + std::to_string(k), std::to_string(plan.rungs[k]), "increasing budgets above 0");
  if (!(plan.keep > 0.0 && plan.keep < 1.0)) fail("/keep", std::to_string(plan.keep), "a fraction in (0, 1)");
}

}  // namespace sprout::report
