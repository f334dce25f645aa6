// `sprout query best --sweep S [--top K] [--group-by KEYS] [--by final|max|area|final-policy] [--emit-spec FILE]`: the
// configurations of a sweep ranked as the authors ranked them (sprout_report): the median curve's mean over the
// last 10 % of episodes ("final", the default: the paper's "best median of J over the testing phase"), its
// maximum, the area under it, or the median final policy (report/claims.hpp); a header line on stderr names the
// rule. A halving search's configuration is ranked once, at the highest rung it reached (the column rung), and
// exact ties are marked (tied_with). --emit-spec writes the winners as a sweep file whose blocks set every field of
// their spec, so that a plan or EWC setting chosen by a search feeds the next sweep.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "query_common.hpp"
#include "report_options.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/search/search.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::cli {
namespace {

struct BestOptions {
  std::string sweep;
  int top = 5;
  std::string by = "final";
  ReportOptions report;
  std::string emit_spec;
};

report::ConfigurationEnd end_of(const report::Series& s) {
  return report::configuration_end(s.config.runs, s.config.episodes, s.config.env);
}

double criterion(const report::Series& s, const std::string& by) {
  if (by == "max") return s.ranking.max_median;
  if (by == "area") return s.ranking.area;
  if (by == "final-policy") return end_of(s).final_policy;
  return s.ranking.final_median;
}

// What the table is ranked by, for its header line.
std::string ranking_rule(const BestOptions& o) {
  const std::string curve = "the median " + report::metric_label(o.report.metric, o.report.returns) + " curve";
  if (o.by == "max") return "the maximum of " + curve;
  if (o.by == "area") return "the area under " + curve;
  if (o.by == "final-policy")
    return std::string("the median over runs of the final policy (each run's mean ") +
           (o.report.returns == report::Returns::discounted ? "discounted" : "undiscounted") +
           " test return over its last 10 % of episodes)";
  return "the mean over the last 10 % of episodes of " + curve;
}

// The leaves of a spec as dotted keys (arrays are leaves; nulls and the seed are left out).
void flatten(const nlohmann::json& node, const std::string& prefix, nlohmann::ordered_json& out) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object()) flatten(it.value(), key, out);
    else if (!it.value().is_null() && key != "seed" && key != "spec_version") out[key] = it.value();
  }
}

std::string block_name(const std::string& group, int rank) {
  std::string out;
  for (char ch : group) {
    const bool ok = std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' || ch == '-';
    out += ok ? ch : '_';
  }
  return (out.empty() ? std::string("rank") : out.substr(0, 90) + "-rank") + std::to_string(rank);
}

void write_spec_file(const std::string& path, const std::string& sweep, const BestOptions& o,
                     const std::vector<std::pair<std::string, const report::Series*>>& winners) {
  nlohmann::ordered_json file;
  file["name"] = (sweep.substr(0, 95) + "-best");
  file["description"] = "the top " + std::to_string(o.top) + " configuration(s) of sweep " + sweep + " by " +
                        ranking_rule(o) + " (sprout query best)";
  file["grid"] = nlohmann::ordered_json::array();
  std::map<std::string, int> rank_in_group;
  for (const auto& [group, s] : winners) {
    nlohmann::ordered_json set = nlohmann::ordered_json::object();
    flatten(s->config.spec, "", set);
    file["grid"].push_back({{"name", block_name(group, ++rank_in_group[group])}, {"set", set}});
  }
  // One line per key of a block's "set" (arrays and all), so that a key is easy to move to "axes" or delete.
  std::string grid;
  for (std::size_t b = 0; b < file["grid"].size(); ++b) {
    const auto& block = file["grid"][b];
    grid += std::string(b ? ",\n" : "") + "    {\n      \"name\": " + block["name"].dump() + ",\n      \"set\": {\n";
    std::size_t k = 0;
    for (auto it = block["set"].begin(); it != block["set"].end(); ++it, ++k)
      grid += std::string(k ? ",\n" : "") + "        " + nlohmann::json(it.key()).dump() + ": " + it.value().dump();
    grid += "\n      }\n    }";
  }
  const std::string text =
      "// Written by `sprout query best --sweep " + sweep + " --emit-spec`: each block sets every field of one\n"
      "// winner's job spec. Add \"seeds\" (e.g. {\"from\": 0, \"to\": 59}), and move a key from \"set\" to \"axes\"\n"
      "// to vary it (a key may not be in both). Without seeds each block is its winner's seed-0 job.\n{\n"
      "  \"name\": " + file["name"].dump() + ",\n  \"description\": " + file["description"].dump() +
      ",\n  \"grid\": [\n" + grid + "\n  ]\n}\n";
  util::write_file_atomically(path, text);
}

