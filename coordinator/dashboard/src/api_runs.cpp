// The runs browser's endpoints (API.md): /api/configurations, a sweep's configurations with each one's value on
// every axis the sweep varies, and /api/configuration, one configuration with its runs at each rung. A search's
// configuration is one row, whatever rungs it ran: its scores and runs are its highest rung's.
#include <algorithm>
#include <map>
#include <optional>
#include <set>

#include "api_detail.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/load.hpp"

namespace sprout::dashboard {
namespace {

using json = nlohmann::json;
using namespace detail;

// The dotted keys of a spec's leaves (arrays are leaves), the seed and the spec version left out.
void leaf_keys(const json& node, const std::string& prefix, std::set<std::string>& out) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object()) leaf_keys(it.value(), key, out);
    else if (key != "seed" && key != "spec_version") out.insert(key);
  }
}

constexpr const char* kPlanKey = "development.plan";

// Each row's value on every axis the sweep varies. The axes of its blocks (and their plans) read from each
// configuration's assignment label (sweep::assignment_values: the value as the sweep file gives it, not its
// expansion: pi+ 0.25, not one per stage); then any key the blocks set whose values differ between the rows (a
// sweep stored without its file: any spec key whose values differ).
struct Axes {
  std::vector<std::string> keys;  // varied: two or more values among the rows (the plan as "plan")
  std::vector<json> values;       // per row, {key: value}
};

Axes axes_of(store::Store& store, const std::string& sweep, const std::vector<const report::Configuration*>& rows) {
  std::optional<sweep::SweepFile> file;
  try {
    file = search::stored_sweep(store, sweep);
  } catch (const util::InputError&) {
  }
  std::vector<std::string> declared;
  Axes out;
  for (const auto* c : rows) {
    json values = json::object();
    if (file)
      for (const auto& block : file->grid)
        if (block.name == c->block)
          for (auto& [key, value] : sweep::assignment_values(block, c->label)) {
            if (std::find(declared.begin(), declared.end(), key) == declared.end()) declared.push_back(key);
            values[key] = std::move(value);
          }
    out.values.push_back(std::move(values));
  }
  // Other keys: those the blocks set (the defaults of one algorithm's parameters differ from another's, but only
  // the algorithm was chosen); without the file, every leaf of the specs.
  std::set<std::string> keys;
  if (file)
    for (const auto& block : file->grid)
      for (const auto& a : block.set) keys.insert(a.key);
  else
    for (const auto* c : rows) leaf_keys(c->spec, "", keys);
  std::vector<std::string> others;
  const auto declared_has = [&](const std::string& key) {
    return std::find(declared.begin(), declared.end(), key) != declared.end();
  };
  for (const std::string& key : keys) {
    if (declared_has(key)) continue;
    // A key that holds others in some specs (null in a no-DL spec, an object in a DL one): its leaves tell.
    const auto next = keys.upper_bound(key);
    if (next != keys.end() && next->rfind(key + ".", 0) == 0) continue;
    // An algorithm's parameter is compared among its own configurations: another algorithm's defaults differ.
    const bool per_algorithm = key.rfind("algorithm.params.", 0) == 0;
    std::map<std::string, json> first;  // per algorithm (or one group)
    bool varied = false;
    for (std::size_t i = 0; i < rows.size() && !varied; ++i) {
      json value = report::spec_value(*rows[i], key);
      const auto [at, added] = first.try_emplace(per_algorithm ? rows[i]->algorithm : "", value);
      varied = !added && at->second != value;
    }
    if (!varied) continue;
    if (key == kPlanKey) {
      if (!declared_has("plan")) declared.insert(declared.begin(), "plan");
    } else {
      others.push_back(key);
    }
  }
  // A block without an axis another block has: the value its spec holds.
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (const std::string& key : declared)
      if (!out.values[i].contains(key) || out.values[i][key].is_null())
        out.values[i][key] = key == "plan" ? json(rows[i]->plan) : report::spec_value(*rows[i], key);
    for (const std::string& key : others) out.values[i][key] = report::spec_value(*rows[i], key);
  }
  for (const std::string& key : declared) {
    std::set<std::string> distinct;
    for (const json& v : out.values) distinct.insert(v[key].dump());
    if (distinct.size() > 1) out.keys.push_back(key);
  }
  out.keys.insert(out.keys.end(), others.begin(), others.end());
  for (json& v : out.values) {
    json kept = json::object();
    for (const std::string& key : out.keys) kept[key] = v[key];
    v = std::move(kept);
  }
  return out;
}

