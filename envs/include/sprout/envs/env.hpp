#pragma once
// The environment interface. An env takes its parameters once, owns all its state, and changes only
// through reset(seed) and step(action). Envs never see agents; they meet only in the runner.
//
// Contract of one episode:
//   obs = env.reset(seed);            // the reset state; env.reset_reward() is its reward (logged in the
//                                     // discounted return as r_0, never a transition)
//   loop: const StepResult& r = env.step(action);   // until r.terminated or r.truncated or r.diverged
// A StepResult stays valid until the next reset() or step().
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sprout/protocol/catalogue.hpp"

namespace sprout::envs {

// An env's parameters, names and limb groups have one source, its entry in the env catalogue of sprout_protocol,
// which the coordinator reads without linking ODE (as a model file serves both sides); the envs read it too.
// A named set of state and action indices that a development plan enables together (name, state, action).
using LimbGroup = protocol::CatalogueLimbGroup;
// One declared env parameter: its default and bounds (bools are 0 or 1, ints are whole numbers).
using ParamSpec = protocol::CatalogueParam;
// The catalogue entry of a registered env (throws std::logic_error when it has none).
const protocol::CatalogueEntry& catalogue_entry(const std::string& env_name);

// Parameter values by name; validated against the env's ParamSpecs by make_env.
using EnvParams = std::map<std::string, double>;


// What an env is: fixed at construction.
struct EnvInfo {
  std::string name;
  int obs_dim = 0;
  int action_dim = 0;
  std::vector<std::string> observation_names;  // obs_dim entries
  std::vector<std::string> action_names;       // action_dim entries
  std::vector<std::string> reward_term_names;  // names of StepResult::reward_terms, in order
  std::vector<LimbGroup> limb_groups;
  double total_mass = 0.0;  // kg, 0 for envs without bodies
};

// An env's description from its catalogue entry under `params` (dims, names, limb groups: one source with the
// coordinator), with what only the env knows: its reward terms and its bodies' total mass.
EnvInfo info_from_catalogue(const std::string& env_name, const EnvParams& params,
                            std::vector<std::string> reward_term_names, double total_mass = 0.0);

// One collision shape of a body, in world coordinates now: what a picture of the env draws (read-only).
struct Shape {
  enum class Kind { capsule, sphere };
  Kind kind = Kind::capsule;
  int body = 0;                // index of the body it belongs to (0 = torso), in the env's body order
  std::array<double, 3> a{};   // capsule: one end of its axis segment (m); sphere: the centre
  std::array<double, 3> b{};   // capsule: the other end; sphere: the centre again
  double radius = 0.0;         // m
};

// The outcome of one control step.
struct StepResult {
  std::span<const double> observation;   // obs_dim values, after the step
  double reward = 0.0;                   // equals the sum of reward_terms exactly
  std::span<const double> reward_terms;  // aligned with EnvInfo::reward_term_names
  bool terminated = false;               // absorbing state reached: no bootstrap
  bool truncated = false;                // time limit reached: bootstrap
  std::optional<std::string> diverged;   // set when the simulation blew up: the episode (and job) ends
};

class Env {
 public:
  virtual ~Env() = default;
  // The env's fixed description.
  virtual const EnvInfo& info() const = 0;
  // Starts an episode; returns the initial observation (valid until the next reset/step).
  virtual std::span<const double> reset(std::uint64_t seed) = 0;
  // The reward of the state reset() produced (Half-Cheetah 0, Humanoid the alive bonus).
  virtual double reset_reward() const = 0;
  // Applies one action (action_dim values, clipped to [-1, 1] by the env). Throws InputError naming the
  // env, the step and the dim for a NaN or infinite action.
  virtual const StepResult& step(std::span<const double> action) = 0;
  // The collision shapes of the current state in world coordinates, for drawing; empty for envs without
  // bodies (the default). Changes nothing.
  virtual std::vector<Shape> shapes() const { return {}; }
  // The torso's forward (x) position in metres: a test episode's distance is its change from reset to the
  // last step (the gait measure of `sprout query shocks`). 0 for envs without bodies (the default).
  virtual double forward_position() const { return 0.0; }
};

// The parameters an env takes, by env name. Throws InputError for an unknown env.
const std::vector<ParamSpec>& env_param_specs(const std::string& env_name);
// Names of every registered env.
std::vector<std::string> env_names();
// Builds a registered env; params are validated (unknown key, out of bounds, non-integer, non-bool ->
// InputError naming the key) and missing ones take their defaults.
std::unique_ptr<Env> make_env(const std::string& env_name, const EnvParams& params);
// `params` with every missing parameter filled in with its default, validated as make_env does.
EnvParams resolve_env_params(const std::string& env_name, const EnvParams& params);

// Throws InputError naming env, step and dim when an action value is NaN or infinite.
void check_action_finite(const std::string& env_name, long step, std::span<const double> action);
// Throws InputError when the action does not have action_dim values, then as check_action_finite.
void check_action(const std::string& env_name, long step, std::span<const double> action, int action_dim);

}  // namespace sprout::envs
