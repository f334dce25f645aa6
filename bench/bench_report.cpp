// bench_report: the cost of a figure from a database of the paper's size: 20 configurations x 60 seeds x 2,000
// learning episodes (one test episode each: 2.4 million curve rows) in one sweep of a real WAL file.
//   load_s       report::load_configurations: the job rows, then one primary-key SELECT of curve rows per run,
//                over up to 4 read-only connections in parallel
//   sqlite_scan_s  the bound of one connection: a bare scan of the same 2.4 million rows (sweep_jobs -> curves)
//   aggregate_s  make_figures: per run the running maximum, per configuration and episode the quartiles
//   svg_s        figure_csv + figure_json + figure_svg of every figure
//   total_s      the three together (the target: under 0.5 s)
// Prints one JSON object. Usage: bench_report [configurations (20)] [seeds (60)] [episodes (2000)]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/build_info.hpp"

using namespace sprout;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

protocol::JobSpec spec(int config, int seed, int episodes) {
  const nlohmann::json j = {{"env", {{"name", "half_cheetah"}}},
                            {"algorithm", {{"name", config % 2 ? "nfac" : "ddpg"}}},
                            {"transfer", {{"method", "none"}}},
                            {"network", {{"init_std", 0.01 + 0.001 * config}}},
                            {"seed", seed},
                            {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}};
  return protocol::parse_job_spec(j, "bench");
}

protocol::JobResult result(const std::string& id, int seed, int episodes) {
  protocol::JobResult r;
  r.job_id = id;
  r.build_id = util::build_id();
  for (int e = 0; e < episodes; ++e) {
    const double x = std::sin(e * 0.01 + seed) * 50 + e * 0.1;
    r.learning.push_back({e, 500, x, x * 0.5, 0});
    r.tests.push_back({e, 0, 500, x + 1.0, x * 0.25});
  }
  r.wall_time_s = 300.0;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int configs = argc > 1 ? std::atoi(argv[1]) : 20;
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 60;
  const int episodes = argc > 3 ? std::atoi(argv[3]) : 2000;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("bench_report_" + std::to_string(::getpid()) + ".db")).string();
  double build_s = 0;
  {
    const auto t0 = Clock::now();
    store::Store s = store::Store::open(path);
    std::vector<store::NewJob> jobs;
    for (int c = 0; c < configs; ++c)
      for (int seed = 0; seed < seeds; ++seed) {
        jobs.push_back(ingest::to_new_job(sweep::expanded_job(spec(c, seed, episodes), {"grid", "config " + std::to_string(c)})));
      }
    (void)s.add_sweep("bench", "", 0, "", jobs, 0.0);
    for (std::size_t i = 0; i < jobs.size(); ++i)
      (void)s.record_result(result(jobs[i].id, static_cast<int>(i % seeds), episodes), 1.0);
    build_s = seconds_since(t0);
  }
  double load_s = 0, aggregate_s = 0, svg_s = 0, scan_s = 0;
  std::size_t figures = 0, bytes = 0;
  constexpr int kRepeats = 3;  // the best of three (a warm page cache, as after the sweep wrote the file)
  for (int rep = 0; rep < kRepeats; ++rep) {
    store::Store s = store::Store::open_read_only(path);
    auto t0 = Clock::now();
    report::Selection sel;
    sel.sweeps = {"bench"};
    auto loaded = report::load_configurations(s, sel);
    const double l = seconds_since(t0);
    t0 = Clock::now();
    {
      store::Query q = s.database().query(
          "SELECT c.job, c.episode, c.train_discounted_return, c.test_discounted_return FROM sweep_jobs m "
          "JOIN curves c ON c.job = m.job WHERE m.sweep = 1");
      double sum = 0;
      while (q->step()) sum += q->column_double(3) + static_cast<double>(q->column_int(1));
      if (sum == 0.123) std::printf("?");
    }
    if (rep == 0 || seconds_since(t0) < scan_s) scan_s = seconds_since(t0);
    t0 = Clock::now();
    const auto figs = report::make_figures(std::move(loaded), {});
    const double a = seconds_since(t0);
    t0 = Clock::now();
    bytes = 0;
    for (const auto& f : figs)
      bytes += report::figure_csv(f).size() + report::figure_json(f).size() + report::figure_svg(f).size();
    const double v = seconds_since(t0);
    if (rep == 0 || l + a + v < load_s + aggregate_s + svg_s) load_s = l, aggregate_s = a, svg_s = v;
    figures = figs.size();
  }
  if (!std::getenv("BENCH_REPORT_KEEP")) std::filesystem::remove(path);
  std::filesystem::remove(path + "-wal");
  std::filesystem::remove(path + "-shm");
  const nlohmann::ordered_json out = {
      {"bench", "report"},
      {"build", util::build_id()},
      {"configurations", configs},
      {"seeds", seeds},
      {"episodes", episodes},
      {"curve_rows", static_cast<long long>(configs) * seeds * episodes},
      {"figures", figures},
      {"output_bytes", bytes},
      {"build_db_s", build_s},
      {"load_s", load_s},
      {"sqlite_scan_s", scan_s},
      {"aggregate_s", aggregate_s},
      {"svg_s", svg_s},
      {"total_s", load_s + aggregate_s + svg_s},
      {"target_total_s", 0.5}};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
