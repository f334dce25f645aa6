#pragma once
// The coordinator's side of a successive-halving search (sweep::Halving, report::promotions): from the stored
// results of a sweep's halving blocks, the configurations to admit to their next rung, whose seeds' jobs it adds to
// the sweep with the budget of that rung and the checkpoint of the rung before. The decisions depend only on what
// is stored (results, and the rungs already added), so a restarted coordinator makes the same ones.
#include <cstddef>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sprout/report/load.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::search {

// What a caller keeps between the decisions (or standings) of searches, so that each reads and scores only what
// is new: the curves read so far, and each complete rung's score under the results it was computed from.
// Not thread-safe.
struct SearchCache {
  report::CurveCache curves;
  std::unordered_map<std::string, std::pair<std::string, double>> scores;  // rung's configuration id -> (results, score)
};

// Adds the next-rung jobs that the sweep's results promote now; returns how many. Nothing for a sweep without a
// halving block. With `cache`, only the results stored since the last call are read and scored (a decision at the
// paper's size reads 2 million curve rows otherwise: bench_decision). Throws util::InputError when the stored sweep
// source does not parse.
std::size_t advance_search(store::Store& store, const std::string& sweep, double now,
                           SearchCache* cache = nullptr);

// Where a configuration of a search stands: finished (the last rung completed), running (its rung's jobs are not
// all done), promoted (a promotion is due: the coordinator adds its next rung's jobs within a second), waiting
// (completed its rung, which is still open: later configurations may promote it), stopped (completed its rung,
// closed without it).
enum class StandingState { finished, running, promoted, waiting, stopped };
const char* standing_state_name(StandingState s);

// Where one configuration of a search stands.
struct SearchStanding {
  std::string block;
  std::string configuration;  // its first rung's configuration id
  std::vector<std::string> rung_ids;  // the configuration id of its jobs at each rung admitted to, from rung 0
  std::string label;          // its assignment label
  int rung = 0;               // the highest rung it was admitted to
  int episodes = 0;           // that rung's budget
  int seeds = 0;              // the seeds it runs there
  std::vector<double> scores; // its score at each rung it completed
  StandingState state = StandingState::running;
  int race = -1;              // a stage-wise search's race (0, 1, ...), -1 for a plain search
  std::string fixed;          // the stages its race fixed, as a plan label ("[ankles.state]"); "" in the first race

  // The configuration id of its highest rung's jobs (their curves are the longest).
  const std::string& at_rung() const { return rung_ids.back(); }
};

// The sweep file a sweep was stored with, parsed; nullopt for an unknown sweep or one stored without its source.
// Throws util::InputError when it does not parse.
std::optional<sweep::SweepFile> stored_sweep(store::Store& store, const std::string& sweep_name);

// The sweep's halving blocks: (block name, its plan), in block order; empty without one.
std::vector<std::pair<std::string, sweep::Halving>> search_plans(store::Store& store, const std::string& sweep);

// Every configuration of the sweep's halving blocks, in block order; empty without one.
std::vector<SearchStanding> search_standings(store::Store& store, const std::string& sweep,
                                             SearchCache* cache = nullptr);

// A standing's place in the ranking of `sprout query search` and the dashboard: the configurations that completed
// a higher rung first, then by their score there (NaN last). Exact ties are common (a plateau of the curve).
struct Rank {
  int rank = 0;       // 1, 2, ...
  int tied_with = 0;  // the first rank of its score when another configuration has exactly the same, else 0
};
// Sorts `standings` (stably) into that ranking; returns each one's rank, in the new order.
std::vector<Rank> rank_standings(std::vector<SearchStanding>& standings);

}  // namespace sprout::search
