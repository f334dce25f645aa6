// bench_decision: what one decision of a halving search costs at the paper's size (issue 12). The paper's
// Half-Cheetah plan search as a search (sweeps/paper/search-plans-hc-halving.json: 1,224 configurations x 3 seeds,
// rungs 200 / 600 / 2000, a third kept) in a real WAL file, its results written through the store with synthetic
// curves (each configuration its own quality); after each rung completes, search::advance_search decides (what the
// coordinator does on its own thread, at most once a second while results arrive).
//   rung<k>_jobs, rung<k>_curve_rows  the jobs of rung k and the curve rows stored once they finished
//   decide_after_rung<k>_s            advance_search once rung k is complete (the promotions it adds), with
//                                     the coordinator's curve cache: it reads only the results new since the last
//                                     decision; decide_after_rung<k>_load_uncached_s: what it reads without
//                                     the cache (report::load_configurations of the whole sweep)
//   decide_idle_s                     advance_search again at the end, with nothing left to decide (cached)
//   standings_s                       search_standings (`sprout query search`), without a cache
// Prints one JSON object. Usage: bench_decision [sweep file (sweeps/paper/search-plans-hc-halving.json)]
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/search/search.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/files.hpp"

using namespace sprout;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A run's curves: a quality per configuration (from its id), a seed offset, a learning curve towards it.
protocol::JobResult synthetic_result(const std::string& id, const std::string& configuration, std::uint64_t seed,
                                     int episodes) {
  const double quality = static_cast<double>(std::hash<std::string>{}(configuration) % 1000) / 10.0;
  const double offset = static_cast<double>((seed * 7919) % 21) - 10.0;
  protocol::JobResult r;
  r.job_id = id;
  r.build_id = util::build_id();
  for (int e = 0; e < episodes; ++e) {
    const double x = quality * (1.0 - std::exp(-(e + 1) / 300.0)) + offset + std::sin(e * 0.37 + seed) * 5.0;
    r.learning.push_back({e, 500, x, x * 0.5, 0});
    r.tests.push_back({e, 0, 500, x + 1.0, x * 0.25});
  }
  r.wall_time_s = 1.0;
  return r;
}

// Stores a result for every pending job of `rung`; returns the jobs and the curve rows written.
std::pair<std::size_t, std::size_t> finish_rung(store::Store& s, int rung) {
  struct Pending {
    std::string id, configuration;
    std::uint64_t seed;
    int episodes;
  };
  std::vector<Pending> pending;
  {
    store::Query q = s.database().query("SELECT id, configuration, seed, spec FROM jobs WHERE rung = ?1 AND state = 'pending'");
    q->bind(1, static_cast<std::int64_t>(rung));
    while (q->step()) {
      const auto spec = protocol::parse_job_spec(nlohmann::json::parse(q->column_text(3)), "stored");
      pending.push_back({q->column_text(0), q->column_text(1), static_cast<std::uint64_t>(q->column_int(2)),
                         spec.budget.learning_episodes});
    }
  }
  std::size_t rows = 0;
  for (const auto& p : pending) {
    (void)s.record_result(synthetic_result(p.id, p.configuration, p.seed, p.episodes), 1.0);
    rows += static_cast<std::size_t>(p.episodes);
  }
  return {pending.size(), rows};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string file = argc > 1 ? argv[1] : std::string(SPROUT_SOURCE_DIR) + "/sweeps/paper/search-plans-hc-halving.json";
  const std::string path =
      (std::filesystem::temp_directory_path() / ("bench_decision_" + std::to_string(::getpid()) + ".db")).string();
  nlohmann::ordered_json out = {{"bench", "decision"}, {"build", util::build_id()}, {"sweep_file", file}};
  {
    store::Store s = store::Store::open(path);
    const auto sweep = sweep::load_sweep_file(file);
    auto t0 = Clock::now();
    (void)ingest::store_sweep(s, sweep, util::read_text_file(file, "the sweep file"), 0.0);  // decisions read it back
    out["submit_s"] = seconds_since(t0);
    std::size_t total_rows = 0;
    search::SearchCache cache;
    for (int rung = 0;; ++rung) {
      t0 = Clock::now();
      const auto [jobs, rows] = finish_rung(s, rung);
      if (jobs == 0) break;
      total_rows += rows;
      out["rung" + std::to_string(rung) + "_jobs"] = jobs;
      out["rung" + std::to_string(rung) + "_curve_rows"] = rows;
      out["rung" + std::to_string(rung) + "_store_s"] = seconds_since(t0);
      const std::string name = "decide_after_rung" + std::to_string(rung);
      t0 = Clock::now();
      (void)report::load_configurations(s, {{sweep.name}});  // what an uncached decision reads
      out[name + "_load_uncached_s"] = seconds_since(t0);
      t0 = Clock::now();
      const std::size_t added = search::advance_search(s, sweep.name, 2.0, &cache);
      out[name + "_s"] = seconds_since(t0);
      out["decide_after_rung" + std::to_string(rung) + "_added"] = added;
    }
    out["curve_rows"] = total_rows;
    t0 = Clock::now();
    const std::size_t idle = search::advance_search(s, sweep.name, 3.0, &cache);
    out["decide_idle_s"] = seconds_since(t0);
    out["decide_idle_added"] = idle;
    t0 = Clock::now();
    out["standings"] = search::search_standings(s, sweep.name).size();
    out["standings_s"] = seconds_since(t0);
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
