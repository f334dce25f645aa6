// DDPG and NFAC with developmental layers, through real episodes of the point_mass env.
#include <catch2/catch.hpp>

#include "job_fixture.hpp"
#include "sprout/agents/ddpg.hpp"
#include "sprout/agents/factory.hpp"
#include "sprout/agents/nfac.hpp"
#include "sprout/envs/point_mass.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;
using sprout::testing::hide_dims_23;
using sprout::testing::point_mass_job;

namespace {
agents::StagedDims staged(const protocol::JobSpec& spec) {
  const auto plan = protocol::resolve_plan(spec);
  return {plan.state_stage, plan.action_stage};
}

std::unique_ptr<envs::Env> env_of(const protocol::JobSpec& spec) { return envs::make_env(spec.env.name, spec.env.params); }

template <class A>
void play(A& agent, envs::Env& env, int episodes) {
  for (int e = 0; e < episodes; ++e) {
    runner::play_episode(env, agent, 0, true, 0.99);
    runner::play_episode(env, agent, 0, false, 0.99);
  }
}

// Weights of `net` that touch input i or output j: column i of the first layer, row j (and bias j) of the last.
nn::Vector connected_weights(const nn::Mlp& net, std::vector<int> inputs, std::vector<int> outputs) {
  const auto& layout = net.layout();
  const int in = net.shape().input, h0 = net.shape().hidden.front(), h_last = net.shape().hidden.back();
  const int out = net.shape().output;
  std::vector<nn::Scalar> picked;
  for (int i : inputs)
    for (int r = 0; r < h0; ++r) picked.push_back(net.params()[layout[0].offset + i * h0 + r]);
  const auto& w_last = layout[layout.size() - 2];
  const auto& b_last = layout.back();
  for (int j : outputs) {
    for (int c = 0; c < h_last; ++c) picked.push_back(net.params()[w_last.offset + c * out + j]);
    picked.push_back(net.params()[b_last.offset + j]);
  }
  (void)in;
  return Eigen::Map<nn::Vector>(picked.data(), static_cast<Eigen::Index>(picked.size()));
}
}  // namespace

TEST_CASE("weights connected to disabled inputs and outputs stay unchanged (paper Fig. 3)", "[agents]") {
  for (const std::string algorithm : {"ddpg", "nfac"}) {
    const auto spec = point_mass_job(algorithm, hide_dims_23("initialization", 19));
    auto env = env_of(spec);
    std::unique_ptr<agents::ActorAgent> agent, fresh;
    if (algorithm == "ddpg") {
      agent = std::make_unique<agents::Ddpg>(spec, 4, 4, staged(spec));
      fresh = std::make_unique<agents::Ddpg>(spec, 4, 4, staged(spec));
    } else {
      agent = std::make_unique<agents::Nfac>(spec, 4, 4, staged(spec));
      fresh = std::make_unique<agents::Nfac>(spec, 4, 4, staged(spec));
    }
    play(*agent, *env, 15);
    INFO(algorithm);
    CHECK(agent->actor().params() != fresh->actor().params());  // learning happened
    CHECK(connected_weights(agent->actor(), {2, 3}, {2, 3}) == connected_weights(fresh->actor(), {2, 3}, {2, 3}));
    // Enabled dims did learn.
    CHECK(connected_weights(agent->actor(), {0}, {0}) != connected_weights(fresh->actor(), {0}, {0}));
    if (algorithm == "ddpg") {
      const auto& critic = static_cast<agents::Ddpg&>(*agent).critic();
      const auto& critic0 = static_cast<agents::Ddpg&>(*fresh).critic();
      // Critic input = (s0..s3, a0..a3): disabled are s2, s3, a2, a3 = inputs 2, 3, 6, 7.
      CHECK(connected_weights(critic, {2, 3, 6, 7}, {}) == connected_weights(critic0, {2, 3, 6, 7}, {}));
    } else {
      const auto& critic = static_cast<agents::Nfac&>(*agent).critic();
      const auto& critic0 = static_cast<agents::Nfac&>(*fresh).critic();
      CHECK(connected_weights(critic, {2, 3}, {}) == connected_weights(critic0, {2, 3}, {}));
    }
  }
}

