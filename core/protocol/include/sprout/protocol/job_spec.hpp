#pragma once
// The job spec: everything that defines one run (env, algorithm, networks, development plan, transfer,
// seed, budget), as plain data. Parsed once at the edge (job_json.hpp); every default is filled in there.
// The defaults below are DEFAULTS.md's; PROTOCOL.md documents every field.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sprout::protocol {

// Job spec versions (PROTOCOL.md 1.1). A version selects the defaults of the keys a spec leaves out; the structs
// below hold the newest version's. Version 2 made DDPG's inverting_grad true (docs/defaults.md, experiment E6).
// The canonical form is written in version 1's terms with every field explicit, so that equivalent specs get
// one job id whatever version they were written in.
inline constexpr int kOldestJobSpecVersion = 1;
inline constexpr int kJobSpecVersion = 2;
inline constexpr int kCanonicalSpecVersion = 1;

// The environment and its parameters (validated against the env catalogue; every parameter filled in).
struct EnvSpec {
  std::string name = "point_mass";
  std::map<std::string, double> params;  // bools as 0/1

  bool operator==(const EnvSpec&) const = default;
};

enum class HiddenActivation { leaky_relu, tanh, relu, linear };

// Network shapes shared by both algorithms.
struct NetworkSpec {
  std::vector<int> actor_hidden = {50, 25};
  std::vector<int> critic_hidden = {50, 25};
  HiddenActivation activation = HiddenActivation::leaky_relu;  // slope 0.01
  bool actor_input_batch_norm = true;  // BN on the actor's input only (after DL_s), no learnable scale
  double init_std = 0.01;              // weights and biases ~ N(0, init_std)

  bool operator==(const NetworkSpec&) const = default;
};

enum class DdpgNoise { ornstein_uhlenbeck, truncated_gaussian };

// DDPG hyperparameters (REFERENCE.md 10).
struct DdpgSpec {
  double alpha_actor = 1e-4;
  double alpha_critic = 1e-3;
  double gamma = 0.99;
  int minibatch = 64;
  int replay_capacity = 1000000;
  int warmup = 250;             // transitions stored before the first update
  double tau = 0.001;           // soft target update
  int force_more_update = 0;    // extra update rounds per stored transition
  DdpgNoise noise = DdpgNoise::ornstein_uhlenbeck;
  double noise_sigma = 1e-3;    // OU sigma, or the truncated Gaussian's std
  double ou_theta = 0.15;
  double ou_dt = 1e-2;
  bool reset_replay_at_transfer = false;
  // Inverting gradients (REFERENCE.md 10): dQ/da scaled by (1 - a)/2 when it pushes a up, (a + 1)/2 when down,
  // so the actor's unclipped output is pulled back into [-1, 1].
  bool inverting_grad = true;  // false in spec_version 1
  double adam_beta1 = 0.0;
  double adam_beta2 = 0.999;

  bool operator==(const DdpgSpec&) const = default;
};

// NFAC(lambda)-V hyperparameters (REFERENCE.md 11).
struct NfacSpec {
  double alpha_actor = 1e-4;
  double alpha_critic = 1e-3;
  double gamma = 0.99;
  double lambda = 0.9;         // < 0: plain fitted targets
  int fitted_iterations = 10;
  int critic_steps = 1;        // full-batch Adam steps per fitted iteration
  int actor_steps = 30;        // full-batch Adam steps of CACLA
  double noise_sigma = 0.1;    // truncated Gaussian exploration in [-1, 1]
  bool gae = false;
  bool update_critic_first = false;
  bool update_delta_neg = false;
  bool vnn_from_scratch = false;

  bool operator==(const NfacSpec&) const = default;
};

