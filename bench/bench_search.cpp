// bench_search: how often a search finds the best configuration, and at what cost (issue 12). Synthetic
// configurations with a known true quality: run (c, s) has the test return q_c (1 - exp(-(t + 1) / tau_c)) + a
// seed offset (normal, sd seed_sd) + episode noise (normal, sd episode_sd) at learning episode t, so slow starters
// overtake fast ones and seeds disagree, as in RL. The true best is the configuration with the highest noise-free
// return at the full budget. Per repetition, three searches see the same curves:
//   grid             every configuration and seed to the full budget; the best median final score wins
//   halving          report::promotions over configurations (all seeds together), asynchronous: W simulated
//                    workers, a promoted configuration's seeds continue from their checkpoints at the front of the
//                    queue; the best at the last rung wins
//   per-run halving  the same rule over single runs (one lucky or unlucky seed decides, as in ASHA or Optuna's
//                    pruners with seeds as trials); the configuration of the best run at the last rung wins
// Scores are report::rung_score (the `sprout query best` final score of the median best-so-far curve).
// Prints one JSON object: p_best_* (the fraction of repetitions that chose the true best), regret_* (its mean gap
// in true quality), episodes_fraction (halving's episodes over the grid's) and episodes_fraction_per_run.
// Usage: bench_search [repetitions (200)] [configurations (27)] [seeds (3)] [workers (8)]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/report/halving.hpp"

using namespace sprout;

namespace {

constexpr double kSeedSd = 20.0, kEpisodeSd = 10.0;
const report::HalvingPlan kPlan{{100, 300, 800}, 1.0 / 3.0, report::Score::final};

struct World {
  std::vector<double> quality;                     // noise-free return at the full budget, per configuration
  std::vector<std::vector<report::Run>> runs;      // [configuration][seed], full-budget curves
};

World make_world(int configs, int seeds, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> q(0.0, 100.0), tau(50.0, 400.0);
  std::normal_distribution<double> seed_noise(0.0, kSeedSd), episode_noise(0.0, kEpisodeSd);
  const int budget = kPlan.rungs.back();
  World w;
  for (int c = 0; c < configs; ++c) {
    const double qc = q(rng), tc = tau(rng);
    w.quality.push_back(qc * (1.0 - std::exp(-budget / tc)));
    std::vector<report::Run> runs;
    for (int s = 0; s < seeds; ++s) {
      report::Run r;
      r.state = report::RunState::completed;
      const double offset = seed_noise(rng);
      for (int t = 0; t < budget; ++t) r.test.push_back(qc * (1.0 - std::exp(-(t + 1) / tc)) + offset + episode_noise(rng));
      r.train = r.test;
      runs.push_back(std::move(r));
    }
    w.runs.push_back(std::move(runs));
  }
  return w;
}

int argmax(const std::vector<double>& v) { return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin()); }

struct Outcome {
  int chosen = -1;
  long long episodes = 0;
};

Outcome grid(const World& w) {
  std::vector<double> scores;
  long long episodes = 0;
  for (const auto& runs : w.runs) {
    scores.push_back(report::rung_score(runs, kPlan.rungs.back(), kPlan.score));
    episodes += static_cast<long long>(runs.size()) * kPlan.rungs.back();
  }
  return {argmax(scores), episodes};
}

