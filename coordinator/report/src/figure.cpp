#include "sprout/report/figure.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "sprout/util/files.hpp"

namespace sprout::report {
namespace {

std::string number(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json json_numbers(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(json_number(x));
  return out;
}

// File-name safe: [A-Za-z0-9._-], the rest as '_'.
std::string file_stem(const std::string& s) {
  std::string out;
  for (char ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '-';
    out += ok ? ch : '_';
  }
  return out.empty() ? "figure" : out;
}

std::string legend_of(const Series& s) {
  std::string legend = method_legend(s.config.method);
  if (!s.distinction.empty()) legend += ", " + s.distinction;
  legend += " (n = " + std::to_string(s.aggregate.runs.used);
  if (s.aggregate.runs.diverged) legend += ", " + std::to_string(s.aggregate.runs.diverged) + " diverged";
  return legend + ")";
}

// What tells each of `members` (series of one method in one figure) apart from the others: see label_series.
void distinguish(std::vector<Series>& series, const std::vector<std::size_t>& members) {
  std::set<std::string> blocks;
  std::set<std::size_t> budgets;
  std::vector<std::string> keys;  // in order of first appearance
  std::vector<std::map<std::string, std::string>> values;
  for (std::size_t i : members) {
    const Configuration& c = series[i].config;
    blocks.insert(c.block);
    budgets.insert(c.episodes);
    auto& v = values.emplace_back();
    for (auto& [key, value] : axis_values(c.label)) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
      v.emplace(key, value);
    }
  }
  std::vector<std::string> differing;  // keys whose value (or absence) is not the same in all members
  for (const std::string& key : keys) {
    std::set<std::string> seen;
    for (const auto& v : values) seen.insert(v.count(key) ? "=" + v.at(key) : "");
    if (seen.size() > 1) differing.push_back(key);
  }
  std::map<std::string, int> short_uses;
  for (const std::string& key : differing) ++short_uses[short_key(key)];
  std::map<std::string, int> uses;
  for (std::size_t m = 0; m < members.size(); ++m) {
    const Configuration& c = series[members[m]].config;
    std::vector<std::string> parts;
    if (blocks.size() > 1 && !c.block.empty()) parts.push_back(c.block);
    std::string axes;
    for (const std::string& key : differing)
      if (const auto it = values[m].find(key); it != values[m].end()) {
        const std::string name = short_uses[short_key(key)] > 1 || key.empty() ? key : short_key(key);
        axes += (axes.empty() ? "" : " ") + (name.empty() ? it->second : name + "=" + it->second);
      }
    if (!axes.empty()) parts.push_back(axes);
    if (budgets.size() > 1) parts.push_back(std::to_string(c.episodes) + " episodes");
    std::string text;
    for (const auto& p : parts) text += (text.empty() ? "" : ", ") + p;
    series[members[m]].distinction = text;
    ++uses[text];
  }
  for (std::size_t i : members)  // nothing else tells them apart
    if (uses[series[i].distinction] > 1)
      series[i].distinction += (series[i].distinction.empty() ? "" : ", ") + series[i].config.id.substr(0, 8);
}

}  // namespace

std::string method_legend(const std::string& method) {
  if (method == "none") return "no DL";
  if (method == "initialization") return "DL + initialization";
  if (method == "ewc") return "DL + EWC";
  return "DL + " + method;
}

std::string display_name(const std::string& value) {
  if (value == "half_cheetah") return "Half-Cheetah";
  if (value == "humanoid") return "Humanoid";
  if (value == "ddpg") return "DDPG";
  if (value == "nfac") return "NFAC(\u03bb)";
  return value;
}

std::string metric_label(Metric metric, Returns returns) {
  const std::string kind = returns == Returns::discounted ? "discounted" : "undiscounted";
  switch (metric) {
    case Metric::best: return "best " + kind + " test return so far";
    case Metric::test: return kind + " test return";
    case Metric::train: return kind + " training return";
  }
  return kind;
}

Series make_series(Configuration config, Metric metric) {
  Series s;
  s.aggregate = aggregate(config.runs, metric, config.episodes);
  s.ranking = rank(s.aggregate.band);
  std::vector<double> finals;
  for (const Run& r : config.runs)
    if (r.state == RunState::completed || r.state == RunState::diverged) finals.push_back(final_policy(r, config.episodes));
  s.final_policy = quartiles(finals);
  s.config = std::move(config);
  s.legend = legend_of(s);
  return s;
}

std::vector<std::pair<std::string, std::string>> axis_values(const std::string& label) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t start = 0;
  while (start < label.size()) {
    std::size_t end = label.find(' ', start);
    if (end == std::string::npos) end = label.size();
    const std::string token = label.substr(start, end - start);
    start = end + 1;
    if (token.empty()) continue;
    const auto eq = token.find('=');
    if (eq == std::string::npos || eq == 0) {  // a value with a space in it ("[1, 2]") goes on
      if (out.empty()) out.emplace_back("", token);
      else out.back().second += " " + token;
      continue;
    }
    out.emplace_back(token.substr(0, eq), token.substr(eq + 1));
  }
  return out;
}