// The `dummy` agent's knobs, for the sweep system's tests and benchmarks: no learning, deterministic curves.
struct DummyAgentSpec {
  int sleep_ms = 0;       // per learning episode
  int fail_at = -1;       // throw at this learning episode (-1: never)
  int diverge_at = -1;    // report divergence at this learning episode (-1: never)
  // Late fields (PROTOCOL.md 1.3 rule 7): a known true quality. With quality set, the return after n learning
  // episodes is an increasing affine function of quality (1 - exp(-n / tau)) + a per-seed offset (sd seed_sd) +
  // per-episode noise (sd episode_sd); unset, the agent behaves as before and the other three are ignored.
  std::optional<double> quality;  // in [-kMaxQuality, kMaxQuality]
  double tau = 100.0;       // learning episodes
  double seed_sd = 0.0;
  double episode_sd = 0.0;
  static constexpr double kMaxQuality = 1000.0;  // also where the agent's reward reaches 0 (dummy_agent.hpp)

  bool operator==(const DummyAgentSpec&) const = default;
};

enum class Algorithm { ddpg, nfac, dummy };

struct AlgorithmSpec {
  Algorithm name = Algorithm::ddpg;
  DdpgSpec ddpg;    // used when name == ddpg
  NfacSpec nfac;    // used when name == nfac
  DummyAgentSpec dummy;

  bool operator==(const AlgorithmSpec&) const = default;
};

// One stage entry of a plan: a limb group, or only its state or action part.
struct StageEntry {
  enum class Part { both, state, action };
  std::string group;      // a limb group name of the env
  Part part = Part::both;

  bool operator==(const StageEntry&) const = default;
};
using Stage = std::vector<StageEntry>;

enum class TriggerKind { intrinsic_motivation, fixed_episodes };

// When to transfer to the next stage (REFERENCE.md 8).
struct TriggerSpec {
  TriggerKind kind = TriggerKind::intrinsic_motivation;
  int sm = 10;                  // smoothing: scores per mean
  int wi = 20;                  // window shift between the two means
  std::vector<int> episodes;    // fixed_episodes: learning episode at which stage k+1 is enabled

  bool operator==(const TriggerSpec&) const = default;
};

// The development plan and pi+. Dims in no stage are always enabled; stage 0 is enabled at episode 0.
struct DevelopmentSpec {
  std::vector<Stage> plan;
  std::vector<double> pi_plus;      // one value per action dim (filled with 0.0 by default)
  bool informed = true;             // disabled action dims get pi+ after the noise (false: keep the noise)
  TriggerSpec trigger;

  bool operator==(const DevelopmentSpec&) const = default;
};

enum class TransferMethod { none, initialization, ewc };

// How to transfer (REFERENCE.md 9); `none` is the no-DL baseline (no plan, full space from the start).
struct TransferSpec {
  TransferMethod method = TransferMethod::none;
  double ewc_beta = 1.0;
  double ewc_eta = 0.995;         // per learning episode decay of the penalty; < 0: no decay
  double ewc_fisher_beta = 0.99;  // decay of the Fisher estimate per actor update
  // Option: at a transfer the actor's BN running statistics restart from the last learning episode's states,
  // seen through the new gates (so the acting network never normalises with an empty count).
  bool reset_batch_norm = false;
  bool reset_adam = false;        // option: reset the Adam state at a transfer
  // Option beyond the paper: the BN running statistics of hidden state dims are gathered from the ungated
  // observations during the source task, so a dim that opens is normalised correctly from its first step.
  bool ungated_bn_statistics = false;
  // Beyond the paper (its conclusion's "continuous transfer"): the gates of the dims a transfer opens go from 0 to
  // 1 over ramp_episodes learning episodes (0: at once, the reference), and an opening action dim blends
  // gate * pi(s) + (1 - gate) * pi+. With ramp_stochastic each opening dim is instead open at each step with a
  // probability that rises the same way.
  int ramp_episodes = 0;
  bool ramp_stochastic = false;

  bool operator==(const TransferSpec&) const = default;
};

// The run length.
struct BudgetSpec {
  int learning_episodes = 2000;
  int test_episodes = 1;  // test episodes (no noise) after every learning episode

  bool operator==(const BudgetSpec&) const = default;
};

struct JobSpec {
  EnvSpec env;
  AlgorithmSpec algorithm;
  NetworkSpec network;
  DevelopmentSpec development;  // ignored (and canonicalised away) when transfer.method == none
  TransferSpec transfer;
  std::uint64_t seed = 0;
  BudgetSpec budget;

  bool operator==(const JobSpec&) const = default;
};

}  // namespace sprout::protocol