// A search's configurations by the id of each rung's jobs, and their ranks (search::rank_standings: the CLI's).
struct Searched {
  std::vector<search::SearchStanding> standings;  // ranked
  std::vector<search::Rank> ranks;
  std::map<std::string, std::size_t> by_rung_id;  // any rung's configuration id -> index in standings
};

Searched searched(std::vector<search::SearchStanding> standings) {
  Searched out;
  out.ranks = search::rank_standings(standings);
  out.standings = std::move(standings);
  for (std::size_t i = 0; i < out.standings.size(); ++i)
    for (const std::string& id : out.standings[i].rung_ids) out.by_rung_id[id] = i;
  return out;
}

json search_fields(const Searched& s, std::size_t i) {
  const search::SearchStanding& st = s.standings[i];
  return {{"rank", s.ranks[i].rank}, {"tied_with", s.ranks[i].tied_with ? json(s.ranks[i].tied_with) : json()},
          {"rung", st.rung}, {"rung_episodes", st.episodes}, {"search_state", search::standing_state_name(st.state)},
          {"race", st.race < 0 ? json() : json(st.race)}, {"at_rung", st.at_rung()}, {"rung_ids", st.rung_ids},
          {"scores", numbers(st.scores)}, {"score", st.scores.empty() ? json() : score(st.scores.back())}};
}

// The scores and run counts of a configuration's series.
json series_fields(const report::Series& s) {
  const auto& r = s.aggregate.runs;
  const bool scored = r.used > 0;
  return {{"episodes", s.config.episodes}, {"seeds", s.config.runs.size()}, {"done", r.completed},
          {"diverged", r.diverged}, {"running", r.running}, {"pending", r.pending}, {"failed", r.failed},
          {"cancelled", r.cancelled}, {"final", scored ? score(s.ranking.final_median) : json()},
          {"max", scored ? score(s.ranking.max_median) : json()},
          {"max_episode", scored ? json(s.ranking.max_episode) : json()},
          {"area", scored ? score(s.ranking.area) : json()},
          {"final_policy", scored ? score(s.final_policy.median) : json()}};
}

const json kNoSearch = {{"rank", nullptr}, {"tied_with", nullptr}, {"rung", nullptr}, {"rung_episodes", nullptr},
                        {"search_state", nullptr}, {"race", nullptr}, {"at_rung", nullptr}, {"rung_ids", nullptr},
                        {"scores", nullptr}, {"score", nullptr}};

// The configurations shown as rows: a search's at its first rung (continuations folded in), any other as it is.
std::vector<const report::Series*> rows_of(const std::vector<report::Series>& all, const Searched& s) {
  std::vector<const report::Series*> out;
  for (const auto& series : all) {
    const auto it = s.by_rung_id.find(series.config.id);
    if (it == s.by_rung_id.end() || s.standings[it->second].configuration == series.config.id) out.push_back(&series);
  }
  return out;
}

// What both endpoints read of a sweep: its series by configuration id, the rows (a search's configurations folded),
// their axes, and the search's ranked standings.
struct SweepRows {
  Searched search;
  std::map<std::string, const report::Series*> by_id;
  std::vector<const report::Series*> rows;
  Axes axes;
};

SweepRows sweep_rows(store::Store& store, const std::string& sweep, const std::vector<report::Series>& all,
                     std::vector<search::SearchStanding> standings) {
  SweepRows out{searched(std::move(standings)), {}, {}, {}};
  for (const auto& series : all) out.by_id[series.config.id] = &series;
  out.rows = rows_of(all, out.search);
  std::vector<const report::Configuration*> configs;
  for (const auto* r : out.rows) configs.push_back(&r->config);
  out.axes = axes_of(store, sweep, configs);
  return out;
}

}  // namespace