TEST_CASE("jobs with the same seed and different plans start from the same initial weights", "[agents]") {
  const auto no_dl = point_mass_job("ddpg");
  const auto dl = point_mass_job("ddpg", hide_dims_23("ewc", 5));
  agents::Ddpg a(no_dl, 4, 4, staged(no_dl)), b(dl, 4, 4, staged(dl));
  CHECK(a.actor().params() == b.actor().params());
  CHECK(a.critic().params() == b.critic().params());
  auto other_seed = point_mass_job("ddpg", {{"seed", 1}});
  agents::Ddpg c(other_seed, 4, 4, staged(other_seed));
  CHECK(a.actor().params() != c.actor().params());
}

namespace {
// Records every action an env receives.
class RecordingEnv final : public envs::Env {
 public:
  explicit RecordingEnv(std::unique_ptr<envs::Env> inner) : inner_(std::move(inner)) {}
  const envs::EnvInfo& info() const override { return inner_->info(); }
  std::span<const double> reset(std::uint64_t seed) override { return inner_->reset(seed); }
  double reset_reward() const override { return inner_->reset_reward(); }
  const envs::StepResult& step(std::span<const double> a) override {
    actions.emplace_back(a.begin(), a.end());
    return inner_->step(a);
  }
  std::vector<std::vector<double>> actions;

 private:
  std::unique_ptr<envs::Env> inner_;
};
}  // namespace

TEST_CASE("pi+ values are what the env receives on disabled action dims", "[agents]") {
  for (const std::string algorithm : {"ddpg", "nfac"}) {
    const auto spec = point_mass_job(algorithm, hide_dims_23("initialization", 3, {0.0, 0.0, 0.3, -0.7}));
    RecordingEnv env(env_of(spec));
    auto agent = agents::make_agent(spec, 4, 4, staged(spec));
    for (bool learning : {true, false}) {
      env.actions.clear();
      runner::play_episode(env, *agent, 0, learning, 0.99);
      INFO(algorithm << (learning ? " learning" : " test"));
      REQUIRE(env.actions.size() == 50);
      for (const auto& a : env.actions) {
        CHECK(a[2] == 0.3);
        CHECK(a[3] == -0.7);
      }
      CHECK(env.actions[10][0] != 0.0);
    }
    for (int e = 0; e < 3; ++e) runner::play_episode(env, *agent, 0, true, 0.99);  // the transfer happens at 3
    env.actions.clear();
    runner::play_episode(env, *agent, 0, true, 0.99);
    CHECK(agent->stage() == 1);
    CHECK(env.actions[5][2] != 0.3);  // enabled now: the actor controls it
  }
}

TEST_CASE("a gradual transfer blends an opening action dim: gate * pi(s) + (1 - gate) * pi+", "[agents]") {
  // DDPG makes no update before its 250-transition warm-up: two agents that differ only in pi+ keep the same
  // weights through 2 learning episodes of 50 steps, so a test episode's action shows the blend's pi+ share.
  const auto first_test_action = [](int ramp, double pi_plus, bool stochastic) {
    nlohmann::json patch = hide_dims_23("initialization", 1, {0.0, 0.0, pi_plus, pi_plus});
    patch["transfer"]["ramp_episodes"] = ramp;
    patch["transfer"]["ramp_stochastic"] = stochastic;
    const auto spec = point_mass_job("ddpg", patch);
    RecordingEnv env(env_of(spec));
    auto agent = agents::make_agent(spec, 4, 4, staged(spec));
    runner::play_episode(env, *agent, 0, true, 0.99);
    runner::play_episode(env, *agent, 0, true, 0.99);  // the transfer at episode 1 opens dims 2 and 3
    REQUIRE(agent->stage() == 1);
    env.actions.clear();
    runner::play_episode(env, *agent, 0, false, 0.99);  // after learning episode 1: gate (2 - 1 + 1) / K
    return env.actions;
  };
  const auto ramped0 = first_test_action(4, 0.0, false), ramped1 = first_test_action(4, 1.0, false);
  CHECK(ramped1[0][2] - ramped0[0][2] == Approx(0.5).epsilon(1e-12));  // (1 - 0.5) * (1 - 0)
  CHECK(ramped1[0][3] - ramped0[0][3] == Approx(0.5).epsilon(1e-12));
  CHECK(ramped1[0][0] == ramped0[0][0]);  // a stage-0 dim is not on a ramp
  const auto open0 = first_test_action(0, 0.0, false), open1 = first_test_action(0, 1.0, false);
  CHECK(open1[0][2] == open0[0][2]);  // at once (the reference): the actor alone
  CHECK(open1[0][2] != ramped1[0][2]);
  // The stochastic form: at gate 0.5 each step plays pi+ exactly or the actor's output, both often.
  const auto coin = first_test_action(4, 0.7, true);
  int closed = 0;
  for (const auto& a : coin) closed += a[2] == 0.7;
  CHECK(closed > 10);
  CHECK(closed < 40);
}

