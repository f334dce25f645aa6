// `sprout query shocks --sweep S [--gait-return R]`: what each transfer did, per configuration of a sweep and
// transfer (issue 10): the runs that reached it, the median undiscounted test return just before and just after
// it, the median drop, and how many runs had a gait before it (test return >= R) and kept it (back to half of it
// within protocol::kShockWindow episodes). The per-run numbers are the transfer_shocks view.
#include <cmath>
#include <cstdio>

#include "query_common.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/figure.hpp"

namespace sprout::cli {
namespace {

struct ShockOptions {
  std::string sweep;
  double gait_return = report::kGaitReturn;
};

int query_shocks(const QueryOptions& qo, ShockOptions o) {
  auto store = open_for_query(qo.db);
  o.sweep = sweep_or_only(store, qo.db, o.sweep);
  report::Selection sel;
  sel.sweeps = {o.sweep};
  sel.gaits = true;
  Table t;
  t.columns = {"block", "label", "method", "plan", "transfer", "reached", "median_test_before", "median_test_after",
               "median_drop", "gaits_before", "gaits_kept", "walking_before", "walking_kept", "configuration"};
  t.defaults = {"block", "label", "plan", "reached", "median_drop", "gaits_kept"};
  auto real = [](double v) { return std::isnan(v) ? Cell{} : Cell{Cell::Kind::real, 0, v, ""}; };
  auto integer = [](std::int64_t v) { return Cell{Cell::Kind::integer, v, 0, ""}; };
  auto text = [](const std::string& v) { return Cell{Cell::Kind::text, 0, 0, v}; };
  auto measured = [&](int v) { return v < 0 ? Cell{} : integer(v); };
  for (const report::Configuration& c : report::load_configurations(store, sel)) {
    const std::optional<report::GaitRule> rule = report::default_gait_rule(c.env);
    for (const report::ShockSummary& s : report::summarize_shocks(c.runs, o.gait_return, rule ? &*rule : nullptr))
      t.rows.push_back({text(c.block), text(c.label), text(c.method), text(c.plan), integer(s.transfer),
                        integer(s.reached), real(s.median_before), real(s.median_after), real(s.median_drop),
                        integer(s.gaits_before), integer(s.gaits_kept), measured(s.walking_before),
                        measured(s.walking_kept), text(c.id)});
  }
  if (!qo.csv && !qo.json)
    std::fprintf(stderr, "sprout: undiscounted test returns; a negative drop is a rise; gaits: a test return >= %g "
                         "before the transfer (kept: back to half of it within %d episodes); walking: a gait by "
                         "distance (docs/results.md \"Gaits\") before it and again within the window\n",
                 o.gait_return, protocol::kShockWindow);
  return emit(store, qo, t);
}

}  // namespace

void add_query_shocks(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options) {
  auto o = std::make_shared<ShockOptions>();
  auto* shocks = query.add_subcommand(
      "shocks", "per configuration and transfer: median undiscounted test return before and after it, the median "
                "drop, and the gaits kept");
  shocks->add_option("--sweep", o->sweep, "the sweep (default: the database's only one)");
  shocks->add_option("--gait-return", o->gait_return,
                     "the undiscounted test return that counts as a gait (default 300, Half-Cheetah)")
      ->check(CLI::Range(-1e12, 1e12));
  shocks->callback([&action, options, o] { action = [options, o] { return query_shocks(*options, *o); }; });
}

}  // namespace sprout::cli
