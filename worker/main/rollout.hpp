#pragma once
// Playing one episode of an env with a chosen source of actions (zero, constant, random, a file of action
// vectors, or a saved actor), reporting every state to an observer. Used by `env rollout`, `env render`.
// Not thread-safe.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sprout/agents/agent.hpp"
#include "sprout/envs/env.hpp"

namespace sprout::worker {

// Where the actions of a rollout come from. One episode: begin, then next/observe per step, then end.
class ActionSource {
 public:
  virtual ~ActionSource() = default;
  virtual void begin(std::span<const double> obs, double reset_reward) { (void)obs, (void)reset_reward; }
  // The action for the current step (action_dim values), valid until the next call.
  virtual std::span<const double> next() = 0;
  virtual void observe(double reward, std::span<const double> obs, bool terminated) {
    (void)reward, (void)obs, (void)terminated;
  }
  virtual void end() {}
  // How many actions the source holds (a file's lines), or nullopt for an endless source.
  virtual std::optional<int> length() const { return std::nullopt; }
  // One line for titles and summaries, e.g. "zero", "random:7", "actions.txt".
  virtual std::string describe() const = 0;
};

// The source that `--actions TEXT` names: "zero", "const:V" or "const:V1,...,Vn" (n = action_dim),
// "random:SEED" (uniform in [-1, 1) from a portable generator seeded with SEED), or a FILE with one action
// vector per line (values separated by whitespace or commas; blank lines and lines starting with # skipped).
// Throws InputError naming the option or the file and line, with what was expected.
std::unique_ptr<ActionSource> parse_action_source(const std::string& text, int action_dim);

// The acting actor of `agent` (test mode: no noise, no update), as play_episode drives it.
std::unique_ptr<ActionSource> agent_source(agents::Agent& agent, std::string description);

// What one rollout gave.
struct RolloutSummary {
  int steps = 0;
  double reset_reward = 0.0;
  double return_ = 0.0;            // sum of the step rewards (reset reward excluded)
  double discounted_return = 0.0;  // reset_reward + sum_k gamma^k r_k, k = 1 the first step (DEFAULTS.md)
  bool terminated = false;
  bool truncated = false;
  std::optional<std::string> diverged;  // the env's or a non-finite observation's reason
};

// Called after reset (step 0, result null, action empty) and after every step k >= 1 with the action given.
using StepObserver =
    std::function<void(int step, std::span<const double> action, const envs::StepResult* result)>;

// Plays from env.reset(env_seed) until termination, truncation, divergence or `max_steps` steps (nullopt: no
// limit but the env's). Throws InputError when `source` has fewer actions than the steps asked for.
RolloutSummary roll_out(envs::Env& env, ActionSource& source, std::uint64_t env_seed, std::optional<int> max_steps,
                        double gamma, const StepObserver& observer);

}  // namespace sprout::worker
