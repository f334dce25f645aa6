#include "sprout/runner/replay.hpp"

#include "sprout/agents/factory.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/seed.hpp"

namespace sprout::runner {
namespace {

void check_length(std::size_t got, long expected, const std::string& source, const std::string& field) {
  if (static_cast<long>(got) != expected)
    throw util::InputError("actor snapshot does not fit the job's actor",
                           {source, field, std::to_string(got) + " values", std::to_string(expected) + " values"});
}

}  // namespace

Replay make_replay(const protocol::JobSpec& spec, const protocol::ActorSnapshot& actor, const std::string& source) {
  Replay r;
  r.env = envs::make_env(spec.env.name, spec.env.params);
  const auto& info = r.env->info();
  const protocol::ResolvedPlan plan = protocol::resolve_plan(spec);
  r.agent = agents::make_agent(spec, info.obs_dim, info.action_dim, {plan.state_stage, plan.action_stage});
  r.gamma = job_gamma(spec);
  const nn::MlpState fresh = r.agent->actor_state();
  check_length(actor.parameters.size(), fresh.params.size(), source, "parameters");
  check_length(actor.bn_running.size(), fresh.bn_mean_sum.size() == 0 ? 0 : 1 + 2 * fresh.bn_mean_sum.size(), source,
               "bn_running");
  check_length(actor.state_mask.size(), fresh.input_theta.size(), source, "state_mask");
  check_length(actor.action_mask.size(), fresh.output_theta.size(), source, "action_mask");
  r.agent->load_actor(from_snapshot(actor));
  return r;
}

std::uint64_t test_env_seed(const protocol::JobSpec& spec, int episode, int index) {
  util::Rng env_rng = util::stream_rng(spec.seed, util::stream::kEnv);
  const long draws = static_cast<long>(episode) * (1 + spec.budget.test_episodes) + 1 + index;
  for (long i = 0; i < draws; ++i) (void)env_rng.next_u64();
  return env_rng.next_u64();
}

std::optional<protocol::TestEpisode> recorded_test(const protocol::JobResult& result, Policy policy) {
  const auto& tests = result.tests;
  if (policy == Policy::final) {
    if (result.learning.empty()) return std::nullopt;
    const int last = result.learning.back().episode;
    for (const auto& t : tests)
      if (t.episode == last && t.index == 0 && result.final_actor.episode == last) return t;
    return std::nullopt;
  }
  std::optional<protocol::TestEpisode> best;
  for (const auto& t : tests)
    if (!best || t.discounted_return > best->discounted_return) best = t;
  if (best && best->episode != result.best_actor.episode) return std::nullopt;
  return best;
}

}  // namespace sprout::runner