int query_best(const QueryOptions& qo, BestOptions o) {
  auto store = open_for_query(qo.db);
  o.sweep = sweep_or_only(store, qo.db, o.sweep);
  report::Selection sel;
  sel.sweeps = {o.sweep};
  sel.returns = o.report.returns;
  sel.gaits = true;  // how the runs end: the undiscounted final policy and the gaits held
  report::FigureOptions fo = o.report.figure_options();
  std::vector<report::Figure> groups = report::make_figures(report::load_configurations(store, sel), fo);
  // A halving search's configurations once each, at the highest rung each reached (its continuations to lower
  // rungs have other configuration ids and shorter curves); blocks without a search as they are.
  std::set<std::string> search_blocks;
  std::map<std::string, int> rung_of;  // highest rung's configuration id -> that rung
  for (const search::SearchStanding& st : search::search_standings(store, o.sweep)) {
    search_blocks.insert(st.block);
    rung_of[st.at_rung()] = st.rung;
  }
  const auto shown = [&](const report::Series& s) {
    return !search_blocks.count(s.config.block) || rung_of.count(s.config.id);
  };
  Table t;
  t.columns = {"group", "rank", "block", "label", "method", "plan", "runs", "diverged", "left_out",
               "final_median", "max_median", "max_episode", "area", "final_policy_median",
               "final_policy_undiscounted_median", "gaits_end", "tied_with", "rung", "configuration"};
  t.defaults = {"group", "rank", "block", "label", "runs", "final_median", "final_policy_median", "gaits_end"};
  std::vector<std::pair<std::string, const report::Series*>> winners;
  int left_out = 0;
  for (const report::Figure& g : groups) {
    // Each series' score once: --by final-policy takes a median over its runs.
    std::vector<std::pair<double, const report::Series*>> ranked;
    for (const report::Series& s : g.series)
      if (shown(s)) ranked.emplace_back(criterion(s, o.by), &s);
    std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
      if (std::isnan(a.first) != std::isnan(b.first)) return std::isnan(b.first);
      return a.first > b.first;
    });
    const std::string group = g.name;
    std::size_t first_equal = 0;  // the first rank of the current score: tied_with (exact ties are common, a plateau)
    for (std::size_t i = 0; i < ranked.size() && static_cast<int>(i) < o.top; ++i) {
      const auto& [score, series] = ranked[i];
      const report::Series& s = *series;
      if (i > 0 && ranked[i - 1].first != score) first_equal = i;
      const bool tied = first_equal < i || (i + 1 < ranked.size() && ranked[i + 1].first == score);
      const auto& runs = s.aggregate.runs;
      const report::ConfigurationEnd ends = end_of(s);
      left_out += runs.running + runs.pending;
      auto real = [](double v) { return std::isnan(v) ? Cell{} : Cell{Cell::Kind::real, 0, v, ""}; };
      auto integer = [](std::int64_t v) { return Cell{Cell::Kind::integer, v, 0, ""}; };
      auto text = [](const std::string& v) { return Cell{Cell::Kind::text, 0, 0, v}; };
      t.rows.push_back({text(group), integer(static_cast<std::int64_t>(i) + 1), text(s.config.block),
                        text(s.config.label), text(s.config.method), text(s.config.plan), integer(runs.used),
                        integer(runs.diverged), integer(runs.running + runs.pending + runs.failed + runs.cancelled),
                        real(s.ranking.final_median), real(s.ranking.max_median), integer(s.ranking.max_episode),
                        real(s.ranking.area), real(ends.final_policy),
                        real(ends.undiscounted), ends.gaits < 0 ? Cell{} : integer(ends.gaits),
                        tied ? integer(static_cast<std::int64_t>(first_equal) + 1) : Cell{},
                        rung_of.count(s.config.id) ? integer(rung_of[s.config.id]) : Cell{}, text(s.config.id)});
      winners.emplace_back(group, &s);
    }
  }
  if (!qo.csv && !qo.json) std::fprintf(stderr, "sprout: ranked by %s\n", ranking_rule(o).c_str());
  if (left_out > 0)
    std::fprintf(stderr, "sprout: note: %d unfinished run(s) of the ranked configurations are left out\n", left_out);
  const int code = emit(store, qo, t);
  if (!o.emit_spec.empty()) {
    if (winners.empty())
      throw util::InputError("nothing to emit: the sweep has no configuration", {qo.db, "", o.sweep, ""});
    write_spec_file(o.emit_spec, o.sweep, o, winners);
    std::fprintf(stderr, "sprout: wrote %zu winner(s) to %s\n", winners.size(), o.emit_spec.c_str());
  }
  return code;
}

}  // namespace

void add_query_best(CLI::App& query, Action& action, std::shared_ptr<QueryOptions> options) {
  auto o = std::make_shared<BestOptions>();
  auto* best = query.add_subcommand(
      "best", "rank a sweep's configurations by their median curve (per group); --emit-spec writes the winners");
  best->add_option("--sweep", o->sweep, "the sweep (default: the database's only one)");
  best->add_option("--top", o->top, "winners per group")->check(CLI::Range(1, 1000000));
  best->add_option("--by", o->by, "final: the median curve's mean over the last 10 % of episodes (default); max: "
                                  "its maximum; area: the area under it; final-policy: the median over runs of "
                                  "their mean test return over the last 10 % of episodes")
      ->check(CLI::IsMember({"final", "max", "area", "final-policy"}));
  add_report_options(*best, o->report, /*group_by_default=*/"env.name,algorithm.name");
  best->add_option("--emit-spec", o->emit_spec, "write the winners as a sweep file (a block per winner)");
  best->callback([&action, options, o] { action = [options, o] { return query_best(*options, *o); }; });
}

}  // namespace sprout::cli
