// `sprout figure --db FILE (--sweep S [--configs ID,...] | --paper [--sweep S ...]) --out DIR`: median/quartile
// figures from a database (sprout_report). Per figure DIR/<name>.csv, .json and .svg, and .png when rsvg-convert is
// installed.
// --paper builds the panels of the paper's Figures 5 (no DL vs DL + EWC) and 6 (no DL vs DL + initialization) per
// env and algorithm from the jobs with a panel seed (0-59) of the named panel sweeps (or of the whole database),
// choosing per panel the configuration of each method with the best final median of the best curve (--plan
// ENV=PLAN pins the development plan). Naming the sweeps keeps a committed figure rebuildable byte for byte
// when later sweeps add configurations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "commands.hpp"
#include "query_common.hpp"
#include "report_options.hpp"
#include "sprout/search/search.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

struct FigureCommand {
  std::string db, out;
  std::vector<std::string> sweeps;  // one without --paper; with it, the panel sweeps to read (default: every job)
  bool paper = false, strict = false, png = true;
  std::vector<std::string> plans;  // ENV=PLAN
  std::vector<std::string> blocks;  // only the configurations of these grid blocks (empty: all)
  std::vector<std::string> configs;  // exactly these configurations (ids or unique prefixes), in this order
  ReportOptions report;
};

// Refuses (--strict) or warns about series whose results come from more than one build.
void check_series_builds(const std::vector<report::Figure>& figures, const FigureCommand& o) {
  int mixed = 0;
  for (const auto& f : figures)
    for (const auto& s : f.series)
      if (s.aggregate.builds.size() > 1) {
        ++mixed;
        std::fprintf(stderr, "sprout: %s: %s: %s mixes results of %zu builds\n", o.strict ? "error" : "warning",
                     f.name.c_str(), s.legend.c_str(), s.aggregate.builds.size());
      }
  if (mixed && o.strict)
    throw util::Error(std::to_string(mixed) + " series mix results of different builds (--strict)",
                      {o.db, "", "", "one build per configuration: re-run the other builds' jobs, or drop --strict"});
}

void write_figures(const std::vector<report::Figure>& figures, const FigureCommand& o) {
  check_series_builds(figures, o);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw util::InputError("cannot create the output directory (--out)", {o.out, "", "", ec.message()});
  const std::string converter = o.png ? report::png_converter() : "";
  if (o.png && converter.empty())
    std::fprintf(stderr, "sprout: note: rsvg-convert not found (Debian: librsvg2-bin): SVG only, no PNG\n");
  for (const report::Figure& f : figures) {
    const fs::path stem = fs::path(o.out) / f.name;
    util::write_file_atomically(stem.string() + ".csv", report::figure_csv(f));
    util::write_file_atomically(stem.string() + ".json", report::figure_json(f));
    util::write_file_atomically(stem.string() + ".svg", report::figure_svg(f));
    bool png = false;
    if (!converter.empty()) {
      png = report::convert_png(converter, stem.string() + ".svg", stem.string() + ".png");
      if (!png) std::fprintf(stderr, "sprout: warning: %s: rsvg-convert failed, no PNG\n", f.name.c_str());
    }
    std::printf("%s.{csv,json,svg%s}: %s\n", stem.c_str(), png ? ",png" : "", f.title.c_str());
    for (const report::Series& s : f.series) {
      const auto& r = s.aggregate.runs;
      std::printf("  %-48s final median %10.3f  max %10.3f at %lld", s.legend.c_str(), s.ranking.final_median,
                  s.ranking.max_median, static_cast<long long>(s.ranking.max_episode));
      if (r.running + r.pending) std::printf("  (%d unfinished left out)", r.running + r.pending);
      if (r.failed + r.cancelled) std::printf("  (%d failed or cancelled)", r.failed + r.cancelled);
      std::printf("\n");
    }
  }
  std::fflush(stdout);
}

// --- --paper ----------------------------------------------------------------------------------------------------

std::map<std::string, std::string> pinned_plans(const FigureCommand& o) {
  std::map<std::string, std::string> out;
  for (const auto& p : o.plans) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == p.size())
      throw util::InputError("bad --plan", {"", "--plan", p, "ENV=PLAN, e.g. half_cheetah=[][ankles][knees]"});
    out[p.substr(0, eq)] = p.substr(eq + 1);
  }
  return out;
}

// a > b, where NaN (no finished run yet) loses to any number.
bool better(double a, double b) { return !std::isnan(a) && (std::isnan(b) || a > b); }

