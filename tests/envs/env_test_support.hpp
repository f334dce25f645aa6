#pragma once
// Helpers of the ODE env tests: seeded action sequences, recorded traces, golden files.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/util/rng.hpp"

namespace sprout::envs::test {

// One step as the env reported it (copied out of the StepResult).
struct StepRecord {
  std::vector<double> observation;
  std::vector<double> terms;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  bool diverged = false;
};

inline StepRecord record(const StepResult& r) {
  return {std::vector<double>(r.observation.begin(), r.observation.end()),
          std::vector<double>(r.reward_terms.begin(), r.reward_terms.end()),
          r.reward,
          r.terminated,
          r.truncated,
          r.diverged.has_value()};
}

// Uniform actions in [-1.2, 1.2] (so that clipping is exercised) from a portable generator.
class ActionSequence {
 public:
  ActionSequence(std::uint64_t seed, int dim) : rng_(seed, 0), action_(dim) {}
  const std::vector<double>& next() {
    for (double& a : action_) a = rng_.uniform(-1.2, 1.2);
    return action_;
  }

 private:
  util::Rng rng_;
  std::vector<double> action_;
};

// Runs `steps` steps of seeded actions from a reset, resetting after every episode end.
inline std::vector<StepRecord> run_trace(Env& env, int steps, std::uint64_t action_seed) {
  ActionSequence actions(action_seed, env.info().action_dim);
  std::vector<StepRecord> out;
  env.reset(0);
  for (int t = 0; t < steps; ++t) {
    out.push_back(record(env.step(actions.next())));
    if (out.back().terminated || out.back().truncated || out.back().diverged) env.reset(0);
  }
  return out;
}

// Bit-for-bit equality of two traces (NaN-free traces: == on doubles is exact equality).
inline void require_identical(const std::vector<StepRecord>& a, const std::vector<StepRecord>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t t = 0; t < a.size(); ++t) {
    INFO("step " << t);
    REQUIRE(a[t].observation == b[t].observation);
    REQUIRE(a[t].terms == b[t].terms);
    REQUIRE(a[t].reward == b[t].reward);
    REQUIRE(a[t].terminated == b[t].terminated);
    REQUIRE(a[t].truncated == b[t].truncated);
  }
}

inline std::string golden_path(const std::string& name) {
  return std::string(SPROUT_SOURCE_DIR) + "/tests/envs/golden/" + name + ".txt";
}

inline std::string format_golden(const std::vector<StepRecord>& trace) {
  std::string text;
  char buffer[64];
  for (std::size_t t = 0; t < trace.size(); ++t) {
    const StepRecord& r = trace[t];
    text += std::to_string(t) + " " + (r.terminated ? "1" : "0") + " " + (r.truncated ? "1" : "0");
    std::snprintf(buffer, sizeof buffer, " %.17g", r.reward);
    text += buffer;
    for (double v : r.observation) {
      std::snprintf(buffer, sizeof buffer, " %.17g", v);
      text += buffer;
    }
    text += "\n";
  }
  return text;
}

// Compares `trace` with the golden file of `name` line by line and value by value (%.17g round-trips
// doubles, so equality is exact). With SPROUT_UPDATE_GOLDEN=1 in the environment it rewrites the file
// instead. `header` is written as '#' comment lines.
inline void check_golden(const std::string& name, const std::string& header, const std::vector<StepRecord>& trace) {
  const std::string path = golden_path(name);
  const std::string text = format_golden(trace);
  const char* update = std::getenv("SPROUT_UPDATE_GOLDEN");
  if (update != nullptr && std::string(update) == "1") {
    std::ofstream out(path);
    REQUIRE(out.good());
    std::istringstream lines(header);
    for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
    out << text;
    WARN("golden file rewritten: " << path);
    return;
  }
  std::ifstream in(path);
  INFO("golden file " << path << " (regenerate with SPROUT_UPDATE_GOLDEN=1 after an intended physics change)");
  REQUIRE(in.good());
  std::vector<std::string> expected;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') expected.push_back(line);
  std::vector<std::string> actual;
  std::istringstream got(text);
  for (std::string line; std::getline(got, line);) actual.push_back(line);
  REQUIRE(actual.size() == expected.size());
  for (std::size_t t = 0; t < actual.size(); ++t) {
    std::istringstream e(expected[t]), a(actual[t]);
    std::vector<double> ev, av;
    for (double v; e >> v;) ev.push_back(v);
    for (double v; a >> v;) av.push_back(v);
    INFO("step " << t);
    REQUIRE(av.size() == ev.size());
    for (std::size_t i = 0; i < av.size(); ++i) {
      INFO("column " << i << " (0 step, 1 terminated, 2 truncated, 3 reward, 4.. observation)");
      REQUIRE(av[i] == ev[i]);
    }
  }
}

// The reward is the sum of the terms in order, bit for bit.
inline double sum_terms(const std::vector<double>& terms) {
  double s = 0.0;
  for (double v : terms) s += v;
  return s;
}

}  // namespace sprout::envs::test
