#pragma once
// Seed-aware asynchronous successive halving (issue 12): the decisions of a search over configurations, each run on
// all its seeds together. A configuration runs its seeds to the first rung's budget; it is ranked by the score of
// its median curve over its seeds (the scores of `sprout query best`), and the best fraction of those that completed
// a rung is admitted to the next, where its seeds continue from their checkpoints. As in ASHA, a promotion needs
// only the configurations completed so far, so no worker waits for a rung to fill. The decisions are a function of
// the completed rungs' scores alone: recomputed from the stored results, they are the same. Pure computation.
#include <string>
#include <utility>
#include <vector>

#include "sprout/report/aggregate.hpp"

namespace sprout::report {

// Which score of a median curve ranks configurations (`sprout query best --by`; sweep/scoring.hpp).
using Score = sweep::Score;

struct HalvingPlan {
  std::vector<int> rungs;   // increasing learning-episode budgets; the last one is the full budget
  double keep = 1.0 / 3.0;  // the fraction of a rung's completed configurations admitted to the next
  Score score = Score::final;
  Metric metric = Metric::best;  // the curve scored: the paper's best so far, or the per-episode test return
  bool admit_ties = false;  // admit also those tied exactly with the last one admitted (else the id decides)
};

// One configuration in a search.
struct Contender {
  std::string id;              // the configuration id: breaks ties
  std::vector<double> scores;  // scores[k]: its score at rung k, for every rung its seeds all completed
  int admitted = 0;            // the highest rung it was admitted to (0: the first)
};

struct Promotion {
  std::string id;
  int rung = 0;  // the rung it is admitted to
  bool operator==(const Promotion&) const = default;
};

// True once no later result can change rung k's ranking: rung k-1 is closed (for k > 0) and its last admissions
// to rung k were made, and every contender admitted to rung k has completed it. `keep` is the plan's fraction.
bool rung_closed(const std::vector<Contender>& contenders, int k, double keep);

// The admissions due now: for each rung k below the last, the best floor(n_k × keep) of the n_k contenders that
// completed rung k (by their score there, higher first, NaN last, then by id), those not yet admitted beyond it;
// at least the best one once every contender admitted to rung k has completed it; with admit_ties, also every
// contender whose score equals the last admitted one's.
std::vector<Promotion> promotions(const std::vector<Contender>& contenders, const HalvingPlan& plan);

// The best of the contenders that completed the last rung (ranked as promotions ranks them), or null.
const Contender* winner(const std::vector<Contender>& contenders, const HalvingPlan& plan);

// A configuration's score at `budget` episodes: its runs' curves cut there, aggregated under `metric` (the
// best-so-far curve by default), ranked.
double rung_score(const std::vector<Run>& runs, int budget, Score score, Metric metric = Metric::best);

// Checks a plan: at least one rung, increasing positive budgets, keep in (0, 1). Throws util::InputError naming the
// field of `where`.
void check_plan(const HalvingPlan& plan, const std::string& where);

}  // namespace sprout::report