// The candidate of `method` with the best final median of the best curve, or nullopt.
std::optional<report::Series> choose(const std::vector<report::Configuration>& configs, const std::string& env,
                                     const std::string& algorithm, const std::string& method,
                                     const std::map<std::string, std::string>& pins, report::Metric metric,
                                     int& candidates) {
  std::optional<report::Series> best;
  candidates = 0;
  const auto pin = pins.find(env);
  std::vector<std::string> plans;
  for (const auto& c : configs) {
    if (c.env != env || c.algorithm != algorithm || c.method != method) continue;
    plans.push_back(c.plan);
    if (method != "none" && pin != pins.end() && c.plan != pin->second) continue;
    ++candidates;
    report::Series chosen = report::make_series(c, report::Metric::best);
    if (!best || better(chosen.ranking.final_median, best->ranking.final_median)) best = std::move(chosen);
  }
  if (method != "none" && pin != pins.end() && !plans.empty() && candidates == 0) {
    std::string known;
    for (const auto& p : plans) known += (known.empty() ? "" : ", ") + p;
    throw util::InputError("no " + algorithm + " " + method + " configuration with the pinned plan (--plan)",
                           {"", "--plan", env + "=" + pin->second, "one of " + known});
  }
  if (best && metric != report::Metric::best) best = report::make_series(best->config, metric);
  return best;
}

std::vector<report::Figure> paper_figures(const std::vector<report::Configuration>& configs, const FigureCommand& o) {
  const auto pins = pinned_plans(o);
  std::vector<report::Figure> figures;
  for (const auto& [number, method] : {std::pair{5, "ewc"}, std::pair{6, "initialization"}})
    for (const char* env : {"half_cheetah", "humanoid"})
      for (const char* algorithm : {"ddpg", "nfac"}) {
        report::Figure f;
        f.name = "fig" + std::to_string(number) + "-" + env + "-" + algorithm;
        f.title = "Figure " + std::to_string(number) + ": " + report::display_name(env) + ", " +
                  report::display_name(algorithm);
        f.group = {{"env.name", env}, {"algorithm.name", algorithm}, {"transfer.method", method}};
        f.metric = o.report.metric;
        f.returns = o.report.returns;
        for (const std::string m : {"none", method}) {
          int candidates = 0;
          auto s = choose(configs, env, algorithm, m, pins, o.report.metric, candidates);
          if (!s) {
            std::printf("%s: %s: no run with a panel seed (0-59)\n", f.name.c_str(), report::method_legend(m).c_str());
            continue;
          }
          std::printf("%s: %s: configuration %s%s%s, final median of the best curve %.3f (best of %d)\n",
                      f.name.c_str(), report::method_legend(m).c_str(), s->config.id.substr(0, 12).c_str(),
                      s->config.plan.empty() ? "" : ", plan ", s->config.plan.c_str(), s->ranking.final_median,
                      candidates);
          if (s->aggregate.runs.completed < 60)
            std::fprintf(stderr, "sprout: warning: %s: %s has %d complete run(s); the paper has 60\n",
                         f.name.c_str(), report::method_legend(m).c_str(), s->aggregate.runs.completed);
          f.series.push_back(std::move(*s));
        }
        if (!f.series.empty()) figures.push_back(std::move(f));
      }
  if (figures.empty())
    throw util::InputError("no panel of Figures 5 and 6 has runs (--paper)",
                           {o.db, "", "", "jobs with seeds 0-59 of the sweeps in sweeps/paper/"});
  return figures;
}

// The configurations of the blocks named by --blocks (all without it); an unknown block is bad input.
std::vector<report::Configuration> only_blocks(std::vector<report::Configuration> configs, const FigureCommand& o) {
  if (o.blocks.empty()) return configs;
  for (const std::string& b : o.blocks)
    if (std::none_of(configs.begin(), configs.end(), [&](const auto& c) { return c.block == b; }))
      throw util::InputError("no configuration of the sweep is in this block (--blocks)",
                             {o.db, "--blocks", b, "a grid block of the sweep: see `sprout query configs`"});
  std::erase_if(configs, [&](const report::Configuration& c) {
    return std::find(o.blocks.begin(), o.blocks.end(), c.block) == o.blocks.end();
  });
  return configs;
}

// The configurations named by --configs, in that order (all without it): what the dashboard's figure page shows.
std::vector<report::Configuration> only_configs(std::vector<report::Configuration> configs, const FigureCommand& o) {
  if (o.configs.empty()) return configs;
  std::vector<report::Configuration> out;
  for (const std::string& p : o.configs) {
    std::vector<const report::Configuration*> match;
    for (const auto& c : configs)
      if (c.id.compare(0, p.size(), p) == 0) match.push_back(&c);
    if (match.size() != 1)
      throw util::InputError(match.empty() ? "no configuration of the sweep has this id (--configs)"
                                           : "more than one configuration has this id prefix (--configs)",
                             {o.db, "--configs", p,
                              "configuration ids or unique prefixes: see `sprout query configs`"});
    out.push_back(*match[0]);
  }
  return out;
}

