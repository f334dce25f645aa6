#include "sprout/sweep/scoring.hpp"

namespace sprout::sweep {
namespace {

template <class Enum, std::size_t N>
std::optional<Enum> parse(std::string_view name, const std::array<Enum, N>& all, const char* (*name_of)(Enum)) {
  for (Enum e : all)
    if (name == name_of(e)) return e;
  return std::nullopt;
}

template <class Enum, std::size_t N>
std::string choices(const std::array<Enum, N>& all, const char* (*name_of)(Enum)) {
  std::string out = "one of ";
  for (std::size_t i = 0; i < N; ++i) out += (i ? ", " : "") + std::string(name_of(all[i]));
  return out;
}

}  // namespace

const char* metric_name(Metric m) {
  switch (m) {
    case Metric::best: return "best";
    case Metric::test: return "test";
    case Metric::train: return "train";
  }
  return "?";
}

const char* score_name(Score s) {
  switch (s) {
    case Score::final: return "final";
    case Score::max: return "max";
    case Score::area: return "area";
  }
  return "?";
}

std::optional<Metric> parse_metric(std::string_view name) { return parse(name, kMetrics, metric_name); }
std::optional<Score> parse_score(std::string_view name) { return parse(name, kScores, score_name); }
std::string metric_choices() { return choices(kMetrics, metric_name); }
std::string score_choices() { return choices(kScores, score_name); }

}  // namespace sprout::sweep
