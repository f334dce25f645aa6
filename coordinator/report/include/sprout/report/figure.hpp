#pragma once
// Figures like the paper's Figures 5 and 6: configurations grouped into figures by spec keys, each series
// aggregated (aggregate.hpp) and written as data (CSV with a header, JSON) and as an SVG picture: the median line,
// a shaded band between the quartiles, a dashed vertical line at each mean transfer episode, and a legend
// ("no DL", "DL + initialization", "DL + EWC", with n).
#include <map>
#include <string>
#include <vector>

#include "sprout/report/aggregate.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/load.hpp"

namespace sprout::report {

struct Series {
  Configuration config;  // with its runs (the data files list the seeds and flag the diverged ones)
  std::string legend;    // "DL + EWC (n = 60)", "DL + initialization, E5-bn-reset (n = 10)"
  std::string distinction;  // what tells it apart in its figure ("E5-bn-reset", "wi=20 plan=[][knees]"), or ""
  Aggregate aggregate;
  Ranking ranking;
  Quartiles final_policy;  // over the used runs: each one's mean test return over its last 10 % of episodes
};

struct Figure {
  std::string name;                               // file stem: the group values, e.g. "half_cheetah-ddpg"
  std::string title;                              // "Half-Cheetah, DDPG"
  std::vector<std::pair<std::string, std::string>> group;  // the group-by keys and values
  Metric metric = Metric::best;
  Returns returns = Returns::discounted;
  std::vector<Series> series;
};

struct FigureOptions {
  std::vector<std::string> group_by = {"env.name", "algorithm.name"};
  Metric metric = Metric::best;
  Returns returns = Returns::discounted;
};

// "no DL", "DL + initialization" or "DL + EWC" for a transfer method.
std::string method_legend(const std::string& method);

// One series of a configuration: aggregated over its budget, legend without disambiguation.
Series make_series(Configuration config, Metric metric);

// Groups the configurations by the options' keys (in order of first appearance) into figures and labels their
// series (label_series).
std::vector<Figure> make_figures(std::vector<Configuration> configs, const FigureOptions& options);
// The same from series already made (the dashboard's cached ones) under the options' metric.
std::vector<Figure> group_series(std::vector<Series> series, const FigureOptions& options);

// The axis values of an assignment label ("algorithm.params.tau=0.01 plan=[][knees]"), in order.
std::vector<std::pair<std::string, std::string>> axis_values(const std::string& label);
// A dotted key's last part: "algorithm.params.tau" -> "tau".
std::string short_key(const std::string& key);
// Sets each series' distinction and legend among the series of one figure. A series alone with its method is
// "DL + EWC (n = 60)"; series that share a method are told apart by their block when the blocks differ and by
// the axis values that are not the same in all of them (the last part of the key when that is unique), then by
// their budget, and by their configuration id when nothing else does: "DL + initialization, E5-bn-reset (n = 10)".
void label_series(std::vector<Series>& series);

// The figure's data: one row per series and episode (long format) with a header row.
std::string figure_csv(const Figure& figure);
// The figure's data as JSON: the figure's keys, then per series its configuration, spec, run counts, builds,
// transfer moments, ranking and the per-episode statistics (NaN as null).
std::string figure_json(const Figure& figure);
// The picture: a self-contained SVG 1.1 document.
std::string figure_svg(const Figure& figure);

// The PNG of an SVG file, as `sprout figure` writes it: rsvg-convert at twice the SVG's size on white, through a
// temporary file beside `png`; false when the converter fails. `converter`: png_converter().
bool convert_png(const std::string& converter, const std::string& svg, const std::string& png);
// rsvg-convert on PATH, or "" (Debian: librsvg2-bin).
std::string png_converter();

// "Half-Cheetah", "Humanoid", "DDPG", "NFAC(λ)"; other values as they are.
std::string display_name(const std::string& value);
// The y-axis label: "best discounted test return so far", "undiscounted training return", ...
std::string metric_label(Metric metric, Returns returns);

}  // namespace sprout::report
