// NFAC's CACLA step in the authors' order (REFERENCE.md 19.20), on crafted batches and on real episodes; and the
// batch-norm treatments at a transfer (reset_batch_norm, ungated_bn_statistics).
#include <catch2/catch.hpp>

#include "job_fixture.hpp"
#include "sprout/agents/ddpg.hpp"
#include "sprout/agents/nfac.hpp"
#include "sprout/envs/point_mass.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/runner/runner.hpp"

using namespace sprout;
using nn::Matrix;
using nn::Mode;
using nn::Scalar;
using nn::Vector;
using sprout::testing::hide_dims_23;
using sprout::testing::point_mass_job;

namespace {

nn::Mlp actor_net(std::uint64_t seed) {
  nn::Mlp net({3, {5, 4}, 2, nn::Activation::leaky_relu, true});
  util::Rng rng(seed);
  net.init_normal(rng, 0.3);
  return net;
}

Matrix batch(int rows, int cols, std::uint64_t seed) {
  util::Rng rng(seed);
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<Scalar>(rng.normal(0.5, 2.0));
  return m;
}

// The running sums after `k` training forwards of the same batch from empty statistics (REFERENCE.md 6.1).
struct Running {
  Scalar count;
  Vector mean_sum, var_sum;
};
Running after_forwards(const Matrix& x, int k) {
  const auto n = static_cast<Scalar>(x.cols());
  const Vector mean = x.rowwise().mean();
  const Vector var = (x.colwise() - mean).array().square().rowwise().sum() / (n - 1);  // unbiased
  Running r{0, Vector::Zero(x.rows()), Vector::Zero(x.rows())};
  for (int i = 0; i < k; ++i) {
    r.count = Scalar(0.999) * r.count + n;
    r.mean_sum = Scalar(0.999) * r.mean_sum + n * mean;
    r.var_sum = Scalar(0.999) * r.var_sum + n * var;
  }
  return r;
}

agents::StagedDims staged(const protocol::JobSpec& spec) {
  const auto plan = protocol::resolve_plan(spec);
  return {plan.state_stage, plan.action_stage};
}

}  // namespace

TEST_CASE("CACLA: the running statistics after one update are those of the whole batch, to the formula", "[agents]") {
  nn::Mlp net = actor_net(1);
  const Matrix s = batch(3, 7, 2), targets = batch(2, 7, 3);
  Vector pulls = Vector::Zero(7);
  pulls[1] = pulls[4] = 1;  // two samples pull; the five others stay in the batch
  int steps_taken = 0;
  agents::cacla_update(net, s, targets, pulls, 3, [&] { ++steps_taken; });
  CHECK(steps_taken == 3);
  const Running expected = after_forwards(s, 3);
  CHECK(net.batch_norm().count() == Approx(expected.count).epsilon(1e-12));
  for (int i = 0; i < 3; ++i) {
    CHECK(net.batch_norm().mean_sum()[i] == Approx(expected.mean_sum[i]).epsilon(1e-12));
    CHECK(net.batch_norm().var_sum()[i] == Approx(expected.var_sum[i]).epsilon(1e-12));
  }
}

TEST_CASE("CACLA: with nothing to pull, one training forward updates the statistics and no step is taken", "[agents]") {
  nn::Mlp net = actor_net(4);
  const Vector before = net.params();
  const Matrix s = batch(3, 6, 5);
  int steps_taken = 0;
  agents::cacla_update(net, s, Matrix::Zero(2, 6), Vector::Zero(6), 10, [&] { ++steps_taken; });
  CHECK(steps_taken == 0);
  CHECK(net.params() == before);
  const Running expected = after_forwards(s, 1);
  CHECK(net.batch_norm().count() == Approx(expected.count));
  CHECK(net.batch_norm().mean_sum()[2] == Approx(expected.mean_sum[2]));
}

TEST_CASE("CACLA: a sample that does not pull contributes nothing to the gradient", "[agents]") {
  const Matrix s = batch(3, 5, 6);
  Matrix targets = batch(2, 5, 7);
  Vector pulls = Vector::Ones(5);
  pulls[2] = 0;
  auto grads_of = [&](const Matrix& t) {
    nn::Mlp net = actor_net(8);
    Vector g;
    agents::cacla_update(net, s, t, pulls, 1, [&] { g = net.grads(); });
    return g;
  };
  const Vector g = grads_of(targets);
  CHECK(g.norm() > 0);
  targets.col(2) << 1e6, -1e6;  // only the non-pulling sample's target changes
  CHECK(grads_of(targets) == g);
  pulls[2] = 1;  // and it does matter once it pulls
  CHECK((grads_of(targets) - g).norm() > 1.0);
}

TEST_CASE("CACLA: the error comes from the running statistics after the step's training forward", "[agents]") {
  const Matrix s = batch(3, 6, 9), targets = batch(2, 6, 10);
  const Vector pulls = Vector::Ones(6);
  nn::Mlp net = actor_net(11);
  nn::Mlp by_hand = actor_net(11);
  nn::Mlp old_order = actor_net(11);
  Vector g;
  agents::cacla_update(net, s, targets, pulls, 1, [&] { g = net.grads(); });
  // The authors' order: training forward (statistics updated), then the running-statistics output.
  by_hand.forward(s, Mode::train);
  Matrix error = by_hand.predict(s) - targets;
  by_hand.backward(error, true, false);
  CHECK((g - by_hand.grads()).norm() <= 1e-12 * std::max<Scalar>(1, g.norm()));
  // The order Sprout had before: the running output taken before the training forward (empty statistics).
  error = old_order.predict(s) - targets;
  old_order.forward(s, Mode::train);
  old_order.backward(error, true, false);
  CHECK((g - old_order.grads()).norm() > 1e-3 * g.norm());
}

