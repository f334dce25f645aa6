// `sprout-worker eval RESULT [--policy best|final] [--episodes N] [--job JOB] [--json]`: test episodes (no noise)
// of a saved actor, in the env and agent rebuilt from the result's job spec.
//
// Env seeds: episode 0 uses the seed run_job gave the recorded test episode of the snapshot (so it replays that
// episode: its return must equal the recorded one), the others successive draws of the job's "eval" stream
// H(seed, "eval"). The current envs reset deterministically, ignoring the seed.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/runner/replay.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/seed.hpp"

namespace sprout::worker {
namespace {

struct EvalOptions {
  std::string result_path;          // the result JSON
  std::string policy = "best";      // best | final
  int episodes = 1;                 // test episodes to play
  std::optional<std::string> job;   // the job spec, for results without a "spec" field
  bool json = false;                // one JSON object instead of text
};

struct EvalEpisode {
  std::uint64_t env_seed = 0;
  runner::EpisodeOutcome outcome;
};

ojson episode_json(int i, const EvalEpisode& e) {
  ojson j = {{"episode", i},
             {"env_seed", e.env_seed},
             {"steps", e.outcome.steps},
             {"return", json_real(e.outcome.return_)},
             {"discounted_return", json_real(e.outcome.discounted_return)},
             {"terminated", e.outcome.terminated}};
  if (e.outcome.diverged) j["diverged"] = *e.outcome.diverged;
  return j;
}

int eval_command(const EvalOptions& o) {
  const runner::Policy policy = parse_policy(o.policy);
  const LoadedResult loaded = load_result(o.result_path, o.job);
  const protocol::ActorSnapshot& actor = policy_actor(loaded.result, policy);
  if (actor.parameters.empty())
    throw util::InputError("the result holds no " + o.policy + " actor",
                           {o.result_path, "/" + o.policy + "_actor/parameters", "[]", "a saved actor"});
  runner::Replay replay = runner::make_replay(loaded.spec, actor, o.result_path + " /" + o.policy + "_actor");
  const std::optional<protocol::TestEpisode> recorded = runner::recorded_test(loaded.result, policy);

  std::vector<EvalEpisode> played;
  util::Rng eval_seeds = util::stream_rng(loaded.spec.seed, "eval");
  double steps = 0, ret = 0, disc = 0;
  for (int i = 0; i < o.episodes; ++i) {
    EvalEpisode e;
    e.env_seed = i == 0 && recorded ? runner::test_env_seed(loaded.spec, recorded->episode, recorded->index)
                                    : eval_seeds.next_u64();
    e.outcome = runner::play_episode(*replay.env, *replay.agent, e.env_seed, false, replay.gamma);
    steps += e.outcome.steps;
    ret += e.outcome.return_;
    disc += e.outcome.discounted_return;
    played.push_back(e);
  }
  const double n = o.episodes;
  const bool reproduced = recorded && played[0].outcome.return_ == recorded->return_ &&
                          played[0].outcome.discounted_return == recorded->discounted_return;
  const std::string seeds_note =
      std::string(recorded ? "episode 0 replays the env seed of the recorded test episode; " : "") +
      "other episodes use the job's \"eval\" stream H(seed, \"eval\"); the current envs reset deterministically";

  if (o.json) {
    ojson episodes = ojson::array();
    for (int i = 0; i < o.episodes; ++i) episodes.push_back(episode_json(i, played[static_cast<std::size_t>(i)]));
    ojson rec = nullptr;
    if (recorded)
      rec = {{"episode", recorded->episode},
             {"index", recorded->index},
             {"env_seed", played[0].env_seed},
             {"steps", recorded->steps},
             {"return", json_real(recorded->return_)},
             {"discounted_return", json_real(recorded->discounted_return)}};
    ojson out = {{"result", o.result_path},
                 {"job_id", loaded.result.job_id},
                 {"spec_source", loaded.spec_source},
                 {"env", loaded.spec.env.name},
                 {"algorithm", protocol::algorithm_name(loaded.spec.algorithm.name)},
                 {"policy", o.policy},
                 {"actor_episode", actor.episode},
                 {"gamma", replay.gamma},
                 {"seeds", seeds_note},
                 {"episodes", episodes},
                 {"mean", {{"steps", steps / n}, {"return", json_real(ret / n)}, {"discounted_return", json_real(disc / n)}}},
                 {"recorded", rec},
                 {"reproduced", recorded ? ojson(reproduced) : ojson(nullptr)}};
    std::cout << out.dump() << std::endl;
    return 0;
  }
  std::printf("eval of %s: job %s, env %s, %s, %s actor (taken after learning episode %d)\n", o.result_path.c_str(),
              loaded.result.job_id.c_str(), loaded.spec.env.name.c_str(),
              protocol::algorithm_name(loaded.spec.algorithm.name), o.policy.c_str(), actor.episode);
  std::printf("job spec from %s; env seeds: %s\n", loaded.spec_source.c_str(), seeds_note.c_str());
  std::printf("%8s %21s %7s %16s %16s\n", "episode", "env seed", "steps", "return", "discounted");
  for (int i = 0; i < o.episodes; ++i) {
    const EvalEpisode& e = played[static_cast<std::size_t>(i)];
    std::printf("%8d %21llu %7d %16.8g %16.8g%s%s\n", i, static_cast<unsigned long long>(e.env_seed), e.outcome.steps,
                e.outcome.return_, e.outcome.discounted_return, e.outcome.terminated ? "  terminated" : "",
                e.outcome.diverged ? ("  diverged: " + *e.outcome.diverged).c_str() : "");
  }
  std::printf("%8s %21s %7.1f %16.8g %16.8g\n", "mean", "", steps / n, ret / n, disc / n);
  if (recorded)
    std::printf("recorded test episode (after learning episode %d, test %d): return %.17g, discounted %.17g -> %s\n",
                recorded->episode, recorded->index, recorded->return_, recorded->discounted_return,
                reproduced ? "reproduced exactly by episode 0" : "NOT reproduced by episode 0");
  else
    std::printf("no recorded test episode for the %s actor\n", o.policy.c_str());
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<EvalOptions>();
  auto* eval = app.add_subcommand("eval", "play test episodes (no noise) of an actor saved in a result");
  eval->add_option("RESULT", o->result_path, "the result (JSON) written by run")->required();
  eval->add_option("--policy", o->policy, "which saved actor: best or final (also called last)")
      ->transform(policy_names());
  eval->add_option("--episodes,-n", o->episodes, "test episodes to play")->check(CLI::Range(1, 1000000));
  eval->add_option("--job", o->job, "the job spec, for results that carry none");
  eval->add_flag("--json", o->json, "one JSON object instead of text");
  eval->callback([o, &action] { action = [o] { return eval_command(*o); }; });
}

}  // namespace sprout::worker
