// bench_coordinator forks a coordinator process and processes of simulated workers: killed by a timeout, it must
// take them with it instead of leaving them spinning.
#include <catch2/catch.hpp>

#include "fixtures/cluster_fixture.hpp"

using namespace sprout::cluster_test;

namespace {

// Beside the worker in the build tree; absent when benchmarks are not built.
std::string bench_coordinator() {
  return (fs::path(SPROUT_WORKER_EXE).parent_path().parent_path() / "bench" / "bench_coordinator").string();
}

std::vector<pid_t> children_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
  std::vector<pid_t> out;
  for (pid_t child; in >> child;) out.push_back(child);
  return out;
}

// Running, as opposed to gone or a zombie waiting for init.
bool alive(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(in, stat);
  const auto close = stat.rfind(')');
  return close != std::string::npos && close + 2 < stat.size() && stat[close + 2] != 'Z';
}

}  // namespace

TEST_CASE("bench_coordinator killed with SIGKILL takes its child processes with it", "[bench]") {
  if (!fs::exists(bench_coordinator())) return;  // benchmarks not built
  Cluster c;
  ::setenv("SPROUT_BENCH_ONLY", "hold", 1);  // the part with the most children: a coordinator, then worker holders
  Process bench({bench_coordinator(), "1", "300", "1"}, c.file("bench.log"));
  ::unsetenv("SPROUT_BENCH_ONLY");
  std::vector<pid_t> children;
  REQUIRE(eventually([&] { return (children = children_of(bench.pid())).size() >= 2; }, 30s));
  bench.kill(SIGKILL);
  const bool all_gone = eventually([&] {
    return std::none_of(children.begin(), children.end(), alive);
  }, 10s);
  for (pid_t p : children) ::kill(p, SIGKILL);  // whatever the outcome, nothing outlives the test
  CHECK(all_gone);
}
