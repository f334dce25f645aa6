// bench_submit: a big sweep into the store, as `sprout submit --db` and `sprout run` store it (ingest::store_sweep:
// expanded as a stream, 4,096 jobs per store call, one transaction), on a real WAL file in the temp directory.
//   submit_s          wall time from the parsed sweep file to the committed sweep
//   submit_cpu_s      the process's CPU time (user + system) over it
//   jobs_per_s        jobs / submit_s
//   peak_rss_mb       the process's peak resident set (VmHWM) after it; the parsed file alone is a few kB
//   db_mb             the database file's size
// The sweep: dummy env and agent, seeds 0 .. jobs-1, one block. Prints one JSON object.
// Usage: bench_submit [jobs (1000000)]
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/broker/broker.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/clock.hpp"

using namespace sprout;

namespace {

double cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  const long jobs = argc > 1 ? std::atol(argv[1]) : 1000000;
  if (jobs < 1 || jobs > static_cast<long>(sweep::kMaxCombinations)) {
    std::fprintf(stderr, "usage: bench_submit [jobs (1 to %zu)]\n", sweep::kMaxCombinations);
    return 2;
  }
  const auto dir = std::filesystem::temp_directory_path() / ("sprout_bench_submit_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const nlohmann::json doc = {{"name", "big"},
                              {"base", {{"env", {{"name", "dummy"}}},
                                        {"algorithm", {{"name", "dummy"}}},
                                        {"budget", {{"learning_episodes", 1}, {"test_episodes", 1}}}}},
                              {"seeds", {{"from", 0}, {"to", jobs - 1}}},
                              {"grid", nlohmann::json::array({{{"name", "all"}}})}};
  const auto file = sweep::parse_sweep(doc, "bench_submit");
  const std::string db = (dir / "submit.db").string();
  ingest::StoredSweep stored;
  const double cpu0 = cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  {
    auto store = store::Store::open(db);
    stored = ingest::store_sweep(store, file, doc.dump(), util::unix_now());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_s() - cpu0;
  const double db_mb = static_cast<double>(std::filesystem::file_size(db)) / (1 << 20);
  std::filesystem::remove_all(dir);
  const nlohmann::json out = {{"bench", "submit"},
                              {"build_id", util::build_id()},
                              {"jobs", stored.jobs},
                              {"new_jobs", stored.report.new_jobs},
                              {"submit_s", wall},
                              {"submit_cpu_s", cpu},
                              {"jobs_per_s", static_cast<double>(stored.jobs) / wall},
                              {"peak_rss_mb", peak_rss_mb()},
                              {"db_mb", db_mb}};
  std::printf("%s\n", out.dump().c_str());
  return stored.jobs == static_cast<std::size_t>(jobs) ? 0 : 1;
}