std::string short_key(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

void label_series(std::vector<Series>& series) {
  std::map<std::string, std::vector<std::size_t>> by_method;
  for (std::size_t i = 0; i < series.size(); ++i) {
    series[i].distinction.clear();
    by_method[method_legend(series[i].config.method)].push_back(i);
  }
  for (const auto& [method, members] : by_method)
    if (members.size() > 1) distinguish(series, members);
  for (Series& s : series) s.legend = legend_of(s);
}

std::vector<Figure> make_figures(std::vector<Configuration> configs, const FigureOptions& options) {
  std::vector<Series> series;
  series.reserve(configs.size());
  for (Configuration& c : configs) series.push_back(make_series(std::move(c), options.metric));
  return group_series(std::move(series), options);
}

std::vector<Figure> group_series(std::vector<Series> series, const FigureOptions& options) {
  std::vector<Figure> figures;
  std::map<std::vector<std::string>, std::size_t> index;  // group values -> figure
  for (Series& s : series) {
    std::vector<std::string> values;
    for (const auto& key : options.group_by) values.push_back(spec_text(s.config, key));
    auto [it, fresh] = index.emplace(values, figures.size());
    if (fresh) {
      Figure f;
      f.metric = options.metric;
      f.returns = options.returns;
      std::string stem, title;
      for (std::size_t i = 0; i < values.size(); ++i) {
        f.group.emplace_back(options.group_by[i], values[i]);
        stem += (i ? "-" : "") + values[i];
        const bool named = options.group_by[i] == "env.name" || options.group_by[i] == "algorithm.name";
        title += (i ? ", " : "") + (named ? display_name(values[i]) : options.group_by[i] + " = " + values[i]);
      }
      f.name = file_stem(stem);
      f.title = title.empty() ? "all configurations" : title;
      figures.push_back(std::move(f));
    }
    figures[it->second].series.push_back(std::move(s));
  }
  for (Figure& f : figures) label_series(f.series);
  return figures;
}

bool convert_png(const std::string& converter, const std::string& svg, const std::string& png) {
  namespace fs = std::filesystem;
  const std::string tmp = png + ".tmp";
  if (!util::run_program(converter, {converter, "--zoom", "2", "--background-color", "white", "-o", tmp, svg})) {
    std::error_code ec;
    fs::remove(tmp, ec);
    return false;
  }
  fs::rename(tmp, png);
  return true;
}

std::string png_converter() { return util::find_program("rsvg-convert"); }

std::string figure_csv(const Figure& figure) {
  std::string out = "figure,series,configuration,method,plan,episode,n,median,q1,q3,mean,min,max\n";
  auto quoted = [](const std::string& s) {
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  for (const Series& s : figure.series) {
    const Band& b = s.aggregate.band;
    const std::string prefix = quoted(figure.name) + "," + quoted(s.legend) + "," + s.config.id + "," +
                               s.config.method + "," + quoted(s.config.plan) + ",";
    for (std::size_t e = 0; e < b.size(); ++e)
      out += prefix + std::to_string(e) + "," + std::to_string(b.n[e]) + "," + number(b.median[e]) + "," +
             number(b.q1[e]) + "," + number(b.q3[e]) + "," + number(b.mean[e]) + "," + number(b.min[e]) + "," +
             number(b.max[e]) + "\n";
  }
  return out;
}

std::string figure_json(const Figure& figure) {
  nlohmann::ordered_json j;
  j["figure"] = figure.name;
  j["title"] = figure.title;
  nlohmann::ordered_json group = nlohmann::ordered_json::object();
  for (const auto& [k, v] : figure.group) group[k] = v;
  j["group"] = group;
  j["metric"] = metric_name(figure.metric);
  j["returns"] = figure.returns == Returns::discounted ? "discounted" : "undiscounted";
  j["y_label"] = metric_label(figure.metric, figure.returns);
  j["series"] = nlohmann::ordered_json::array();
  for (const Series& s : figure.series) {
    const Aggregate& a = s.aggregate;
    nlohmann::ordered_json o;
    o["legend"] = s.legend;
    o["configuration"] = s.config.id;
    o["block"] = s.config.block;
    o["label"] = s.config.label;
    o["method"] = s.config.method;
    o["plan"] = s.config.plan;
    o["episodes"] = s.config.episodes;
    o["runs"] = {{"used", a.runs.used},       {"completed", a.runs.completed}, {"diverged", a.runs.diverged},
                 {"running", a.runs.running}, {"pending", a.runs.pending},     {"failed", a.runs.failed},
                 {"cancelled", a.runs.cancelled}};
    nlohmann::ordered_json seeds = nlohmann::ordered_json::array(), diverged = nlohmann::ordered_json::array();
    for (const Run& r : s.config.runs) {
      if (r.state == RunState::completed || r.state == RunState::diverged) seeds.push_back(r.seed);
      if (r.state == RunState::diverged)
        diverged.push_back({{"seed", r.seed}, {"job", r.job_id}, {"episode", r.diverged_episode.value_or(-1)}});
    }
    o["seeds"] = seeds;
    o["diverged"] = diverged;
    o["builds"] = std::vector<std::string>(a.builds.begin(), a.builds.end());
    o["transfers"] = nlohmann::ordered_json::array();
    for (const TransferMoment& t : a.transfers)
      o["transfers"].push_back({{"transfer", t.transfer}, {"reached", t.reached}, {"mean", t.mean},
                                {"q1", t.q1}, {"median", t.median}, {"q3", t.q3}});
    o["shocks"] = nlohmann::ordered_json::array();  // undiscounted test returns, whatever the figure plots
    for (const ShockSummary& k : summarize_shocks(s.config.runs))
      o["shocks"].push_back({{"transfer", k.transfer}, {"reached", k.reached},
                             {"median_test_before", json_number(k.median_before)},
                             {"median_test_after", json_number(k.median_after)},
                             {"median_drop", json_number(k.median_drop)}, {"gaits_before", k.gaits_before},
                             {"gaits_kept", k.gaits_kept}});
    o["ranking"] = {{"max_median", json_number(s.ranking.max_median)}, {"max_episode", s.ranking.max_episode},
                    {"final_median", json_number(s.ranking.final_median)}, {"area", s.ranking.area}};
    // The policy the runs end with (report/claims.hpp), in the figure's returns, whatever the metric plotted.
    o["final_policy"] = {{"n", s.final_policy.n}, {"q1", json_number(s.final_policy.q1)},
                         {"median", json_number(s.final_policy.median)}, {"q3", json_number(s.final_policy.q3)}};
    o["spec"] = s.config.spec;
    o["n"] = a.band.n;
    o["median"] = json_numbers(a.band.median);
    o["q1"] = json_numbers(a.band.q1);
    o["q3"] = json_numbers(a.band.q3);
    o["mean"] = json_numbers(a.band.mean);
    o["min"] = json_numbers(a.band.min);
    o["max"] = json_numbers(a.band.max);
    j["series"].push_back(std::move(o));
  }
  return j.dump(1) + "\n";
}

}  // namespace sprout::report