TEST_CASE("a gradual transfer of 0 episodes is the reference: the same job id and the same curve, bit for bit",
          "[agents]") {
  nlohmann::json patch = hide_dims_23("initialization", 3);
  const auto reference = point_mass_job("nfac", patch);
  patch["transfer"]["ramp_episodes"] = 0;
  patch["transfer"]["ramp_stochastic"] = false;
  const auto explicit_zero = point_mass_job("nfac", patch);
  CHECK(protocol::job_id(explicit_zero) == protocol::job_id(reference));
  CHECK(protocol::canonical_text(reference).find("ramp") == std::string::npos);
  const auto a = runner::run_job(reference), b = runner::run_job(explicit_zero);
  CHECK(a.learning == b.learning);
  CHECK(a.tests == b.tests);
  patch["transfer"]["ramp_episodes"] = 5;
  CHECK(protocol::job_id(point_mass_job("nfac", patch)) != protocol::job_id(reference));
}

TEST_CASE("at a transfer: EWC writes theta_source into the actor only - initialization changes no weight", "[agents]") {
  for (const std::string method : {"ewc", "initialization"}) {
    const auto spec = point_mass_job("ddpg", hide_dims_23(method, 6));
    auto env = env_of(spec);
    agents::Ddpg agent(spec, 4, 4, staged(spec));
    for (int e = 0; e < 6; ++e) runner::play_episode(*env, agent, 0, true, 0.99);
    const nn::Vector actor_before = agent.actor().params();
    const nn::Vector target_before = agent.target_actor().params();
    const nn::Vector adam_v = agent.actor_adam().second_moment();
    const long adam_t = agent.actor_adam().steps();
    const nn::Scalar bn_count = agent.actor().batch_norm().count();
    const auto obs = env->reset(0);
    agent.begin_episode(obs, env->reset_reward(), true);  // the transfer happens here
    INFO(method);
    REQUIRE(agent.stage() == 1);
    CHECK(agent.target_actor().params() == target_before);
    CHECK(agent.actor_adam().second_moment() == adam_v);
    CHECK(agent.actor_adam().steps() == adam_t);
    CHECK(agent.actor().batch_norm().count() == bn_count);
    CHECK(agent.acting_actor().params() == agent.actor().params());  // acting net refreshed
    CHECK(agent.actor().input_dl().all_enabled());
    CHECK(agent.target_actor().output_dl().all_enabled());
    if (method == "ewc") {
      CHECK(agent.actor().params() == agent.ewc()->source());
      CHECK(agent.actor().params() != actor_before);  // the best episode was not the last one here
      CHECK(agent.ewc()->fisher().maxCoeff() == Approx(1.0));
    } else {
      CHECK(agent.actor().params() == actor_before);
    }
  }
}

TEST_CASE("the reset options restart BN statistics and clear the Adam state at a transfer", "[agents]") {
  auto patch = hide_dims_23("initialization", 6);
  patch["transfer"]["reset_batch_norm"] = true;
  patch["transfer"]["reset_adam"] = true;
  const auto spec = point_mass_job("ddpg", patch);
  auto env = env_of(spec);
  agents::Ddpg agent(spec, 4, 4, staged(spec));
  for (int e = 0; e < 6; ++e) runner::play_episode(*env, agent, 0, true, 0.99);
  REQUIRE(agent.actor_adam().steps() > 0);
  agent.begin_episode(env->reset(0), env->reset_reward(), true);
  CHECK(agent.actor_adam().steps() == 0);
  CHECK(agent.actor().batch_norm().count() == Approx(50));  // the last episode's states (nfac_cacla_test.cpp)
}
