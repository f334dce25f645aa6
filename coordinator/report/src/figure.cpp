#include "sprout/report/figure.hpp"

#include <charconv>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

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

std::string legend_of(const Series& s, bool disambiguate) {
  std::string legend = method_legend(s.config.method);
  if (disambiguate)  // the assignment label, else the grid block, else the configuration id
    legend += ", " + (!s.config.label.empty() ? s.config.label
                      : !s.config.block.empty() ? s.config.block
                                                : s.config.id.substr(0, 8));
  legend += " (n = " + std::to_string(s.aggregate.runs.used);
  if (s.aggregate.runs.diverged) legend += ", " + std::to_string(s.aggregate.runs.diverged) + " diverged";
  return legend + ")";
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
  s.legend = legend_of(s, false);
  return s;
}

std::vector<Figure> make_figures(std::vector<Configuration> configs, const FigureOptions& options) {
  std::vector<Figure> figures;
  std::map<std::vector<std::string>, std::size_t> index;  // group values -> figure
  for (Configuration& c : configs) {
    std::vector<std::string> values;
    for (const auto& key : options.group_by) values.push_back(spec_text(c, key));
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
    figures[it->second].series.push_back(make_series(std::move(c), options.metric));
  }
  for (Figure& f : figures) {
    std::map<std::string, int> uses;
    for (const Series& s : f.series) ++uses[method_legend(s.config.method)];
    for (Series& s : f.series) s.legend = legend_of(s, uses[method_legend(s.config.method)] > 1);
  }
  return figures;
}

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