// Asynchronous halving over contenders, each a group of runs (a configuration's seeds, or one run).
Outcome halving(const World& w, bool per_run, int workers) {
  struct Group {
    int config;
    std::vector<const report::Run*> runs;
    std::vector<int> done;  // per run, the rungs completed
  };
  std::vector<Group> groups;
  for (int c = 0; c < static_cast<int>(w.runs.size()); ++c) {
    if (per_run) {
      for (const auto& r : w.runs[c]) groups.push_back({c, {&r}, {0}});
    } else {
      Group g{c, {}, {}};
      for (const auto& r : w.runs[c]) g.runs.push_back(&r), g.done.push_back(0);
      groups.push_back(std::move(g));
    }
  }
  std::vector<report::Contender> contenders;
  for (std::size_t g = 0; g < groups.size(); ++g) contenders.push_back({std::to_string(1000000 + g), {}, 0});
  struct Job { std::size_t group, run; int rung; };
  std::deque<Job> queue;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (std::size_t r = 0; r < groups[g].runs.size(); ++r) queue.push_back({g, r, 0});
  std::multimap<long long, Job> running;  // by finishing time
  long long now = 0, episodes = 0;
  const auto cost = [](int rung) { return kPlan.rungs[rung] - (rung > 0 ? kPlan.rungs[rung - 1] : 0); };
  for (;;) {
    while (static_cast<int>(running.size()) < workers && !queue.empty()) {
      const Job j = queue.front();
      queue.pop_front();
      episodes += cost(j.rung);
      running.emplace(now + cost(j.rung), j);
    }
    if (running.empty()) break;
    const auto [t, job] = *running.begin();
    running.erase(running.begin());
    now = t;
    Group& g = groups[job.group];
    g.done[job.run] = job.rung + 1;
    if (std::all_of(g.done.begin(), g.done.end(), [&](int d) { return d == job.rung + 1; })) {
      std::vector<report::Run> runs;
      for (const auto* r : g.runs) runs.push_back(*r);
      contenders[job.group].scores.push_back(report::rung_score(runs, kPlan.rungs[job.rung], kPlan.score));
      for (const auto& p : report::promotions(contenders, kPlan)) {
        const std::size_t id = std::stoul(p.id) - 1000000;
        contenders[id].admitted = p.rung;
        for (std::size_t r = groups[id].runs.size(); r-- > 0;) queue.push_front({id, r, p.rung});  // promotions first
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
  return {groups[best].config, episodes};
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::atoi(argv[1]) : 200;
  const int configs = argc > 2 ? std::atoi(argv[2]) : 27;
  const int seeds = argc > 3 ? std::atoi(argv[3]) : 3;
  const int workers = argc > 4 ? std::atoi(argv[4]) : 8;
  std::mt19937_64 rng(12);
  int hits_grid = 0, hits_halving = 0, hits_per_run = 0;
  double regret_grid = 0, regret_halving = 0, regret_per_run = 0;
  long long episodes_grid = 0, episodes_halving = 0, episodes_per_run = 0;
  for (int rep = 0; rep < repetitions; ++rep) {
    const World w = make_world(configs, seeds, rng);
    const int truth = argmax(w.quality);
    const auto score = [&](const Outcome& o, int& hits, double& regret, long long& episodes) {
      hits += o.chosen == truth;
      regret += w.quality[truth] - w.quality[o.chosen];
      episodes += o.episodes;
    };
    score(grid(w), hits_grid, regret_grid, episodes_grid);
    score(halving(w, false, workers), hits_halving, regret_halving, episodes_halving);
    score(halving(w, true, workers), hits_per_run, regret_per_run, episodes_per_run);
  }
  const double n = repetitions;
  const nlohmann::json out = {
      {"repetitions", repetitions}, {"configurations", configs}, {"seeds", seeds}, {"workers", workers},
      {"rungs", kPlan.rungs}, {"keep", kPlan.keep}, {"seed_sd", kSeedSd}, {"episode_sd", kEpisodeSd},
      {"p_best_grid", hits_grid / n}, {"p_best_halving", hits_halving / n}, {"p_best_per_run_halving", hits_per_run / n},
      {"regret_grid", regret_grid / n}, {"regret_halving", regret_halving / n},
      {"regret_per_run_halving", regret_per_run / n},
      {"episodes_fraction", static_cast<double>(episodes_halving) / static_cast<double>(episodes_grid)},
      {"episodes_fraction_per_run", static_cast<double>(episodes_per_run) / static_cast<double>(episodes_grid)}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