json Api::configurations(const Params& params) {
  auto store = connect();
  const std::string& sweep = sweep_param(*store, params);
  const auto cached = aggregated(*store, sweep);
  const bool is_search = !plans_of(*store, sweep).empty();
  const SweepRows v = sweep_rows(*store, sweep, cached->paper,
                                 is_search ? standings(*store, sweep) : std::vector<search::SearchStanding>{});
  const Searched& s = v.search;
  json out = {{"sweep", sweep}, {"search", is_search}, {"axes", v.axes.keys}, {"configurations", json::array()}};
  for (std::size_t i = 0; i < v.rows.size(); ++i) {
    const auto& c = v.rows[i]->config;
    json e = {{"id", c.id}, {"block", c.block}, {"label", c.label}, {"env", c.env}, {"algorithm", c.algorithm},
              {"method", c.method}, {"plan", c.plan}, {"axes", v.axes.values[i]}};
    const auto it = s.by_rung_id.find(c.id);
    // A search's configuration scores at its highest rung: its longest curves.
    const report::Series* shown = it == s.by_rung_id.end() ? v.rows[i] : v.by_id.at(s.standings[it->second].at_rung());
    e.update(series_fields(*shown));
    e.update(it == s.by_rung_id.end() ? kNoSearch : search_fields(s, it->second));
    out["configurations"].push_back(std::move(e));
  }
  return out;
}

json Api::configuration(const Params& params) {
  auto store = connect();
  const std::string& sweep = sweep_param(*store, params);
  const std::string& given = required(params, "id");
  if (!is_id_prefix(given, 6)) throw ApiError(400, "parameter id: \"" + given + "\" is not 6 to 32 hex digits");
  const auto cached = aggregated(*store, sweep);
  const report::Series& match = series_with_prefix(cached->paper, given, sweep, "id");
  const bool is_search = !plans_of(*store, sweep).empty();
  const SweepRows v = sweep_rows(*store, sweep, cached->paper,
                                 is_search ? standings(*store, sweep) : std::vector<search::SearchStanding>{});
  const Searched& s = v.search;
  const auto& by_id = v.by_id;
  // A rung's continuation names its search configuration: the page is the same.
  const auto it = s.by_rung_id.find(match.config.id);
  const report::Series& first = it == s.by_rung_id.end() ? match : *by_id.at(s.standings[it->second].configuration);
  const auto& c = first.config;
  json row_axes = json::object();
  for (std::size_t i = 0; i < v.rows.size(); ++i)
    if (&v.rows[i]->config == &c) row_axes = v.axes.values[i];
  json out = {{"sweep", sweep}, {"id", c.id}, {"block", c.block}, {"label", c.label}, {"env", c.env},
              {"algorithm", c.algorithm}, {"method", c.method}, {"plan", c.plan}, {"axes", row_axes},
              {"spec", c.spec}, {"search", it == s.by_rung_id.end() ? json() : search_fields(s, it->second)},
              {"rungs", json::array()}};
  std::vector<std::string> ids = {c.id};
  if (it != s.by_rung_id.end()) ids = s.standings[it->second].rung_ids;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto found = by_id.find(ids[k]);
    if (found == by_id.end()) continue;
    const report::Series& series = *found->second;
    json runs = json::array();
    for (const report::Run& r : series.config.runs) {
      const bool finished = r.state == report::RunState::completed || r.state == report::RunState::diverged;
      runs.push_back({{"job_id", r.job_id}, {"seed", r.seed}, {"state", report::run_state_name(r.state)},
                      {"final_policy", finished ? score(report::final_policy(r, series.config.episodes)) : json()},
                      {"received", r.received > 0 ? json(r.received) : json()}});
    }
    json rung = {{"rung", it == s.by_rung_id.end() ? json() : json(k)}, {"configuration", ids[k]}};
    rung.update(series_fields(series));
    rung["runs"] = std::move(runs);
    out["rungs"].push_back(std::move(rung));
  }
  return out;
}

}  // namespace sprout::dashboard
