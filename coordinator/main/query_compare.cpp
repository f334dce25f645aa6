// `sprout query compare --sweep S --baseline BLOCK [--metric best|final-policy] [--undiscounted]`: the claims
// table (issue 22). Per env and algorithm, every configuration of the sweep against the one of block BLOCK on the
// seeds both finished: the median and quartiles of the score before the arm's first transfer (its median T1) and
// at the end, the exact two-sided rank-sum p-value and the Holm-adjusted one over all the table's tests, the
// episodes its median best-so-far curve takes to reach the baseline's final median, and the runs that hold a gait
// over their last 10 % of episodes (report/claims.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "query_common.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/load.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

struct CompareOptions {
  std::string sweep, baseline;
  report::ClaimMetric metric = report::ClaimMetric::best;
  bool undiscounted = false;
};

struct Row {
  const report::Configuration* config;
  report::ArmComparison c;
  bool is_baseline;
};

int query_compare(const QueryOptions& qo, const CompareOptions& o) {
  auto store = open_for_query(qo.db);
  require_sweep(store, qo.db, o.sweep, "--sweep");
  report::Selection sel;
  sel.sweeps = {o.sweep};
  sel.returns = o.undiscounted ? report::Returns::undiscounted : report::Returns::discounted;
  sel.gaits = true;
  const std::vector<report::Configuration> configs = report::load_configurations(store, sel);
  std::map<std::string, const report::Configuration*> baseline_of;  // env/algorithm -> the baseline block's
  for (const auto& c : configs) {
    if (c.block != o.baseline) continue;
    const std::string group = c.env + "/" + c.algorithm;
    if (baseline_of.count(group))
      throw util::InputError("the baseline block has more than one configuration for " + group,
                             {qo.db, "--baseline", o.baseline, "a block with one configuration per env and algorithm"});
    baseline_of[group] = &c;
  }
  if (baseline_of.empty())
    throw util::InputError("no configuration of the sweep is in the baseline block",
                           {qo.db, "--baseline", o.baseline, "a block of the sweep: see `sprout query configs`"});
  std::vector<Row> rows;
  for (const auto& c : configs) {
    const auto base = baseline_of.find(c.env + "/" + c.algorithm);
    if (base == baseline_of.end()) continue;
    rows.push_back({&c, report::compare_arm(c.runs, base->second->runs, c.episodes, o.metric,
                                            report::default_gait_rule(c.env)),
                    base->second == &c});
  }
  // Holm over every test of the table: the before-T1 and end p-values of the arms (not the baseline's own rows).
  std::vector<double> p;
  for (const Row& r : rows) p.push_back(r.is_baseline ? NAN : r.c.p_before_t1), p.push_back(r.is_baseline ? NAN : r.c.p_end);
  const std::vector<double> adjusted = report::holm(p);

  const std::string m = o.metric == report::ClaimMetric::best ? "best" : "final_policy";
  Table t;
  t.columns = {"group", "block", "label", "method", "plan", "seeds", "t1",
               m + "_before_t1_median", m + "_before_t1_q1", m + "_before_t1_q3", "baseline_before_t1_median",
               "p_before_t1", "holm_before_t1",
               m + "_end_median", m + "_end_q1", m + "_end_q3", "baseline_end_median", "p_end", "holm_end",
               "episodes_to_reach", "gaits_end", "gaits_end_return_300", "configuration"};
  auto real = [](double v) { return std::isnan(v) ? Cell{} : Cell{Cell::Kind::real, 0, v, ""}; };
  auto integer = [](std::int64_t v) { return Cell{Cell::Kind::integer, v, 0, ""}; };
  auto text = [](const std::string& v) { return Cell{Cell::Kind::text, 0, 0, v}; };
  auto optional = [&](const std::optional<std::size_t>& v) { return v ? integer(static_cast<std::int64_t>(*v)) : Cell{}; };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const report::ArmComparison& c = r.c;
    const int n = static_cast<int>(c.seeds.size());
    const std::string gaits = c.runs_with_distance > 0 ? std::to_string(c.gaits_end) + "/" + std::to_string(c.runs_with_distance) : "";
    t.rows.push_back({text(r.config->env + "/" + r.config->algorithm), text(r.config->block), text(r.config->label),
                      text(r.config->method), text(r.config->plan), integer(n), optional(c.t1),
                      real(c.before_t1.median), real(c.before_t1.q1), real(c.before_t1.q3),
                      real(c.baseline_before_t1.median), real(r.is_baseline ? NAN : c.p_before_t1),
                      real(adjusted[2 * i]), real(c.end.median), real(c.end.q1), real(c.end.q3),
                      real(c.baseline_end.median), real(r.is_baseline ? NAN : c.p_end), real(adjusted[2 * i + 1]),
                      optional(c.episodes_to_reach), text(gaits),
                      text(std::to_string(c.gaits_end_return) + "/" + std::to_string(n)), text(r.config->id)});
  }
  if (!qo.csv && !qo.json)
    std::fprintf(stderr,
                 "sprout: score: %s of the %s test return (%s); p: exact two-sided rank-sum against block %s on "
                 "paired seeds; holm: Holm-adjusted over the table's %zu tests; gaits_end: runs walking in at least "
                 "half of their last 10 %% of test episodes\n",
                 o.metric == report::ClaimMetric::best ? "the best-so-far score" : "the final policy",
                 o.undiscounted ? "undiscounted" : "discounted",
                 o.metric == report::ClaimMetric::best ? "its running maximum"
                                                       : "the mean over the last 10 % of episodes before the point",
                 o.baseline.c_str(),
                 static_cast<std::size_t>(std::count_if(p.begin(), p.end(), [](double v) { return !std::isnan(v); })));
  return emit(store, qo, t);
}

}  // namespace

void add_query_compare(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options) {
  auto o = std::make_shared<CompareOptions>();
  auto* compare = query.add_subcommand(
      "compare", "the claims table: each configuration against a baseline block (per env and algorithm) before its "
                 "first transfer and at the end, with exact rank-sum and Holm-adjusted p-values and the gaits held");
  compare->add_option("--sweep", o->sweep, "the sweep")->required();
  compare->add_option("--baseline", o->baseline, "the block of the baseline (e.g. no-dl)")->required();
  compare->add_option("--metric", o->metric,
                      "best: the paper's best-so-far score (default); final-policy: the mean test return over the "
                      "last 10 % of episodes")
      ->transform(CLI::CheckedTransformer(std::map<std::string, report::ClaimMetric>{
          {"best", report::ClaimMetric::best}, {"final-policy", report::ClaimMetric::final_policy}}));
  compare->add_flag("--undiscounted", o->undiscounted, "undiscounted returns (default: discounted, as the paper)");
  compare->callback([&action, options, o] { action = [options, o] { return query_compare(*options, *o); }; });
}

}  // namespace sprout::cli
