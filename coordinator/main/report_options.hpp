#pragma once
// The options `sprout figure` and `sprout query best` share: how configurations are grouped and what is plotted.
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "sprout/report/figure.hpp"
#include "sprout/sweep/scoring.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {

struct ReportOptions {
  std::string group_by;  // comma-separated dotted spec keys
  report::Metric metric = report::Metric::best;
  report::Returns returns = report::Returns::discounted;

  report::FigureOptions figure_options() const {
    report::FigureOptions f;
    f.group_by.clear();
    f.metric = metric;
    f.returns = returns;
    std::size_t start = 0;
    while (start <= group_by.size() && !group_by.empty()) {
      const std::size_t comma = group_by.find(',', start);
      const std::string key = group_by.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (key.empty())
        throw util::InputError("empty key in --group-by", {"", "--group-by", group_by, "dotted spec keys, e.g. "
                                                                                       "env.name,algorithm.name"});
      f.group_by.push_back(key);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return f;
  }
};

// --metric's names and values (sweep/scoring.hpp).
inline std::map<std::string, report::Metric> metric_choices() {
  std::map<std::string, report::Metric> out;
  for (const report::Metric m : sweep::kMetrics) out[sweep::metric_name(m)] = m;
  return out;
}

inline void add_report_options(CLI::App& cmd, ReportOptions& o, const std::string& group_by_default) {
  o.group_by = group_by_default;
  cmd.add_option("--group-by", o.group_by,
                 "dotted spec keys whose values make one group (figure), comma-separated; \"\" for one group")
      ->capture_default_str();
  cmd.add_option("--metric", o.metric,
                 "best: running maximum of the test return (the paper's); test: the test return; train: the "
                 "learning episode's return")
      ->transform(CLI::CheckedTransformer(metric_choices()));
  cmd.add_flag_callback("--undiscounted", [&o] { o.returns = report::Returns::undiscounted; },
                        "undiscounted returns (default: discounted, as the paper plots)");
}

}  // namespace sprout::cli
