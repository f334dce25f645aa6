#pragma once
// The vocabulary of ranking, one source for the sweep file's halving blocks ("score", "metric"), the report's
// figures and rankings, and the CLI's --metric and --by: which curve is scored and which score of its median ranks.
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace sprout::sweep {

// What is plotted or scored per run and episode.
enum class Metric {
  best,   // running maximum of the test return (the paper's "best registered performance")
  test,   // the test return itself
  train,  // the learning episode's return
};
inline constexpr std::array kMetrics = {Metric::best, Metric::test, Metric::train};

// Which score of a median curve ranks configurations: its mean over the last 10 % of episodes, its maximum, or the
// area under it.
enum class Score { final, max, area };
inline constexpr std::array kScores = {Score::final, Score::max, Score::area};

const char* metric_name(Metric m);
const char* score_name(Score s);
// The one with that name, or nullopt.
std::optional<Metric> parse_metric(std::string_view name);
std::optional<Score> parse_score(std::string_view name);
// "one of best, test, train": what an error expects.
std::string metric_choices();
std::string score_choices();

}  // namespace sprout::sweep
