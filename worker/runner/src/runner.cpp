#include "sprout/runner/runner.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "sprout/agents/factory.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/seed.hpp"

namespace sprout::runner {

double job_gamma(const protocol::JobSpec& spec) {
  switch (spec.algorithm.name) {
    case protocol::Algorithm::ddpg: return spec.algorithm.ddpg.gamma;
    case protocol::Algorithm::nfac: return spec.algorithm.nfac.gamma;
    case protocol::Algorithm::dummy: return 0.99;
  }
  return 0.99;
}

EpisodeOutcome play_episode(envs::Env& env, agents::Agent& agent, std::uint64_t env_seed, bool learning, double gamma) {
  EpisodeOutcome out;
  const auto obs = env.reset(env_seed);
  const double reset_reward = env.reset_reward();
  agent.begin_episode(obs, reset_reward, learning);
  out.discounted_return = reset_reward;
  double discount = 1.0;
  for (;;) {
    const envs::StepResult& r = env.step(agent.act());
    ++out.steps;
    if (r.diverged) {
      out.diverged = *r.diverged;
      return out;
    }
    for (double v : r.observation)
      if (!std::isfinite(v)) {
        out.diverged = "non-finite observation at step " + std::to_string(out.steps);
        return out;
      }
    out.return_ += r.reward;
    discount *= gamma;
    out.discounted_return += discount * r.reward;
    agent.observe(r.reward, r.observation, r.terminated);
    if (r.terminated || r.truncated) {
      out.terminated = r.terminated;
      break;
    }
  }
  agent.end_episode();
  if (!out.diverged && agent.diverged()) out.diverged = agent.diverged();
  return out;
}

protocol::ActorSnapshot to_snapshot(const nn::MlpState& s, int episode) {
  protocol::ActorSnapshot snap;
  snap.parameters.assign(s.params.data(), s.params.data() + s.params.size());
  if (s.bn_mean_sum.size() > 0) {
    snap.bn_running.push_back(static_cast<double>(s.bn_count));
    snap.bn_running.insert(snap.bn_running.end(), s.bn_mean_sum.data(), s.bn_mean_sum.data() + s.bn_mean_sum.size());
    snap.bn_running.insert(snap.bn_running.end(), s.bn_var_sum.data(), s.bn_var_sum.data() + s.bn_var_sum.size());
  }
  snap.state_mask.assign(s.input_theta.data(), s.input_theta.data() + s.input_theta.size());
  snap.action_mask.assign(s.output_theta.data(), s.output_theta.data() + s.output_theta.size());
  snap.episode = episode;
  return snap;
}

namespace {
nn::Vector to_vector(const std::vector<double>& v, std::size_t from, std::size_t count) {
  nn::Vector out(static_cast<Eigen::Index>(count));
  for (std::size_t i = 0; i < count; ++i) out[static_cast<Eigen::Index>(i)] = static_cast<nn::Scalar>(v[from + i]);
  return out;
}
}  // namespace

nn::MlpState from_snapshot(const protocol::ActorSnapshot& snap) {
  nn::MlpState s;
  s.params = to_vector(snap.parameters, 0, snap.parameters.size());
  if (!snap.bn_running.empty()) {
    const std::size_t dim = (snap.bn_running.size() - 1) / 2;
    s.bn_count = static_cast<nn::Scalar>(snap.bn_running[0]);
    s.bn_mean_sum = to_vector(snap.bn_running, 1, dim);
    s.bn_var_sum = to_vector(snap.bn_running, 1 + dim, dim);
  }
  s.input_theta = to_vector(snap.state_mask, 0, snap.state_mask.size());
  s.output_theta = to_vector(snap.action_mask, 0, snap.action_mask.size());
  return s;
}

protocol::JobResult run_job(const protocol::JobSpec& spec, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  auto env = envs::make_env(spec.env.name, spec.env.params);
  const auto& info = env->info();
  const protocol::ResolvedPlan plan = protocol::resolve_plan(spec);
  auto agent = agents::make_agent(spec, info.obs_dim, info.action_dim, {plan.state_stage, plan.action_stage});
  util::Rng env_rng = util::stream_rng(spec.seed, util::stream::kEnv);
  const double gamma = job_gamma(spec);

  protocol::JobResult result;
  result.job_id = protocol::job_id(spec);
  result.build_id = util::build_id();
  result.spec = protocol::canonicalize(spec);
  double best_test = -std::numeric_limits<double>::infinity();
  Progress progress;
  progress.total = spec.budget.learning_episodes;
  for (int episode = 0; episode < spec.budget.learning_episodes; ++episode) {
    const int stage_before = agent->stage();
    const EpisodeOutcome learned = play_episode(*env, *agent, env_rng.next_u64(), true, gamma);
    if (agent->stage() != stage_before) result.transfers.push_back({episode, agent->stage()});
    result.learning.push_back({episode, learned.steps, learned.return_, learned.discounted_return, agent->stage()});
    if (learned.diverged) {
      result.status = protocol::JobStatus::diverged;
      result.diverged_episode = episode;
      result.diverged_reason = *learned.diverged;
      break;
    }
    progress.test_return = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k < spec.budget.test_episodes; ++k) {
      const EpisodeOutcome tested = play_episode(*env, *agent, env_rng.next_u64(), false, gamma);
      result.tests.push_back({episode, k, tested.steps, tested.return_, tested.discounted_return});
      progress.test_return = tested.return_;
      if (tested.diverged) {
        result.status = protocol::JobStatus::diverged;
        result.diverged_episode = episode;
        result.diverged_reason = *tested.diverged;
        break;
      }
      if (tested.discounted_return > best_test) {
        best_test = tested.discounted_return;
        result.best_actor = to_snapshot(agent->actor_state(), episode);
      }
    }
    if (result.status == protocol::JobStatus::diverged) break;
    if (options.on_progress) {
      progress.episode = episode + 1;
      progress.stage = agent->stage();
      progress.train_return = learned.return_;
      progress.best_test_discounted = best_test;
      progress.elapsed_s = elapsed();
      options.on_progress(progress);
    }
  }
  result.final_actor = to_snapshot(agent->actor_state(), static_cast<int>(result.learning.size()) - 1);
  if (result.best_actor.parameters.empty()) result.best_actor = result.final_actor;
  result.wall_time_s = elapsed();
  return result;
}

}  // namespace sprout::runner
