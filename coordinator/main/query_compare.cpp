// `sprout query compare --sweep S [--sweep S2] --baseline BLOCK[,ARM=BASE...] [--metric best|final-policy]
// [--undiscounted] [--at E]`: the claims table (issue 22). Per env and algorithm, every configuration of the sweeps
// against the one of block BLOCK (or its own BASE) on the seeds both finished: the median and quartiles of the score before the arm's first transfer (its median T1) and
// at the end, the exact two-sided rank-sum p-value and the Holm-adjusted one over all the table's tests, the
// episodes its median best-so-far curve takes to reach the baseline's final median, and the runs that hold a gait
// over their last 10 % of episodes (report/claims.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "query_common.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/load.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

struct CompareOptions {
  std::vector<std::string> sweeps;
  std::string baseline;
  report::ClaimMetric metric = report::ClaimMetric::best;
  bool undiscounted = false;
  int at = 0;  // score "at the end" at this many episodes instead of the budget (0: the budget)
};

struct Row {
  const report::Configuration* config;
  report::ArmComparison c;
  bool is_baseline;
};

// --baseline: BLOCK (the baseline of its env and algorithm) or ARM=BASE (block BASE is block ARM's), comma-separated.
struct Baselines {
  std::set<std::string> blocks;                 // per env and algorithm
  std::map<std::string, std::string> of_block;  // arm block -> its own baseline block
};
Baselines parse_baselines(const std::string& text, const std::string& db) {
  Baselines b;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const std::size_t eq = item.find('=');
    if (item.empty() || eq == 0 || eq + 1 == item.size())
      throw util::InputError("an empty block name in --baseline",
                             {db, "--baseline", text, "BLOCK or ARM=BASE, comma-separated (no-dl,E3-no-bn=E3-no-bn-no-dl)"});
    if (eq == std::string::npos) b.blocks.insert(item);
    else b.of_block[item.substr(0, eq)] = item.substr(eq + 1);
    start = comma + 1;
  }
  return b;
}

int query_compare(const QueryOptions& qo, const CompareOptions& o) {
  auto store = open_for_query(qo.db);
  for (const auto& sweep : o.sweeps) require_sweep(store, qo.db, sweep, "--sweep");
  report::Selection sel;
  sel.sweeps = o.sweeps.empty() ? std::vector<std::string>{sweep_or_only(store, qo.db, "")} : o.sweeps;
  sel.returns = o.undiscounted ? report::Returns::undiscounted : report::Returns::discounted;
  sel.gaits = true;
  const std::vector<report::Configuration> configs = report::load_configurations(store, sel);
  const Baselines baselines = parse_baselines(o.baseline, qo.db);
  // A baseline block's baseline (per env and algorithm): its only configuration, else its one without DL.
  std::map<std::string, std::vector<const report::Configuration*>> candidates;  // key -> configurations
  for (const auto& c : configs) {
    if (baselines.blocks.count(c.block)) candidates[c.env + "/" + c.algorithm].push_back(&c);
    for (const auto& [arm, base] : baselines.of_block)
      if (c.block == base) candidates[arm + "@" + c.env + "/" + c.algorithm].push_back(&c);
  }
  std::map<std::string, const report::Configuration*> baseline_of;
  for (auto& [key, list] : candidates) {
    if (list.size() > 1)
      std::erase_if(list, [](const report::Configuration* c) { return c->method != "none"; });
    if (list.size() != 1)
      throw util::InputError("a baseline block has no single configuration for " + key,
                             {qo.db, "--baseline", o.baseline,
                              "per env and algorithm one configuration, or one without DL (transfer.method none)"});
    baseline_of[key] = list.front();
  }
  if (baseline_of.empty())
    throw util::InputError("no configuration of the sweep is in a baseline block",
                           {qo.db, "--baseline", o.baseline, "blocks of the sweep: see `sprout query configs`"});
  std::vector<Row> rows;
  for (const auto& c : configs) {
    const std::string group = c.env + "/" + c.algorithm;
    const auto own = baseline_of.find(c.block + "@" + group);
    const auto shared = baseline_of.find(group);
    const report::Configuration* base = own != baseline_of.end() ? own->second
                                        : shared != baseline_of.end() ? shared->second : nullptr;
    if (!base) continue;
    const std::size_t end = o.at > 0 ? std::min<std::size_t>(static_cast<std::size_t>(o.at), c.episodes) : c.episodes;
    rows.push_back({&c, report::compare_arm(c.runs, base->runs, end, o.metric, report::default_gait_rule(c.env)),
                    base == &c});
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
  t.defaults = {"block", "label", "seeds", m + "_end_median", "baseline_end_median", "p_end", "holm_end", "gaits_end"};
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
                      report::has_return_gait(r.config->env)
                          ? text(std::to_string(c.gaits_end_return) + "/" + std::to_string(n))
                          : Cell{},
                      text(r.config->id)});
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
  compare->add_option("--sweep", o->sweeps,
                      "the sweep (repeat it to pool the configurations of several; default: the database's only one)");
  compare->add_option("--baseline", o->baseline,
                      "the baseline's block (e.g. no-dl), or one block per env and algorithm, comma-separated "
                      "(ddpg-no-dl,nfac-no-dl)")
      ->required();
  compare->add_option("--metric", o->metric,
                      "best: the paper's best-so-far score (default); final-policy: the mean test return over the "
                      "last 10 % of episodes")
      ->transform(CLI::CheckedTransformer(std::map<std::string, report::ClaimMetric>{
          {"best", report::ClaimMetric::best}, {"final-policy", report::ClaimMetric::final_policy}}));
  compare->add_flag("--undiscounted", o->undiscounted, "undiscounted returns (default: discounted, as the paper)");
  compare->add_option("--at", o->at, "judge \"the end\" after this many episodes instead of the whole budget")
      ->check(CLI::Range(1, 100000000));
  compare->callback([&action, options, o] { action = [options, o] { return query_compare(*options, *o); }; });
}

}  // namespace sprout::cli
