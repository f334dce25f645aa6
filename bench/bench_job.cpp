// bench_job: the cost of real jobs, per env and algorithm, so that users can size sweeps and Slurm's --mem.
// Each job runs in its own child process (so max RSS is its own); prints one JSON object:
//   train_steps_per_s (learning steps: act, step, store, update), core_s_per_episode (learning + test episode,
//   CPU time), max_rss_mb, with the episode count and the learning steps per episode.
// replay_mb_at_capacity: DDPG's replay memory once full (1e6 transitions by default), to add for long runs.
// Usage: bench_job [EPISODES]   (default 40 learning episodes, one test episode each; DDPG updates start after
// 250 stored transitions, which short Humanoid episodes reach only after about 10 episodes)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"
#include "sprout/envs/env.hpp"
#include "sprout/nn/types.hpp"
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
    // DDPG's replay grows to its capacity over a long run: the memory a full-length job needs beyond max_rss_mb.
    const auto env = envs::make_env(spec.env.name, spec.env.params);
    const auto& info = *env;
    const double transition_bytes = sizeof(nn::Scalar) * (2.0 * info.info().obs_dim + info.info().action_dim + 2.0);
    const double replay_mb = algorithm == "ddpg" ? spec.algorithm.ddpg.replay_capacity * transition_bytes / (1 << 20) : 0.0;
    const nlohmann::json out = {{"replay_mb_at_capacity", replay_mb},
                                {"train_steps_per_s", static_cast<double>(learning_steps + test_steps) / cpu},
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
  const int episodes = argc > 1 ? std::atoi(argv[1]) : 40;
  nlohmann::json out = {{"bench", "job"}, {"build_id", util::build_id()}};
  for (const std::string env : {"half_cheetah", "humanoid"})
    for (const std::string algorithm : {"ddpg", "nfac"}) out[env + "_" + algorithm] = measure_in_child(env, algorithm, episodes);
  std::printf("%s\n", out.dump(2).c_str());
}
