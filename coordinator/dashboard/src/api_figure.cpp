// GET /api/figure and its downloads: a sweep's picked configurations grouped into figures per env and algorithm
// by report::group_series, as `sprout figure` groups them, each series labelled by what tells it apart in its
// figure; and each figure as the CSV, SVG and PNG files that `sprout figure` writes (the same report functions).
#include <algorithm>
#include <fstream>

#include "api_detail.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/util/files.hpp"

namespace sprout::dashboard {
namespace {

using json = nlohmann::json;
using namespace detail;

constexpr std::size_t kMaxPicked = 100;

json series_json(const report::Series& s, std::size_t figure) {
  json transfers = json::array();
  for (const auto& t : s.aggregate.transfers)
    transfers.push_back({{"transfer", t.transfer}, {"reached", t.reached}, {"median", t.median}, {"mean", t.mean}});
  const auto& c = s.config;
  const auto& r = s.aggregate.runs;
  return {{"id", c.id}, {"figure", figure}, {"legend", s.legend}, {"distinction", s.distinction},
          {"block", c.block}, {"label", c.label}, {"env", c.env}, {"algorithm", c.algorithm}, {"method", c.method},
          {"plan", c.plan}, {"episodes", c.episodes}, {"n", r.used},
          {"runs", {{"completed", r.completed}, {"diverged", r.diverged}, {"running", r.running},
                    {"pending", r.pending}, {"failed", r.failed}, {"cancelled", r.cancelled}}},
          {"median", numbers(s.aggregate.band.median)}, {"q1", numbers(s.aggregate.band.q1)},
          {"q3", numbers(s.aggregate.band.q3)}, {"transfers", transfers}};
}

std::string group_value(const report::Figure& f, const std::string& key) {
  for (const auto& [k, v] : f.group)
    if (k == key) return v;
  return "";
}

// The PNG `sprout figure` would write for this SVG: rsvg-convert in a private temporary directory.
std::string png_of(const std::string& svg) {
  const std::string converter = report::png_converter();
  if (converter.empty()) throw ApiError(501, "no PNG here: rsvg-convert is not installed (Debian: librsvg2-bin)");
  const util::PrivateTempDir dir("sprout-figure");
  const std::string svg_path = dir.path() + "/figure.svg", png_path = dir.path() + "/figure.png";
  std::ofstream(svg_path, std::ios::binary) << svg;
  if (!report::convert_png(converter, svg_path, png_path)) throw ApiError(500, "no PNG: rsvg-convert failed");
  return util::read_text_file(png_path, "the PNG");
}

}  // namespace

struct Api::Figures {
  std::string sweep, view;
  report::Metric metric = report::Metric::best;
  std::vector<report::Figure> figures;
};

Api::Figures Api::figures_of(store::Store& store, const Params& params) {
  Figures out;
  out.sweep = sweep_param(store, params);
  const auto view_it = params.find("view");
  out.view = view_it == params.end() || view_it->second.empty() ? "paper" : view_it->second;
  if (out.view != "paper" && out.view != "episode")
    throw ApiError(400, "parameter view: \"" + out.view + "\" is not paper or episode");
  out.metric = out.view == "paper" ? report::Metric::best : report::Metric::test;
  std::vector<std::string> picked;
  if (const auto it = params.find("configs"); it != params.end()) picked = split(it->second, ',');
  if (picked.size() > kMaxPicked) throw ApiError(400, "parameter configs: more than 100 configurations");
  for (const auto& p : picked)
    if (!is_id_prefix(p, 1)) throw ApiError(400, "parameter configs: \"" + p + "\" is not a configuration id");
  const auto cached = aggregated(store, out.sweep);
  const auto& all = out.view == "paper" ? cached->paper : cached->episode;
  std::vector<report::Series> series;
  if (picked.empty()) series = all;
  for (const auto& p : picked) series.push_back(series_with_prefix(all, p, out.sweep, "configs"));
  report::FigureOptions options;  // per env and algorithm, as `sprout figure` draws them by default
  options.metric = out.metric;
  out.figures = report::group_series(std::move(series), options);
  return out;
}

json Api::figure(const Params& params) {
  auto store = connect();
  const Figures f = figures_of(*store, params);
  json out = {{"sweep", f.sweep}, {"view", f.view},
              {"y_label", report::metric_label(f.metric, report::Returns::discounted)},
              {"episodes", 0}, {"figures", json::array()}, {"series", json::array()}};
  std::size_t episodes = 0, index = 0;
  for (std::size_t k = 0; k < f.figures.size(); ++k) {
    const report::Figure& fig = f.figures[k];
    json members = json::array();
    for (const report::Series& s : fig.series) {
      episodes = std::max(episodes, s.aggregate.band.size());
      out["series"].push_back(series_json(s, k));
      members.push_back(index++);
    }
    out["figures"].push_back({{"name", fig.name}, {"title", fig.title}, {"env", group_value(fig, "env.name")},
                              {"algorithm", group_value(fig, "algorithm.name")}, {"series", members}});
  }
  out["episodes"] = episodes;
  return out;
}

Download Api::figure_file(const std::string& format, const Params& params) {
  if (format != "csv" && format != "svg" && format != "png")
    throw ApiError(404, "no endpoint /api/figure." + format + " (csv, svg or png)");
  auto store = connect();
  const Figures f = figures_of(*store, params);
  if (f.figures.empty()) throw ApiError(404, "no configuration to draw in sweep " + f.sweep);
  std::string names;
  for (const auto& fig : f.figures) names += (names.empty() ? "" : ", ") + fig.name;
  const report::Figure* chosen = nullptr;
  const auto it = params.find("figure");
  if (it == params.end() || it->second.empty()) {
    if (f.figures.size() > 1)
      throw ApiError(400, "parameter figure: these configurations make " + std::to_string(f.figures.size()) +
                              " figures: name one of " + names);
    chosen = &f.figures[0];
  } else {
    for (const auto& fig : f.figures)
      if (fig.name == it->second) chosen = &fig;
    if (!chosen) throw ApiError(400, "parameter figure: \"" + it->second.substr(0, 100) + "\" is not one of " + names);
  }
  if (format == "csv") return {report::figure_csv(*chosen), "text/csv; charset=utf-8", chosen->name + ".csv"};
  const std::string svg = report::figure_svg(*chosen);
  if (format == "svg") return {svg, "image/svg+xml", chosen->name + ".svg"};
  return {png_of(svg), "image/png", chosen->name + ".png"};
}

}  // namespace sprout::dashboard
