// bench_nn: DDPG update throughput and act() latency at Half-Cheetah (18 x 6) and Humanoid (45 x 17) sizes.
// One thread; everything an update really does (DL, BN, Adam, soft updates; EWC off); act() with DL, BN running
// statistics, OU noise and pi+. Prints one JSON object.
#include <chrono>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/agents/ddpg.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/rng.hpp"

using namespace sprout;

namespace {

struct Figures {
  double updates_per_s;
  double act_us;
};

Figures measure(int obs_dim, int action_dim) {
  nlohmann::json j = {{"env", {{"name", "dummy"}, {"params", {{"obs_dim", obs_dim}, {"action_dim", action_dim}, {"steps", 1000}}}}},
                      {"algorithm", {{"name", "ddpg"}}},
                      {"development", {{"plan", nlohmann::json::array({nlohmann::json::array({"all"})})}}},
                      {"transfer", {{"method", "initialization"}}}};
  const auto spec = protocol::parse_job_spec(j, "bench_nn");
  // Gate the last state dim and the last action dim off, so the DL layers really mask.
  agents::StagedDims dims{std::vector<int>(obs_dim, 0), std::vector<int>(action_dim, 0)};
  dims.state_stage.back() = 1;
  dims.action_stage.back() = 1;
  agents::Ddpg agent(spec, obs_dim, action_dim, dims);
  util::Rng rng(1);
  std::vector<double> obs(obs_dim);
  for (auto& v : obs) v = rng.normal();
  agent.begin_episode(obs, 0.0, true);
  for (int t = 0; t < 400; ++t) {  // fills the replay past the warm-up (updates run from 250 on)
    agent.act();
    for (auto& v : obs) v = rng.normal();
    agent.observe(rng.normal(), obs, false);
  }
  using clock = std::chrono::steady_clock;
  const int updates = 4000;
  auto start = clock::now();
  for (int i = 0; i < updates; ++i) agent.update_round();
  const double update_s = std::chrono::duration<double>(clock::now() - start).count();
  const int acts = 200000;
  double sink = 0;
  start = clock::now();
  for (int i = 0; i < acts; ++i) sink += agent.act()[0];
  const double act_s = std::chrono::duration<double>(clock::now() - start).count();
  if (sink == 12345.678) std::puts("");
  return {updates / update_s, act_s / acts * 1e6};
}

}  // namespace

int main() {
  const Figures hc = measure(18, 6), hum = measure(45, 17);
  nlohmann::json out = {{"bench", "nn"},
                        {"build_id", util::build_id()},
                        {"scalar", util::scalar_name()},
                        {"ddpg_updates_per_s_half_cheetah", hc.updates_per_s},
                        {"ddpg_updates_per_s_humanoid", hum.updates_per_s},
                        {"act_us_half_cheetah", hc.act_us},
                        {"act_us_humanoid", hum.act_us}};
  std::printf("%s\n", out.dump(2).c_str());
}
