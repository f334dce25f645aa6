// Env throughput: control steps per second of each ODE env under uniform random actions in [-1, 1], one
// core, resets (full rebuilds) included. Prints one JSON object on stdout. The steps-per-second figures use
// this thread's CPU time, so that other processes on a shared machine do not distort them; the wall-clock
// figures are printed beside them.
//   build-envs/bench/bench_envs [seconds_per_env]   (default 3)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/util/rng.hpp"

namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Measure {
  double steps_per_s = 0.0;       // per CPU second
  double wall_steps_per_s = 0.0;  // per wall-clock second
  double us_per_step = 0.0;
  double mean_episode_steps = 0.0;
  long diverged = 0;
};

Measure run(const std::string& name, double seconds) {
  using Clock = std::chrono::steady_clock;
  auto env = sprout::envs::make_env(name, {});
  sprout::util::Rng rng(12345, 0);
  std::vector<double> action(env->info().action_dim);
  long steps = 0, episodes = 0, diverged = 0;
  env->reset(0);
  const auto start = Clock::now();
  const double cpu_start = thread_cpu_seconds();
  const auto deadline = start + std::chrono::duration<double>(seconds);
  while (Clock::now() < deadline) {
    for (int k = 0; k < 200; ++k) {
      for (double& a : action) a = rng.uniform(-1.0, 1.0);
      const auto& r = env->step(action);
      ++steps;
      if (r.diverged) ++diverged;
      if (r.terminated || r.truncated || r.diverged) {
        ++episodes;
        env->reset(0);
      }
    }
  }
  const double elapsed = thread_cpu_seconds() - cpu_start;
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  Measure m;
  m.steps_per_s = steps / elapsed;
  m.wall_steps_per_s = steps / wall;
  m.us_per_step = 1e6 * elapsed / steps;
  m.mean_episode_steps = episodes > 0 ? static_cast<double>(steps) / episodes : static_cast<double>(steps);
  m.diverged = diverged;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
  const Measure hc = run("half_cheetah", seconds);
  const Measure hu = run("humanoid", seconds);
  std::printf(
      "{\"env_steps_per_s_half_cheetah\": %.0f, \"wall_env_steps_per_s_half_cheetah\": %.0f, "
      "\"us_per_step_half_cheetah\": %.2f, \"mean_episode_steps_half_cheetah\": %.1f, "
      "\"diverged_half_cheetah\": %ld, "
      "\"env_steps_per_s_humanoid\": %.0f, \"wall_env_steps_per_s_humanoid\": %.0f, "
      "\"us_per_step_humanoid\": %.2f, \"mean_episode_steps_humanoid\": %.1f, "
      "\"diverged_humanoid\": %ld, \"seconds_per_env\": %.1f}\n",
      hc.steps_per_s, hc.wall_steps_per_s, hc.us_per_step, hc.mean_episode_steps, hc.diverged, hu.steps_per_s,
      hu.wall_steps_per_s, hu.us_per_step, hu.mean_episode_steps, hu.diverged, seconds);
  return 0;
}
