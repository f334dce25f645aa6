// `sprout query search --sweep S`: where each configuration of a successive-halving search stands (issue 12): the
// highest rung it reached, its score at each rung it completed, and whether it finished the full budget, is running,
// waits for the rung's other configurations, was promoted, or stopped at its rung; and at the highest rung it
// completed, the paper's score (best so far, as `query best` ranks) and how its runs end (the final policy, the
// gaits held: issue 22), so that a winner is reported on both metrics. Ranked by the highest rung completed, then
// the score there; exact ties are marked. `--by final-policy` orders the rows by the median final policy at the
// highest rung completed instead (the rank stays the search's): the panels' rule for a baseline without a gait.
#include <algorithm>
#include <cmath>
#include <map>

#include "query_common.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/search/search.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {
namespace {

// The rows' order: the search's own (its rank), or by the final policy among the configurations that completed as
// many rungs (a short rung's few seeds are no match for the last rung's), those without one last.
void order_rows(Table& t, const std::vector<std::size_t>& rungs_completed, const std::vector<double>& final_policy,
                const std::string& by) {
  if (by != "final-policy") return;
  std::vector<std::size_t> order(t.rows.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto policy = [&](std::size_t i) { return std::isnan(final_policy[i]) ? -INFINITY : final_policy[i]; };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (rungs_completed[a] != rungs_completed[b]) return rungs_completed[a] > rungs_completed[b];
    return policy(a) > policy(b);
  });
  std::vector<std::vector<Cell>> rows;
  for (std::size_t i : order) rows.push_back(std::move(t.rows[i]));
  t.rows = std::move(rows);
}

int query_search(const QueryOptions& qo, std::string sweep, const std::string& by) {
  auto store = open_for_query(qo.db);
  sweep = sweep_or_only(store, qo.db, sweep);
  if (search::search_plans(store, sweep).empty())
    throw util::InputError("the sweep is not a search: none of its blocks has \"halving\"",
                           {qo.db, "--sweep", "\"" + sweep + "\"",
                            "a sweep with a halving block (`sprout query best` ranks the configurations of any sweep)"});
  Table t;
  auto standings = search::search_standings(store, sweep);
  const std::vector<search::Rank> ranks = search::rank_standings(standings);
  // A stage-wise search's configurations also give their race and the stages it fixed.
  const bool races = std::any_of(standings.begin(), standings.end(), [](const auto& s) { return s.race >= 0; });
  // Each configuration's runs at every rung, for the scores of the rung it completed last.
  report::Selection sel;
  sel.sweeps = {sweep};
  sel.gaits = true;
  std::map<std::string, report::Series> series_of;  // configuration id (of a rung's jobs) -> its best-so-far series
  for (report::Configuration& c : report::load_configurations(store, sel)) {
    const std::string id = c.id;
    series_of.emplace(id, report::make_series(std::move(c), report::Metric::best));
  }
  t.columns = {"rank", "tied_with", "block", "label", "state", "rung", "episodes", "seeds", "scores", "best_so_far",
               "final_policy", "final_policy_undiscounted", "gaits_end", "configuration"};
  if (races) t.columns.insert(t.columns.begin() + 3, {"race", "fixed"});
  t.defaults = {"rank",   "block",  "label",       "state",        "rung",
                "seeds",  "scores", "best_so_far", "final_policy", "gaits_end"};
  auto integer = [](std::int64_t v) { return Cell{Cell::Kind::integer, v, 0, ""}; };
  auto real = [](double v) { return std::isnan(v) ? Cell{} : Cell{Cell::Kind::real, 0, v, ""}; };
  auto text = [](const std::string& v) { return Cell{Cell::Kind::text, 0, 0, v}; };
  std::vector<std::size_t> rungs_completed;
  std::vector<double> final_policy;
  for (std::size_t i = 0; i < standings.size(); ++i) {
    const search::SearchStanding& s = standings[i];
    std::string scores;
    for (double v : s.scores) scores += (scores.empty() ? "" : " ") + (std::isnan(v) ? std::string("NaN") : std::to_string(v));
    // The highest rung it completed: its last score's.
    const auto found = s.scores.empty() ? series_of.end() : series_of.find(s.rung_ids.at(s.scores.size() - 1));
    const report::Series* done = found == series_of.end() ? nullptr : &found->second;
    const report::ConfigurationEnd end =
        done ? report::configuration_end(done->config.runs, done->config.episodes, done->config.env)
             : report::ConfigurationEnd{};
    // Exact ties are common (a plateau of the curve): tied_with names the first rank of this one's score.
    t.rows.push_back({integer(ranks[i].rank), ranks[i].tied_with ? integer(ranks[i].tied_with) : Cell{},
                      text(s.block), text(s.label), text(search::standing_state_name(s.state)), integer(s.rung),
                      integer(s.episodes), integer(s.seeds), text(scores),
                      real(done ? done->ranking.final_median : NAN), real(end.final_policy),
                      real(end.undiscounted), end.gaits < 0 ? Cell{} : integer(end.gaits), text(s.configuration)});
    if (races) t.rows.back().insert(t.rows.back().begin() + 3, {integer(s.race), text(s.fixed)});
    rungs_completed.push_back(s.scores.size());
    final_policy.push_back(end.final_policy);
  }
  order_rows(t, rungs_completed, final_policy, by);
  if (!qo.csv && !qo.json)
    std::fprintf(stderr, "sprout: %s\n",
                 by == "final-policy"
                     ? "ordered by the rungs completed, then the median final policy at the last of them (each run's "
                       "mean discounted test return over its last 10 % of episodes); rank: the search's own"
                     : "ranked by the rungs completed, then the search's own score at the last of them (its "
                       "halving.score of the halving.metric curve)");
  return emit(store, qo, t);
}

}  // namespace

void add_query_search(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options) {
  auto sweep = std::make_shared<std::string>();
  auto* search = query.add_subcommand(
      "search", "per configuration of a successive-halving search: the rung it reached, its score at each rung, "
                "whether it finished, runs, waits, was promoted or stopped, and at the last rung it completed its "
                "best-so-far score, final policy and gaits held at the end");
  auto by = std::make_shared<std::string>("search");
  search->add_option("--sweep", *sweep, "the sweep (default: the database's only one)");
  search->add_option("--by", *by, "search: the search's own ranking (default); final-policy: by the median final "
                                  "policy among the configurations that completed as many rungs")
      ->check(CLI::IsMember({"search", "final-policy"}));
  search->callback([&action, options, sweep, by] {
    action = [options, sweep, by] { return query_search(*options, *sweep, *by); };
  });
}

}  // namespace sprout::cli
