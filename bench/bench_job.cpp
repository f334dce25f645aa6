// bench_job: the cost of real jobs, per env and algorithm, so that users can size sweeps and Slurm's --mem.
// Each job runs in its own child process (so max RSS is its own); prints one JSON object:
//   train_steps_per_s (learning steps: act, step, store, update), core_s_per_episode (learning + test episode,
//   CPU time), max_rss_mb, with the episode count and the learning steps per episode.
// Usage: bench_job [EPISODES]   (default 20 learning episodes, one test episode each)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/build_info.hpp"

using namespace sprout;

namespace {

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

nlohmann::json measure_in_child(const std::string& env, const std::string& algorithm, int episodes) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const auto spec = protocol::parse_job_spec(
        {{"env", {{"name", env}}}, {"algorithm", {{"name", algorithm}}}, {"transfer", {{"method", "none"}}},
         {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}},
        "bench_job");
    const double start = cpu_seconds();
    const auto result = runner::run_job(spec);
    const double cpu = cpu_seconds() - start;
    long learning_steps = 0, test_steps = 0;
    for (const auto& e : result.learning) learning_steps += e.steps;
    for (const auto& e : result.tests) test_steps += e.steps;
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    // Learning steps carry the updates; test steps cost about one env step and one act each.
    const nlohmann::json out = {{"train_steps_per_s", static_cast<double>(learning_steps + test_steps) / cpu},
                                {"core_s_per_episode", cpu / episodes},
                                {"max_rss_mb", static_cast<double>(usage.ru_maxrss) / 1024.0},
                                {"learning_steps_per_episode", static_cast<double>(learning_steps) / episodes},
                                {"episodes", episodes}};
    const std::string text = out.dump();
    if (write(fds[1], text.data(), text.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buffer[4096];
  ssize_t n;
  while ((n = read(fds[0], buffer, sizeof buffer)) > 0) text.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || text.empty()) return {{"error", "child failed"}};
  return nlohmann::json::parse(text);
}

}  // namespace

int main(int argc, char** argv) {
  const int episodes = argc > 1 ? std::atoi(argv[1]) : 20;
  nlohmann::json out = {{"bench", "job"}, {"build_id", util::build_id()}};
  for (const std::string env : {"half_cheetah", "humanoid"})
    for (const std::string algorithm : {"ddpg", "nfac"}) out[env + "_" + algorithm] = measure_in_child(env, algorithm, episodes);
  std::printf("%s\n", out.dump(2).c_str());
}
