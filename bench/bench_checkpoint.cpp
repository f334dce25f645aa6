// bench_checkpoint: the size and the cost of a checkpoint of the largest state, a Half-Cheetah DDPG job with its
// replay buffer at capacity (1e6 transitions by default). Prints one JSON object: the file's size, the agent's
// state without the replay, and the seconds to serialise, to checksum (CRC-32C), to write (with fsync), and to
// read and verify and load it back. The replay is a standalone buffer filled with random transitions (filling the agent's own
// would take a million update rounds); its bytes are the same.
// Usage: bench_checkpoint [CAPACITY]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/agents/factory.hpp"
#include "sprout/agents/replay_buffer.hpp"
#include "sprout/envs/env.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/state_archive.hpp"

using namespace sprout;

namespace {
double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

agents::ReplayBuffer full_replay(int obs_dim, int action_dim, long capacity) {
  agents::ReplayBuffer replay(obs_dim, action_dim, capacity);
  util::Rng rng(1);
  std::vector<nn::Scalar> obs(static_cast<std::size_t>(obs_dim)), action(static_cast<std::size_t>(action_dim));
  for (long i = 0; i < capacity; ++i) {
    for (auto& v : obs) v = static_cast<nn::Scalar>(rng.normal());
    for (auto& v : action) v = static_cast<nn::Scalar>(rng.uniform(-1, 1));
    replay.add(obs.data(), action.data(), rng.normal(), obs.data(), false);
  }
  return replay;
}
}  // namespace

int main(int argc, char** argv) {
  const long capacity = argc > 1 ? std::atol(argv[1]) : 1000000;
  const auto spec = protocol::parse_job_spec({{"env", {{"name", "half_cheetah"}}},
                                              {"algorithm", {{"name", "ddpg"}, {"params", {{"replay_capacity", capacity}}}}},
                                              {"transfer", {{"method", "none"}}}},
                                             "bench_checkpoint");
  const auto env = envs::make_env(spec.env.name, spec.env.params);
  const int obs_dim = env->info().obs_dim, action_dim = env->info().action_dim;
  const auto agent = agents::make_agent(spec, obs_dim, action_dim, {});
  const agents::ReplayBuffer replay = full_replay(obs_dim, action_dim, capacity);

  auto start = std::chrono::steady_clock::now();
  util::StateWriter out;
  agent->save(out);
  const std::size_t agent_bytes = out.payload().size();
  out.section("replay", replay);
  const double serialize_s = seconds_since(start);
  const std::string path = (std::filesystem::temp_directory_path() / ("bench_checkpoint." + std::to_string(::getpid()) + ".state")).string();
  start = std::chrono::steady_clock::now();
  const std::string file = std::move(out).file();
  const double checksum_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  util::write_file_atomically(path, file);  // as write_state_file does
  const double write_s = seconds_since(start);
  const auto file_bytes = std::filesystem::file_size(path);

  start = std::chrono::steady_clock::now();
  util::StateReader in = util::read_state_file(path);
  const double read_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  const auto loaded_agent = agents::make_agent(spec, obs_dim, action_dim, {});
  agents::ReplayBuffer loaded(obs_dim, action_dim, capacity);
  loaded_agent->load(in);
  in.section("replay", loaded);
  in.finish();
  const double load_s = seconds_since(start);
  std::filesystem::remove(path);

  const nlohmann::json result = {{"bench", "checkpoint"},
                                 {"build_id", util::build_id()},
                                 {"job", "half_cheetah ddpg"},
                                 {"replay_capacity", capacity},
                                 {"file_mb", static_cast<double>(file_bytes) / (1 << 20)},
                                 {"agent_without_replay_kb", static_cast<double>(agent_bytes) / 1024},
                                 {"serialize_s", serialize_s},
                                 {"checksum_s", checksum_s},
                                 {"write_and_fsync_s", write_s},
                                 {"read_and_verify_s", read_s},
                                 {"load_s", load_s}};
  std::printf("%s\n", result.dump(2).c_str());
}
