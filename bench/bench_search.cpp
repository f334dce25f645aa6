// bench_search: how often a search finds the best configuration, and at what cost (issue 12), on real jobs: the
// dummy env (kSteps-step episodes) and the dummy agent's quality curve (dummy_agent.hpp), run in-process through
// the worker's runner. Per repetition, configuration c has a known true quality q_c ~ U(0, 100) and time constant
// tau_c ~ U(50, 400) learning episodes, and runs on S seeds with a seed offset (sd seed_sd) and episode noise (sd
// episode_sd): the test return after learning episode t is an increasing affine function of
// q_c (1 - exp(-(t + 1) / tau_c)) + offset + noise, so slow starters overtake fast ones and seeds disagree, as in
// RL. Every run has a job seed of its own: configurations sharing seeds would share their offsets and noise, a
// paired comparison that real RL does not give. Each run is run once, to the full budget: a job resumed from a
// checkpoint is bit-identical to an uninterrupted one (tests/runner/checkpoint_test.cpp), so a rung's curve is the
// prefix of the full run's. The true best is the configuration with the highest noise-free level at the full
// budget. Per repetition, three searches see the same curves:
//   grid             every configuration and seed to the full budget; the best median final score wins
//   halving          report::promotions over configurations (all seeds together), asynchronous: W simulated
//                    workers, a promoted configuration's seeds continue from their checkpoints at the front of the
//                    queue; the best at the last rung wins. With seeds per rung, a configuration promoted to rung k
//                    also starts its next seeds, up to rung_seeds[k], from episode 0: the last decisions, among a few
//                    configurations, see more seeds than the grid's
//   per-run halving  the same rule over single runs (one lucky or unlucky seed decides, as in ASHA or Optuna's
//                    pruners with seeds as trials); the configuration of the best run at the last rung wins
// Scores are report::rung_score over the discounted test returns (what a search reads from the store: the
// `sprout query best` final score of the median best-so-far curve).
// Prints one JSON object: p_best_* (the fraction of repetitions that chose the true best), regret_* (its mean gap
// in true quality), episodes_fraction (halving's episodes over the grid's), episodes_fraction_per_run, the env and
// agent, and the learning episodes the runner played.
// The repetitions are paired (the three searches see the same curves), so diff_halving_grid, halving's p_best minus
// the grid's, has the paired standard error diff_se = sqrt(discordant repetitions) / repetitions.
// true_best_rungs_completed[k]: the repetitions in which halving ran the true best through k rungs (k = the rung
// count: to the full budget), which tells a miss by an early stop from one at the last rung.
// Usage: bench_search [repetitions (200)] [configurations (27)] [seeds (3)] [workers (8)] [keep (1/3)]
//                     [rungs (100,300,800)] [halving's seeds per rung (the grid's at every rung), e.g. 3,3,6,6]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/report/halving.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;

namespace {

constexpr int kSteps = 10;  // per episode: short, the curve is set by the agent alone
constexpr double kSeedSd = 20.0, kEpisodeSd = 10.0;
const report::HalvingPlan kDefaultPlan{{100, 300, 800}, 1.0 / 3.0, report::Score::final};
report::HalvingPlan kPlan = kDefaultPlan;  // main() sets keep and the rungs from the command line
std::vector<int> kRungSeeds;                // halving's seeds per rung (empty: the grid's at every rung)

struct World {
  std::vector<double> quality;                     // noise-free level at the full budget, per configuration
  std::vector<std::vector<report::Run>> runs;      // [configuration][seed], full-budget curves
};

protocol::JobSpec quality_job(double quality, double tau, std::uint64_t seed) {
  const nlohmann::json params = {{"quality", quality}, {"tau", tau}, {"seed_sd", kSeedSd}, {"episode_sd", kEpisodeSd}};
  return protocol::parse_job_spec({{"env", {{"name", "dummy"}, {"params", {{"steps", kSteps}}}}},
                                   {"algorithm", {{"name", "dummy"}, {"params", params}}},
                                   {"seed", seed},
                                   {"budget", {{"learning_episodes", kPlan.rungs.back()}, {"test_episodes", 1}}}},
                                  "bench_search");
}

// A result's curves as a search loads them (report/load.cpp): discounted returns, tests averaged per episode.
report::Run to_run(const protocol::JobResult& result) {
  report::Run r;
  r.state = report::RunState::completed;
  r.train.assign(result.learning.size(), 0.0);
  r.test.assign(result.learning.size(), 0.0);
  std::vector<int> tests(result.learning.size(), 0);
  for (const auto& e : result.learning) r.train[e.episode] = e.discounted_return;
  for (const auto& e : result.tests) r.test[e.episode] += e.discounted_return, ++tests[e.episode];
  for (std::size_t e = 0; e < tests.size(); ++e) r.test[e] /= tests[e];
  return r;
}

// Where the repetitions' configurations and job seeds come from, and what their runs cost.
struct Source {
  std::mt19937_64 rng{12};
  std::uint64_t next_seed = 0;  // every run its own job seed
  long long episodes_run = 0;   // learning episodes played by the runner
};

World make_world(int configs, int seeds, Source& source) {
  std::uniform_real_distribution<double> q(0.0, 100.0), tau(50.0, 400.0);
  const int budget = kPlan.rungs.back();
  World w;
  for (int c = 0; c < configs; ++c) {
    const double qc = q(source.rng), tc = tau(source.rng);
    w.quality.push_back(qc * (1.0 - std::exp(-budget / tc)));
    std::vector<report::Run> runs;
    for (int s = 0; s < seeds; ++s) {
      const protocol::JobResult result = runner::run_job(quality_job(qc, tc, source.next_seed++));
      source.episodes_run += static_cast<long long>(result.learning.size());
      runs.push_back(to_run(result));
    }
    w.runs.push_back(std::move(runs));
  }
  return w;
}

// "60,160,400,800" -> {60, 160, 400, 800}
std::vector<int> int_list(const std::string& text) {
  std::vector<int> out;
  for (std::size_t at = 0; at <= text.size();) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    out.push_back(std::atoi(text.substr(at, comma - at).c_str()));
    at = comma + 1;
  }
  return out;
}