TEST_CASE("NFAC: the first episode's statistics are those of every state it visited", "[agents]") {
  // point_mass rewards are negative and the fresh critic is near 0, so the first episode has no positive delta:
  // the update is one training forward over the whole episode, and the weights do not move.
  const auto spec = point_mass_job("nfac", {{"algorithm", {{"params", {{"actor_steps", 5}}}}}});
  auto env = envs::make_env(spec.env.name, spec.env.params);
  agents::Nfac agent(spec, 4, 4, staged(spec));
  const Vector weights = agent.actor().params();
  std::vector<Vector> states;
  std::span<const double> obs = env->reset(0);
  agent.begin_episode(obs, env->reset_reward(), true);
  for (int t = 0; t < 50; ++t) {
    states.push_back(Eigen::Map<const Eigen::VectorXd>(obs.data(), 4).cast<Scalar>());
    const envs::StepResult& r = env->step(agent.act());
    agent.observe(r.reward, r.observation, r.terminated);
    obs = r.observation;
    if (r.terminated || r.truncated) break;
  }
  agent.end_episode();
  REQUIRE(agent.last_positive_samples() == 0);
  CHECK(agent.actor().params() == weights);
  Matrix x(4, static_cast<Eigen::Index>(states.size()));
  for (std::size_t i = 0; i < states.size(); ++i) x.col(static_cast<Eigen::Index>(i)) = states[i];
  const Running expected = after_forwards(x, 1);
  const nn::BatchNorm& bn = agent.acting_actor().batch_norm();
  CHECK(bn.count() == Approx(static_cast<double>(states.size())));
  for (int i = 0; i < 4; ++i) CHECK(bn.mean_sum()[i] == Approx(expected.mean_sum[i]).margin(1e-12));
}

TEST_CASE("reset_batch_norm restarts the statistics from the last episode's states: never an empty count", "[agents]") {
  for (const std::string algorithm : {"ddpg", "nfac"}) {
    auto patch = hide_dims_23("initialization", 4, 0.5);
    patch["transfer"]["reset_batch_norm"] = true;
    const auto spec = point_mass_job(algorithm, patch);
    auto env = envs::make_env(spec.env.name, spec.env.params);
    std::unique_ptr<agents::ActorAgent> agent;
    if (algorithm == "ddpg")
      agent = std::make_unique<agents::Ddpg>(spec, 4, 4, staged(spec));
    else
      agent = std::make_unique<agents::Nfac>(spec, 4, 4, staged(spec));
    for (int e = 0; e < 4; ++e) runner::play_episode(*env, *agent, 0, true, 0.99);
    agent->begin_episode(env->reset(0), env->reset_reward(), true);  // the transfer
    const nn::BatchNorm& bn = agent->acting_actor().batch_norm();
    INFO(algorithm);
    CHECK(bn.count() == Approx(50));  // one episode of 50 states, as if one training forward had seen them
    // The dims that just opened have statistics of their own: the acting net no longer scales them by 1/sqrt(eps).
    for (int i = 2; i < 4; ++i) CHECK(bn.var_sum()[i] / bn.count() > 1e-4);
  }
}

TEST_CASE("ungated_bn_statistics: hidden dims keep their own statistics and a zero input until they open", "[agents]") {
  auto patch = hide_dims_23("initialization", 3, 0.5);
  patch["transfer"]["ungated_bn_statistics"] = true;
  const auto spec = point_mass_job("nfac", patch);
  auto env = envs::make_env(spec.env.name, spec.env.params);
  agents::Nfac agent(spec, 4, 4, staged(spec));
  for (int e = 0; e < 3; ++e) runner::play_episode(*env, agent, 0, true, 0.99);
  const nn::Mlp& acting = agent.acting_actor();
  const nn::BatchNorm& bn = acting.batch_norm();
  for (int i = 2; i < 4; ++i) CHECK(bn.var_sum()[i] / bn.count() > 1e-4);  // gathered while hidden
  // While hidden, the dims change nothing: the output is the same whatever their value.
  Matrix x = Matrix::Constant(4, 1, 0.3), y = x;
  y(2, 0) = -5;
  y(3, 0) = 7;
  CHECK(acting.predict(x) == acting.predict(y));
  // The reference leaves their statistics at 0.
  auto reference = hide_dims_23("initialization", 3, 0.5);
  const auto ref_spec = point_mass_job("nfac", reference);
  agents::Nfac ref_agent(ref_spec, 4, 4, staged(ref_spec));
  for (int e = 0; e < 3; ++e) runner::play_episode(*env, ref_agent, 0, true, 0.99);
  CHECK(ref_agent.acting_actor().batch_norm().var_sum()[2] == 0);
  // The option is a late field: left out of the canonical form (and so the job id) while false.
  CHECK(protocol::canonical_text(ref_spec).find("ungated_bn_statistics") == std::string::npos);
  CHECK(protocol::canonical_text(spec).find("\"ungated_bn_statistics\":true") != std::string::npos);
}