// A search's configurations as one series each: its highest rung's (whose curve continues the rungs before),
// the label marked with where it stands ("stopped at rung 0, 80 episodes"). Other configurations are kept as they are.
// `cache` holds the curves the figure read, so that the standings do not read them again.
std::vector<report::Configuration> one_per_search_configuration(std::vector<report::Configuration> configs,
                                                                store::Store& store, const std::string& sweep,
                                                                search::SearchCache& cache) {
  std::vector<search::SearchStanding> standings;  // empty for a sweep without a halving block
  try {
    standings = search::search_standings(store, sweep, &cache);
  } catch (const util::InputError&) {  // a stored source that is no sweep file (databases of early versions)
  }
  if (standings.empty()) return configs;
  std::map<std::string, const search::SearchStanding*> top;  // highest rung's configuration id -> its standing
  for (const auto& s : standings) top[s.at_rung()] = &s;
  std::set<std::string> blocks;
  for (const auto& s : standings) blocks.insert(s.block);
  std::erase_if(configs, [&](const report::Configuration& c) { return blocks.count(c.block) && !top.count(c.id); });
  for (auto& c : configs) {
    const auto it = top.find(c.id);
    if (it == top.end()) continue;
    const search::SearchStanding& s = *it->second;
    const std::string state = search::standing_state_name(s.state);
    const std::string where = s.state == search::StandingState::finished ? state : state + " at rung " + std::to_string(s.rung);
    c.label += (c.label.empty() ? "" : " ") + ("[" + where + ", " + std::to_string(s.episodes) + " episodes]");
  }
  return configs;
}

int run_figure(const FigureCommand& o) {
  if (!o.paper && o.sweeps.size() != 1)
    throw util::InputError("give one --sweep S, or --paper (with any number of --sweep)",
                           {"", "--sweep", std::to_string(o.sweeps.size()) + " given", "one"});
  auto store = open_for_query(o.db);
  report::Selection sel;
  sel.returns = o.report.returns;
  sel.sweeps = o.sweeps;
  if (o.paper) {
    sel.max_seed = 59;
    if (o.sweeps.empty())
      std::fprintf(stderr, "sprout: note: --paper reads every job with a panel seed; name the panel sweeps with "
                           "--sweep to rebuild a figure from exactly them\n");
    write_figures(paper_figures(report::load_configurations(store, sel), o), o);
    return kExitOk;
  }
  search::SearchCache cache;
  if (!o.configs.empty()) {  // picked: as they are, a search's rungs too (as the dashboard shows them)
    auto configs = only_configs(only_blocks(report::load_configurations(store, sel), o), o);
    write_figures(report::make_figures(std::move(configs), o.report.figure_options()), o);
    return kExitOk;
  }
  auto configs = one_per_search_configuration(only_blocks(report::load_configurations(store, sel, &cache.curves), o),
                                             store, o.sweeps[0], cache);
  if (configs.empty()) throw util::InputError("the sweep has no jobs", {o.db, "", o.sweeps[0], ""});
  write_figures(report::make_figures(std::move(configs), o.report.figure_options()), o);
  return kExitOk;
}

}  // namespace

void register_figure_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<FigureCommand>();
  auto* cmd = app.add_subcommand(
      "figure", "median/quartile learning-curve figures (CSV, JSON, SVG, PNG) of a sweep, or the paper's panels");
  cmd->add_option("--db", o->db, "the Sprout database (opened read-only)")->required();
  cmd->add_option("--sweep", o->sweeps,
                  "the sweep: one figure per group (--group-by), a series per configuration; with --paper, the "
                  "panel sweeps to read (repeatable)");
  cmd->add_flag("--paper", o->paper,
                "the panels of Figures 5 and 6 from the jobs with a panel seed (0-59), of the --sweep given or all");
  cmd->add_option("--out", o->out, "the output directory (created)")->required();
  add_report_options(*cmd, o->report, "env.name,algorithm.name");
  cmd->add_option("--plan", o->plans, "with --paper: pin the development plan of an env, e.g. "
                                      "half_cheetah=[][ankles][knees] (repeatable)");
  cmd->add_option("--blocks", o->blocks, "with --sweep: only the configurations of these grid blocks")
      ->delimiter(',');
  cmd->add_option("--configs", o->configs, "with --sweep: exactly these configurations (ids or unique prefixes), "
                                          "in this order, a search's rungs each on its own (the dashboard's figure)")
      ->delimiter(',');
  cmd->add_flag("--strict", o->strict, "refuse series that mix results of different builds (default: a warning)");
  cmd->add_flag_callback("--no-png", [o] { o->png = false; }, "SVG only, even when rsvg-convert is installed");
  cmd->callback([&action, o] { action = [o] { return run_figure(*o); }; });
}

}  // namespace sprout::cli