int argmax(const std::vector<double>& v) { return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin()); }

struct Outcome {
  int chosen = -1;
  long long episodes = 0;
  std::vector<int> completed;  // per configuration, the rungs all its seeds completed (halving)
};

Outcome grid(const World& w, int seeds) {
  std::vector<double> scores;
  long long episodes = 0;
  for (const auto& all : w.runs) {
    const std::vector<report::Run> runs(all.begin(), all.begin() + seeds);
    scores.push_back(report::rung_score(runs, kPlan.rungs.back(), kPlan.score));
    episodes += static_cast<long long>(seeds) * kPlan.rungs.back();
  }
  return {argmax(scores), episodes, {}};
}

// Asynchronous halving over contenders, each a group of runs (a configuration's seeds, or one run). At rung k a
// configuration runs its first rung_seeds[k] seeds (all `seeds` when rung_seeds is empty): those of the rung before
// continue, the others start at episode 0.
Outcome halving(const World& w, bool per_run, int workers, int seeds) {
  struct Group {
    int config;
    std::vector<const report::Run*> runs;
    std::vector<int> done;  // per run, the rungs completed
  };
  std::vector<Group> groups;
  for (int c = 0; c < static_cast<int>(w.runs.size()); ++c) {
    if (per_run) {
      for (int s = 0; s < seeds; ++s) groups.push_back({c, {&w.runs[c][s]}, {0}});
    } else {
      Group g{c, {}, {}};
      for (const auto& r : w.runs[c]) g.runs.push_back(&r), g.done.push_back(0);
      groups.push_back(std::move(g));
    }
  }
  const auto seeds_at = [&](const Group& g, int rung) {
    return per_run || kRungSeeds.empty() ? g.runs.size() : static_cast<std::size_t>(kRungSeeds[rung]);
  };
  std::vector<report::Contender> contenders;
  for (std::size_t g = 0; g < groups.size(); ++g) contenders.push_back({std::to_string(1000000 + g), {}, 0});
  struct Job { std::size_t group, run; int rung; };
  std::deque<Job> queue;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (std::size_t r = 0; r < seeds_at(groups[g], 0); ++r) queue.push_back({g, r, 0});
  std::multimap<long long, Job> running;  // by finishing time
  long long now = 0, episodes = 0;
  const auto cost = [&](const Job& j) {
    const bool continues = j.rung > 0 && j.run < seeds_at(groups[j.group], j.rung - 1);
    return kPlan.rungs[j.rung] - (continues ? kPlan.rungs[j.rung - 1] : 0);
  };
  for (;;) {
    while (static_cast<int>(running.size()) < workers && !queue.empty()) {
      const Job j = queue.front();
      queue.pop_front();
      episodes += cost(j);
      running.emplace(now + cost(j), j);
    }
    if (running.empty()) break;
    const auto [t, job] = *running.begin();
    running.erase(running.begin());
    now = t;
    Group& g = groups[job.group];
    g.done[job.run] = job.rung + 1;
    const std::size_t n = seeds_at(g, job.rung);
    if (std::all_of(g.done.begin(), g.done.begin() + static_cast<long>(n), [&](int d) { return d == job.rung + 1; })) {
      std::vector<report::Run> runs;
      for (std::size_t r = 0; r < n; ++r) runs.push_back(*g.runs[r]);
      contenders[job.group].scores.push_back(report::rung_score(runs, kPlan.rungs[job.rung], kPlan.score));
      for (const auto& p : report::promotions(contenders, kPlan)) {
        const std::size_t id = std::stoul(p.id) - 1000000;
        contenders[id].admitted = p.rung;
        for (std::size_t r = seeds_at(groups[id], p.rung); r-- > 0;) queue.push_front({id, r, p.rung});  // promotions first
      }
    }
  }
  // The best contender at the highest rung any reached.
  std::size_t best = 0;
  for (std::size_t i = 1; i < contenders.size(); ++i) {
    const auto& a = contenders[i].scores;
    const auto& b = contenders[best].scores;
    if (a.size() > b.size() || (a.size() == b.size() && !a.empty() && a.back() > b.back())) best = i;
  }
  Outcome out{groups[best].config, episodes, std::vector<int>(w.runs.size(), 0)};
  for (std::size_t g = 0; g < groups.size(); ++g)
    out.completed[groups[g].config] = std::max(out.completed[groups[g].config], static_cast<int>(contenders[g].scores.size()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::atoi(argv[1]) : 200;
  const int configs = argc > 2 ? std::atoi(argv[2]) : 27;
  const int seeds = argc > 3 ? std::atoi(argv[3]) : 3;
  const int workers = argc > 4 ? std::atoi(argv[4]) : 8;
  if (argc > 5) kPlan.keep = std::atof(argv[5]);
  if (argc > 6) kPlan.rungs = int_list(argv[6]);
  if (argc > 7) kRungSeeds = int_list(argv[7]);
  try {
    report::check_plan(kPlan, "bench_search's arguments");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_search: %s\n", e.what());
    return 2;
  }
  if (!kRungSeeds.empty() && (kRungSeeds.size() != kPlan.rungs.size() || kRungSeeds.front() < 1 ||
                              !std::is_sorted(kRungSeeds.begin(), kRungSeeds.end()))) {
    std::fprintf(stderr, "bench_search: RUNG_SEEDS: one non-decreasing count per rung, at least 1\n");
    return 2;
  }
  const int pooled = std::max(seeds, kRungSeeds.empty() ? 0 : kRungSeeds.back());
  Source source;
  int hits_grid = 0, hits_halving = 0, hits_per_run = 0, discordant = 0;
  double regret_grid = 0, regret_halving = 0, regret_per_run = 0;
  long long episodes_grid = 0, episodes_halving = 0, episodes_per_run = 0;
  std::vector<int> true_best_completed(kPlan.rungs.size() + 1, 0);  // repetitions, by the rungs halving ran it
  for (int rep = 0; rep < repetitions; ++rep) {
    const World w = make_world(configs, pooled, source);
    const int truth = argmax(w.quality);
    const auto score = [&](const Outcome& o, int& hits, double& regret, long long& episodes) {
      hits += o.chosen == truth;
      regret += w.quality[truth] - w.quality[o.chosen];
      episodes += o.episodes;
    };
    const Outcome by_grid = grid(w, seeds), by_halving = halving(w, false, workers, seeds);
    discordant += (by_grid.chosen == truth) != (by_halving.chosen == truth);
    ++true_best_completed[by_halving.completed[truth]];
    score(by_grid, hits_grid, regret_grid, episodes_grid);
    score(by_halving, hits_halving, regret_halving, episodes_halving);
    score(halving(w, true, workers, seeds), hits_per_run, regret_per_run, episodes_per_run);
  }
  const double n = repetitions;
  const nlohmann::json out = {
      {"repetitions", repetitions}, {"configurations", configs}, {"seeds", seeds}, {"workers", workers},
      {"rungs", kPlan.rungs}, {"rung_seeds", kRungSeeds}, {"keep", kPlan.keep}, {"seed_sd", kSeedSd}, {"episode_sd", kEpisodeSd},
      {"env", "dummy"}, {"env_steps", kSteps}, {"agent", "dummy"}, {"learning_episodes_run", source.episodes_run},
      {"p_best_grid", hits_grid / n}, {"p_best_halving", hits_halving / n}, {"p_best_per_run_halving", hits_per_run / n},
      {"diff_halving_grid", (hits_halving - hits_grid) / n}, {"diff_se", std::sqrt(discordant) / n},
      {"regret_grid", regret_grid / n}, {"regret_halving", regret_halving / n},
      {"regret_per_run_halving", regret_per_run / n}, {"true_best_rungs_completed", true_best_completed},
      {"episodes_fraction", static_cast<double>(episodes_halving) / static_cast<double>(episodes_grid)},
      {"episodes_fraction_per_run", static_cast<double>(episodes_per_run) / static_cast<double>(episodes_grid)}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
